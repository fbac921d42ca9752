//! Bit flipping: the classic test of hindsight experience replay.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{
    ActionSpace, EnvError, EnvSpec, EpisodeClock, GoalEnv, GoalObservation, Layout, SparseReward, Step, make_step,
};

/// `n` bits start at random; action `i` flips bit `i`; the goal is another random bit string.
///
/// With the sparse reward and `n` steps an episode, random exploration almost never sees a success for `n >= 10`:
/// learning needs hindsight relabelling (Andrychowicz et al. 2017). Episodes never terminate early.
///
/// ```
/// use cairn_env::{GoalEnv, envs::BitFlip};
/// let mut env = BitFlip::new(4).unwrap();
/// let first = env.reset(7);
/// let step = env.step(&[0.0]).unwrap();
/// assert_ne!(first.achieved_goal[0], step.observation.achieved_goal[0]);
/// ```
#[derive(Debug, Clone)]
pub struct BitFlip {
    spec: EnvSpec,
    bits: Vec<f32>,
    goal: Vec<f32>,
    clock: EpisodeClock,
}

impl BitFlip {
    /// A bit-flipping env of `n` bits with `n` steps an episode.
    ///
    /// # Errors
    /// [`EnvError::InvalidParameter`] unless `1 <= n <= 64`.
    pub fn new(n: usize) -> Result<Self, EnvError> {
        if !(1..=64).contains(&n) {
            return Err(EnvError::InvalidParameter {
                name: "n".into(),
                value: n.to_string(),
                allowed: "1..=64 bits".into(),
            });
        }
        let spec = EnvSpec {
            name: format!("bit-flip-{n}"),
            observation_layout: Layout::new([("bits", n)])?,
            goal_layout: Layout::new([("bits", n)])?,
            action_space: ActionSpace::Discrete { n },
            max_episode_steps: n,
            reward: SparseReward::new(0.5),
            terminates_on_success: false,
        };
        Ok(Self { spec, bits: vec![0.0; n], goal: vec![0.0; n], clock: EpisodeClock::new() })
    }

    fn current(&self) -> GoalObservation {
        GoalObservation {
            observation: self.bits.clone(),
            achieved_goal: self.bits.clone(),
            desired_goal: self.goal.clone(),
        }
    }
}

impl GoalEnv for BitFlip {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for b in &mut self.bits {
            *b = f32::from(u8::from(rng.random::<bool>()));
        }
        loop {
            for g in &mut self.goal {
                *g = f32::from(u8::from(rng.random::<bool>()));
            }
            if self.goal != self.bits {
                break;
            }
        }
        self.clock.reset();
        self.current()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let i = self.spec.action_space.discrete_index(action)?;
        self.clock.check_running()?;
        self.bits[i] = 1.0 - self.bits[i];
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
