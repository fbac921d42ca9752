//! `cairn train` killed with SIGKILL mid-run, resumed with `--resume`, and evaluated with `cairn eval`: the resumed
//! run's metrics are those of a run never killed, and the evaluation names every subgoal.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use cairn_run_dir::{METRICS, Summary, without_wall_clock};
use cairn_tests::{workspace_binary, workspace_root};

const NAME: &str = "door-key-15__dqn__ad__33";

fn train(out: &Path) -> Command {
    let mut cmd = Command::new(workspace_binary("cairn"));
    cmd.args(["train", "--task", "door-key-15", "--algo", "dqn", "--variant", "ad", "--seed", "33"])
        .args(["--profile", "smoke", "--epochs", "6", "--quiet", "--out"])
        .arg(out)
        .current_dir(workspace_root())
        .env("RAYON_NUM_THREADS", "1");
    cmd
}

fn metrics(dir: &Path) -> Vec<String> {
    without_wall_clock(&std::fs::read_to_string(dir.join(METRICS)).unwrap())
}

#[test]
fn a_killed_run_resumes_to_the_uninterrupted_metrics_and_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let reference = dir.path().join("reference");
    assert!(train(&reference).status().unwrap().success());

    let out = dir.path().join("killed");
    let run = out.join(NAME);
    let mut child = train(&out).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while !run.join("checkpoints").join("LATEST").is_file() {
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint within two minutes");
        assert!(child.try_wait().unwrap().is_none(), "the run ended before its first checkpoint was seen");
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL: no handler runs
    child.wait().unwrap();
    let killed_at = Summary::read(&run).map(|s| s.epochs_done).unwrap_or(0);
    assert!(killed_at < 6, "the run was killed before it finished (epoch {killed_at})");

    let resumed = Command::new(workspace_binary("cairn"))
        .args(["train", "--quiet", "--resume"])
        .arg(&run)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert!(Summary::read(&run).unwrap().finished);
    assert_eq!(metrics(&run), metrics(&reference.join(NAME)), "resumed after a kill at epoch {killed_at}");

    let eval = Command::new(workspace_binary("cairn"))
        .args(["eval", "--episodes", "5", "--json"])
        .arg(&run)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
    let rows: Vec<serde_json::Value> = serde_json::from_slice(&eval.stdout).unwrap();
    let subgoals: Vec<&str> = rows.iter().map(|r| r["subgoal"].as_str().unwrap()).collect();
    assert_eq!(subgoals, ["key", "door", "goal"]);
    for row in &rows {
        for mode in ["chained", "direct"] {
            let share = row[mode].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&share) && (share * 5.0).fract() == 0.0, "{row}");
        }
    }
}
