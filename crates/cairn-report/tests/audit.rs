//! The audit's cases (issue 43) through the public API, on run directories written as the trainer writes them:
//! float ties, one estimator per comparison, censored times, exact p-values and the claims table.

use std::path::Path;

use cairn_report::evidence::{Claim, Estimator};
use cairn_report::{Options, analyse, write_report};

/// A finished ChestPick DDPG run whose epoch `i + 1` tested `tests[i]` successes of 30, with an optional final
/// evaluation (successes of 100).
fn write_run(root: &Path, variant: &str, seed: u64, tests: &[u32], evaluation: Option<u32>) {
    let name = format!("chest-pick__ddpg__{variant}__{seed}");
    let dir = root.join(&name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("config.toml"), "[schedule]\ntest_episodes = 30\n").unwrap();
    let mut metrics = String::from("epoch,episodes,env_steps,wall_seconds,final_success\n");
    for (i, k) in tests.iter().enumerate() {
        // As float32, the way `metrics.csv` stores it.
        let rate = *k as f32 / 30.0;
        metrics.push_str(&format!("{},{},{},{},{rate}\n", i + 1, 320 * (i + 1), 16_000 * (i + 1), 30 * (i + 1)));
    }
    std::fs::write(dir.join("metrics.csv"), metrics).unwrap();
    let last = tests.len();
    let evaluation = evaluation.map_or(String::new(), |k| {
        format!(
            r#", "final_evaluation": {{"epoch": {last}, "episodes": 100, "final_success": {}, "chained_success": 0.5}}"#,
            k as f32 / 100.0
        )
    });
    let summary = format!(
        r#"{{"name": "{name}", "task": "chest-pick", "algo": "ddpg", "variant": "{variant}", "seed": {seed},
            "profile": "fast", "epochs_planned": {last}, "epochs_done": {last}, "finished": true,
            "final_success": 0.5, "best_success": 0.5, "episodes": {}, "env_steps": 0, "updates": 0,
            "wall_seconds": 1.0, "subgoals": ["lid"]{evaluation}}}"#,
        320 * last
    );
    std::fs::write(dir.join("summary.json"), summary).unwrap();
}

#[test]
fn a_smoothed_tie_at_the_threshold_reaches_it_and_equal_shares_tie() {
    let runs = tempfile::tempdir().unwrap();
    // 29/30 then 25/30: pooled over two tests exactly 0.9, which the float mean (0.89999997) missed.
    for seed in [1, 2, 3] {
        write_run(runs.path(), "ad", seed, &[0, 29, 25, 27, 27, 27], None);
        // The same last-5 share in another order: a tie, not a win either way.
        write_run(runs.path(), "vanilla", seed, &[0, 27, 27, 29, 27, 25], None);
    }
    let analysis = analyse(&[runs.path()], &Options { smoothing: 2, ..Options::default() }).unwrap();
    let ad = analysis.estimates.cells.iter().find(|c| c.cell.variant == "ad").unwrap();
    let time = ad.cell.runs[0].time;
    assert_eq!(
        (time.episodes, time.censored),
        (960.0, false),
        "reached at epoch 3, which the float mean (0.89999997) missed"
    );
    let improvement = &analysis.estimates.improvements[0];
    assert_eq!(improvement.estimate.point, 0.5, "every pair ties");
    assert_eq!(improvement.p.p, 1.0);
}

#[test]
fn one_estimator_scores_every_run_of_a_comparison() {
    let runs = tempfile::tempdir().unwrap();
    write_run(runs.path(), "ad", 1, &[27, 28, 29, 30, 30], None);
    write_run(runs.path(), "ad", 2, &[27, 28, 29, 30, 30], Some(80));
    write_run(runs.path(), "vanilla", 1, &[0, 0, 0, 0, 0], Some(0));
    write_run(runs.path(), "vanilla", 2, &[0, 0, 0, 0, 0], Some(0));
    let analysis = analyse(&[runs.path()], &Options::default()).unwrap();
    for cell in &analysis.estimates.cells {
        assert!(cell.cell.runs.iter().all(|r| r.source == Estimator::LastEpochs), "{:?}", cell.cell.variant);
    }
    // The final evaluation where every run has it goes to the second table; AD's seed 1 lacks it.
    let other = analysis.estimates.other.iter().find(|o| o.variant == "ad").unwrap();
    assert_eq!(other.source, Estimator::FinalEvaluation);
    assert!(other.mean.is_none() && other.scores[1].1 == Some(0.8));
    let vanilla = analysis.estimates.other.iter().find(|o| o.variant == "vanilla").unwrap();
    assert!(vanilla.mean.is_some());
}

#[test]
fn the_claims_have_a_row_each_with_exact_p_values_and_holm() {
    let runs = tempfile::tempdir().unwrap();
    for seed in 1..=5 {
        write_run(runs.path(), "ad", seed, &[10, 20, 28, 29, 30, 30], None);
        write_run(runs.path(), "adae", seed, &[20, 28, 29, 30, 30, 30], None);
        write_run(runs.path(), "vanilla", seed, &[0, 0, 0, 0, 1, 0], None);
    }
    let out = tempfile::tempdir().unwrap();
    write_report(runs.path(), out.path(), &Options::default()).unwrap();
    let text = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(text.contains("### The paper's claims, a row per task and algorithm"), "{text}");
    let analysis = analyse(&[runs.path()], &Options::default()).unwrap();
    let claims = &analysis.estimates.claims;
    assert_eq!(claims.len(), Claim::ALL.len());
    let above = claims.iter().find(|c| c.claim == Claim::AdAboveVanilla).unwrap();
    assert!((above.p.p - 1.0 / 252.0).abs() < 1e-12 && above.p.exact, "{:?}", above.p);
    // Alone in its claim's family, Holm leaves it as it is; over the four rows it is multiplied.
    assert!((above.holm - above.p.p).abs() < 1e-12 && above.holds);
    assert!(above.holm_all > above.holm);
    // Vanilla never reaches 0.9: AD is sooner on every pair, 1/252 again; its median is not reached.
    let sooner = claims.iter().find(|c| c.claim == Claim::AdSoonerThanVanilla).unwrap();
    assert!((sooner.p.p - 1.0 / 252.0).abs() < 1e-12, "{:?}", sooner.p);
    let vanilla = analysis.estimates.cells.iter().find(|c| c.cell.variant == "vanilla").unwrap();
    assert!(vanilla.median_time.unwrap().point.is_infinite());
    assert_eq!(vanilla.processors, vec![("unrecorded".to_string(), 5)]);
    assert!(text.contains("(1/252)"), "{text}");
}

#[test]
fn the_report_names_the_runs_that_stopped_early() {
    let runs = tempfile::tempdir().unwrap();
    write_run(runs.path(), "ad", 1, &[10, 28, 28], None);
    write_run(runs.path(), "ad", 2, &[10, 20, 28], None);
    let summary = runs.path().join("chest-pick__ddpg__ad__1/summary.json");
    let text = std::fs::read_to_string(&summary).unwrap();
    let text = text.replace(r#""epochs_planned": 3"#, r#""epochs_planned": 85, "stopped_early": true"#);
    std::fs::write(&summary, text).unwrap();
    let out = tempfile::tempdir().unwrap();
    write_report(runs.path(), out.path(), &Options::default()).unwrap();
    let report = std::fs::read_to_string(out.path().join("report.md")).unwrap();
    assert!(report.contains("Stopped early") && report.contains("`chest-pick__ddpg__ad__1` after 3 of 85 epochs"));
    assert!(!report.contains("`chest-pick__ddpg__ad__2` after"), "seed 2 ran its budget");
}
