//! The command as a user runs it.

use std::process::Command;

fn cairn(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cairn")).args(args).output().expect("cairn runs")
}

#[test]
fn zero_rounds_or_episodes_are_errors_naming_the_option_not_a_panic_or_nan() {
    for (args, option) in [
        (&["bench", "replay", "--rounds", "0"][..], "--rounds"),
        (&["bench", "learner", "--updates", "0"][..], "--updates"),
        (&["eval", "runs/none", "--episodes", "0"][..], "--episodes"),
        (&["eval", "runs/none", "--episodes", "20000"][..], "--episodes"),
    ] {
        let out = cairn(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(option) && !stderr.contains("panicked") && !stderr.contains("NaN"), "{stderr}");
    }
}

#[test]
fn tasks_lists_every_task_with_its_sizes() {
    let out = cairn(&["tasks"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    for needle in ["door-key-15", "door-key-25", "door-key-35", "point-reach", "cell: 2", "discrete(3)"] {
        assert!(text.contains(needle), "{needle} missing in\n{text}");
    }
}

#[test]
fn tasks_json_is_machine_readable() {
    let out = cairn(&["tasks", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let door = v.as_array().unwrap().iter().find(|t| t["name"] == "door-key-15").unwrap();
    assert_eq!(door["observation"], 9);
    assert_eq!(door["goal"], 2);
    assert_eq!(door["max_episode_steps"], 40);
    // The algorithms each task pairs with, and the epochs of every built-in profile that gives it some.
    assert_eq!(door["algorithms"], serde_json::json!(["dqn"]));
    assert_eq!(door["epochs"]["paper"], 31);
    let chest = v.as_array().unwrap().iter().find(|t| t["name"] == "chest-push").unwrap();
    assert_eq!(chest["algorithms"], serde_json::json!(["ddpg", "sac"]));
    assert_eq!(chest["epochs"]["fast"], 20);
    assert_eq!((door["paper"].as_bool(), chest["paper"].as_bool()), (Some(true), Some(true)));
    let papers = v.as_array().unwrap().iter().filter(|t| t["paper"] == true).count();
    assert_eq!(papers, 6, "the paper's three DoorKey sizes and three manipulation tasks");
    assert!(chest["description"].as_str().unwrap().starts_with("ChestPush"));
    let push = v.as_array().unwrap().iter().find(|t| t["name"] == "push").unwrap();
    assert!(push["description"].as_str().unwrap().starts_with("Push"));
    // What `cairn render` can show: a scripted solver and the views besides the env's own.
    assert_eq!((chest["scripted"].as_bool(), door["scripted"].as_bool()), (Some(true), Some(true)));
    assert_eq!(chest["views"], serde_json::json!(["front", "side"]));
    assert_eq!(door["views"], serde_json::json!([]));
    // A sanity task's budgets come from its catalogue entry, not from the profiles' tables.
    let point = v.as_array().unwrap().iter().find(|t| t["name"] == "point-reach").unwrap();
    // `faster` extends `fast`, so it takes the task's budget for `fast`.
    assert_eq!(point["epochs"], serde_json::json!({"fast": 5, "faster": 5, "paper": 10, "quick": 3, "smoke": 2}));
    assert_eq!(point["scripted"], false);
}

#[test]
fn unknown_subcommands_fail_with_help() {
    let out = cairn(&["fly"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("Usage"));
}

fn metrics_without_wall_time(dir: &std::path::Path) -> Vec<String> {
    cairn_run_dir::without_wall_clock(&std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap())
}

const SMOKE: &[&str] =
    &["--task", "door-key-15", "--algo", "dqn", "--variant", "adae", "--profile", "smoke", "--epochs", "4", "--quiet"];

#[test]
fn train_writes_a_finished_run_directory() {
    let out = tempfile::tempdir().unwrap();
    let mut args = vec!["train"];
    args.extend_from_slice(SMOKE);
    args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
    let o = cairn(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dir = out.path().join("door-key-15__dqn__adae__11");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["finished"], true);
    assert_eq!(metrics_without_wall_time(&dir).len(), 5);
    // Training it again into the same place is refused, naming --resume.
    let again = cairn(&args);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    // Render plays the trained policy.
    let frames = cairn(&["render", dir.to_str().unwrap(), "--seed", "2"]);
    assert!(frames.status.success(), "{}", String::from_utf8_lossy(&frames.stderr));
    assert!(String::from_utf8_lossy(&frames.stdout).contains("step 1"));
    // Eval reads the checkpoint.
    let eval = cairn(&["eval", dir.to_str().unwrap(), "--episodes", "3", "--json"]);
    assert!(eval.status.success(), "{}", String::from_utf8_lossy(&eval.stderr));
    let rows: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 3);
    // A finished run trains further with a larger budget; --resume takes no option that would change the run.
    let extend = cairn(&["train", "--resume", dir.to_str().unwrap(), "--epochs", "5", "--quiet"]);
    assert!(extend.status.success(), "{}", String::from_utf8_lossy(&extend.stderr));
    assert_eq!(metrics_without_wall_time(&dir).len(), 6);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!((summary["finished"].as_bool(), summary["epochs_done"].as_u64()), (Some(true), Some(5)));
    // Resumed again at that budget it trains nothing and writes nothing, saying so.
    let before = std::fs::read(dir.join("summary.json")).unwrap();
    let again = cairn(&["train", "--resume", dir.to_str().unwrap()]);
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert!(String::from_utf8_lossy(&again.stdout).contains("already finished its 5 epochs"), "{again:?}");
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), before);
    let refused = cairn(&["train", "--resume", dir.to_str().unwrap(), "--seed", "22"]);
    assert!(String::from_utf8_lossy(&refused.stderr).contains("cannot be used with"), "{refused:?}");
}

#[test]
fn train_continue_creates_resumes_or_leaves_a_run_as_its_directory_says() {
    let out = tempfile::tempdir().unwrap();
    let args = |epochs: &str, extra: &[&str]| {
        let mut args = vec!["train"];
        args.extend(smoke_with_epochs(epochs));
        args.extend_from_slice(&["--out", out.path().to_str().unwrap(), "--continue"]);
        args.extend_from_slice(extra);
        args.into_iter().map(str::to_string).collect::<Vec<_>>()
    };
    let run = |args: Vec<String>| Command::new(env!("CARGO_BIN_EXE_cairn")).args(&args).output().unwrap();
    let dir = out.path().join("door-key-15__dqn__adae__11");
    // New: created and trained.
    let first = run(args("2", &[]));
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    assert_eq!(metrics_without_wall_time(&dir).len(), 3, "a header and 2 rows");
    // Again, finished with the epochs asked for: left as it is (a requeued job, a queue run twice).
    let before = std::fs::read(dir.join("summary.json")).unwrap();
    assert!(run(args("2", &[])).status.success());
    assert!(run(args("1", &[])).status.success());
    assert_eq!(std::fs::read(dir.join("summary.json")).unwrap(), before);
    // More epochs: resumed from its checkpoint, keeping the epochs it has.
    let more = run(args("3", &[]));
    assert!(more.status.success(), "{}", String::from_utf8_lossy(&more.stderr));
    assert_eq!(metrics_without_wall_time(&dir).len(), 4);
    // Another configuration in the same place: refused, nothing changed.
    let before = std::fs::read(dir.join("metrics.csv")).unwrap();
    let other = run(args("3", &["--set", "schedule.batch_size=64"]));
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr).contains("another configuration"), "{other:?}");
    // Its pointer lost: refused, naming the fallback, which then resumes it.
    std::fs::remove_file(dir.join("checkpoints/LATEST")).unwrap();
    let lost = run(args("4", &[]));
    assert!(!lost.status.success() && String::from_utf8_lossy(&lost.stderr).contains("--fallback"), "{lost:?}");
    assert_eq!(std::fs::read(dir.join("metrics.csv")).unwrap(), before);
    let fallback = run(args("4", &["--fallback"]));
    assert!(fallback.status.success(), "{}", String::from_utf8_lossy(&fallback.stderr));
    assert_eq!(metrics_without_wall_time(&dir).len(), 5);
    assert!(std::fs::read_to_string(dir.join("events.jsonl")).unwrap().contains("\"fallback\""));
}

#[test]
fn record_takes_a_trained_runs_policy() {
    let out = tempfile::tempdir().unwrap();
    let mut args = vec!["train"];
    args.extend(smoke_with_epochs("1"));
    args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
    assert!(cairn(&args).status.success());
    let dir = out.path().join("door-key-15__dqn__adae__11");
    let file = out.path().join("episodes.jsonl");
    let recorded =
        cairn(&["record", "--run", dir.to_str().unwrap(), "--episodes", "1", "--out", file.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&recorded.stderr);
    if recorded.status.success() {
        // A policy of one smoke epoch that solves an episode: the file holds it, of the run's task.
        let episodes = cairn_decompose::Episodes::read_file(&file).unwrap();
        assert_eq!((episodes.episodes.len(), episodes.task.as_deref()), (1, Some("door-key-15")));
    } else {
        assert!(stderr.contains("recording the policy of") && stderr.contains("episodes succeeded"), "{stderr}");
    }
    let both = cairn(&["record", "--run", dir.to_str().unwrap(), "--task", "door-key-15", "--out", "x.jsonl"]);
    assert!(!both.status.success() && String::from_utf8_lossy(&both.stderr).contains("cannot be used with"));
}

/// Kill -9 at several points, resume each time: the finished metrics equal an uninterrupted run's.
/// When to kill a training process.
#[derive(Debug, Clone, Copy)]
enum KillAt {
    /// After this long.
    After(std::time::Duration),
    /// As soon as a checkpoint is being written (a `checkpoints/ckpt-*` directory without its manifest exists), or
    /// after the duration if none is.
    CheckpointWrite(std::time::Duration),
}

/// A tiny deterministic generator for kill moments (xorshift64*).
struct Moments(u64);

impl Moments {
    fn next_fraction(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Whether a checkpoint of the run in `dir` is being written: a numbered directory without its manifest yet.
fn checkpoint_being_written(dir: &std::path::Path) -> bool {
    std::fs::read_dir(dir.join("checkpoints")).is_ok_and(|entries| {
        entries
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with("ckpt-") && !e.path().join("manifest.json").exists())
    })
}

/// Trains the smoke run, killing it with SIGKILL at each of `kills` and resuming after each, then to the end.
/// After every kill the run directory must open (`cairn eval`, once it has a checkpoint) and resume. Returns the
/// run directory and the number of kills that landed.
fn train_through_kills(out: &std::path::Path, epochs: &str, kills: &[KillAt]) -> (std::path::PathBuf, usize) {
    let dir = out.join("door-key-15__dqn__adae__11");
    let mut fresh = vec!["train"];
    fresh.extend(smoke_with_epochs(epochs));
    fresh.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let resume = ["train", "--resume", dir.to_str().unwrap(), "--quiet"];
    let mut landed = 0;
    for (attempt, kill) in kills.iter().enumerate() {
        let args: &[&str] = if dir.join("config.toml").exists() { &resume } else { &fresh };
        let mut child = Command::new(env!("CARGO_BIN_EXE_cairn"))
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        let started = std::time::Instant::now();
        let deadline = match *kill {
            KillAt::After(d) | KillAt::CheckpointWrite(d) => d,
        };
        while started.elapsed() < deadline && child.try_wait().unwrap().is_none() {
            if matches!(kill, KillAt::CheckpointWrite(_)) && checkpoint_being_written(&dir) {
                break;
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            landed += 1;
        }
        child.wait().unwrap();
        if dir.join("checkpoints/LATEST").exists() {
            let o = cairn(&["eval", dir.to_str().unwrap(), "--episodes", "2"]);
            assert!(o.status.success(), "after kill {attempt}: {}", String::from_utf8_lossy(&o.stderr));
        }
        if cairn_run_dir::Summary::read(&dir).is_ok_and(|s| s.finished) {
            break;
        }
    }
    if !cairn_run_dir::Summary::read(&dir).is_ok_and(|s| s.finished) {
        let o = cairn(&resume);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    (dir, landed)
}

/// [`SMOKE`] with another number of epochs.
fn smoke_with_epochs(epochs: &str) -> Vec<&str> {
    SMOKE.iter().map(|a| if *a == "4" { epochs } else { a }).collect()
}

/// The uninterrupted smoke run's metrics (without wall time) and how long it took.
fn reference_run(epochs: &str) -> (Vec<String>, std::time::Duration) {
    let straight = tempfile::tempdir().unwrap();
    let mut args = vec!["train"];
    args.extend(smoke_with_epochs(epochs));
    args.extend_from_slice(&["--out", straight.path().to_str().unwrap()]);
    let started = std::time::Instant::now();
    assert!(cairn(&args).status.success());
    (metrics_without_wall_time(&straight.path().join("door-key-15__dqn__adae__11")), started.elapsed())
}

#[test]
fn killed_runs_resume_to_the_same_metrics() {
    let (reference, duration) = reference_run("4");
    let broken = tempfile::tempdir().unwrap();
    // Three kill points: early, at a checkpoint write, late; then as many more as it takes to land them.
    let mut kills = vec![
        KillAt::After(duration.mul_f64(0.15)),
        KillAt::CheckpointWrite(duration),
        KillAt::After(duration.mul_f64(0.55)),
    ];
    kills.extend((0..17).map(|i| KillAt::After(duration.mul_f64(0.15 + 0.2 * f64::from(i % 4)))));
    let (dir, landed) = train_through_kills(broken.path(), "4", &kills);
    assert!(landed >= 1, "the run was never killed; the test proves nothing");
    assert_eq!(metrics_without_wall_time(&dir), reference, "after {landed} kills");
}

/// The soak test of issue 14, opt in: a 24-epoch smoke run killed with SIGKILL 20 times, each after a random
/// 2 % to 12 % of an uninterrupted run's duration (every fourth at a checkpoint write instead), a resume after
/// each. `cargo test --workspace -- --ignored soak` (`CAIRN_SOAK_SEED` picks the moments).
#[test]
#[ignore = "a soak test of a few minutes: cargo test --workspace -- --ignored soak"]
fn soak_twenty_random_kills_leave_a_usable_run_with_the_same_metrics() {
    let (reference, duration) = reference_run("24");
    let seed = std::env::var("CAIRN_SOAK_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0x5EED_u64);
    let mut moments = Moments(seed | 1);
    let kills: Vec<KillAt> = (0..20)
        .map(|i| {
            let at = duration.mul_f64(0.02 + 0.1 * moments.next_fraction());
            if i % 4 == 3 { KillAt::CheckpointWrite(at) } else { KillAt::After(at) }
        })
        .collect();
    let broken = tempfile::tempdir().unwrap();
    let (dir, landed) = train_through_kills(broken.path(), "24", &kills);
    eprintln!("soak: {landed} of {} kills landed (seed {seed:#x})", kills.len());
    assert!(landed >= 15, "too few kills landed ({landed}) to call it a soak");
    assert_eq!(metrics_without_wall_time(&dir), reference, "after {landed} kills");
}

#[test]
fn bad_options_name_the_problem() {
    let out = tempfile::tempdir().unwrap();
    let o = out.path().to_str().unwrap();
    // A DoorKey-15 DQN smoke run with one thing wrong each time.
    let train = |task: &str, algo: &str, profile: &str, extra: &[&str]| -> Vec<String> {
        let mut args = vec!["train", "--task", task, "--algo", algo, "--profile", profile, "--out", o];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect()
    };
    for (args, needle) in [
        (train("door-key-15", "dqn", "smoke", &["--set", "demonstrator.eta=2"]), "eta"),
        (train("door-key-15", "dqn", "smoke", &["--set", "schedule.batch_size=0"]), "batch_size"),
        (train("nowhere", "dqn", "smoke", &["--epochs", "1"]), "unknown task"),
        (train("nope", "dqn", "smoke", &[]), "unknown task `nope` (known: door-key-15"),
        (train("door-key-15", "ppo", "smoke", &[]), "ppo"),
        (train("door-key-15", "dqn", "fastest", &[]), "fastest"),
        (vec!["train".into(), "--resume".into(), "/nonexistent/run".into()], "config.toml"),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let result = cairn(&args);
        assert!(!result.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&result.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn render_writes_a_scripted_gif_and_doorkey_text() {
    let out = tempfile::tempdir().unwrap();
    let gif = out.path().join("push.gif");
    let o = cairn(&["render", "--scripted", "--task", "chest-push", "--seed", "1", "--out", gif.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&gif).unwrap();
    assert_eq!(&bytes[..6], b"GIF89a");
    // The extension decides the format: a `.png` is the last frame as a PNG, anything else is refused.
    let png = out.path().join("push.png");
    let o = cairn(&["render", "--scripted", "--task", "chest-push", "--seed", "1", "--out", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(&std::fs::read(&png).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
    let o =
        cairn(&["render", "--scripted", "--task", "chest-push", "--out", out.path().join("e.mp4").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(".png"));
    // Another of the task's views; an unknown one is named with the task's.
    let side = out.path().join("side.png");
    let o = cairn(&[
        "render",
        "--scripted",
        "--task",
        "chest-push",
        "--seed",
        "1",
        "--view",
        "side",
        "--out",
        side.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_ne!(std::fs::read(&side).unwrap(), std::fs::read(&png).unwrap(), "another camera");
    let o = cairn(&["render", "--scripted", "--task", "chest-push", "--view", "top", "--out", side.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("no view `top` (its views: front, side)"));
    let o = cairn(&["render", "--scripted", "--task", "door-key-15", "--seed", "3"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("step 0")
            && (text.contains("step 1 (forward)") || text.contains("step 1 (turn-"))
            && text.contains('#')
    );
    assert!(text.trim_end().ends_with("reached the goal"), "{text}");
    // A task without a solver, or one that cannot draw itself, is an error naming it.
    let o = cairn(&["render", "--scripted", "--task", "point-reach"]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("scripted solver of task `point-reach`: the task has none"));
}

/// A second writer is refused with the first one's process id; once that process is killed (-9), the lock is gone.
#[test]
fn a_run_being_trained_refuses_a_second_trainer() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("door-key-15__dqn__adae__11");
    let spawn = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_cairn"))
            .args(args)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap()
    };
    let wait_for = |what: &dyn Fn() -> bool| {
        let started = std::time::Instant::now();
        while !what() {
            assert!(started.elapsed().as_secs() < 120, "timed out");
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
    };
    let mut args: Vec<&str> = vec!["train"];
    args.extend(smoke_with_epochs("1000"));
    args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
    let mut first = spawn(&args);
    wait_for(&|| dir.join("config.toml").exists());
    let second = cairn(&["train", "--resume", dir.to_str().unwrap(), "--quiet"]);
    assert!(!second.status.success());
    let message = String::from_utf8_lossy(&second.stderr);
    assert!(message.contains(&format!("pid {}", first.id())), "{message}");
    first.kill().unwrap();
    first.wait().unwrap();
    // No stale lock: a resume starts (it records a resume event), then is stopped.
    let mut resumed = spawn(&["train", "--resume", dir.to_str().unwrap(), "--quiet"]);
    let events = dir.join("events.jsonl");
    wait_for(&|| std::fs::read_to_string(&events).unwrap_or_default().contains("\"resume\""));
    resumed.kill().unwrap();
    resumed.wait().unwrap();
}

/// `RAYON_NUM_THREADS` sets a run's threads; a value that is not a whole number of at least 1 is refused by name.
#[test]
fn the_thread_count_comes_from_rayon_num_threads() {
    let out = tempfile::tempdir().unwrap();
    let run = |threads: &str| {
        let mut args = vec!["train"];
        args.extend_from_slice(SMOKE);
        args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
        Command::new(env!("CARGO_BIN_EXE_cairn")).args(&args).env("RAYON_NUM_THREADS", threads).output().unwrap()
    };
    for bad in ["0", "two", "-1"] {
        let o = run(bad);
        assert!(!o.status.success(), "RAYON_NUM_THREADS={bad} was accepted");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("RAYON_NUM_THREADS={bad}: expected a whole number")), "{err}");
        assert!(!out.path().join("door-key-15__dqn__adae__11").exists(), "a rejected run left a directory");
    }
    let o = run("2");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary = cairn_run_dir::Summary::read(&out.path().join("door-key-15__dqn__adae__11")).unwrap();
    assert!(summary.finished);
}

/// Two processes with one seed and configuration write the same metrics, byte for byte apart from wall time.
#[test]
fn two_processes_with_one_seed_write_identical_metrics() {
    let dirs = [tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap()];
    let metrics: Vec<Vec<String>> = dirs
        .iter()
        .map(|out| {
            let mut args = vec!["train"];
            args.extend_from_slice(SMOKE);
            args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
            let o = cairn(&args);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            metrics_without_wall_time(&out.path().join("door-key-15__dqn__adae__11"))
        })
        .collect();
    assert_eq!(metrics[0].len(), 5);
    assert_eq!(metrics[0], metrics[1]);
}

/// SIGTERM, which Slurm sends at a job's time limit: the trainer checkpoints at the next cycle boundary and exits
/// 130 ("interrupted, resume me"), and `--resume` continues from there.
#[test]
fn sigterm_checkpoints_and_exits_130_for_a_resume() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("door-key-15__dqn__adae__11");
    let mut args: Vec<&str> = vec!["train"];
    args.extend(smoke_with_epochs("1000"));
    args.extend_from_slice(&["--out", out.path().to_str().unwrap()]);
    let child = Command::new(env!("CARGO_BIN_EXE_cairn"))
        .args(&args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !dir.join("checkpoints/LATEST").exists() {
        assert!(started.elapsed().as_secs() < 120, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let term = Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert!(term.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130), "{}", String::from_utf8_lossy(&output.stderr));
    assert!(String::from_utf8_lossy(&output.stderr).contains("resume with `cairn train --resume"));
    let events = std::fs::read_to_string(dir.join("events.jsonl")).unwrap();
    assert!(events.lines().last().is_some_and(|l| l.contains("\"interrupted\"")), "{events}");
    // The checkpoint written at the interrupt opens.
    let o = cairn(&["eval", dir.to_str().unwrap(), "--episodes", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}
