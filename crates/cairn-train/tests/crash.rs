//! Crash safety, tested the way SQLite tests its own: a run's process is aborted just before each file-system
//! step of its writes to the run directory in turn (`fault-injection` feature, `CAIRN_FAULT_CRASH_AT`), then run
//! again as the Slurm script would (`--resume` where a `config.toml` exists, else afresh). Every time, the run must
//! end with the metrics and final evaluation of an uninterrupted run, having resumed from exactly the last
//! checkpoint committed before the crash: never from an older one, never silently from the start.
//!
//! `a_crash_at_every_step_...` is the smoke version CI runs (a two-epoch run, every step once). The soak,
//! `soak_two_crashes_at_every_pair_of_steps` (opt-in: `cargo test --workspace -- --ignored soak_two_crashes`),
//! also crashes the second process at a step of its own before a third finishes the run. `docs/reliability.md`
//! records the counts.

#![cfg(feature = "fault-injection")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;

use cairn_train::{Algo, Profile, Quiet, RunConfig, TrainConfig, Trainer, Variant, resolve};

/// Where the child process trains (set only in the children this test spawns).
const CHILD_OUT: &str = "CAIRN_CRASH_TEST_OUT";
/// Epochs of the child's run (set by the parent).
const CHILD_EPOCHS: &str = "CAIRN_CRASH_TEST_EPOCHS";

fn config(epochs: usize) -> TrainConfig {
    cairn_agents::single_threaded();
    let run = RunConfig::new("door-key-15", Algo::DQN, Variant::Adae, 11, "");
    let sets: Vec<String> = [
        "schedule.cycles_per_epoch=1",
        "schedule.test_episodes=2",
        "schedule.final_test_episodes=3",
        "dqn.learner.hidden=[16, 16]",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    resolve(run, &Profile::builtin("smoke").unwrap(), None, &sets, Some(epochs)).unwrap()
}

/// The child: trains the run under `$CAIRN_CRASH_TEST_OUT` to its end, resuming it if it has a `config.toml`.
/// Without the variable (a normal test run) it does nothing.
#[test]
fn child_trains_the_run() {
    let Some(out) = std::env::var_os(CHILD_OUT).map(PathBuf::from) else { return };
    let epochs = std::env::var(CHILD_EPOCHS).unwrap().parse().unwrap();
    let config = config(epochs);
    let task = cairn_tasks::find(&config.run.task).unwrap();
    let dir = out.join(config.run_name());
    let mut trainer = if dir.join("config.toml").is_file() {
        Trainer::resume(task, &dir).unwrap()
    } else {
        Trainer::create(task, config, &out).unwrap()
    };
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
}

/// Runs the child in `out`, crashing before step `crash_at` if given, tracing its steps to `trace` if given.
fn child(out: &Path, epochs: usize, crash_at: Option<usize>, trace: Option<&Path>) -> Output {
    child_with(out, epochs, crash_at, trace, false)
}

/// As [`child`]; with `power_loss`, the crash is a power cut that first loses every change not yet fsynced.
fn child_with(out: &Path, epochs: usize, crash_at: Option<usize>, trace: Option<&Path>, power_loss: bool) -> Output {
    let mut command = Command::new(std::env::current_exe().unwrap());
    command
        .args(["--exact", "child_trains_the_run", "--test-threads=1", "--nocapture"])
        .env(CHILD_OUT, out)
        .env(CHILD_EPOCHS, epochs.to_string())
        .env_remove("CAIRN_FAULT_CRASH_AT")
        .env_remove("CAIRN_FAULT_TRACE")
        .env_remove("CAIRN_FAULT_POWER_LOSS");
    if power_loss {
        command.env("CAIRN_FAULT_POWER_LOSS", "1");
    }
    if let Some(n) = crash_at {
        command.env("CAIRN_FAULT_CRASH_AT", n.to_string());
    }
    if let Some(trace) = trace {
        command.env("CAIRN_FAULT_TRACE", trace);
    }
    command.output().unwrap()
}

fn assert_crashed(output: &Output, what: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success() && stderr.contains("fault injection: crashing before step"), "{what}: {stderr}");
}

fn assert_finished(output: &Output, what: &str) {
    assert!(
        output.status.success(),
        "{what}: {}\n{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The labels of a traced run's steps, in order (step n is `labels[n - 1]`).
fn trace_labels(trace: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(trace).unwrap();
    text.lines()
        .enumerate()
        .map(|(i, line)| {
            let (n, label) = line.split_once('\t').unwrap();
            assert_eq!(n.parse::<usize>().unwrap(), i + 1, "steps are counted from 1 without gaps");
            label.to_string()
        })
        .collect()
}

/// What an uninterrupted run leaves: its metrics without the wall clock, and its final evaluation.
#[derive(Debug, PartialEq)]
struct Outcome {
    metrics: Vec<String>,
    final_evaluation: Option<cairn_run_dir::FinalEvaluation>,
    epochs_done: usize,
}

fn outcome(dir: &Path) -> Outcome {
    let text = std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap();
    let summary = cairn_run_dir::Summary::read(dir).unwrap();
    assert!(summary.finished, "{}", dir.display());
    Outcome {
        metrics: cairn_run_dir::without_wall_clock(&text),
        final_evaluation: summary.final_evaluation,
        epochs_done: summary.epochs_done,
    }
}

/// The epochs of the checkpoint committed before step `n` (checkpoints are committed once an epoch, by the rename
/// of `LATEST`), from the uninterrupted run's trace.
fn committed_epochs_before(labels: &[String], n: usize) -> usize {
    labels[..n - 1].iter().filter(|l| l.as_str() == "rename checkpoints/LATEST.tmp to checkpoints/LATEST").count()
}

/// The epochs of the checkpoint made durable before step `n`: a rename of `LATEST` survives a power cut once the
/// fsync of `checkpoints/` after it has run.
fn durable_epochs_before(labels: &[String], n: usize) -> usize {
    let done = &labels[..n - 1];
    done.iter()
        .enumerate()
        .filter(|(i, l)| {
            l.as_str() == "rename checkpoints/LATEST.tmp to checkpoints/LATEST"
                && done[i + 1..].iter().any(|later| later.starts_with("fsync ") && later.ends_with("/checkpoints/"))
        })
        .count()
}

/// The epochs of every `resume` event of the run, in order.
fn resumed_at(dir: &Path) -> Vec<usize> {
    let text = std::fs::read_to_string(dir.join(cairn_run_dir::EVENTS)).unwrap();
    text.lines()
        .map(|line| serde_json::from_str::<serde_json::Value>(line).unwrap_or_else(|e| panic!("`{line}`: {e}")))
        .filter(|event| event["event"] == "resume")
        .map(|event| event["epoch"].as_u64().unwrap() as usize)
        .collect()
}

/// The uninterrupted run: its outcome and its steps' labels.
fn reference(epochs: usize) -> (Outcome, Vec<String>) {
    let out = tempfile::tempdir().unwrap();
    let trace = out.path().join("trace.tsv");
    assert_finished(&child(out.path(), epochs, None, Some(&trace)), "the uninterrupted run");
    let labels = trace_labels(&trace);
    let reference = outcome(&out.path().join(config(epochs).run_name()));
    assert_eq!(reference.epochs_done, epochs);
    assert_eq!(committed_epochs_before(&labels, labels.len() + 1), epochs, "one checkpoint an epoch: {labels:?}");
    (reference, labels)
}

#[test]
fn a_crash_at_every_step_resumes_to_the_metrics_of_an_uninterrupted_run() {
    if std::env::var_os(CHILD_OUT).is_some() {
        return;
    }
    let epochs = 2;
    let (reference, labels) = reference(epochs);
    for n in 1..=labels.len() {
        let what = format!("crash before step {n} ({})", labels[n - 1]);
        let out = tempfile::tempdir().unwrap();
        assert_crashed(&child(out.path(), epochs, Some(n), None), &what);
        let dir = out.path().join(config(epochs).run_name());
        let had_config = dir.join("config.toml").is_file();
        assert_finished(&child(out.path(), epochs, None, None), &what);
        assert_eq!(outcome(&dir), reference, "{what}");
        let expected = committed_epochs_before(&labels, n);
        if had_config {
            assert_eq!(resumed_at(&dir), [expected], "{what}: resumed from the last committed checkpoint");
        } else {
            assert_eq!(expected, 0, "{what}: a run without config.toml has no checkpoint");
        }
    }
    eprintln!("{} crash points tried, each resumed to the uninterrupted run's metrics", labels.len());
}

#[test]
fn a_power_cut_at_every_step_resumes_to_the_metrics_of_an_uninterrupted_run() {
    if std::env::var_os(CHILD_OUT).is_some() {
        return;
    }
    let epochs = 2;
    let (reference, labels) = reference(epochs);
    let mut lost_changes = 0;
    for n in 1..=labels.len() {
        let what = format!("power cut before step {n} ({})", labels[n - 1]);
        let out = tempfile::tempdir().unwrap();
        let crashed = child_with(out.path(), epochs, Some(n), None, true);
        assert_crashed(&crashed, &what);
        let stderr = String::from_utf8_lossy(&crashed.stderr);
        assert!(stderr.contains("fault injection: power cut"), "{what}: {stderr}");
        if !stderr.contains(": 0 changes lost") {
            lost_changes += 1;
        }
        let dir = out.path().join(config(epochs).run_name());
        let had_config = dir.join("config.toml").is_file();
        assert_finished(&child(out.path(), epochs, None, None), &what);
        assert_eq!(outcome(&dir), reference, "{what}");
        let expected = durable_epochs_before(&labels, n);
        if had_config {
            assert_eq!(resumed_at(&dir), [expected], "{what}: resumed from the last durable checkpoint");
        } else {
            assert_eq!(expected, 0, "{what}: a run whose config.toml was lost has no durable checkpoint");
        }
    }
    eprintln!(
        "{} power cuts tried ({lost_changes} of them lost changes not yet fsynced), each resumed to the \
         uninterrupted run's metrics",
        labels.len()
    );
}

#[test]
#[ignore = "a soak of about a minute: cargo test --workspace -- --ignored soak_two_crashes"]
fn soak_two_crashes_at_every_pair_of_steps() {
    if std::env::var_os(CHILD_OUT).is_some() {
        return;
    }
    let epochs = 3;
    let (reference, labels) = reference(epochs);
    let mut pairs = 0;
    for n in 1..=labels.len() {
        // The second process crashes at a few of its own steps: its first, one in its middle, one near its end.
        for m in [1, 7, 19, 31] {
            let what = format!("crash before step {n} ({}), then before the next run's step {m}", labels[n - 1]);
            let out = tempfile::tempdir().unwrap();
            assert_crashed(&child(out.path(), epochs, Some(n), None), &what);
            let second = child(out.path(), epochs, Some(m), None);
            let dir = out.path().join(config(epochs).run_name());
            assert_finished(&child(out.path(), epochs, None, None), &what);
            assert_eq!(outcome(&dir), reference, "{what}");
            if !second.status.success() {
                pairs += 1;
            }
            let resumes = if dir.join("events.jsonl").exists() { resumed_at(&dir) } else { Vec::new() };
            assert!(resumes.windows(2).all(|w| w[0] <= w[1]), "{what}: a resume went back: {resumes:?}");
        }
    }
    eprintln!("{} first crash points, {pairs} runs crashed twice, each resumed to the same metrics", labels.len());
}
