//! The trainer trains a goal env that Cairn does not ship (the `lever_corridor` example), and abstract
//! demonstrations beat vanilla HER on it within seconds.
//!
//! Budget: 7 epochs of 80 episodes, DQN, seed 11. Measured (final-goal success by epoch, 16 test episodes):
//! AD 0, 0, 0, 0.63, 0, 1, 1; vanilla 0, 0.25, 0, 0, 0, 0, 0. Vanilla learns too, later (1.0 from epoch 8): the
//! corridor is small. The example's own command is in its `main.rs`.

#[path = "../examples/lever_corridor/env.rs"]
mod env;
#[path = "../examples/lever_corridor/experiment.rs"]
mod experiment;

use cairn_env::conformance::check_env;
use cairn_train::Variant;

fn final_success_by_epoch(variant: Variant) -> Vec<f32> {
    cairn_agents::single_threaded();
    let out = tempfile::tempdir().unwrap();
    let summary = experiment::train(variant, 11, 7, &[], out.path()).unwrap();
    assert!(summary.finished);
    let text = std::fs::read_to_string(out.path().join(&summary.name).join(cairn_run_dir::METRICS)).unwrap();
    let (metrics, _) = cairn_run_dir::parse_metrics(&text).unwrap();
    metrics.rows.iter().map(|row| row.final_success as f32).collect()
}

#[test]
fn the_users_env_keeps_the_contract_and_its_decomposition_binds() {
    check_env(env::LeverCorridor::new, 0..4, 3).unwrap();
    let task = experiment::task().unwrap();
    assert_eq!(task.bind().unwrap().labels(), ["pull-lever", "reach-goal"]);
}

#[test]
fn abstract_demonstrations_beat_vanilla_on_a_users_env() {
    let ad = final_success_by_epoch(Variant::Ad);
    let vanilla = final_success_by_epoch(Variant::Vanilla);
    assert!(ad[5] >= 0.9 && ad[6] >= 0.9, "AD solves the corridor by epoch 6 and holds it: {ad:?}");
    assert!(vanilla.iter().all(|&s| s <= 0.3), "vanilla does not, in the same budget: {vanilla:?}");
}
