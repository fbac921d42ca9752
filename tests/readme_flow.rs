//! The README's main job on the smoke profile, through the commands a newcomer runs: `xtask ablate` (the real
//! `cairn` binary), then `xtask report`; the report's table agrees with the runs' own `summary.json`.

use std::path::Path;
use std::process::{Command, Output};

use cairn_run_dir::Summary;
use cairn_tests::{workspace_binary, workspace_root};

const CELLS: [&str; 3] = ["door-key-15__dqn__vanilla__11", "door-key-15__dqn__ad__11", "door-key-15__dqn__adae__11"];

fn run(cmd: &mut Command) -> (bool, String) {
    let Output { status, stdout, stderr } = cmd.current_dir(workspace_root()).output().unwrap();
    (status.success(), format!("{}{}", String::from_utf8_lossy(&stdout), String::from_utf8_lossy(&stderr)))
}

fn ablate(cairn: &Path, out: &Path) -> Command {
    let mut cmd = Command::new(workspace_binary("xtask"));
    cmd.args(["ablate", "--profile", "smoke", "--jobs", "2", "--cairn"]).arg(cairn).arg("--out").arg(out);
    cmd
}

/// The rows of the report's "Final success" table: (run name without the seed, final success as printed).
fn final_success_rows(report: &str) -> Vec<(String, String)> {
    let section = report.split("## Final success").nth(1).expect("a Final success section");
    let table = section.split("\n## ").next().unwrap_or_default();
    table
        .lines()
        .filter(|line| line.starts_with("| door-key-15 "))
        .map(|line| {
            let cells: Vec<&str> = line.split('|').map(str::trim).collect();
            (format!("{}__{}__{}", cells[1], cells[2], cells[3]), cells[6].to_string())
        })
        .collect()
}

#[test]
fn ablate_then_report_on_the_smoke_profile() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("runs");
    let cairn = workspace_binary("cairn");
    let (ok, text) = run(&mut ablate(&cairn, &out));
    assert!(ok, "{text}");
    for name in CELLS {
        let summary = Summary::read(&out.join(name)).unwrap();
        assert!(summary.finished && summary.profile == "smoke", "{name}");
        let rows = std::fs::read_to_string(out.join(name).join("metrics.csv")).unwrap().lines().count() - 1;
        assert_eq!(rows, summary.epochs_done, "{name}: a metrics row per epoch");
        assert!(summary.final_evaluation.is_some(), "{name}: a finished run ends in its final evaluation");
    }
    // A second ablate finds every cell finished.
    let (ok, text) = run(&mut ablate(&cairn, &out));
    assert!(ok && text.matches("skipped (finished)").count() == 3, "{text}");

    let report_dir = dir.path().join("report");
    let (ok, text) =
        run(Command::new(workspace_binary("xtask")).args(["report", "--runs"]).arg(&out).arg("--out").arg(&report_dir));
    assert!(ok, "{text}");
    let report = std::fs::read_to_string(report_dir.join("report.md")).unwrap();
    for section in ["Final success", "Per-subgoal success", "Which variant wins", "Intervals over seeds"] {
        assert!(report.contains(section), "report.md lacks `{section}`:\n{report}");
    }
    // The table's final success of each cell (one seed) is its run's final evaluation, to the printed digits.
    let rows = final_success_rows(&report);
    assert_eq!(rows.len(), 3, "{report}");
    for (cell, printed) in rows {
        let summary = Summary::read(&out.join(format!("{cell}__11"))).unwrap();
        let evaluation = summary.final_evaluation.expect("a final evaluation");
        assert_eq!(printed, format!("{:.3}", evaluation.final_success), "{cell}");
    }
    for figure in ["fig3.png", "fig3.svg", "profiles.png"] {
        let bytes = std::fs::read(report_dir.join(figure)).unwrap();
        assert!(bytes.len() > 1000, "{figure} is nearly empty");
    }
    assert_eq!(&std::fs::read(report_dir.join("fig3.png")).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
}
