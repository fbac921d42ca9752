//! What a damaged, edited or half-written run directory does on resume: it resumes where it can, and where it
//! cannot it is refused with the file and the reason and left as it was. Never a silent restart. The crash at
//! every write step is `tests/crash.rs`; the faults are listed in `docs/reliability.md`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use cairn_train::{Algo, EpochMetrics, Observer, Progress, Quiet, TrainConfig, TrainError, Trainer, Variant};

mod common;
use common::shipped_task as task;

/// The smoke configuration of an AD run.
fn config(task: &str, algo: Algo, sets: &[&str]) -> TrainConfig {
    common::smoke_config(task, algo, Variant::Ad, sets)
}

fn resume(dir: &Path) -> Result<Trainer, TrainError> {
    Trainer::resume(task(&cairn_train::read_config(dir)?), dir)
}

/// A finished door-key-15 run of `epochs` epochs under `out`; returns its directory.
fn trained(out: &Path, epochs: usize) -> PathBuf {
    let c = config("door-key-15", Algo::DQN, &[&format!("run.epochs={epochs}")]);
    let mut trainer = Trainer::create(task(&c), c, out).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    trainer.dir().to_path_buf()
}

/// Every file under `dir` with its contents, to show that a refusal changed nothing.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut files = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.file_name().is_some_and(|n| n != ".lock") {
                files.push((path.clone(), std::fs::read(&path).unwrap()));
            }
        }
    }
    files.sort();
    files
}

fn committed(dir: &Path) -> PathBuf {
    let name = std::fs::read_to_string(dir.join("checkpoints/LATEST")).unwrap();
    dir.join("checkpoints").join(name.trim())
}

fn refused(dir: &Path, needles: &[&str]) {
    let before = snapshot(dir);
    let err = resume(dir).err().expect("refused").to_string();
    for needle in needles {
        assert!(err.contains(needle), "`{needle}` not in: {err}");
    }
    assert_eq!(snapshot(dir), before, "a refusal changes nothing: {err}");
}

#[test]
fn a_run_that_had_a_checkpoint_never_opens_as_a_fresh_run() {
    let out = tempfile::tempdir().unwrap();
    let dir = trained(out.path(), 2);
    // The pointer lost (by hand, or a disk's fault) while summary.json counts the epochs: refused.
    let pointer = dir.join("checkpoints/LATEST");
    let text = std::fs::read(&pointer).unwrap();
    std::fs::remove_file(&pointer).unwrap();
    refused(&dir, &["summary.json says the run finished 2 epochs", "LATEST is missing", "nothing was changed"]);
    // A pointer to a checkpoint that is gone: refused.
    std::fs::write(&pointer, "ckpt-000099\n").unwrap();
    refused(&dir, &["ckpt-000099", "does not exist"]);
    std::fs::write(&pointer, &text).unwrap();
    // Zeroed weights of the same length load as valid weights, unless a checksum says otherwise.
    let weights = committed(&dir).join("learner/network.bpk");
    let original = std::fs::read(&weights).unwrap();
    let mut zeroed = original.clone();
    let middle = zeroed.len() / 2;
    zeroed[middle..middle + 64].fill(0);
    std::fs::write(&weights, &zeroed).unwrap();
    refused(&dir, &["network.bpk is damaged", "CRC-32"]);
    std::fs::write(&weights, &original).unwrap();
    assert_eq!(resume(&dir).unwrap().progress().epoch, 2);
}

/// The metrics rows of a run without the wall clock.
fn rows(dir: &Path) -> Vec<String> {
    cairn_run_dir::without_wall_clock(&std::fs::read_to_string(dir.join("metrics.csv")).unwrap())
}

fn events(dir: &Path, event: &str) -> Vec<serde_json::Value> {
    let text = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    text.lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|e| e["event"] == event)
        .collect()
}

#[test]
fn a_lost_pointer_and_summary_are_refused_not_restarted_and_the_fallback_resumes_the_newest_checkpoint() {
    let out = tempfile::tempdir().unwrap();
    let reference = trained(out.path(), 3);
    let reference_rows = rows(&reference);
    let other = tempfile::tempdir().unwrap();
    let dir = trained(other.path(), 2);
    // `checkpoints/LATEST` and `summary.json` both gone: the manifests, the metrics rows and the events still show
    // two committed epochs, which a fresh start would have cut and deleted.
    std::fs::remove_file(dir.join("checkpoints/LATEST")).unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    refused(&dir, &["events.jsonl logs", "metrics.csv has 2 rows", "checkpoint 2 verifies", "--fallback"]);
    let err = resume(&dir).err().unwrap();
    assert!(matches!(&err, TrainError::Resume { reason: cairn_train::Refusal::Lost { newest: Some(2), .. }, .. }));
    // Asked for, the fallback resumes from checkpoint 2, points LATEST at it and logs it.
    let mut resumed = Trainer::resume_falling_back(task(&cairn_train::read_config(&dir).unwrap()), &dir).unwrap();
    assert_eq!(resumed.progress().epoch, 2);
    resumed.set_epochs(3).unwrap();
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(rows(&dir), reference_rows, "the run goes on as if nothing was lost");
    let fallback = events(&dir, "fallback");
    assert_eq!(fallback.len(), 1);
    assert_eq!(fallback[0]["checkpoint"], 2);
}

#[test]
fn a_damaged_latest_checkpoint_offers_the_one_before_and_the_fallback_trains_on_from_it() {
    let out = tempfile::tempdir().unwrap();
    let reference = trained(out.path(), 2);
    let reference_rows = rows(&reference);
    let other = tempfile::tempdir().unwrap();
    let dir = trained(other.path(), 2);
    let state = committed(&dir).join("state.json");
    let mut bytes = std::fs::read(&state).unwrap();
    let last = bytes.len() - 3;
    bytes[last] ^= 1;
    std::fs::write(&state, bytes).unwrap();
    // Refused, naming the verified checkpoint before it; nothing is deleted.
    refused(&dir, &["state.json is damaged", "checkpoint 1 before it verifies", "--fallback"]);
    let mut resumed = Trainer::resume_falling_back(task(&cairn_train::read_config(&dir).unwrap()), &dir).unwrap();
    assert_eq!(resumed.progress().epoch, 1, "from the checkpoint before the damaged one");
    assert!(!resumed.is_finished());
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(rows(&dir), reference_rows, "epoch 2 trained again, to the same metrics");
    assert_eq!(events(&dir, "fallback")[0]["checkpoint"], 1);
    // The damaged checkpoint was replaced; the run resumes plainly now.
    drop(resumed);
    assert!(resume(&dir).unwrap().is_finished());
}

#[test]
fn a_checkpoint_of_the_layout_before_resumes_even_from_its_crash_window() {
    // The layout before numbered checkpoints renamed `latest` to `.old`, then `.partial` to `latest`; a crash
    // between the two left only `.old`, and the run opened as a fresh one. Built here from a real checkpoint.
    let out = tempfile::tempdir().unwrap();
    let dir = trained(out.path(), 2);
    let checkpoints = dir.join("checkpoints");
    let ckpt = committed(&dir);
    std::fs::remove_file(ckpt.join("manifest.json")).unwrap();
    std::fs::rename(&ckpt, checkpoints.join(".old")).unwrap();
    std::fs::create_dir_all(checkpoints.join(".partial")).unwrap();
    std::fs::remove_file(checkpoints.join("LATEST")).unwrap();
    for entry in std::fs::read_dir(&checkpoints).unwrap() {
        let path = entry.unwrap().path();
        if path.file_name().unwrap().to_string_lossy().starts_with("ckpt-") {
            std::fs::remove_dir_all(path).unwrap();
        }
    }
    let mut resumed = resume(&dir).unwrap();
    assert_eq!(resumed.progress().epoch, 2, "resumed from `.old`, not from the start");
    resumed.set_epochs(3).unwrap();
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    // The save after it wrote the new layout and removed the old directories.
    assert!(checkpoints.join("LATEST").is_file() && !checkpoints.join(".old").exists());
    assert!(!checkpoints.join(".partial").exists());
}

/// `text`'s lines with the column `drop` removed and a column `extra` appended (`value` in every row).
fn another_versions_metrics(text: &str, drop: &str, extra: &str, value: &str) -> String {
    let at = text.lines().next().unwrap().split(',').position(|c| c == drop).unwrap();
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let mut fields: Vec<&str> = line.split(',').collect();
        fields.remove(at);
        fields.push(if i == 0 { extra } else { value });
        out.push_str(&fields.join(","));
        out.push('\n');
    }
    out
}

#[test]
fn a_run_keeps_its_own_metrics_header_on_resume_and_loses_no_rows() {
    let straight = tempfile::tempdir().unwrap();
    let reference = std::fs::read_to_string(trained(straight.path(), 3).join("metrics.csv")).unwrap();
    let out = tempfile::tempdir().unwrap();
    let dir = trained(out.path(), 2);
    let metrics = dir.join("metrics.csv");
    // As another version of Cairn would have written it: without `temperature`, with a column this one lacks.
    let older = another_versions_metrics(&std::fs::read_to_string(&metrics).unwrap(), "temperature", "kl", "0.5");
    std::fs::write(&metrics, &older).unwrap();
    let mut resumed = resume(&dir).unwrap();
    resumed.set_epochs(3).unwrap();
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(&metrics).unwrap();
    // The rows on disk are kept as they were, and the new one follows the run's own header: the column this
    // version does not know is empty, the one the run never had is left out.
    assert!(text.starts_with(&older), "{text}");
    let expected = another_versions_metrics(&reference, "temperature", "kl", "");
    let strip = |t: &str| cairn_run_dir::without_wall_clock(t).last().cloned().unwrap();
    assert_eq!(strip(&text), strip(&expected));
    assert_eq!(cairn_run_dir::parse_metrics(&text).unwrap().0.rows.len(), 3);
}

#[test]
fn resume_refuses_metrics_it_cannot_keep_and_an_edited_decomposition() {
    let out = tempfile::tempdir().unwrap();
    let dir = trained(out.path(), 2);
    let metrics = dir.join("metrics.csv");
    let original = std::fs::read_to_string(&metrics).unwrap();
    // A header without a column every reader needs (`epoch`).
    std::fs::write(&metrics, original.replacen("epoch,", "epoch_number,", 1)).unwrap();
    refused(&dir, &["metrics.csv", "header cannot be read back", "epoch"]);
    // Rows lost: the checkpoint has 2 epochs, the file 1.
    let one_row: String = original.lines().take(2).map(|l| format!("{l}\n")).collect();
    std::fs::write(&metrics, one_row).unwrap();
    refused(&dir, &["metrics.csv", "1 rows", "2 epochs"]);
    std::fs::remove_file(&metrics).unwrap();
    refused(&dir, &["metrics.csv", "missing"]);
    std::fs::write(&metrics, [0xff, 0xfe, 0x00]).unwrap();
    refused(&dir, &["metrics.csv", "not UTF-8"]);
    // Half a row after the kept rows (a torn append) is dropped, and the run resumes.
    std::fs::write(&metrics, format!("{original}3,64,25")).unwrap();
    drop(resume(&dir).unwrap());
    assert_eq!(std::fs::read_to_string(&metrics).unwrap(), original);

    // A decomposition file edited after the run started: refused, naming it.
    let file = out.path().join("door-key.toml");
    let shipped = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../cairn-grid/decompositions/door-key.toml"),
    )
    .unwrap();
    std::fs::write(&file, &shipped).unwrap();
    let sets = ["run.epochs=1".to_string(), format!("run.decomposition=\"{}\"", file.display())];
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    let c = config("door-key-15", Algo::DQN, &sets);
    let other = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::create(task(&c), c, other.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let own = trainer.dir().to_path_buf();
    drop(trainer);
    let without_door =
        shipped.replace("[[subgoal]]\nname = \"door\"\ngoal = { cell = { observation = \"door\" } }", "");
    assert_ne!(without_door, shipped);
    std::fs::write(&file, without_door).unwrap();
    refused(&own, &["decomposition", "door-key.toml", "differs from the one the run was trained with"]);
    std::fs::write(&file, &shipped).unwrap();
    drop(resume(&own).unwrap());
}

/// Raises the stop flag after `cycles` cycles, as Ctrl-C would.
struct StopAfter<'a> {
    cycles: usize,
    stop: &'a AtomicBool,
}

impl Observer for StopAfter<'_> {
    fn cycle(&mut self, progress: &Progress) {
        if progress.cycle >= self.cycles {
            self.stop.store(true, Ordering::SeqCst);
        }
    }
    fn epoch(&mut self, _metrics: &EpochMetrics) {}
}

#[test]
fn a_stop_raised_before_training_leaves_the_checkpoint_as_it_was() {
    let out = tempfile::tempdir().unwrap();
    let c = config("door-key-15", Algo::DQN, &["run.epochs=2"]);
    let mut trainer = Trainer::create(task(&c), c, out.path()).unwrap();
    let dir = trainer.dir().to_path_buf();
    // Stopped after the first cycle: a checkpoint in the middle of an epoch.
    let stop = AtomicBool::new(false);
    let err = trainer.run(&mut StopAfter { cycles: 1, stop: &stop }, &stop).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { epoch: 0, cycle: 1, .. }), "{err}");
    drop(trainer);
    // A signal while the run loads: the flag is up before the first cycle, and nothing is trained or written.
    let mut resumed = resume(&dir).unwrap();
    let before = snapshot(&dir.join("checkpoints"));
    let err = resumed.run(&mut Quiet, &AtomicBool::new(true)).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { epoch: 0, cycle: 1, .. }), "{err}");
    assert_eq!(snapshot(&dir.join("checkpoints")), before);
}

#[test]
fn the_policy_opens_without_the_replay_and_a_damaged_replay_is_refused_for_training() {
    let out = tempfile::tempdir().unwrap();
    let dir = trained(out.path(), 1);
    let replay = committed(&dir).join("replay.bin");
    let bytes = std::fs::read(&replay).unwrap();
    std::fs::write(&replay, &bytes[..bytes.len() / 2]).unwrap();
    // Evaluation reads only the policy: the damaged replay is neither read nor checked.
    let mut policy = Trainer::open_policy(task(&cairn_train::read_config(&dir).unwrap()), &dir).unwrap();
    assert_eq!(policy.progress().epoch, 1);
    let (chained, direct) = policy.evaluate(2).unwrap();
    assert_eq!((chained.len(), direct.len()), (3, 3));
    // Training needs the replay, and its checksum catches the damage.
    refused(&dir, &["replay.bin is damaged"]);
}

#[test]
fn sizes_beyond_the_machine_are_refused_naming_the_key_before_anything_is_allocated() {
    let out = tempfile::tempdir().unwrap();
    for (set, key) in [
        ("her.capacity=4000000000", "`her.capacity` = 4000000000"),
        ("dqn.learner.hidden=[60000, 60000, 60000]", "`dqn.learner.hidden`"),
        ("schedule.test_episodes=100000000", "`schedule.test_episodes` = 100000000"),
        ("schedule.final_test_episodes=20000", "`schedule.final_test_episodes` = 20000"),
        ("dqn.learner.hidden=[100000]", "dqn.learner.hidden"),
        ("schedule.batch_size=100000000", "`schedule.batch_size`"),
    ] {
        // Refused while the configuration is resolved (a range) or, for what fits the ranges but not the machine's
        // memory, by `create` before it allocates.
        let base = config("door-key-15", Algo::DQN, &[]);
        let err = match base.set(set).and_then(|c| c.validate().map(|()| c)) {
            Err(e) => e.to_string(),
            Ok(c) => Trainer::create(task(&c), c, out.path()).err().expect(set).to_string(),
        };
        assert!(err.contains(key), "{set}: {err}");
    }
}

/// PointReach, whose observation turns NaN at the fourth step of every episode: a simulator's blow-up.
struct BlowsUp {
    inner: cairn_env::envs::PointReach,
    steps: usize,
}

impl cairn_env::GoalEnv for BlowsUp {
    fn spec(&self) -> &cairn_env::EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: u64) -> cairn_env::GoalObservation {
        self.steps = 0;
        self.inner.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Result<cairn_env::Step, cairn_env::EnvError> {
        self.steps += 1;
        let mut step = self.inner.step(action)?;
        if self.steps == 4 {
            step.observation.observation[1] = f32::NAN;
        }
        Ok(step)
    }
    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), cairn_env::EnvError> {
        self.inner.set_desired_goal(goal)
    }
    fn observe(&self) -> Result<cairn_env::GoalObservation, cairn_env::EnvError> {
        self.inner.observe()
    }
}

#[test]
fn a_non_finite_observation_stops_the_run_naming_the_epoch_cycle_and_env() {
    let out = tempfile::tempdir().unwrap();
    let mut c = config("point-reach", Algo::DDPG, &["run.epochs=1"]);
    c.run.task = "blows-up".into();
    c.run.variant = Variant::Vanilla;
    c.demonstrator.eta = 0.0;
    let task = cairn_train::Task::single_goal("blows-up", || {
        Box::new(BlowsUp { inner: cairn_env::envs::PointReach::new(), steps: 0 })
    });
    let mut trainer = Trainer::create(task, c, out.path()).unwrap();
    let err = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap_err();
    assert!(
        matches!(err, TrainError::NonFiniteObservation { epoch: 1, cycle: 1, phase: "training", env: 0, index: 1, .. }),
        "{err}"
    );
    let message = err.to_string();
    assert!(
        message.contains("env 0 returned a non-finite observation") && message.contains("epoch 1, cycle 1"),
        "{message}"
    );
}

#[test]
fn a_fresh_start_clears_a_run_killed_before_its_first_checkpoint_under_the_lock_only() {
    let out = tempfile::tempdir().unwrap();
    let c = config("door-key-15", Algo::DQN, &["run.epochs=1"]);
    // What a run killed in its first epoch leaves: its config, a header and half a row, no checkpoint.
    let dir = out.path().join(c.run_name());
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("config.toml"), "[run]\ntask = \"door-key-15\"\n").unwrap();
    std::fs::write(dir.join("metrics.csv"), "epoch,episodes\n1,3").unwrap();
    std::fs::write(dir.join("train.log"), "the runner's log\n").unwrap();
    // While another process trains it, a second start is refused and removes nothing.
    let lock = std::fs::OpenOptions::new().create(true).truncate(false).write(true).open(dir.join(".lock")).unwrap();
    lock.try_lock().unwrap();
    let before = snapshot(&dir);
    let err = Trainer::create(task(&c), c.clone(), out.path()).err().expect("locked").to_string();
    assert!(err.contains("another process"), "{err}");
    assert_eq!(snapshot(&dir), before);
    drop(lock);
    // Once the lock is free, the start clears what the killed run left (not the runner's log) and trains.
    let mut trainer = Trainer::create(task(&c), c, out.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert!(cairn_run_dir::Summary::read(&dir).unwrap().finished);
    assert_eq!(std::fs::read_to_string(dir.join("train.log")).unwrap(), "the runner's log\n");
    drop(trainer);
    // A run with a checkpoint is never cleared.
    let again = cairn_train::read_config(&dir).unwrap();
    let err = Trainer::create(task(&again), again, out.path()).err().expect("refused").to_string();
    assert!(err.contains("already holds a run"), "{err}");
}
