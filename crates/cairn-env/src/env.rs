//! The goal-conditioned environment trait and the values it exchanges.

use serde::{Deserialize, Serialize};

use crate::{ActionSpace, EnvError, Layout, RewardFunction, SparseReward};

/// What an agent sees: the observation proper and the two goals.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct GoalObservation {
    /// The state as the agent sees it (`EnvSpec::observation_layout`).
    pub observation: Vec<f32>,
    /// The goal the current state achieves (`EnvSpec::goal_layout`).
    pub achieved_goal: Vec<f32>,
    /// The goal the agent is asked to reach (`EnvSpec::goal_layout`).
    pub desired_goal: Vec<f32>,
}

/// The outcome of one environment step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Step {
    /// The observation after the step.
    pub observation: GoalObservation,
    /// `spec.reward` applied to the new achieved goal and the desired goal.
    pub reward: f32,
    /// The episode ended by reaching a terminal state (bootstrapping stops here).
    pub terminated: bool,
    /// The episode ended by its time limit (bootstrapping does not stop here).
    pub truncated: bool,
    /// The new achieved goal is within the threshold of the desired goal.
    pub success: bool,
}

/// Everything fixed about an environment: sizes, layouts, reward, time limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// A short identifier, e.g. `door-key-15`.
    pub name: String,
    /// Named components of the observation vector.
    pub observation_layout: Layout,
    /// Named components of the goal vector (achieved and desired goals share it).
    pub goal_layout: Layout,
    /// The actions accepted by `step`.
    pub action_space: ActionSpace,
    /// Steps after which an episode is truncated.
    pub max_episode_steps: usize,
    /// The sparse reward of the task.
    pub reward: SparseReward,
    /// Whether reaching the episode's final goal (the one sampled by `reset`) ends the episode, as in DoorKey.
    /// A desired goal set from outside (a subgoal) never ends it: reaching a subgoal is only a success.
    pub terminates_on_success: bool,
}

impl EnvSpec {
    /// Length of the observation vector.
    #[must_use]
    pub fn observation_dim(&self) -> usize {
        self.observation_layout.dim()
    }

    /// Length of a goal vector.
    #[must_use]
    pub fn goal_dim(&self) -> usize {
        self.goal_layout.dim()
    }

    /// Length of an action.
    #[must_use]
    pub fn action_dim(&self) -> usize {
        self.action_space.dim()
    }

    /// Checks a goal's length and that its entries are finite.
    ///
    /// # Errors
    /// [`EnvError::GoalLength`] or [`EnvError::NonFiniteGoal`].
    pub fn validate_goal(&self, goal: &[f32]) -> Result<(), EnvError> {
        if goal.len() != self.goal_dim() {
            return Err(EnvError::GoalLength { expected: self.goal_dim(), got: goal.len() });
        }
        if let Some((index, &value)) = goal.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EnvError::NonFiniteGoal { index, value });
        }
        Ok(())
    }
}

/// A goal-conditioned environment with a sparse reward.
///
/// The contract (checked for every env by [`crate::conformance::check_env`]):
/// - `reset(seed)` samples the initial state and a final desired goal, deterministically from `seed`;
/// - `step` returns the reward that `spec().reward` gives on (new achieved goal, desired goal), `success` exactly when
///   that reward is 0, and `truncated` once `max_episode_steps` steps are taken without termination;
/// - `terminated` only when the new state reaches the episode's final goal (the one `reset` sampled) and
///   `spec().terminates_on_success` is set; reaching a desired goal set from outside is a `success`, never an end;
/// - a bad action (wrong length, NaN, infinite, not an index) is an `Err` and changes nothing;
/// - the desired goal can be replaced with `set_desired_goal` from the first reset on, between steps and after the
///   episode ended, until the next reset (this is how abstract demonstrations hand a subgoal over, also right after
///   an episode's last step); `observe` and the following steps then show it, and their reward is computed
///   against it;
/// - the desired goal does not change the dynamics: the same state and action lead to the same next state whatever
///   goal is shown (hindsight relabelling relies on it).
///
/// Handing a subgoal over, also after the episode ended:
///
/// ```
/// # #[cfg(feature = "test-envs")] {
/// use cairn_env::{EnvError, GoalEnv, envs::PointReach};
///
/// let mut env = PointReach::new();
/// let err = env.set_desired_goal(&[0.0, 0.0]).unwrap_err();
/// assert_eq!(err, EnvError::NotReset { call: "set_desired_goal" });
///
/// let first = env.reset(5);
/// env.set_desired_goal(&first.achieved_goal).unwrap();
/// let step = env.step(&[0.0, 0.0]).unwrap();
/// assert!(step.success && !step.terminated); // a subgoal reached is a success, not an end
/// while !env.step(&[0.0, 0.0]).unwrap().truncated {}
/// env.set_desired_goal(&[0.5, 0.5]).unwrap(); // allowed until the next reset
/// assert_eq!(env.observe().unwrap().desired_goal, [0.5, 0.5]);
/// assert!(matches!(env.step(&[0.0, 0.0]), Err(EnvError::EpisodeOver { .. })));
/// # }
/// ```
///
/// A `GoalEnv` is `Send`, so a vector of envs can be stepped on another thread (the Python binding's vector env
/// steps them with the interpreter's lock released).
pub trait GoalEnv: Send {
    /// The fixed description of the environment.
    fn spec(&self) -> &EnvSpec;

    /// Starts a new episode, deterministically from `seed`, and returns its first observation.
    fn reset(&mut self, seed: u64) -> GoalObservation;

    /// Applies one action.
    ///
    /// # Errors
    /// A bad action, a step before the first reset, or a step after the episode ended; the state is unchanged.
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError>;

    /// Replaces the desired goal shown from now until the next `reset`.
    ///
    /// Allowed from the first reset on, while the episode runs and after it ended (terminated or truncated): the
    /// demonstrator and the trainer hand the next subgoal over right after every step, the last one included.
    /// `observe` and the following steps show `goal` as the desired goal, and their reward and success are computed
    /// against it. A goal set from outside never ends the episode; only reaching the final goal sampled by `reset`
    /// may (see [`EnvSpec::terminates_on_success`]). Implementations check with [`EnvSpec::validate_goal`] and
    /// [`EpisodeClock::check_started`].
    ///
    /// # Errors
    /// [`EnvError::GoalLength`] or [`EnvError::NonFiniteGoal`] for a bad goal, [`EnvError::NotReset`] (naming
    /// `set_desired_goal`) before the first reset; the state is then unchanged.
    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError>;

    /// The current observation, without stepping (also after the episode ended, until the next reset).
    ///
    /// # Errors
    /// [`EnvError::NotReset`] (naming `observe`) before the first reset.
    fn observe(&self) -> Result<GoalObservation, EnvError>;

    /// The reward of `achieved` against `desired`, by the env's reward function.
    fn compute_reward(&self, achieved: &[f32], desired: &[f32]) -> f32 {
        self.spec().reward.reward(achieved, desired)
    }

    /// A picture of the env as it stands, for viewers (`render()` in the Python binding). `None` (the default)
    /// when the env cannot draw itself, or before the first reset.
    fn render(&self) -> Option<Frame> {
        None
    }
}

/// What [`GoalEnv::render`] draws.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Frame {
    /// An RGB picture, rows top to bottom, 3 bytes a pixel (`pixels.len() == width * height * 3`).
    Rgb {
        /// Width in pixels.
        width: u32,
        /// Height in pixels.
        height: u32,
        /// The pixels, row-major, RGB.
        pixels: Vec<u8>,
    },
    /// A text picture (a gridworld's cells), lines separated by `\n`.
    Text(String),
}

/// Step counting and end-of-episode bookkeeping shared by environments.
///
/// `step` starts with [`EpisodeClock::check_running`]; `set_desired_goal` and `observe` with
/// [`EpisodeClock::check_started`], since they stay allowed after the episode ended.
///
/// ```
/// use cairn_env::{EnvError, EpisodeClock};
/// let mut clock = EpisodeClock::new();
/// assert_eq!(clock.check_started("set_desired_goal"), Err(EnvError::NotReset { call: "set_desired_goal" }));
/// clock.reset();
/// assert!(clock.tick(false, 1)); // the time limit of 1 step: truncated
/// assert_eq!(clock.check_running(), Err(EnvError::EpisodeOver { steps: 1 }));
/// assert_eq!(clock.check_started("set_desired_goal"), Ok(()));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EpisodeClock {
    steps: usize,
    started: bool,
    over: bool,
}

impl EpisodeClock {
    /// A clock before the first reset.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Marks the start of an episode.
    pub fn reset(&mut self) {
        *self = Self { steps: 0, started: true, over: false };
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// Errors unless an episode is running: the check of `step`.
    ///
    /// # Errors
    /// [`EnvError::NotReset`] naming `step` before the first reset, [`EnvError::EpisodeOver`] after the episode ended.
    pub fn check_running(&self) -> Result<(), EnvError> {
        if !self.started {
            Err(EnvError::NotReset { call: "step" })
        } else if self.over {
            Err(EnvError::EpisodeOver { steps: self.steps })
        } else {
            Ok(())
        }
    }

    /// Errors unless an episode has been started (running or finished): the check of `set_desired_goal` and
    /// `observe`. `call` names the method in the error.
    ///
    /// # Errors
    /// [`EnvError::NotReset`] naming `call` before the first reset.
    pub fn check_started(&self, call: &'static str) -> Result<(), EnvError> {
        if self.started { Ok(()) } else { Err(EnvError::NotReset { call }) }
    }

    /// Counts one step and returns `truncated` (the time limit was hit without termination).
    pub fn tick(&mut self, terminated: bool, max_steps: usize) -> bool {
        self.steps += 1;
        let truncated = !terminated && self.steps >= max_steps;
        self.over = terminated || truncated;
        truncated
    }
}

/// Builds a [`Step`] from the new observation by the spec's reward, so every env computes reward and success alike.
///
/// `reached_final_goal` says whether the state reached the episode's final goal; with `terminates_on_success` that
/// ends the episode (`terminated`).
#[must_use]
pub fn make_step(
    spec: &EnvSpec,
    observation: GoalObservation,
    reached_final_goal: bool,
    clock: &mut EpisodeClock,
) -> Step {
    let success = spec.reward.is_success(&observation.achieved_goal, &observation.desired_goal);
    let reward = if success { 0.0 } else { -1.0 };
    let terminated = reached_final_goal && spec.terminates_on_success;
    let truncated = clock.tick(terminated, spec.max_episode_steps);
    Step { observation, reward, terminated, truncated, success }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_clock_names_the_call_before_the_first_reset() {
        let clock = EpisodeClock::new();
        assert_eq!(clock.check_running(), Err(EnvError::NotReset { call: "step" }));
        let err = clock.check_started("set_desired_goal").unwrap_err();
        assert_eq!(err.to_string(), "set_desired_goal called before the first reset");
        assert_eq!(clock.check_started("observe").unwrap_err().to_string(), "observe called before the first reset");
    }

    #[test]
    fn a_finished_episode_refuses_steps_but_not_goals() {
        let mut clock = EpisodeClock::new();
        clock.reset();
        assert!(!clock.tick(true, 10)); // terminated, not truncated
        assert_eq!(clock.check_running(), Err(EnvError::EpisodeOver { steps: 1 }));
        assert_eq!(clock.check_started("set_desired_goal"), Ok(()));
        clock.reset();
        assert_eq!(clock.check_running(), Ok(()));
    }
}
