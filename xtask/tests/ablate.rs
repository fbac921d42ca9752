//! `cargo xtask ablate` end to end, over the stand-in trainer `tests/fixtures/fake-cairn.sh` (`--cairn`), which
//! takes `cairn train`'s command line and writes a valid run directory. The real smoke matrix through the real
//! `cairn` binary, then `report`, is the workspace's end-to-end test `tests/readme_flow.rs`.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use cairn_run_dir::Summary;

/// Tests that send signals to child process trees run one at a time: two at once on two loaded cores made the
/// forwarded signal miss its trainer.
static SIGNALS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

/// `xtask ablate` over the stand-in trainer with the test profiles, writing into `out`.
fn ablate(out: &Path, profile: &str) -> Command {
    ablate_jobs(out, profile, 2)
}

/// [`ablate`] with `--jobs jobs`.
fn ablate_jobs(out: &Path, profile: &str, jobs: usize) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_xtask"));
    cmd.arg("ablate")
        .arg("--cairn")
        .arg(fixtures().join("fake-cairn.sh"))
        .arg("--profiles-dir")
        .arg(fixtures().join("profiles"))
        .args(["--profile", profile, "--jobs", &jobs.to_string(), "--out"])
        .arg(out)
        .env_remove("FAKE_CAIRN_SLEEP")
        .env_remove("FAKE_CAIRN_FAIL")
        .env("RAYON_NUM_THREADS", "7");
    cmd
}

fn run(cmd: &mut Command) -> (bool, String) {
    let Output { status, stdout, stderr } = cmd.output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&stdout), String::from_utf8_lossy(&stderr));
    (status.success(), text)
}

fn summary(run_dir: &Path) -> Summary {
    Summary::read(run_dir).unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_default()
}

const SMOKE_CELLS: [&str; 3] =
    ["door-key-15__dqn__vanilla__11", "door-key-15__dqn__ad__11", "door-key-15__dqn__adae__11"];

#[test]
fn smoke_matrix_runs_then_skips() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let calls = dir.path().join("calls");
    let (ok, text) = run(ablate(&out, "smoke").env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    for name in SMOKE_CELLS {
        let run_dir = out.join(name);
        let s = summary(&run_dir);
        assert!(s.finished, "{name}");
        assert_eq!(s.profile, "smoke");
        assert_eq!(read(&run_dir.join("metrics.csv")).lines().count(), 3, "header and two epochs");
        let log = read(&run_dir.join("train.log"));
        assert!(log.contains("RAYON_NUM_THREADS=1 "), "{log}");
        assert!(log.contains(&format!("cwd={}", workspace_root().display())), "{log}");
        assert!(text.contains(&format!("{name} finished in ")), "{text}");
    }
    assert!(text.contains("(final success 0.90)"), "{text}");
    assert!(text.contains("[3/3 done, "), "{text}");
    assert!(text.contains(&format!("cargo xtask report --runs {}", out.display())), "{text}");
    assert_eq!(read(&calls).lines().count(), 3);

    // Again: everything is finished, nothing runs.
    let (ok, text) = run(ablate(&out, "smoke").env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    assert_eq!(text.matches("skipped (finished)").count(), 3, "{text}");
    assert_eq!(read(&calls).lines().count(), 3, "no new call");
}

#[test]
fn a_failed_cell_does_not_stop_the_others_and_resumes_next_time() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let calls = dir.path().join("calls");
    let (ok, text) =
        run(ablate_jobs(&out, "smoke", 1).env("FAKE_CAIRN_FAIL", "__ad__").env("FAKE_CAIRN_CALLS", &calls));
    assert!(!ok, "a failed cell must fail the run:\n{text}");
    assert!(text.contains("door-key-15__dqn__ad__11 FAILED after"), "{text}");
    assert!(text.contains("exit status 3"), "{text}");
    assert!(text.contains("simulated failure of door-key-15__dqn__ad__11"), "the log's tail is shown:\n{text}");
    assert!(text.contains("1 cell(s) failed: door-key-15__dqn__ad__11"), "{text}");
    assert!(summary(&out.join(SMOKE_CELLS[0])).finished);
    assert!(summary(&out.join(SMOKE_CELLS[2])).finished, "the cell after the failed one ran");

    // The failed cell checkpointed its first epoch: the next run resumes it.
    let (ok, text) = run(ablate(&out, "smoke").env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    assert!(text.contains("door-key-15__dqn__ad__11 resumed"), "{text}");
    assert!(summary(&out.join(SMOKE_CELLS[1])).finished);
    assert!(read(&calls).lines().any(|l| l == "door-key-15__dqn__ad__11 resume"));
}

#[test]
fn ctrl_c_checkpoints_the_children_and_the_next_run_resumes() {
    let _serial = SIGNALS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let calls = dir.path().join("calls");
    let child = ablate(&out, "smoke")
        .args(["--epochs", "50"])
        .env("FAKE_CAIRN_SLEEP", "0.2")
        .env("FAKE_CAIRN_CALLS", &calls)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until both running cells have a checkpoint.
    let start = Instant::now();
    while !SMOKE_CELLS[..2].iter().all(|n| out.join(n).join("checkpoints/LATEST").exists()) {
        assert!(start.elapsed() < Duration::from_secs(20), "no checkpoints appeared");
        std::thread::sleep(Duration::from_millis(50));
    }
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(child.id() as i32), nix::sys::signal::Signal::SIGINT).unwrap();
    let output = child.wait_with_output().unwrap();
    let text = format!("{}{}", String::from_utf8_lossy(&output.stdout), String::from_utf8_lossy(&output.stderr));
    assert!(!output.status.success(), "{text}");
    assert!(start.elapsed() < Duration::from_secs(20), "the children did not stop");
    assert!(text.contains("interrupted: sending SIGINT to 2 running cell(s)"), "{text}");
    assert!(text.contains("run the same command again to resume"), "{text}");
    for name in &SMOKE_CELLS[..2] {
        assert!(text.contains(&format!("{name} interrupted after")), "{text}");
        assert!(read(&out.join(name).join("events.jsonl")).contains("\"interrupted\""), "the trainer got SIGINT");
        assert!(!summary(&out.join(name)).finished);
    }
    assert!(!out.join(SMOKE_CELLS[2]).exists(), "no cell starts after Ctrl-C");

    let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", "50"]).env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    let calls = read(&calls);
    for name in &SMOKE_CELLS[..2] {
        assert!(calls.contains(&format!("{name} resume")), "{calls}");
    }
    assert!(calls.contains(&format!("{} fresh", SMOKE_CELLS[2])), "{calls}");
    for name in SMOKE_CELLS {
        assert_eq!(summary(&out.join(name)).epochs_done, 50);
    }
}

#[test]
fn a_larger_epochs_extends_finished_cells_from_their_checkpoints() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let calls = dir.path().join("calls");
    let (ok, text) = run(ablate(&out, "smoke").env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    // The same or fewer epochs: nothing to do. More: every cell resumes to the new budget, keeping its epochs.
    for epochs in ["2", "1"] {
        let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", epochs]));
        assert!(ok && text.matches("skipped (finished)").count() == 3, "{text}");
    }
    let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", "2", "--dry-run"]));
    assert!(ok && text.matches("skip (finished)\n").count() == 3 && !text.contains(" train "), "{text}");
    let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", "4", "--dry-run"]));
    assert!(ok && text.matches(" resume ").count() == 3, "{text}");
    assert!(text.contains("train --resume") && text.contains("--epochs 4"), "{text}");
    let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", "4"]).env("FAKE_CAIRN_CALLS", &calls));
    assert!(ok, "{text}");
    for name in SMOKE_CELLS {
        let s = summary(&out.join(name));
        assert!(s.finished && s.epochs_done == 4, "{name}: {s:?}");
        assert_eq!(read(&out.join(name).join("metrics.csv")).lines().count(), 5, "{name}: epochs 1-2 kept");
        assert!(read(&calls).lines().any(|l| l == format!("{name} resume")));
    }
    // A finished cell whose checkpoint is gone cannot be extended, and is not restarted either.
    std::fs::remove_dir_all(out.join(SMOKE_CELLS[0]).join("checkpoints")).unwrap();
    let (ok, text) = run(ablate(&out, "smoke").args(["--epochs", "6"]));
    assert!(!ok && text.contains("no checkpoint"), "{text}");
    assert_eq!(summary(&out.join(SMOKE_CELLS[0])).epochs_done, 4);
}

#[test]
fn a_run_killed_before_its_first_checkpoint_starts_afresh() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let run_dir = out.join(SMOKE_CELLS[0]);
    std::fs::create_dir_all(&run_dir).unwrap();
    std::fs::write(run_dir.join("config.toml"), "[run]\nprofile = \"smoke\"\n").unwrap();
    let killed = Summary {
        name: SMOKE_CELLS[0].into(),
        task: "door-key-15".into(),
        algo: "dqn".into(),
        variant: "vanilla".into(),
        seed: 11,
        profile: "smoke".into(),
        epochs_planned: 2,
        epochs_done: 0,
        finished: false,
        stopped_early: false,
        final_success: 0.0,
        best_success: 0.0,
        episodes: 0,
        env_steps: 0,
        updates: 0,
        wall_seconds: 0.0,
        subgoals: vec!["key".into(), "door".into(), "goal".into()],
        final_evaluation: None,
        provenance: Vec::new(),
    };
    std::fs::write(run_dir.join("summary.json"), killed.to_json()).unwrap();
    std::fs::write(run_dir.join("train.log"), "the log of the killed run\n").unwrap();
    let (ok, text) = run(&mut ablate(&out, "smoke"));
    assert!(ok, "{text}");
    assert!(summary(&run_dir).finished);
    let log = read(&run_dir.join("train.log"));
    assert!(log.starts_with("the log of the killed run\n"), "the log is appended to:\n{log}");
    assert!(log.contains("fake-cairn: fresh"), "{log}");
}

#[test]
fn no_valid_cell_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = run(ablate(dir.path(), "smoke").args(["--algos", "dqn", "--tasks", "chest-push,block-stack"]));
    assert!(!ok);
    assert!(text.contains("no valid cell"), "{text}");
}

#[test]
fn a_missing_profile_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, text) = run(&mut ablate(dir.path(), "nope"));
    assert!(!ok);
    assert!(text.contains(&fixtures().join("profiles/nope.toml").display().to_string()), "{text}");
}

#[test]
fn profiles_are_not_mixed_in_one_out_dir() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    assert!(run(&mut ablate(&out, "smoke")).0);
    let (ok, text) = run(ablate(&out, "bare").args(["--tasks", "door-key-15", "--algos", "dqn", "--seeds", "1"]));
    assert!(!ok);
    assert!(text.contains("was made with profile `smoke`, not `bare`"), "{text}");
}

#[test]
fn dry_run_lists_the_filtered_matrix() {
    let dir = tempfile::tempdir().unwrap();
    let args =
        ["--algos", "sac,ddpg", "--tasks", "chest-push,door-key-15", "--variants", "ae", "--seeds", "2", "--dry-run"];
    let (ok, text) = run(ablate(dir.path(), "bare").args(args));
    assert!(ok, "{text}");
    assert!(text.contains("note: door-key-15 pairs with none of the chosen algorithms"), "{text}");
    let lines: Vec<_> = text.lines().filter(|l| l.contains(" start ")).collect();
    assert_eq!(lines.len(), 4, "{text}");
    assert!(lines[0].starts_with("chest-push__sac__ae__11"), "{text}");
    assert!(lines[3].starts_with("chest-push__ddpg__ae__22"), "{text}");
    assert!(lines[0].contains("train --task chest-push --algo sac --variant ae --seed 11 --profile bare --out"));
    assert!(!dir.path().join("chest-push__sac__ae__11").exists(), "a dry run writes nothing");

    // Without filters the bare profile gives the paper's whole matrix.
    let (ok, text) = run(ablate(dir.path(), "bare").arg("--dry-run"));
    assert!(ok, "{text}");
    assert!(text.contains("81 cells, profile bare"), "{text}");
}

/// The emitted array script, run by hand once per array index as Slurm would: every cell finishes; run again,
/// every cell is skipped; a signal to the batch shell reaches the trainer as SIGINT and the next run resumes.
#[test]
fn emitted_sbatch_script_runs_each_cell() {
    let _serial = SIGNALS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let (ok, text) = run(ablate(&out, "smoke").args(["--emit", "slurm", "--partition", "debug", "--time", "0:10:00"]));
    assert!(ok, "{text}");
    let sbatch = out.join("slurm/ablate.sbatch");
    assert!(text.contains(&format!("sbatch {}", sbatch.display())), "{text}");
    let script = read(&sbatch);
    assert!(script.contains("#SBATCH --array=0-2\n") && script.contains("#SBATCH --partition=debug\n"), "{script}");
    assert!(script.contains("#SBATCH --time=0:10:00\n") && script.contains("#SBATCH --cpus-per-task=1\n"));
    assert_eq!(read(&out.join("slurm/cells.tsv")).lines().count(), 3);
    let manifest: serde_json::Value = serde_json::from_str(&read(&out.join("slurm/manifest.json"))).unwrap();
    assert_eq!(manifest["profile"], "smoke");
    assert_eq!(manifest["cells"].as_array().unwrap().len(), 3);
    assert_eq!(manifest["cells"][1]["run_dir"], out.join(SMOKE_CELLS[1]).display().to_string());
    assert!(!out.join(SMOKE_CELLS[0]).exists(), "emitting runs nothing");

    let task = |i: usize| {
        // `env --default-signal` undoes an ignored SIGINT inherited from a background CI shell: a bash trap cannot
        // catch a signal that was ignored when the shell started, and the stand-in trainer is a bash script.
        let mut cmd = Command::new("env");
        cmd.args(["--default-signal=INT,TERM", "bash"])
            .arg(&sbatch)
            .env("SLURM_ARRAY_TASK_ID", i.to_string())
            .env_remove("FAKE_CAIRN_SLEEP");
        cmd
    };
    for i in 0..3 {
        let (ok, text) = run(&mut task(i));
        assert!(ok, "array task {i}:\n{text}");
    }
    for name in SMOKE_CELLS {
        assert!(summary(&out.join(name)).finished);
        let log = read(&out.join(name).join("train.log"));
        assert!(log.contains("==> slurm job") && log.contains("RAYON_NUM_THREADS=1 "), "{log}");
    }
    // What `cairn train --continue` (the stand-in) said, from the cell's log.
    let log_of = |i: usize| read(&out.join(SMOKE_CELLS[i]).join("train.log"));
    let (ok, text) = run(&mut task(1));
    assert!(ok && text.contains("--continue"), "{text}");
    assert!(log_of(1).ends_with("door-key-15__dqn__ad__11 already finished; nothing to train\n"), "{}", log_of(1));
    let (ok, text) = run(&mut task(3));
    assert!(!ok && text.contains("no cell for array task 3"), "{text}");

    // Interrupt a long cell through its batch shell, then resume it.
    std::fs::remove_dir_all(out.join(SMOKE_CELLS[0])).unwrap();
    let mut shell = task(0).env("FAKE_CAIRN_SLEEP", "0.2").env("FAKE_CAIRN_EPOCHS", "50").spawn().unwrap();
    let start = Instant::now();
    while !out.join(SMOKE_CELLS[0]).join("checkpoints/LATEST").exists() {
        assert!(start.elapsed() < Duration::from_secs(20), "no checkpoint appeared");
        std::thread::sleep(Duration::from_millis(50));
    }
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(shell.id() as i32), nix::sys::signal::Signal::SIGTERM).unwrap();
    let status = shell.wait().unwrap();
    assert_eq!(status.code(), Some(130), "the trainer's own status, after its checkpoint");
    assert!(read(&out.join(SMOKE_CELLS[0]).join("events.jsonl")).contains("\"interrupted\""));
    let (ok, text) = run(task(0).env("FAKE_CAIRN_EPOCHS", "50"));
    assert!(ok, "{text}");
    assert!(log_of(0).contains("fake-cairn: resume door-key-15__dqn__vanilla__11"), "{}", log_of(0));
    assert_eq!(summary(&out.join(SMOKE_CELLS[0])).epochs_done, 50);

    // Emitted again with more epochs: a cell finished with fewer is trained further, one with as many is skipped.
    let (ok, text) = run(ablate(&out, "smoke").args(["--emit", "slurm", "--epochs", "3"]));
    assert!(ok, "{text}");
    let (ok, text) = run(&mut task(1));
    assert!(ok && text.contains("--continue --epochs 3"), "{text}");
    assert!(log_of(1).contains("fake-cairn: resume door-key-15__dqn__ad__11"), "{}", log_of(1));
    assert_eq!(summary(&out.join(SMOKE_CELLS[1])).epochs_done, 3);
    assert_eq!(read(&out.join(SMOKE_CELLS[1]).join("metrics.csv")).lines().count(), 4);
    let (ok, _) = run(&mut task(0));
    assert!(ok && log_of(0).ends_with("already finished; nothing to train\n"), "{}", log_of(0));
    // A cell finished with fewer epochs whose checkpoint is gone is refused, not started afresh.
    let (ok, text) = run(ablate(&out, "smoke").args(["--emit", "slurm", "--epochs", "4"]));
    assert!(ok, "{text}");
    std::fs::remove_dir_all(out.join(SMOKE_CELLS[1]).join("checkpoints")).unwrap();
    let (ok, _) = run(&mut task(1));
    assert!(!ok && log_of(1).contains("no checkpoint is committed"), "{}", log_of(1));
    assert_eq!(summary(&out.join(SMOKE_CELLS[1])).epochs_done, 3);
}
