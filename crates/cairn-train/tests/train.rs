//! End-to-end runs of the trainer on the smoke profile, determinism, resume, and bad input.

use std::path::Path;
use std::sync::atomic::AtomicBool;

use cairn_train::{Algo, Profile, Quiet, RunConfig, TrainConfig, TrainError, Trainer, Variant, resolve};

mod common;
use common::{StopAfterFirstCycle, metrics_without_wall_time, shipped_task as task, smoke_config as config};

fn create(config: TrainConfig, out: &Path) -> Result<Trainer, TrainError> {
    Trainer::create(task(&config), config, out)
}

fn resume(dir: &Path) -> Result<Trainer, TrainError> {
    Trainer::resume(task(&cairn_train::read_config(dir)?), dir)
}

fn open(dir: &Path) -> Result<Trainer, TrainError> {
    Trainer::open(task(&cairn_train::read_config(dir)?), dir)
}

fn train(config: TrainConfig, out: &Path) -> Trainer {
    let mut trainer = create(config, out).unwrap();
    let summary = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert!(summary.finished);
    trainer
}

/// The checkpoint directory `checkpoints/LATEST` names.
fn committed_checkpoint(dir: &Path) -> std::path::PathBuf {
    let name = std::fs::read_to_string(dir.join("checkpoints/LATEST")).unwrap();
    dir.join("checkpoints").join(name.trim())
}

#[test]
fn every_algo_and_variant_runs_end_to_end() {
    let out = tempfile::tempdir().unwrap();
    let cells = [
        ("door-key-15", Algo::DQN, Variant::Vanilla),
        ("door-key-15", Algo::DQN, Variant::Ad),
        ("door-key-15", Algo::DQN, Variant::Adae),
        ("door-key-15", Algo::DQN, Variant::Ae),
        ("point-reach", Algo::DDPG, Variant::Vanilla),
        ("point-reach", Algo::DDPG, Variant::Adae),
        ("point-reach", Algo::SAC, Variant::Ad),
        ("point-reach", Algo::SAC, Variant::Ae),
        ("chest-push", Algo::DDPG, Variant::Adae),
        ("chest-pick", Algo::SAC, Variant::Ad),
        ("block-stack", Algo::DDPG, Variant::Vanilla),
    ];
    for (task, algo, variant) in cells {
        let trainer = train(config(task, algo.clone(), variant, &[]), out.path());
        let dir = trainer.dir();
        for file in ["config.toml", "metrics.csv", "events.jsonl", "summary.json", "checkpoints/LATEST"] {
            assert!(dir.join(file).exists(), "{}: {file} missing", dir.display());
        }
        let rows = metrics_without_wall_time(dir);
        assert_eq!(rows.len(), 2, "{}: one row per epoch", dir.display());
        let summary = cairn_run_dir::Summary::read(dir).unwrap();
        assert!(summary.finished);
        assert_eq!(summary.name, format!("{task}__{}__{}__11", algo.name(), variant.name()));
        let resolved = TrainConfig::from_toml(&std::fs::read_to_string(dir.join("config.toml")).unwrap()).unwrap();
        assert_eq!(&resolved, trainer.config());
    }
}

#[test]
fn one_seed_gives_identical_metrics() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    let c = config("door-key-15", Algo::DQN, Variant::Adae, &[]);
    let ta = train(c.clone(), a.path());
    let tb = train(c, b.path());
    assert_eq!(metrics_without_wall_time(ta.dir()), metrics_without_wall_time(tb.dir()));
    let c = config("point-reach", Algo::SAC, Variant::Vanilla, &[]);
    let ta = train(c.clone(), a.path());
    let tb = train(c, b.path());
    assert_eq!(metrics_without_wall_time(ta.dir()), metrics_without_wall_time(tb.dir()));
}

#[test]
fn an_interrupted_run_resumes_to_the_same_metrics() {
    let straight = tempfile::tempdir().unwrap();
    let c = config("door-key-15", Algo::DQN, Variant::Adae, &["run.epochs=3"]);
    let reference = metrics_without_wall_time(train(c.clone(), straight.path()).dir());
    let broken = tempfile::tempdir().unwrap();
    let mut trainer = create(c, broken.path()).unwrap();
    let dir = trainer.dir().to_path_buf();
    // Interrupt after the first cycle: a checkpoint in the middle of an epoch.
    let stop = AtomicBool::new(false);
    let err = trainer.run(&mut StopAfterFirstCycle(&stop), &stop).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { epoch: 0, cycle: 1, .. }), "{err}");
    drop(trainer);
    let mut resumed = resume(&dir).unwrap();
    assert_eq!(resumed.progress().cycle, 1);
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(metrics_without_wall_time(&dir), reference);
}

#[test]
fn a_finished_run_extended_has_the_metrics_of_one_planned_longer() {
    let straight = tempfile::tempdir().unwrap();
    let longer = config("door-key-15", Algo::DQN, Variant::Adae, &["run.epochs=3"]);
    let straight_dir = train(longer.clone(), straight.path()).dir().to_path_buf();
    let reference = metrics_without_wall_time(&straight_dir);
    let out = tempfile::tempdir().unwrap();
    let dir = train(config("door-key-15", Algo::DQN, Variant::Adae, &["run.epochs=1"]), out.path()).dir().to_path_buf();
    let mut resumed = resume(&dir).unwrap();
    // No epochs at all is refused naming the key.
    let err = resumed.set_epochs(0).unwrap_err().to_string();
    assert!(err.contains("`run.epochs` = 0"), "{err}");
    // Extended to 2, then killed (dropped) before training: config.toml and summary.json already say 2.
    resumed.set_epochs(2).unwrap();
    drop(resumed);
    assert!(!cairn_run_dir::Summary::read(&dir).unwrap().finished);
    let mut resumed = resume(&dir).unwrap();
    assert_eq!(resumed.progress().epochs, 2);
    assert!(resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
    drop(resumed);
    // Extended again, to 3, from a checkpoint written under the 2-epoch budget.
    let mut resumed = resume(&dir).unwrap();
    // Fewer epochs than are trained are refused, and nothing changes.
    let err = resumed.set_epochs(1).unwrap_err().to_string();
    assert!(err.contains("at least 2"), "{err}");
    assert_eq!(cairn_train::read_config(&dir).unwrap().run.epochs, 2);
    resumed.set_epochs(3).unwrap();
    let summary = resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert!(summary.finished);
    assert_eq!(summary.epochs_planned, 3);
    assert_eq!(metrics_without_wall_time(&dir), reference);
    assert_eq!(cairn_train::read_config(&dir).unwrap(), longer);
    // The final evaluation tests the last policy from a stream of its own: the straight run's, and it changed
    // nothing the extensions did.
    let evaluation = summary.final_evaluation.clone().expect("a finished run has its final evaluation");
    assert_eq!((evaluation.epoch, evaluation.episodes), (3, longer.schedule.final_test_episodes));
    assert_eq!(cairn_run_dir::Summary::read(&straight_dir).unwrap().final_evaluation, Some(evaluation));
    // Every process that trained the run is recorded, and config.toml names the last that wrote it.
    let roles: Vec<(&str, usize)> = summary.provenance.iter().map(|p| (p.role.as_str(), p.epoch)).collect();
    assert_eq!(roles, [("created", 0), ("resumed", 1), ("resumed", 1), ("resumed", 2)]);
    let writer = &summary.provenance[0];
    assert!(writer.cairn_version == env!("CARGO_PKG_VERSION") && !writer.processor.is_empty(), "{writer:?}");
    assert!(writer.commit.is_some(), "built from a git checkout, the commit is recorded: {writer:?}");
    let text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(text.starts_with("# Written by cairn ") && text.contains("resumed at epoch 2"), "{text}");
    // A run opened read-only cannot change its budget.
    assert!(open(&dir).unwrap().set_epochs(4).unwrap_err().to_string().contains("read-only"));
}

#[test]
fn a_finished_run_resumed_is_left_as_it_is() {
    let out = tempfile::tempdir().unwrap();
    let dir = train(config("door-key-15", Algo::DQN, Variant::Ad, &["run.epochs=1"]), out.path()).dir().to_path_buf();
    let files = ["summary.json", "metrics.csv", "config.toml"];
    let read = || files.map(|f| std::fs::read(dir.join(f)).unwrap());
    let before = read();
    let mut resumed = resume(&dir).unwrap();
    assert!(resumed.is_finished());
    let summary = resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(summary, cairn_run_dir::Summary::read(&dir).unwrap());
    drop(resumed);
    assert!(read() == before, "a finished run's files changed when it was resumed and run");
    // Given a larger budget it is no longer finished, and trains.
    let mut resumed = resume(&dir).unwrap();
    resumed.set_epochs(2).unwrap();
    assert!(!resumed.is_finished());
    assert_eq!(resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap().epochs_done, 2);
}

#[test]
fn a_run_that_held_its_goal_for_the_tests_asked_stops_early_and_stays_finished() {
    let out = tempfile::tempdir().unwrap();
    // Success 0 is reached by every test, so the run holds it from its first epoch.
    let held = ["schedule.early_stop_tests=2", "schedule.early_stop_success=0.0"];
    let sets = [&held[..], &["run.epochs=1"]].concat();
    let dir = train(config("door-key-15", Algo::DQN, Variant::Ad, &sets), out.path()).dir().to_path_buf();
    let summary = cairn_run_dir::Summary::read(&dir).unwrap();
    assert!(summary.finished && !summary.stopped_early, "one test is not two: the run ended at its budget");
    // The count of tests held is checkpointed: extended, the run stops after its second test.
    let mut resumed = resume(&dir).unwrap();
    resumed.set_epochs(5).unwrap();
    assert!(!resumed.is_finished() && !resumed.stopped_early());
    let summary = resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!((summary.epochs_done, summary.epochs_planned), (2, 5));
    assert!(summary.finished && summary.stopped_early, "{summary:?}");
    assert_eq!(summary.final_evaluation.as_ref().map(|e| e.epoch), Some(2), "evaluated where it stopped");
    assert_eq!(metrics_without_wall_time(&dir).len(), 2);
    drop(resumed);
    // Resumed again it is left as it is.
    let before = std::fs::read(dir.join("summary.json")).unwrap();
    let mut again = resume(&dir).unwrap();
    assert!(again.is_finished());
    again.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), before);
    // Without the option the same run trains every planned epoch.
    let other = tempfile::tempdir().unwrap();
    let plain = train(config("door-key-15", Algo::DQN, Variant::Ad, &["run.epochs=3"]), other.path());
    assert_eq!(cairn_run_dir::Summary::read(plain.dir()).unwrap().epochs_done, 3);
}

#[test]
fn resume_refuses_a_changed_config_and_a_corrupt_checkpoint() {
    let out = tempfile::tempdir().unwrap();
    let trainer = train(config("door-key-15", Algo::DQN, Variant::Ad, &[]), out.path());
    let dir = trainer.dir().to_path_buf();
    drop(trainer);
    let config_path = dir.join("config.toml");
    let original = std::fs::read_to_string(&config_path).unwrap();
    std::fs::write(&config_path, original.replace("batch_size = 128", "batch_size = 64")).unwrap();
    let err = resume(&dir).err().unwrap().to_string();
    assert!(err.contains("differs"), "{err}");
    std::fs::write(&config_path, &original).unwrap();
    let state = committed_checkpoint(&dir).join("state.json");
    std::fs::write(&state, "{ truncated").unwrap();
    let err = resume(&dir).err().unwrap().to_string();
    assert!(err.contains("state.json is damaged") && err.contains("nothing was changed"), "{err}");
    // The run directory is left as it was: the metrics are intact.
    assert_eq!(metrics_without_wall_time(&dir).len(), 2);
}

#[test]
fn bad_input_is_refused_before_any_work() {
    let run = |task: &str, algo| RunConfig::new(task, algo, Variant::Ad, 1, "");
    let smoke = Profile::builtin("smoke").unwrap();
    let err = resolve(run("door-key-15", Algo::DQN), &smoke, None, &["demonstrator.eta=1.5".into()], None).unwrap_err();
    assert!(err.to_string().contains("eta"), "{err}");
    let err =
        resolve(run("door-key-15", Algo::DQN), &smoke, None, &["schedule.batch_size=0".into()], None).unwrap_err();
    assert!(err.to_string().contains("schedule.batch_size"), "{err}");
    let err = resolve(run("door-key-15", Algo::DQN), &smoke, None, &["dqn.learner.learning_rate=-1".into()], None)
        .unwrap_err();
    assert!(err.to_string().contains("learning_rate"), "{err}");
    let err = resolve(run("door-key-15", Algo::DQN), &smoke, None, &["schedule.early_stop_success=1.5".into()], None)
        .unwrap_err();
    assert!(err.to_string().contains("schedule.early_stop_success"), "{err}");
    let err = resolve(run("door-key-15", Algo::DQN), &smoke, None, &["schedule.bogus=1".into()], None).unwrap_err();
    assert!(err.to_string().contains("schedule.bogus"), "{err}");
    let out = tempfile::tempdir().unwrap();
    // A task of another name than the configuration's.
    let c = resolve(run("door-key-15", Algo::DQN), &smoke, None, &[], None).unwrap();
    let err = Trainer::create(cairn_tasks::find("door-key-25").unwrap(), c, out.path()).err().unwrap().to_string();
    assert!(err.contains("is a run of task `door-key-15`, but it was handed task `door-key-25`"), "{err}");
    let err = create(
        resolve(run("door-key-15", Algo::DDPG), &smoke, None, &[], None).unwrap_or_else(|e| panic!("{e}")),
        out.path(),
    )
    .err();
    assert!(err.is_some());
    // A decomposition that does not fit the task's goal layout.
    let file = out.path().join("bad.toml");
    std::fs::write(&file, "[[subgoal]]\ngoal = { door = \"final\" }\n").unwrap();
    let mut c = resolve(run("door-key-15", Algo::DQN), &smoke, None, &[], None).unwrap();
    c.run.decomposition = Some(file.display().to_string());
    let err = create(c, out.path()).err().unwrap().to_string();
    assert!(err.contains("door"), "{err}");
    // An unwritable output directory.
    let blocker = out.path().join("file");
    std::fs::write(&blocker, "").unwrap();
    let err = create(resolve(run("door-key-15", Algo::DQN), &smoke, None, &[], None).unwrap(), &blocker).err().unwrap();
    assert!(matches!(err, TrainError::Io { .. }), "{err}");
}

#[test]
fn the_goal_normaliser_spreads_on_a_task_whose_final_goal_is_a_constant() {
    // ChestPush's final goal never changes, so in a vanilla run every desired goal is the same vector. The goal
    // normaliser must learn from achieved goals, or every hindsight goal would be clipped at the network input.
    let out = tempfile::tempdir().unwrap();
    let mut config = config("chest-push", Algo::DDPG, Variant::Vanilla, &[]);
    config.run.epochs = 1;
    let trainer = train(config, out.path());
    let (_, goal) = trainer.learner().normalizers();
    let std = goal.std();
    // Goal layout: door, block xyz, gripper xyz. The gripper moves in every episode (seen: std 0.08 to 0.15; with
    // desired goals every entry would sit at the 0.01 floor).
    for (i, s) in std.iter().enumerate().skip(4) {
        assert!(*s > 3.0 * goal.epsilon, "gripper goal entry {i} has std {s} (all: {std:?})");
    }
    let steps = trainer.progress().env_steps;
    assert_eq!(goal.count(), steps, "one row per state after a reset");
}

#[test]
fn a_run_directory_has_one_writer_and_any_number_of_readers() {
    let out = tempfile::tempdir().unwrap();
    let c = config("point-reach", Algo::DDPG, Variant::Ad, &["run.epochs=1"]);
    let first = train(c.clone(), out.path());
    let dir = first.dir().to_path_buf();
    let refusal = resume(&dir).err().expect("a second writer is refused").to_string();
    assert!(refusal.contains(&format!("pid {}", std::process::id())), "{refusal}");
    let refusal = create(c.clone(), out.path()).err().expect("a second writer is refused").to_string();
    assert!(refusal.contains("another process"), "{refusal}");
    // Readers (eval, render) need no lock and write nothing.
    let events = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    let mut reader = open(&dir).unwrap();
    assert_eq!(reader.progress().epoch, 1);
    assert!(reader.run(&mut Quiet, &AtomicBool::new(false)).is_err(), "a read-only trainer must not train");
    assert_eq!(std::fs::read_to_string(dir.join("events.jsonl")).unwrap(), events);
    // The lock goes with its holder.
    drop(first);
    resume(&dir).unwrap();
}

#[test]
fn a_non_finite_learning_rate_stops_the_run_naming_where_and_what() {
    let out = tempfile::tempdir().unwrap();
    let c = config("point-reach", Algo::DDPG, Variant::Vanilla, &["run.epochs=2", "ddpg.learner.learning_rate=1e38"]);
    let mut trainer = create(c, out.path()).unwrap();
    let err = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, TrainError::Diverged { epoch: 1, .. }), "{message}");
    assert!(message.contains("epoch 1, cycle") && message.contains("loss is not finite"), "{message}");
}

#[test]
fn a_run_resumes_only_with_its_own_task() {
    let out = tempfile::tempdir().unwrap();
    let c = config("bit-flip-10", Algo::DQN, Variant::Vanilla, &["run.epochs=1"]);
    let dir = train(c, out.path()).dir().to_path_buf();
    // Another name.
    let err = Trainer::resume(cairn_tasks::find("point-reach").unwrap(), &dir).err().unwrap();
    assert!(matches!(err, TrainError::TaskMismatch { .. }), "{err}");
    // The right name, another env: the checkpoint's spec tells them apart.
    let impostor =
        cairn_train::Task::single_goal("bit-flip-10", || Box::new(cairn_env::envs::BitFlip::new(8).unwrap()));
    let err = Trainer::resume(impostor, &dir).err().unwrap().to_string();
    assert!(
        err.contains("is a run of task `bit-flip-10`") && err.contains("env `bit-flip-10` against `bit-flip-8`"),
        "{err}"
    );
    // The right task resumes (and, all epochs done, has nothing left to train).
    let mut again = resume(&dir).unwrap();
    assert!(again.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
}

/// A tmpfs of a chosen size, unmounted on drop: a disk that fills up for real.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// Mounts a tmpfs of `bytes`, or says why it cannot (it needs root and the right to mount).
    fn mount(bytes: u64) -> Result<Self, String> {
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        let out = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={bytes}"), "tmpfs"])
            .arg(dir.path())
            .output()
            .map_err(|e| format!("cannot run mount: {e}"))?;
        if !out.status.success() {
            return Err(format!("mount -t tmpfs failed: {}", String::from_utf8_lossy(&out.stderr).trim()));
        }
        Ok(Self { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    /// Frees space: the same files on a larger filesystem.
    fn grow(&self, bytes: u64) {
        let status = std::process::Command::new("mount")
            .args(["-o", &format!("remount,size={bytes}")])
            .arg(self.dir.path())
            .status()
            .unwrap();
        assert!(status.success(), "remounting the tmpfs larger failed");
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(self.dir.path()).status();
    }
}

/// Bytes of every file under `dir`.
fn tree_size(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| {
            let entry = entry.unwrap();
            let meta = entry.metadata().unwrap();
            if meta.is_dir() { tree_size(&entry.path()) } else { meta.len() }
        })
        .sum()
}

#[test]
fn a_full_disk_stops_the_run_keeps_its_checkpoint_and_resumes_to_the_same_metrics() {
    let c = config("point-reach", Algo::DDPG, Variant::Ad, &["run.epochs=4"]);
    let straight = tempfile::tempdir().unwrap();
    let reference = metrics_without_wall_time(train(c.clone(), straight.path()).dir());
    // The size of a run directory after its first epoch: room for it, not for the next checkpoint beside it.
    let one = tempfile::tempdir().unwrap();
    let first = train(config("point-reach", Algo::DDPG, Variant::Ad, &["run.epochs=1"]), one.path());
    let room = tree_size(first.dir()) * 3 / 2;
    let disk = match Tmpfs::mount(room) {
        Ok(disk) => disk,
        Err(why) => {
            eprintln!("skipped: no small filesystem to fill ({why}); this test needs root and mount");
            return;
        }
    };
    let mut trainer = create(c, disk.path()).unwrap();
    let dir = trainer.dir().to_path_buf();
    // The error names the full disk, whichever writer met it (metrics, learner, replay, state).
    let err = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap_err();
    assert!(err.to_string().contains("No space left on device"), "{err}");
    drop(trainer);
    // The last complete checkpoint is intact: a reader opens it at a finished epoch.
    let saved = open(&dir).unwrap().progress().clone();
    assert!(saved.epoch >= 1 && saved.epoch < 4 && saved.cycle == 0, "{saved:?}");
    eprintln!("disk full after epoch {} of 4 ({} bytes): {err}", saved.epoch, room);
    disk.grow(room * 8);
    let mut resumed = resume(&dir).unwrap();
    assert!(resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap().finished);
    assert_eq!(metrics_without_wall_time(&dir), reference);
}

#[test]
fn an_n_step_run_is_not_the_one_step_run_and_resumes_to_the_same_metrics() {
    let c = config("point-reach", Algo::SAC, Variant::Ad, &["run.epochs=3", "her.n_step=3"]);
    let straight = tempfile::tempdir().unwrap();
    let reference = metrics_without_wall_time(train(c.clone(), straight.path()).dir());
    let one_step = tempfile::tempdir().unwrap();
    let one = config("point-reach", Algo::SAC, Variant::Ad, &["run.epochs=3"]);
    assert_ne!(metrics_without_wall_time(train(one, one_step.path()).dir()), reference);

    let broken = tempfile::tempdir().unwrap();
    let mut trainer = create(c, broken.path()).unwrap();
    let dir = trainer.dir().to_path_buf();
    let stop = AtomicBool::new(false);
    trainer.run(&mut StopAfterFirstCycle(&stop), &stop).unwrap_err();
    drop(trainer);
    let mut resumed = resume(&dir).unwrap();
    assert_eq!(resumed.config().her.n_step, 3);
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(metrics_without_wall_time(&dir), reference);
}
