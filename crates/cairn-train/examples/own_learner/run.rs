//! The tabular learner's runs on the lever corridor: their configuration, through the public API only.

use cairn_train::{Agent, Profile, RunConfig, TrainConfig, TrainError, Variant, resolve_for};

/// Overrides of the paper's schedule for this small env, as the lever corridor example's (short epochs, a smaller
/// replay), and a faster epsilon decay; the paper's 40 updates an episode (measured, 10 epochs: vanilla reaches
/// 0.88 with 40, 0.00 with 10, `cargo run --release --example own_learner -- OUT 10
/// schedule.updates_per_episode=10`; a table learns from one transition at a time, so values travel back slowly).
pub const SETTINGS: [&str; 4] = [
    "schedule.cycles_per_epoch=5",
    "schedule.test_episodes=16",
    "exploration.greedy_decay_steps=5000",
    "her.capacity=100000",
];

/// The configuration of a run of `agent` (the tabular learner, with or without an exploration of its own) with
/// `variant` for `epochs` epochs, [`SETTINGS`] and then `extra` `key=value` overrides
/// (`tabular-q.learning_rate=0.2`, as `cairn train --set`).
///
/// # Errors
/// An override that names an unknown key or a value out of range.
pub fn config(
    agent: &Agent,
    variant: Variant,
    seed: u64,
    epochs: usize,
    extra: &[String],
) -> Result<TrainConfig, TrainError> {
    let run = RunConfig::new("lever-corridor", agent.algo().clone(), variant, seed, "");
    let sets: Vec<String> = SETTINGS.iter().map(|s| (*s).to_string()).chain(extra.iter().cloned()).collect();
    resolve_for(agent, run, &Profile::builtin("paper")?, None, &sets, Some(epochs))
}
