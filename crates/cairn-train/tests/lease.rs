//! Two writers on two nodes of a filesystem that does not share `flock` (Lustre, some NFS setups): the lease
//! (`.lease`: host, pid, heartbeat) keeps the second out while the first trains, lets it take over once the first
//! is gone and its lease stale, and stops a holder whose lease was taken over before it removes anything.
//!
//! Simulated on one machine: both processes skip the OS lock (`CAIRN_FAULT_NO_FLOCK`, `fault-injection` builds
//! only) and name different hosts (`CAIRN_HOST`).

#![cfg(feature = "fault-injection")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use cairn_train::{Algo, Quiet, Trainer, Variant};

mod common;

const CHILD_OUT: &str = "CAIRN_LEASE_TEST_OUT";
const CHILD_EPOCHS: &str = "CAIRN_LEASE_TEST_EPOCHS";

fn config(epochs: usize) -> cairn_train::TrainConfig {
    common::smoke_config("door-key-15", Algo::DQN, Variant::Ad, &[&format!("run.epochs={epochs}")])
}

/// The child: creates or resumes the run under `$CAIRN_LEASE_TEST_OUT` and trains it to its end.
#[test]
fn lease_child_trains_the_run() {
    let Some(out) = std::env::var_os(CHILD_OUT).map(PathBuf::from) else { return };
    let epochs = std::env::var(CHILD_EPOCHS).unwrap().parse().unwrap();
    let config = config(epochs);
    let task = common::shipped_task(&config);
    let dir = out.join(config.run_name());
    let trainer = if dir.join("config.toml").is_file() {
        Trainer::resume(task, &dir)
    } else {
        Trainer::create(task, config, &out)
    };
    // `CAIRN_LEASE_TEST_STOP_AFTER=n`: a resumed run's budget becomes n epochs more than it has.
    let more: Option<usize> = std::env::var("CAIRN_LEASE_TEST_STOP_AFTER").ok().and_then(|n| n.parse().ok());
    let trainer = trainer.and_then(|mut t| {
        if let Some(n) = more {
            let epochs = t.progress().epoch + n;
            t.set_epochs(epochs)?;
        }
        Ok(t)
    });
    match trainer.and_then(|mut t| t.run(&mut Quiet, &AtomicBool::new(false))) {
        Ok(_) => println!("LEASE-CHILD finished"),
        Err(error) => {
            println!("LEASE-CHILD error: {error}");
            std::process::exit(3);
        }
    }
}

fn child(out: &Path, host: &str, epochs: usize, timeout_s: u64) -> Command {
    let mut command = Command::new(std::env::current_exe().unwrap());
    command
        .args(["--exact", "lease_child_trains_the_run", "--test-threads=1", "--nocapture"])
        .env(CHILD_OUT, out)
        .env(CHILD_EPOCHS, epochs.to_string())
        .env("CAIRN_HOST", host)
        .env("CAIRN_FAULT_NO_FLOCK", "1")
        .env("CAIRN_LEASE_TIMEOUT", timeout_s.to_string())
        .env_remove("CAIRN_FAULT_CRASH_AT")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    command
}

fn output(child: Child) -> String {
    let out = child.wait_with_output().unwrap();
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

/// Waits until the run has a committed checkpoint (it is training).
fn wait_for_checkpoint(dir: &Path) {
    let start = Instant::now();
    while !dir.join("checkpoints/LATEST").exists() {
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_second_writer_on_another_node_is_refused_until_the_first_is_gone_and_its_lease_stale() {
    if std::env::var_os(CHILD_OUT).is_some() {
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join(config(1).run_name());
    // Node A trains a long run; node B, which does not see A's lock, is refused while A's lease is fresh.
    let mut a = child(out.path(), "node-a", 100_000, 3).spawn().unwrap();
    wait_for_checkpoint(&dir);
    let b = output(child(out.path(), "node-b", 100_000, 3).spawn().unwrap());
    assert!(b.contains("LEASE-CHILD error") && b.contains("node-a") && b.contains("another process"), "{b}");
    // A dies without a word (a node lost); B is refused until A's lease goes stale, then takes over.
    a.kill().unwrap();
    a.wait().unwrap();
    let at = std::fs::read_to_string(dir.join("checkpoints/LATEST")).unwrap();
    let b = output(child(out.path(), "node-b", 100_000, 3).spawn().unwrap());
    assert!(b.contains("node-a"), "a fresh lease of a dead node still refuses: {b}");
    assert_eq!(std::fs::read_to_string(dir.join("checkpoints/LATEST")).unwrap(), at, "nothing was written");
    std::thread::sleep(Duration::from_secs(4));
    let b = output(child(out.path(), "node-b", 100_000, 3).env("CAIRN_LEASE_TEST_STOP_AFTER", "1").spawn().unwrap());
    assert!(b.contains("LEASE-CHILD finished"), "{b}");
}

#[test]
fn a_holder_whose_lease_was_taken_over_stops_before_it_removes_anything() {
    if std::env::var_os(CHILD_OUT).is_some() {
        return;
    }
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join(config(1).run_name());
    let a = child(out.path(), "node-a", 100_000, 2).spawn().unwrap();
    wait_for_checkpoint(&dir);
    // Another node's lease, written over A's (as a node that took a stale lease over would).
    let taken = r#"{"host":"node-b","pid":1,"taken":1,"heartbeat":99999999999}"#;
    std::fs::write(dir.join(".lease"), taken).unwrap();
    let sealed_before = cairn_run_dir::checkpoints::sealed(&dir.join("checkpoints"));
    let a = output(a);
    assert!(a.contains("LEASE-CHILD error") && a.contains("took this run's lease over"), "{a}");
    // It wrote no checkpoint after it lost the lease (one save may have been under way when the lease was taken),
    // and the run is left resumable.
    let sealed_after = cairn_run_dir::checkpoints::sealed(&dir.join("checkpoints"));
    let newest_before = sealed_before.last().copied().unwrap_or(0);
    assert!(sealed_after.iter().all(|&n| n <= newest_before + 1), "{sealed_before:?} then {sealed_after:?}");
    assert!(cairn_run_dir::RunDir::new(&dir).has_checkpoint().unwrap());
    assert_eq!(std::fs::read_to_string(dir.join(".lease")).unwrap(), taken, "the other's lease is left alone");
}
