//! One episode of an env under a demonstrator's plan: stepping, handing subgoals over, and recording.

use cairn_env::{Episode, GoalEnv, GoalObservation};

use crate::{DemoError, Demonstrator, EpisodeTracker, Plan};

/// Whether a [`Rollout`] records its transitions (training) or only follows the episode (tests).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Recording {
    /// Record every transition, for [`Rollout::finish`].
    On,
    /// Record nothing: a test episode.
    Off,
}

/// What one [`Rollout::step`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutStep {
    /// The env's reward for the step, against the goal it was shown.
    pub reward: f32,
    /// The episode ended in a terminal state.
    pub terminated: bool,
    /// The episode ended at its time limit.
    pub truncated: bool,
    /// The subgoal pursued during the step was achieved, and the next one handed over.
    pub switched: bool,
    /// The subtask index pursued during the step (the one recorded with its transition).
    pub subtask: usize,
}

/// One episode of an env under a [`Plan`]: the calls an abstract demonstration makes in a fixed order, done in one
/// place.
///
/// [`Rollout::start`] resets the env, starts the plan's [`EpisodeTracker`] and shows the env the first subgoal.
/// Each [`Rollout::step`] steps the env, lets the tracker switch to the next subgoal when the current one is
/// achieved, hands the env the subgoal now current (also after the last step, so that the stored episode's last
/// state shows it), and records the transition. [`Rollout::finish`] turns the recorded episode into the nested
/// prefix episodes to store. The recorded episode's `terminated` is the env's: set on the step that ended it.
///
/// ```
/// use cairn_demo::{Decomposition, Demonstrator, DemonstratorConfig, Plan, Recording, Rollout};
/// use cairn_env::{GoalEnv, envs::PointReach};
///
/// let decomposition = Decomposition::from_toml_str(r#"
///     [[subgoal]]
///     name = "centre"
///     goal = { position = { constant = [0.0, 0.0] } }
///     [[subgoal]]
///     name = "goal"
///     goal = { position = "final" }
/// "#)?;
/// let mut env = PointReach::new();
/// let spec = env.spec().clone();
/// let demo = Demonstrator::new(
///     DemonstratorConfig::default(),
///     decomposition.bind(&spec.goal_layout, &spec.observation_layout)?,
/// )?;
/// let mut rollout = Rollout::start(&mut env, &demo, Plan::Demonstrated, 7, Recording::On)?;
/// while !rollout.is_done() {
///     // A perfect policy: straight at whatever goal it is shown.
///     let o = rollout.observation();
///     let action: Vec<f32> = (0..2).map(|i| (o.desired_goal[i] - o.achieved_goal[i]) * 10.0).collect();
///     rollout.step(&mut env, &demo, &action)?;
/// }
/// // The centre is at most 10 steps away, so the switch happened: two nested episodes are stored.
/// assert_eq!(rollout.tracker().switches().len(), 1);
/// let stored = rollout.finish(&demo)?;
/// assert_eq!(stored.len(), 2);
/// assert!(stored[0].desired_goals.iter().all(|&v| v == 0.0)); // labelled "centre"
/// assert_eq!(stored[1].desired_goal(0), rollout.final_goal()); // the whole episode, labelled "goal"
/// # Ok::<(), cairn_demo::DemoError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    observation: GoalObservation,
    final_goal: Vec<f32>,
    tracker: EpisodeTracker,
    episode: Option<Episode>,
    done: bool,
    return_sum: f32,
}

impl Rollout {
    /// Resets `env` with `seed` and starts `plan` in its first state.
    ///
    /// # Errors
    /// A plan naming a subgoal the decomposition does not have, or an env whose sizes do not fit it.
    pub fn start<E: GoalEnv + ?Sized>(
        env: &mut E,
        demonstrator: &Demonstrator,
        plan: Plan,
        seed: u64,
        recording: Recording,
    ) -> Result<Self, DemoError> {
        let observation = env.reset(seed);
        let final_goal = observation.desired_goal.clone();
        Self::begin(env, demonstrator, plan, observation, final_goal, recording)
    }

    /// Resets `env` with `seed` and plays `actions` (a scripted solver's for that seed, in the env's units) while a
    /// demonstrated plan hands its subgoals over, until subgoal `until` is current (subgoals `0 .. until` achieved
    /// in order) or the actions run out; then starts `plan` in the state reached. The episode, and what it records,
    /// begins there; the env's own step count goes on from the prefix (its time limit counts the prefix's steps).
    /// [`Plan::Demonstrated`] becomes [`Plan::DemonstratedFrom`] the subgoal reached; any other plan is kept. Returns
    /// the rollout and the subgoal reached (`until`, or fewer). A prefix that ends the episode is dropped: the env is
    /// reset with `seed` again and `plan` starts there (subgoal 0 reached). Nothing of the prefix is recorded: this
    /// is a start in a demonstration's state (Nair et al. 2018's resets to demonstration states).
    ///
    /// # Errors
    /// [`DemoError::SubgoalIndex`] for an `until` the decomposition does not have; as [`Rollout::start`]; the env's
    /// error for a bad action.
    pub fn start_after<E: GoalEnv + ?Sized>(
        env: &mut E,
        demonstrator: &Demonstrator,
        plan: Plan,
        seed: u64,
        actions: &[Vec<f32>],
        until: usize,
        recording: Recording,
    ) -> Result<(Self, usize), DemoError> {
        let mut observation = env.reset(seed);
        let final_goal = observation.desired_goal.clone();
        let mut prefix = demonstrator.start_plan(
            Plan::Chained { up_to: until },
            &final_goal,
            &observation.achieved_goal,
            &observation.observation,
        )?;
        env.set_desired_goal(prefix.desired_goal())?;
        for action in actions {
            if prefix.subtask() == until {
                break;
            }
            let step = env.step(action)?;
            if step.terminated || step.truncated {
                return Ok((Self::start(env, demonstrator, plan, seed, recording)?, 0));
            }
            observation = step.observation;
            let reward = &env.spec().reward;
            demonstrator.step(
                &mut prefix,
                reward,
                &final_goal,
                &observation.achieved_goal,
                &observation.observation,
            )?;
            env.set_desired_goal(prefix.desired_goal())?;
        }
        let reached = prefix.subtask();
        let plan = match plan {
            Plan::Demonstrated if reached > 0 => Plan::DemonstratedFrom { subtask: reached },
            other => other,
        };
        Ok((Self::begin(env, demonstrator, plan, observation, final_goal, recording)?, reached))
    }

    /// Starts `plan` in `observation`, the env's current state, aiming at `final_goal`.
    fn begin<E: GoalEnv + ?Sized>(
        env: &mut E,
        demonstrator: &Demonstrator,
        plan: Plan,
        mut observation: GoalObservation,
        final_goal: Vec<f32>,
        recording: Recording,
    ) -> Result<Self, DemoError> {
        let tracker =
            demonstrator.start_plan(plan, &final_goal, &observation.achieved_goal, &observation.observation)?;
        env.set_desired_goal(tracker.desired_goal())?;
        observation.desired_goal.copy_from_slice(tracker.desired_goal());
        let episode = (recording == Recording::On).then(|| Episode::start_for(env.spec(), &observation));
        Ok(Self { observation, final_goal, tracker, episode, done: false, return_sum: 0.0 })
    }

    /// What the agent sees now: its desired goal is the subgoal handed over.
    #[must_use]
    pub fn observation(&self) -> &GoalObservation {
        &self.observation
    }

    /// The episode's own final goal, sampled by the reset.
    #[must_use]
    pub fn final_goal(&self) -> &[f32] {
        &self.final_goal
    }

    /// The tracker: the current subtask, the switches so far.
    #[must_use]
    pub fn tracker(&self) -> &EpisodeTracker {
        &self.tracker
    }

    /// The subtask index pursued now.
    #[must_use]
    pub fn subtask(&self) -> usize {
        self.tracker.subtask()
    }

    /// Whether the episode has ended (terminated or truncated).
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The episode recorded so far (`None` for [`Recording::Off`]).
    #[must_use]
    pub fn episode(&self) -> Option<&Episode> {
        self.episode.as_ref()
    }

    /// The sum of the env's rewards so far.
    #[must_use]
    pub fn return_sum(&self) -> f32 {
        self.return_sum
    }

    /// Steps `env` with `action` and records `action` with the transition.
    ///
    /// # Errors
    /// As [`Rollout::step_recording`].
    pub fn step<E: GoalEnv + ?Sized>(
        &mut self,
        env: &mut E,
        demonstrator: &Demonstrator,
        action: &[f32],
    ) -> Result<RolloutStep, DemoError> {
        self.step_recording(env, demonstrator, action, action)
    }

    /// Steps `env` with `env_action` and records `recorded_action` with the transition: for learners that act in
    /// their own units (DDPG's `[-1, 1]` box) which the caller maps to the env's.
    ///
    /// # Errors
    /// [`DemoError::Episode`] after the episode has ended; the env's error for a bad action; an error of the
    /// decomposition for an env whose sizes do not fit it. On an env error nothing changed.
    pub fn step_recording<E: GoalEnv + ?Sized>(
        &mut self,
        env: &mut E,
        demonstrator: &Demonstrator,
        env_action: &[f32],
        recorded_action: &[f32],
    ) -> Result<RolloutStep, DemoError> {
        if self.done {
            return Err(DemoError::Episode("the episode has ended; start a new rollout".into()));
        }
        let subtask = self.tracker.subtask();
        let subtask_u16 = self.tracker.subtask_u16();
        let step = env.step(env_action)?;
        let mut next = step.observation;
        let switched = demonstrator.step(
            &mut self.tracker,
            &env.spec().reward,
            &self.final_goal,
            &next.achieved_goal,
            &next.observation,
        )?;
        env.set_desired_goal(self.tracker.desired_goal())?;
        next.desired_goal.copy_from_slice(self.tracker.desired_goal());
        if let Some(episode) = &mut self.episode {
            episode.push(recorded_action, subtask_u16, &next)?;
            episode.terminated = step.terminated;
        }
        self.return_sum += step.reward;
        self.observation = next;
        self.done = step.terminated || step.truncated;
        Ok(RolloutStep {
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
            switched,
            subtask,
        })
    }

    /// The episodes to store: the recorded episode's nested prefixes, each labelled with its subgoal (see
    /// [`EpisodeTracker::finish`]). It may be called before the episode ends.
    ///
    /// # Errors
    /// [`DemoError::Episode`] for a rollout started with [`Recording::Off`], or a `demonstrator` that is not the
    /// one the rollout was started with.
    pub fn finish(&self, demonstrator: &Demonstrator) -> Result<Vec<Episode>, DemoError> {
        let episode = self
            .episode
            .as_ref()
            .ok_or_else(|| DemoError::Episode("the rollout records nothing (Recording::Off)".into()))?;
        demonstrator.finish(&self.tracker, &self.final_goal, episode)
    }
}

/// Plays one episode of `plan` on `env` from `reset(seed)`, with `policy` choosing each action from what the
/// agent sees, and returns the rollout (its recorded episode, switches and return) and the episodes to store.
///
/// # Errors
/// As [`Rollout::start`], [`Rollout::step`] and [`Rollout::finish`].
pub fn record_episode<E: GoalEnv + ?Sized>(
    env: &mut E,
    demonstrator: &Demonstrator,
    plan: Plan,
    seed: u64,
    mut policy: impl FnMut(&GoalObservation) -> Vec<f32>,
) -> Result<(Rollout, Vec<Episode>), DemoError> {
    let mut rollout = Rollout::start(env, demonstrator, plan, seed, Recording::On)?;
    while !rollout.is_done() {
        let action = policy(rollout.observation());
        rollout.step(env, demonstrator, &action)?;
    }
    let stored = rollout.finish(demonstrator)?;
    Ok((rollout, stored))
}
