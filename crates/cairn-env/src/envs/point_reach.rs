//! A point that moves in the plane towards a goal: the smallest continuous goal-conditioned task.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    ActionSpace, EnvError, EnvSpec, EpisodeClock, GoalEnv, GoalObservation, Layout, SparseReward, Step, make_step,
};

/// Half-width of the square arena.
const ARENA: f32 = 1.0;
/// Distance moved per unit action per step.
const STEP_SIZE: f32 = 0.1;

/// A point in `[-1, 1]^2` moved by `0.1 * clip(a, -1, 1)` per step towards a random goal; 25 steps, threshold 0.1.
///
/// The observation is the position; the achieved goal is the position too. Episodes never terminate early.
///
/// ```
/// use cairn_env::{GoalEnv, envs::PointReach};
/// let mut env = PointReach::new();
/// let start = env.reset(3);
/// let step = env.step(&[1.0, 0.0]).unwrap();
/// assert!((step.observation.achieved_goal[0] - (start.achieved_goal[0] + 0.1).min(1.0)).abs() < 1e-6);
/// ```
#[derive(Debug, Clone)]
pub struct PointReach {
    spec: EnvSpec,
    position: [f32; 2],
    goal: [f32; 2],
    clock: EpisodeClock,
}

impl Default for PointReach {
    fn default() -> Self {
        Self::new()
    }
}

impl PointReach {
    /// The point-reach env with its default sizes.
    #[must_use]
    pub fn new() -> Self {
        let spec = EnvSpec {
            name: "point-reach".into(),
            observation_layout: Layout::new([("position", 2)]).expect("static layout"),
            goal_layout: Layout::new([("position", 2)]).expect("static layout"),
            action_space: ActionSpace::uniform_box(2, -1.0, 1.0),
            max_episode_steps: 25,
            reward: SparseReward::new(0.1),
            terminates_on_success: false,
        };
        Self { spec, position: [0.0; 2], goal: [0.0; 2], clock: EpisodeClock::new() }
    }

    fn current(&self) -> GoalObservation {
        GoalObservation {
            observation: self.position.to_vec(),
            achieved_goal: self.position.to_vec(),
            desired_goal: self.goal.to_vec(),
        }
    }
}

impl GoalEnv for PointReach {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.position = [rng.random_range(-ARENA..ARENA), rng.random_range(-ARENA..ARENA)];
        loop {
            self.goal = [rng.random_range(-ARENA..ARENA), rng.random_range(-ARENA..ARENA)];
            let d = SparseReward::squared_distance(&self.position, &self.goal).sqrt();
            if d > 2.0 * self.spec.reward.threshold {
                break;
            }
        }
        self.clock.reset();
        self.current()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        self.spec.action_space.validate(action)?;
        self.clock.check_running()?;
        for (p, a) in self.position.iter_mut().zip(action) {
            *p = (*p + STEP_SIZE * a.clamp(-1.0, 1.0)).clamp(-ARENA, ARENA);
        }
        Ok(make_step(&self.spec, self.current(), false, &mut self.clock))
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        self.spec.validate_goal(goal)?;
        self.clock.check_started("set_desired_goal")?;
        self.goal.copy_from_slice(goal);
        Ok(())
    }

    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.clock.check_started("observe")?;
        Ok(self.current())
    }
}
