//! Env steps per second, random actions, resets included: the figure a `cairn bench env` command reports.

use std::time::Instant;

use cairn_env::GoalEnv;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::{ManipConfig, ManipEnv, ManipError, ManipTask};

/// One task's measured speed.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRate {
    /// The task's name.
    pub task: String,
    /// Env steps taken.
    pub steps: u64,
    /// Wall seconds.
    pub seconds: f64,
}

impl StepRate {
    /// Env steps per second.
    #[must_use]
    pub fn steps_per_second(&self) -> f64 {
        self.steps as f64 / self.seconds.max(1e-12)
    }
}

/// Steps `config`'s env `steps` times with uniform random actions on this thread, resetting every episode, and
/// times it.
///
/// # Errors
/// An invalid configuration.
pub fn measure(config: ManipConfig, steps: u64, seed: u64) -> Result<StepRate, ManipError> {
    let mut env = ManipEnv::with_config(config)?;
    let space = env.spec().action_space.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut action = vec![0.0; space.dim()];
    let start = Instant::now();
    let mut taken = 0;
    let mut episode = 0;
    while taken < steps {
        env.reset(seed.wrapping_add(episode));
        episode += 1;
        loop {
            space.sample_into(&mut rng, &mut action);
            let step = env.step(&action)?;
            taken += 1;
            if step.truncated || step.terminated || taken >= steps {
                break;
            }
        }
    }
    Ok(StepRate { task: config.task.name(), steps: taken, seconds: start.elapsed().as_secs_f64() })
}

/// [`measure`] for every task of the crate with default physics.
///
/// # Errors
/// Never for the crate's tasks.
pub fn measure_all(steps: u64, seed: u64) -> Result<Vec<StepRate>, ManipError> {
    ManipTask::all().into_iter().map(|t| measure(ManipConfig::new(t), steps, seed)).collect()
}
