//! The lever corridor as a Cairn task, and the run settings of its comparison: everything through the public API.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use cairn_demo::Decomposition;
use cairn_train::{Algo, Profile, Quiet, RunConfig, Summary, Task, TrainError, Trainer, Variant, resolve};

use crate::env::LeverCorridor;

/// The task's decomposition: pull the lever, then reach the goal cell.
pub const DECOMPOSITION: &str = include_str!("lever-corridor.toml");

/// Overrides of the paper's schedule for this small env: short epochs, a small network, and an epsilon that decays
/// over the steps this budget has (the paper's 5e5 steps are for DoorKey).
pub const SETTINGS: [&str; 6] = [
    "schedule.cycles_per_epoch=5",
    "schedule.updates_per_episode=10",
    "schedule.test_episodes=16",
    "dqn.learner.hidden=[64, 64]",
    "exploration.greedy_decay_steps=15000",
    "her.capacity=100000",
];

/// The corridor as a task: its env factory and its decomposition.
///
/// # Errors
/// A decomposition file that does not parse.
pub fn task() -> Result<Task, TrainError> {
    let decomposition = Decomposition::from_toml_str(DECOMPOSITION)?;
    Ok(Task::new("lever-corridor", || Box::new(LeverCorridor::new()), decomposition)
        .with_description("a corridor whose far end counts once the lever at the other end is pulled (DQN)"))
}

/// Trains DQN with `variant` for `epochs` epochs of [`SETTINGS`], then `extra` `key=value` overrides, into
/// `out/lever-corridor__dqn__<variant>__<seed>`.
///
/// # Errors
/// Any training failure, or a run directory that already holds a run.
pub fn train(variant: Variant, seed: u64, epochs: usize, extra: &[String], out: &Path) -> Result<Summary, TrainError> {
    let run = RunConfig::new("lever-corridor", Algo::DQN, variant, seed, "");
    let sets: Vec<String> = SETTINGS.iter().map(|s| (*s).to_string()).chain(extra.iter().cloned()).collect();
    let config = resolve(run, &Profile::builtin("paper")?, None, &sets, Some(epochs))?;
    let mut trainer = Trainer::create(task()?, config, out)?;
    trainer.run(&mut Quiet, &AtomicBool::new(false))
}
