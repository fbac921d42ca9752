//! `cargo xtask ablate --emit slurm` on a real one-node Slurm: the emitted job array is submitted with
//! `sbatch --wait` and every cell's run directory must end with a finished summary.
//!
//! Needs Slurm running on this machine: `bash xtask/tests/start-slurm.sh` installs (Debian's slurmctld, slurmd,
//! slurm-client, munge) and starts it. Without it the test prints why and passes without checking anything.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// Why Slurm cannot be used here, or `None` when a node is up.
fn slurm_unavailable() -> Option<String> {
    let sinfo = match Command::new("sinfo").args(["-h", "-o", "%T"]).stderr(Stdio::null()).output() {
        Ok(o) => o,
        Err(_) => {
            return Some("`sinfo` not found: Slurm is not installed (run `bash xtask/tests/start-slurm.sh`)".into());
        }
    };
    let state = String::from_utf8_lossy(&sinfo.stdout).trim().to_owned();
    if !sinfo.status.success() || !["idle", "mixed", "allocated"].iter().any(|s| state.starts_with(s)) {
        return Some(format!(
            "Slurm is installed but no node is up (sinfo: `{state}`; run `bash xtask/tests/start-slurm.sh`)"
        ));
    }
    None
}

/// `sbatch --wait SCRIPT` with a deadline; its stdout and stderr.
/// A temporary directory and its `runs/` for a Slurm test, or `None` (saying why) when Slurm is not up.
fn slurm_runs(test: &str) -> Option<(tempfile::TempDir, PathBuf)> {
    if let Some(why) = slurm_unavailable() {
        eprintln!("SKIPPED {test}: {why}");
        return None;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    Some((dir, out))
}

fn sbatch_wait(script: &Path, env: &[(&str, &str)], limit: Duration) -> (bool, String) {
    let mut cmd = Command::new("sbatch");
    cmd.arg("--wait").arg(script).stdout(Stdio::piped()).stderr(Stdio::piped());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = Command::new("scancel").args(["--name", "cairn-ablate-smoke"]).status();
            panic!("sbatch --wait did not end within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = child.wait_with_output().unwrap();
    (out.status.success(), format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr)))
}

fn summary(run_dir: &Path) -> cairn_run_dir::Summary {
    cairn_run_dir::Summary::read(run_dir).unwrap_or_else(|e| {
        let log = std::fs::read_to_string(run_dir.join("train.log")).unwrap_or_default();
        panic!("{e}; train.log:\n{log}")
    })
}

fn check_array(out: &Path, env: &[(&str, &str)]) {
    check_array_within(out, env, Duration::from_secs(120));
}

fn check_array_within(out: &Path, env: &[(&str, &str)], limit: Duration) {
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("slurm/manifest.json")).unwrap()).unwrap();
    let (ok, text) = sbatch_wait(&out.join("slurm/ablate.sbatch"), env, limit);
    let logs = std::fs::read_dir(out.join("slurm/logs"))
        .map(|d| d.filter_map(|e| std::fs::read_to_string(e.ok()?.path()).ok()).collect::<Vec<_>>().join("\n"))
        .unwrap_or_default();
    assert!(ok, "sbatch --wait failed: {text}\narray logs:\n{logs}");
    for cell in manifest["cells"].as_array().unwrap() {
        let run_dir = Path::new(cell["run_dir"].as_str().unwrap());
        assert!(summary(run_dir).finished, "{}", run_dir.display());
        let log = std::fs::read_to_string(run_dir.join("train.log")).unwrap();
        assert!(log.contains("==> slurm job"), "{log}");
    }
}

/// `xtask ablate --emit slurm` over the stand-in trainer and the fixture profile `smoke`, with `args` added.
fn emit_fake_array(out: &Path, args: &[&str]) {
    let status = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .arg("ablate")
        .arg("--cairn")
        .arg(fixtures().join("fake-cairn.sh"))
        .arg("--profiles-dir")
        .arg(fixtures().join("profiles"))
        .args(["--profile", "smoke", "--emit", "slurm"])
        .args(args)
        .arg("--out")
        .arg(out)
        .status()
        .unwrap();
    assert!(status.success());
}

#[test]
fn emitted_array_runs_on_slurm() {
    let Some((_dir, out)) = slurm_runs("emitted_array_runs_on_slurm") else { return };
    emit_fake_array(&out, &["--time", "0:05:00"]);
    check_array(&out, &[("FAKE_CAIRN_SLEEP", "0"), ("FAKE_CAIRN_FAIL", "")]);
    // Resubmitted, the finished cells are skipped.
    check_array(&out, &[("FAKE_CAIRN_FAIL", "")]);
    // `cairn train --continue` (the stand-in) left each finished cell as it was, saying so in the cell's log.
    let logs: String = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| std::fs::read_to_string(e.ok()?.path().join("train.log")).ok())
        .collect();
    assert_eq!(logs.matches("already finished; nothing to train").count(), 3, "{logs}");
}

/// The real smoke matrix through the real `cairn` (the one `cargo test --workspace` built) on Slurm.
#[test]
fn real_smoke_matrix_on_slurm() {
    let Some((_dir, out)) = slurm_runs("real_smoke_matrix_on_slurm") else { return };
    let status = Command::new(env!("CARGO_BIN_EXE_xtask"))
        .args(["ablate", "--profile", "smoke", "--emit", "slurm", "--cairn"])
        .arg(Path::new(env!("CARGO_BIN_EXE_xtask")).with_file_name("cairn"))
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    check_array(&out, &[]);
}

/// A cell cut by its time limit: Slurm signals the array task before the limit, the trainer checkpoints and exits
/// 130, the task requeues itself and the requeued task resumes the cell to the end. Takes about 3 minutes (Slurm
/// delays a requeued job's start).
#[test]
fn a_cell_cut_by_its_time_limit_is_requeued_and_resumed() {
    let Some((dir, out)) = slurm_runs("a_cell_cut_by_its_time_limit_is_requeued_and_resumed") else { return };
    let calls = dir.path().join("calls");
    // One minute is shorter than the signal's lead (120 s): the signal comes as soon as the cell runs.
    emit_fake_array(&out, &["--variants", "vanilla", "--time", "0:01:00"]);
    let env = [("FAKE_CAIRN_SLEEP", "20"), ("FAKE_CAIRN_EPOCHS", "3"), ("FAKE_CAIRN_CALLS", calls.to_str().unwrap())];
    check_array_within(&out, &env, Duration::from_secs(480));
    let calls = std::fs::read_to_string(&calls).unwrap();
    assert!(calls.lines().next().is_some_and(|l| l.ends_with(" fresh")), "{calls}");
    assert!(calls.lines().skip(1).all(|l| l.ends_with(" resume")) && calls.lines().count() >= 2, "{calls}");
    let run_dir = out.join("door-key-15__dqn__vanilla__11");
    let log = std::fs::read_to_string(run_dir.join("train.log")).unwrap();
    assert!(log.contains("interrupted with a checkpoint; requeueing array task"), "{log}");
    assert_eq!(summary(&run_dir).epochs_done, 3);
}
