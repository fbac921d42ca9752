//! The contract holds for the crate's own test envs, and `check_env` rejects envs that break its subgoal clauses.

use cairn_env::conformance::check_env;
use cairn_env::envs::{BitFlip, PointReach};
use cairn_env::{EnvError, EnvSpec, GoalEnv, GoalObservation, RewardFunction, Step};

#[test]
fn bit_flip_keeps_the_contract() {
    for n in [1, 5, 10, 30] {
        check_env(|| BitFlip::new(n).unwrap(), 0..50, n as u64).unwrap();
    }
}

#[test]
fn point_reach_keeps_the_contract() {
    check_env(PointReach::new, 0..200, 9).unwrap();
}

#[test]
fn bit_flip_solved_by_flipping_the_differing_bits() {
    let mut env = BitFlip::new(12).unwrap();
    for seed in 0..100 {
        let obs = env.reset(seed);
        let wrong: Vec<usize> = (0..12).filter(|&i| obs.achieved_goal[i] != obs.desired_goal[i]).collect();
        let mut last = None;
        for i in wrong {
            last = Some(env.step(&[i as f32]).unwrap());
        }
        let last = last.expect("goal differs from start");
        assert!(last.success && last.reward == 0.0, "seed {seed}");
    }
}

#[test]
fn setting_the_goal_changes_the_reward() {
    let mut env = PointReach::new();
    let obs = env.reset(1);
    env.set_desired_goal(&obs.achieved_goal).unwrap();
    let step = env.step(&[0.0, 0.0]).unwrap();
    assert!(step.success);
    assert!(matches!(env.set_desired_goal(&[0.0]), Err(EnvError::GoalLength { expected: 2, got: 1 })));
    assert!(matches!(env.set_desired_goal(&[0.0, f32::NAN]), Err(EnvError::NonFiniteGoal { index: 1, .. })));
}

#[test]
fn a_goal_set_before_the_first_reset_is_an_error_naming_the_call() {
    let mut bits = BitFlip::new(3).unwrap();
    let err = bits.set_desired_goal(&[0.0, 1.0, 0.0]).unwrap_err();
    assert_eq!(err, EnvError::NotReset { call: "set_desired_goal" });
    assert_eq!(err.to_string(), "set_desired_goal called before the first reset");
    assert_eq!(bits.step(&[0.0]).unwrap_err().to_string(), "step called before the first reset");
    assert_eq!(bits.observe().unwrap_err().to_string(), "observe called before the first reset");
    let mut point = PointReach::new();
    assert_eq!(point.set_desired_goal(&[0.0, 0.0]), Err(EnvError::NotReset { call: "set_desired_goal" }));
}

#[test]
fn a_goal_can_be_set_after_the_episode_ended_until_the_next_reset() {
    let mut env = BitFlip::new(4).unwrap();
    let first = env.reset(3);
    for _ in 0..4 {
        env.step(&[0.0]).unwrap();
    }
    assert!(matches!(env.step(&[0.0]), Err(EnvError::EpisodeOver { steps: 4 })));
    env.set_desired_goal(&[1.0, 1.0, 1.0, 1.0]).unwrap();
    assert_eq!(env.observe().unwrap().desired_goal, [1.0, 1.0, 1.0, 1.0]);
    assert!(matches!(env.step(&[0.0]), Err(EnvError::EpisodeOver { .. })), "a goal does not restart the episode");
    assert_eq!(env.reset(3), first, "reset samples the final goal again");
}

/// A mistake a hand-written env can make about handed-over goals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Flaw {
    /// No mistake: the wrapper is the inner env.
    None,
    /// `set_desired_goal` accepts the goal and drops it.
    DropsGoal,
    /// Observations show the handed-over goal, but rewards are still computed against the reset's goal.
    RewardsStaleGoal,
    /// Claims `terminates_on_success` and ends the episode on any success, a handed-over goal's included.
    EndsOnHandedOverGoal,
    /// `set_desired_goal` refuses goals once the episode ended, as `step` does.
    RefusesGoalAfterEnd,
    /// `reset` keeps the last handed-over goal instead of sampling the final goal again.
    KeepsGoalOverReset,
}

/// Any env with one [`Flaw`] put in.
struct Flawed<E> {
    inner: E,
    flaw: Flaw,
    spec: EnvSpec,
    reset_goal: Vec<f32>,
    last_set: Option<Vec<f32>>,
    steps: usize,
    ended: bool,
}

impl<E: GoalEnv> Flawed<E> {
    fn new(inner: E, flaw: Flaw) -> Self {
        let mut spec = inner.spec().clone();
        spec.terminates_on_success |= flaw == Flaw::EndsOnHandedOverGoal;
        Self { inner, flaw, spec, reset_goal: Vec::new(), last_set: None, steps: 0, ended: false }
    }
}

impl<E: GoalEnv> GoalEnv for Flawed<E> {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let mut obs = self.inner.reset(seed);
        self.reset_goal = obs.desired_goal.clone();
        self.steps = 0;
        self.ended = false;
        if let (Flaw::KeepsGoalOverReset, Some(goal)) = (self.flaw, &self.last_set) {
            self.inner.set_desired_goal(goal).unwrap();
            obs.desired_goal = goal.clone();
        }
        obs
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        if self.ended {
            return Err(EnvError::EpisodeOver { steps: self.steps });
        }
        let mut step = self.inner.step(action)?;
        match self.flaw {
            Flaw::RewardsStaleGoal => {
                step.success = self.spec.reward.is_success(&step.observation.achieved_goal, &self.reset_goal);
                step.reward = if step.success { 0.0 } else { -1.0 };
            }
            Flaw::EndsOnHandedOverGoal => {
                step.terminated |= step.success;
                step.truncated &= !step.terminated;
            }
            _ => {}
        }
        self.steps += 1;
        self.ended = step.terminated || step.truncated;
        Ok(step)
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        match self.flaw {
            // Checks everything, then forgets the goal.
            Flaw::DropsGoal => self.spec.validate_goal(goal).and_then(|()| self.inner.observe().map(drop)),
            Flaw::RefusesGoalAfterEnd if self.ended => Err(EnvError::EpisodeOver { steps: self.steps }),
            _ => {
                self.inner.set_desired_goal(goal)?;
                self.last_set = Some(goal.to_vec());
                Ok(())
            }
        }
    }

    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.inner.observe()
    }
}

/// `check_env`'s verdict on `flaw` put into a discrete env (bit flipping) and a continuous one (point reach).
fn verdicts(flaw: Flaw) -> [Result<(), EnvError>; 2] {
    [
        check_env(|| Flawed::new(BitFlip::new(8).unwrap(), flaw), 0..20, 1),
        check_env(|| Flawed::new(PointReach::new(), flaw), 0..20, 2),
    ]
}

fn assert_rejected(flaw: Flaw, clause: &str) {
    for verdict in verdicts(flaw) {
        match verdict {
            Ok(()) => panic!("{flaw:?} passed the check"),
            Err(EnvError::Contract(message)) => assert!(message.contains(clause), "{flaw:?}: {message}"),
            Err(other) => panic!("{flaw:?}: not a contract violation: {other}"),
        }
    }
}

#[test]
fn the_flawless_wrapper_keeps_the_contract() {
    for verdict in verdicts(Flaw::None) {
        verdict.unwrap();
    }
}

#[test]
fn a_dropped_goal_is_rejected() {
    assert_rejected(Flaw::DropsGoal, "set_desired_goal was ignored");
}

#[test]
fn a_reward_against_the_stale_goal_is_rejected() {
    assert_rejected(Flaw::RewardsStaleGoal, "the reward function against the goal set by set_desired_goal");
}

#[test]
fn ending_the_episode_on_a_handed_over_goal_is_rejected() {
    assert_rejected(Flaw::EndsOnHandedOverGoal, "only the final goal sampled by reset may end an episode");
}

#[test]
fn refusing_a_goal_after_the_end_is_rejected() {
    assert_rejected(Flaw::RefusesGoalAfterEnd, "set_desired_goal must work until the next reset");
}

#[test]
fn a_goal_kept_over_a_reset_is_rejected() {
    assert_rejected(Flaw::KeepsGoalOverReset, "reset must sample the final goal again");
}

#[test]
fn invalid_sizes_are_errors() {
    let err = BitFlip::new(0).unwrap_err().to_string();
    assert!(err.contains("`n`"), "{err}");
}
