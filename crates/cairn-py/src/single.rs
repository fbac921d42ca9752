//! One env of a task with its decomposition: what the Python `gymnasium.Env` of a task wraps.

use cairn_demo::{BoundDecomposition, Task};
use cairn_env::{EnvSpec, Frame, GoalEnv, GoalObservation, Step};

use crate::BindingError;

/// An env of a [`Task`], its bound decomposition, and the final goal of the running episode (what subgoals are
/// computed from, also while a subgoal is shown as the desired goal).
pub struct EnvHandle {
    env: Box<dyn GoalEnv>,
    spec: EnvSpec,
    decomposition: BoundDecomposition,
    final_goal: Option<Vec<f32>>,
}

impl std::fmt::Debug for EnvHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EnvHandle").field("spec", &self.spec.name).field("final_goal", &self.final_goal).finish()
    }
}

impl EnvHandle {
    /// A fresh env of `task`, its decomposition bound to the env's layouts.
    ///
    /// # Errors
    /// [`BindingError::Decomposition`] when the task's decomposition does not fit its env.
    pub fn new(task: &Task) -> Result<Self, BindingError> {
        Self::with_view(task, None)
    }

    /// A fresh env of `task` drawn from one of its views ([`Task::views`]; `None`: the env's own).
    ///
    /// # Errors
    /// [`BindingError::Decomposition`] for a view the task does not have (naming its views) or a decomposition
    /// that does not fit the env.
    pub fn with_view(task: &Task, view: Option<&str>) -> Result<Self, BindingError> {
        let env = match view {
            Some(view) => task.make_view(view)?,
            None => task.make_env(),
        };
        let spec = env.spec().clone();
        let decomposition = task.decomposition().bind(&spec.goal_layout, &spec.observation_layout)?;
        Ok(Self { env, spec, decomposition, final_goal: None })
    }

    /// The env's sizes, layouts, action space and reward.
    #[must_use]
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// The task's decomposition, bound to the env.
    #[must_use]
    pub fn decomposition(&self) -> &BoundDecomposition {
        &self.decomposition
    }

    /// Starts an episode; the same seed gives the same episode.
    pub fn reset(&mut self, seed: u64) -> GoalObservation {
        let observation = self.env.reset(seed);
        self.final_goal = Some(observation.desired_goal.clone());
        observation
    }

    /// One step.
    ///
    /// # Errors
    /// [`BindingError::Env`]: a bad action, a step before the first reset or after the episode ended; the env is
    /// unchanged.
    pub fn step(&mut self, action: &[f32]) -> Result<Step, BindingError> {
        self.env.step(action).map_err(|e| BindingError::env(None, e))
    }

    /// The current observation.
    ///
    /// # Errors
    /// [`BindingError::Env`] before the first reset.
    pub fn observe(&self) -> Result<GoalObservation, BindingError> {
        self.env.observe().map_err(|e| BindingError::env(None, e))
    }

    /// Shows `goal` as the desired goal until the next reset (how a subgoal is handed over).
    ///
    /// # Errors
    /// [`BindingError::Env`]: a goal of the wrong length or not finite, or a call before the first reset.
    pub fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), BindingError> {
        self.env.set_desired_goal(goal).map_err(|e| BindingError::env(None, e))
    }

    /// The running episode's final goal (the one its reset drew), after the first reset.
    #[must_use]
    pub fn final_goal(&self) -> Option<&[f32]> {
        self.final_goal.as_deref()
    }

    /// Subgoal `k` of the decomposition at a state (its achieved goal and observation), against the running
    /// episode's final goal.
    ///
    /// # Errors
    /// [`BindingError::NotReset`] before the first reset; [`BindingError::Decomposition`] for `k` out of range or
    /// vectors of the wrong length.
    pub fn subgoal(&self, k: usize, achieved: &[f32], observation: &[f32]) -> Result<Vec<f32>, BindingError> {
        let final_goal = self.final_goal().ok_or(BindingError::NotReset { call: "subgoal" })?;
        Ok(self.decomposition.subgoal(k, achieved, final_goal, observation)?)
    }

    /// The reward of every pair of goals: `achieved` and `desired` hold the same number of goals, one after another.
    ///
    /// # Errors
    /// [`BindingError::Size`] when the lengths differ or are not a whole number of goals.
    pub fn compute_rewards(&self, achieved: &[f32], desired: &[f32]) -> Result<Vec<f32>, BindingError> {
        compute_rewards(self.env.as_ref(), achieved, desired)
    }

    /// A picture of the env, when it draws itself (see [`GoalEnv::render`]).
    #[must_use]
    pub fn render(&self) -> Option<Frame> {
        self.env.render()
    }
}

/// What a task's env draws: `"rgb_array"` for pictures, `"ansi"` for text (Gymnasium's names of the render modes),
/// `None` when it does not draw itself. Found by drawing a fresh env once after a reset.
#[must_use]
pub fn render_mode(task: &Task) -> Option<&'static str> {
    let mut env = task.make_env();
    env.reset(0);
    env.render().map(|frame| match frame {
        Frame::Rgb { .. } => "rgb_array",
        Frame::Text(_) => "ansi",
    })
}

/// The reward of every pair of goals by `env`'s reward function (see [`EnvHandle::compute_rewards`]).
pub(crate) fn compute_rewards(env: &dyn GoalEnv, achieved: &[f32], desired: &[f32]) -> Result<Vec<f32>, BindingError> {
    let goal_dim = env.spec().goal_dim();
    if achieved.len() != desired.len() {
        return Err(BindingError::Size { what: "desired_goal", expected: achieved.len(), got: desired.len() });
    }
    if goal_dim == 0 || !achieved.len().is_multiple_of(goal_dim) {
        let expected = achieved.len().div_ceil(goal_dim.max(1)) * goal_dim;
        return Err(BindingError::Size { what: "achieved_goal", expected, got: achieved.len() });
    }
    Ok(achieved
        .chunks_exact(goal_dim)
        .zip(desired.chunks_exact(goal_dim))
        .map(|(a, d)| env.compute_reward(a, d))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn handle(name: &str) -> EnvHandle {
        EnvHandle::new(&cairn_tasks::find(name).unwrap()).unwrap()
    }

    #[test]
    fn batched_rewards_equal_the_rewards_of_the_steps() {
        let mut env = handle("point-reach");
        let first = env.reset(3);
        let (mut achieved, mut desired, mut rewards) = (Vec::new(), Vec::new(), Vec::new());
        let mut action = vec![0.5, -0.5];
        for t in 0..20 {
            action[0] = if t % 2 == 0 { 0.7 } else { -0.2 };
            let step = env.step(&action).unwrap();
            achieved.extend(&step.observation.achieved_goal);
            desired.extend(&step.observation.desired_goal);
            rewards.push(step.reward);
        }
        assert_eq!(env.compute_rewards(&achieved, &desired).unwrap(), rewards);
        assert_eq!(env.final_goal().unwrap(), first.desired_goal);
        let err = env.compute_rewards(&achieved[..3], &desired[..3]).unwrap_err().to_string();
        assert_eq!(err, "achieved_goal has 3 entries, expected 4");
        let err = env.compute_rewards(&achieved[..2], &desired[..4]).unwrap_err().to_string();
        assert_eq!(err, "desired_goal has 4 entries, expected 2");
    }

    #[test]
    fn subgoals_come_from_the_final_goal_of_the_episode_while_another_goal_is_shown() {
        let mut env = handle("chest-push");
        assert!(matches!(env.subgoal(0, &[], &[]), Err(BindingError::NotReset { call: "subgoal" })));
        let start = env.reset(7);
        let last = env.decomposition().last_index();
        let achieved = &start.achieved_goal;
        let final_goal = env.subgoal(last, achieved, &start.observation).unwrap();
        assert_eq!(final_goal, start.desired_goal);
        let open_door = env.subgoal(0, achieved, &start.observation).unwrap();
        env.set_desired_goal(&open_door).unwrap();
        assert_eq!(env.observe().unwrap().desired_goal, open_door);
        assert_eq!(env.subgoal(last, achieved, &start.observation).unwrap(), start.desired_goal);
        assert!(env.subgoal(last + 1, achieved, &start.observation).is_err());
    }

    #[test]
    fn rapier_tasks_draw_pictures_and_door_key_text() {
        let mut env = handle("chest-pick");
        assert!(env.render().is_none(), "nothing to draw before the first reset");
        env.reset(1);
        let Some(Frame::Rgb { width, height, pixels }) = env.render() else { panic!("an RGB frame") };
        assert_eq!(pixels.len(), (width * height * 3) as usize);
        assert!(pixels.iter().any(|&p| p != pixels[0]), "not a blank picture");
        assert_eq!(render_mode(&cairn_tasks::find("chest-pick").unwrap()), Some("rgb_array"));
        assert_eq!(render_mode(&cairn_tasks::find("door-key-25").unwrap()), Some("ansi"));
        assert_eq!(render_mode(&cairn_tasks::find("point-reach").unwrap()), None);
        let mut grid = handle("door-key-15");
        grid.reset(1);
        let Some(Frame::Text(text)) = grid.render() else { panic!("a text frame") };
        // 15 rows of 15 cells, then the agent's status line.
        assert!(text.lines().take(15).all(|row| row.chars().count() == 15), "{text}");
        assert!(text.contains('K') && text.contains('G'));
    }
}
