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
use cairn_run_dir::TrainingEpisodes;
use cairn_train::Variant;

/// A 7-epoch run's final-goal test success by epoch, and its training episodes by epoch (from the `epoch` events).
fn train(variant: Variant) -> (Vec<f32>, Vec<TrainingEpisodes>) {
    cairn_agents::single_threaded();
    let out = tempfile::tempdir().unwrap();
    let summary = experiment::train(variant, 11, 7, &[], out.path()).unwrap();
    assert!(summary.finished);
    let dir = out.path().join(&summary.name);
    let text = std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap();
    let (metrics, _) = cairn_run_dir::parse_metrics(&text).unwrap();
    let success = metrics.rows.iter().map(|row| row.final_success as f32).collect();
    let events = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    let training = events
        .lines()
        .map(|line| serde_json::from_str::<serde_json::Value>(line).unwrap())
        .filter(|event| event["event"] == "epoch")
        .map(|event| serde_json::from_value(event["training"].clone()).unwrap())
        .collect();
    (success, training)
}

#[test]
fn the_users_env_keeps_the_contract_and_its_decomposition_binds() {
    check_env(env::LeverCorridor::new, 0..4, 3).unwrap();
    let task = experiment::task().unwrap();
    assert_eq!(task.bind().unwrap().labels(), ["pull-lever", "reach-goal"]);
}

#[test]
fn abstract_demonstrations_beat_vanilla_on_a_users_env() {
    let (ad, ad_training) = train(Variant::Ad);
    let (vanilla, vanilla_training) = train(Variant::Vanilla);
    assert!(ad[5] >= 0.9 && ad[6] >= 0.9, "AD solves the corridor by epoch 6 and holds it: {ad:?}");
    assert!(vanilla.iter().all(|&s| s <= 0.3), "vanilla does not, in the same budget: {vanilla:?}");
    // Every epoch's 80 training episodes are counted by plan: AD demonstrates 3 in 4 (eta 0.75), vanilla none.
    assert_eq!(ad_training.len(), 7);
    for (ad, vanilla) in ad_training.iter().zip(&vanilla_training) {
        assert_eq!((ad.demonstrated, ad.direct), (60, 20), "{ad:?}");
        assert_eq!((vanilla.demonstrated, vanilla.direct), (0, 80), "{vanilla:?}");
    }
    // The behaviour policy reaches the goal once AD has learnt (measured: 0 in epochs 1-4, then 2, 4 and 12 of
    // 80), never before: the count follows what the episodes do.
    let reached: Vec<u64> = ad_training.iter().map(|t| t.direct_reached + t.demonstrated_reached).collect();
    assert!(reached[0] == 0 && reached[6] > 0, "AD's training episodes at the goal, by epoch: {reached:?}");
}
