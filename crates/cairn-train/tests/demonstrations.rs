//! Motion-level demonstrations (variants `mo` and `admo`): recorded, replayed, cloned, checkpointed and resumed
//! like the rest of a run; refused where they cannot apply.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use cairn_train::{Algo, Quiet, TrainError, Trainer, Variant};

mod common;
use common::{StopAfterFirstCycle, metrics_without_wall_time, shipped_task as task, smoke_config as config};

fn events(dir: &Path) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join(cairn_run_dir::EVENTS)).unwrap();
    text.lines().map(|l| serde_json::from_str(l).unwrap()).collect()
}

/// The run of `c` in `out`, stopped after its first cycle as by Ctrl-C, then resumed to its end; its directory.
fn interrupted_and_resumed(c: cairn_train::TrainConfig, out: &Path) -> std::path::PathBuf {
    let mut trainer = Trainer::create(task(&c), c, out).unwrap();
    let stop = AtomicBool::new(false);
    let err = trainer.run(&mut StopAfterFirstCycle(&stop), &stop).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { .. }), "{err}");
    let dir = trainer.dir().to_path_buf();
    drop(trainer);
    let read = cairn_train::read_config(&dir).unwrap();
    Trainer::resume(task(&read), &dir).unwrap().run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    dir
}

#[test]
fn mo_and_admo_replay_the_solvers_episodes_clone_them_and_resume_to_the_same_metrics() {
    for (task_name, algo, variant) in
        [("chest-push", Algo::DDPG, Variant::Admo), ("chest-pick", Algo::SAC, Variant::Mo)]
    {
        let c = config(task_name, algo.clone(), variant, &["demonstrations.episodes=4", "run.epochs=2"]);
        let straight = tempfile::tempdir().unwrap();
        let mut trainer = Trainer::create(task(&c), c.clone(), straight.path()).unwrap();
        assert!(trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
        let dir = trainer.dir().to_path_buf();
        let events = events(&dir);
        let start = &events[0]["demonstrations"];
        assert_eq!(start["episodes"], 4, "{start}");
        assert_eq!(start["rows_per_batch"], c.demonstrations.rows(c.schedule.batch_size), "{start}");
        let cloning: Vec<&serde_json::Value> =
            events.iter().filter(|e| e["event"] == "epoch").map(|e| &e["cloning"]).collect();
        assert_eq!(cloning.len(), 2);
        for epoch in cloning {
            let accepted = epoch["accepted"].as_f64().expect("the Q-filter's share");
            assert!((0.0..=1.0).contains(&accepted), "{epoch}");
            assert!(epoch["loss"].as_f64().is_some_and(f64::is_finite), "{epoch}");
        }
        let written = std::fs::read_to_string(dir.join("config.toml")).unwrap();
        assert!(written.contains("[demonstrations]") && written.contains("episodes = 4"), "{written}");

        let broken = tempfile::tempdir().unwrap();
        let resumed = interrupted_and_resumed(c, broken.path());
        assert_eq!(metrics_without_wall_time(&resumed), metrics_without_wall_time(&dir), "{task_name}");
    }
}

#[test]
fn starts_in_demonstration_states_are_counted_and_resume_to_the_same_metrics() {
    let sets = ["demonstrations.episodes=2", "demonstrations.starts=0.5", "run.epochs=2"];
    let c = config("block-stack", Algo::DDPG, Variant::Admo, &sets);
    let straight = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(task(&c), c.clone(), straight.path()).unwrap();
    assert!(trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
    let dir = trainer.dir().to_path_buf();
    let episodes = c.demonstrator.episodes_per_cycle * c.schedule.cycles_per_epoch;
    for epoch in events(&dir).iter().filter(|e| e["event"] == "epoch") {
        // About half the episodes, drawn by the run's generator: well inside (0, all) for the smoke epoch's.
        let starts = epoch["demonstration_starts"].as_u64().expect("counted");
        assert!(starts > 0 && starts < episodes as u64, "{starts} of {episodes}: {epoch}");
    }
    let written = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(written.contains("starts = 0.5"), "{written}");
    // Without the share the same run is another one: the starts change what is learnt.
    let without = config("block-stack", Algo::DDPG, Variant::Admo, &[sets[0], sets[2]]);
    let plain = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(task(&without), without, plain.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_ne!(metrics_without_wall_time(trainer.dir()), metrics_without_wall_time(&dir));

    let broken = tempfile::tempdir().unwrap();
    assert_eq!(metrics_without_wall_time(&interrupted_and_resumed(c, broken.path())), metrics_without_wall_time(&dir));
}

#[test]
fn starts_from_the_front_follow_the_last_chained_test_and_resume_to_the_same_metrics() {
    // A front threshold of 0: no subgoal is ever below it, so after the first test every start hands over at the
    // last subgoal; before it (epoch 1) at any from the second on, as uniform starts.
    let sets = [
        "demonstrations.episodes=2",
        "demonstrations.starts=0.5",
        "demonstrations.starts_from=front",
        "demonstrations.front_success=0",
        "run.epochs=2",
    ];
    let c = config("block-stack", Algo::DDPG, Variant::Admo, &sets);
    let subgoals = task(&c).decomposition().subgoals.len();
    assert!(subgoals > 2, "the test needs a chain with more than one subgoal to hand over at");
    let straight = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(task(&c), c.clone(), straight.path()).unwrap();
    assert!(trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
    let dir = trainer.dir().to_path_buf();
    let at: Vec<Vec<u64>> = events(&dir)
        .iter()
        .filter(|e| e["event"] == "epoch")
        .map(|e| serde_json::from_value(e["demonstration_starts_at"].clone()).expect("counted per subgoal"))
        .collect();
    assert_eq!(at.len(), 2);
    assert_eq!(at[0][0], 0, "the first subgoal is never handed over at: {at:?}");
    assert!(at[0][1..subgoals - 1].iter().sum::<u64>() > 0, "epoch 1 draws from the second subgoal on: {at:?}");
    let (before_last, last) = at[1].split_at(subgoals - 1);
    assert!(before_last.iter().all(|&n| n == 0) && last[0] > 0, "epoch 2 hands over at the last only: {at:?}");
    let written = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(written.contains("starts_from = \"front\""), "{written}");

    let broken = tempfile::tempdir().unwrap();
    assert_eq!(metrics_without_wall_time(&interrupted_and_resumed(c, broken.path())), metrics_without_wall_time(&dir));
}

#[test]
fn demonstrations_from_a_file_train_and_a_changed_file_refuses_the_resume() {
    let files = tempfile::tempdir().unwrap();
    let file = files.path().join("demonstrations.jsonl");
    let chest_push = cairn_tasks::find("chest-push").unwrap();
    let options = cairn_decompose::RecordOptions { episodes: 3, ..cairn_decompose::RecordOptions::default() };
    cairn_decompose::record(&chest_push, &options).unwrap().write_file(&file).unwrap();
    let from = format!("demonstrations.from=\"{}\"", file.display());
    let c = config("chest-push", Algo::DDPG, Variant::Mo, &[&from, "run.epochs=2"]);
    let out = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(task(&c), c.clone(), out.path()).unwrap();
    let stop = AtomicBool::new(false);
    let err = trainer.run(&mut StopAfterFirstCycle(&stop), &stop).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { .. }), "{err}");
    let dir = trainer.dir().to_path_buf();
    drop(trainer);
    assert_eq!(events(&dir)[0]["demonstrations"]["episodes"], 3);

    // Other episodes in the same file: the run would replay other demonstrations than it was trained with.
    let other = cairn_decompose::RecordOptions { first_seed: 50, ..options };
    cairn_decompose::record(&chest_push, &other).unwrap().write_file(&file).unwrap();
    let err = Trainer::resume(task(&c), &dir).err().expect("refused");
    assert!(err.to_string().contains("motion-level demonstrations"), "{err}");
    // Put back, it resumes.
    cairn_decompose::record(&chest_push, &options).unwrap().write_file(&file).unwrap();
    Trainer::resume(task(&c), &dir).unwrap().run(&mut Quiet, &AtomicBool::new(false)).unwrap();

    // Episodes without actions cannot be replayed.
    let mut bare = cairn_decompose::record(&chest_push, &options).unwrap();
    for episode in &mut bare.episodes {
        episode.actions.clear();
    }
    bare.write_file(&file).unwrap();
    let fresh = tempfile::tempdir().unwrap();
    let err = Trainer::create(task(&c), c, fresh.path()).err().expect("refused");
    assert!(err.to_string().contains("no actions"), "{err}");
}

#[test]
fn demonstrations_are_refused_where_they_cannot_apply_naming_the_key() {
    let refusal = |task_name: &str, algo: Algo, variant: Variant, sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_string()).collect();
        let run = cairn_train::RunConfig::new(task_name, algo, variant, 11, "");
        let smoke =
            cairn_train::Profile::builtin("smoke").unwrap().with_budget_of(&cairn_tasks::find(task_name).unwrap());
        match cairn_train::resolve(run, &smoke, None, &sets, None) {
            Ok(c) => Trainer::create(task(&c), c, tempfile::tempdir().unwrap().path()).err().expect("refused"),
            Err(e) => e,
        }
        .to_string()
    };
    let dqn = refusal("door-key-15", Algo::DQN, Variant::Mo, &[]);
    assert!(dqn.contains("run.variant") && dqn.contains("discrete"), "{dqn}");
    let vanilla = refusal("chest-push", Algo::DDPG, Variant::Vanilla, &["demonstrations.episodes=5"]);
    assert!(vanilla.contains("`demonstrations`") && vanilla.contains("mo"), "{vanilla}");
    let share = refusal("chest-push", Algo::DDPG, Variant::Mo, &["demonstrations.batch_share=1.5"]);
    assert!(share.contains("demonstrations.batch_share"), "{share}");
    let typo = refusal("chest-push", Algo::DDPG, Variant::Mo, &["demonstrations.episods=5"]);
    assert!(typo.contains("episods"), "{typo}");
    let missing = refusal("chest-push", Algo::DDPG, Variant::Mo, &["demonstrations.from=\"/no/such/file.jsonl\""]);
    assert!(missing.contains("/no/such/file.jsonl"), "{missing}");
    let starts = refusal("chest-push", Algo::DDPG, Variant::Admo, &["demonstrations.starts=-0.5"]);
    assert!(starts.contains("demonstrations.starts"), "{starts}");
    let solver = refusal("point-reach", Algo::DDPG, Variant::Mo, &["demonstrations.starts=0.5"]);
    assert!(solver.contains("demonstrations.starts") && solver.contains("`point-reach` has none"), "{solver}");
}

#[test]
fn admo_trains_on_every_manipulation_task() {
    for name in cairn_manip::ManipTask::names() {
        let c = config(&name, Algo::DDPG, Variant::Admo, &["demonstrations.episodes=2", "run.epochs=1"]);
        let out = tempfile::tempdir().unwrap();
        let mut trainer = Trainer::create(task(&c), c, out.path()).unwrap();
        let summary = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
        assert!(summary.finished, "{name}");
        assert_eq!(events(trainer.dir())[0]["demonstrations"]["episodes"], 2, "{name}");
    }
}
