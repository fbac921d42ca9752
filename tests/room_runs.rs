//! Training on the button room ([`crate::button_room`]) through `Trainer`, with a given decomposition: the short
//! schedule `own_goal_env.rs` and `inferred_decomposition.rs` compare abstract demonstrations and vanilla HER with.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use cairn_demo::Task;
use cairn_run_dir::{METRICS, parse_metrics};
use cairn_train::{Algo, Profile, Quiet, RunConfig, Trainer, Variant, resolve};

/// Epochs of a run.
pub const EPOCHS: usize = 16;

/// A run's final-goal test success by epoch: DQN on the button room with `task`'s decomposition, 16 epochs of 5
/// cycles, 16 test episodes, exploration decayed over 5,000 steps.
///
/// # Panics
/// When the run cannot be made or does not finish: a test failure.
#[must_use]
pub fn train(task: Task, variant: Variant, out: &Path) -> Vec<f64> {
    let sets: Vec<String> = [
        "schedule.cycles_per_epoch=5",
        "schedule.updates_per_episode=10",
        "schedule.test_episodes=16",
        "schedule.final_test_episodes=0",
        "dqn.learner.hidden=[64, 64]",
        "exploration.greedy_decay_steps=5000",
        "her.capacity=100000",
    ]
    .map(String::from)
    .to_vec();
    let run = RunConfig::new("button-room", Algo::DQN, variant, 11, "");
    let config = resolve(run, &Profile::builtin("paper").unwrap(), None, &sets, Some(EPOCHS)).unwrap();
    let mut trainer = Trainer::create(task, config, out).unwrap();
    let summary = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert!(summary.finished && summary.epochs_done == EPOCHS);
    let text = std::fs::read_to_string(out.join(&summary.name).join(METRICS)).unwrap();
    parse_metrics(&text).unwrap().0.rows.iter().map(|row| row.final_success).collect()
}
