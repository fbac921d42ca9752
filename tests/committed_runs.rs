//! Every run directory committed under `docs/results/` still reads with today's code, and the committed reports
//! are what `cargo xtask report` makes of them today: a change to the configuration, the metrics or the summary
//! that would strand the published results fails here.
//!
//! The committed directories hold a run's small files only (`config.toml`, `metrics.csv`, `summary.json`, and the
//! events), not its checkpoints, so resuming them is tested where checkpoints exist: `cairn-train`'s
//! `tests/reliability.rs` (older checkpoint layouts, another version's metrics header) and `train_kill_resume_eval.rs`.

use std::path::{Path, PathBuf};
use std::process::Command;

use cairn_run_dir::{Summary, parse_metrics};
use cairn_tests::{workspace_binary, workspace_root};
use cairn_train::TrainConfig;

/// Every directory under `dir` that holds a `config.toml` (a run directory), and every one holding a `report.md`.
fn walk(dir: &Path, runs: &mut Vec<PathBuf>, reports: &mut Vec<PathBuf>) {
    if dir.join("config.toml").is_file() {
        runs.push(dir.to_path_buf());
    }
    if dir.join("report.md").is_file() {
        reports.push(dir.to_path_buf());
    }
    let mut entries: Vec<_> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    entries.sort();
    for path in entries.into_iter().filter(|p| p.is_dir()) {
        walk(&path, runs, reports);
    }
}

fn committed() -> (Vec<PathBuf>, Vec<PathBuf>) {
    let (mut runs, mut reports) = (Vec::new(), Vec::new());
    walk(&workspace_root().join("docs/results"), &mut runs, &mut reports);
    (runs, reports)
}

#[test]
fn every_committed_run_reads_with_todays_code() {
    let (runs, _) = committed();
    assert!(runs.len() >= 80, "found only {} committed runs", runs.len());
    for dir in &runs {
        let text = std::fs::read_to_string(dir.join("config.toml")).unwrap();
        let config = TrainConfig::from_toml(&text).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        config.validate().unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        // The run's own agent table is there (older configurations hold all three shipped ones).
        assert!(!config.agent_table().is_empty(), "{}: no [{}] table", dir.display(), config.run.algo);
        let summary = Summary::read(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        let metrics = std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap();
        let (metrics, _) = parse_metrics(&metrics).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert_eq!(metrics.rows.len(), summary.epochs_done, "{}", dir.display());
        assert_eq!(summary.name, config.run_name(), "{}", dir.display());
    }
}

#[test]
fn every_committed_report_is_what_the_report_makes_of_its_runs_today() {
    let (_, reports) = committed();
    assert!(!reports.is_empty());
    let xtask = workspace_binary("xtask");
    for dir in reports {
        let out = tempfile::tempdir().unwrap();
        // From the workspace root with the relative path, as the report was made (it names its runs directory).
        let root = workspace_root();
        let committed = std::fs::read_to_string(dir.join("report.md")).unwrap();
        // A report made against baseline runs names them in its section's heading.
        let baseline = committed.lines().find_map(|line| {
            line.strip_prefix("## Against the baseline runs in `").and_then(|rest| rest.strip_suffix('`'))
        });
        let mut command = Command::new(&xtask);
        command.current_dir(&root).args(["report", "--runs"]).arg(dir.strip_prefix(&root).unwrap());
        if let Some(baseline) = baseline {
            command.args(["--baseline", baseline]);
        }
        let status = command.arg("--out").arg(out.path()).output().unwrap();
        assert!(status.status.success(), "{}: {}", dir.display(), String::from_utf8_lossy(&status.stderr));
        let today = std::fs::read_to_string(out.path().join("report.md")).unwrap();
        assert!(
            committed == today,
            "{}/report.md differs from what `xtask report` writes today: rerun it and look at the diff",
            dir.display()
        );
    }
}
