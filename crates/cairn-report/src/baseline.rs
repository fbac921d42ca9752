//! Runs against baseline runs of the same cells, from another directory: a decomposition inferred from episodes
//! against the hand-written one (issue 40), a new profile against today's defaults (issue 42). For every task,
//! algorithm and variant with finished runs on both sides: P(ours > baseline) on the final scores with its 95 %
//! interval and the exact one-sided p-value, and each side's Kaplan-Meier median of episodes to 0.9 with their
//! ratio. Both sides are scored by one estimator: the final evaluation where every run of both has one, else the
//! last epochs' tests.

use serde::Serialize;

use crate::bootstrap::{self, Estimate, REPLICATES, SEED};
use crate::counts::Successes;
use crate::exact::{self, PValue};
use crate::scores::{Cell, Estimator, estimate_text, median_text, p_text};
use crate::survival::{Median, median_interval};

/// One cell against its baseline.
#[derive(Debug, Clone, Serialize)]
pub struct Against {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
    /// The estimator both sides are scored by.
    pub source: Estimator,
    /// Our runs' scores, in seed order.
    pub ours: Vec<f64>,
    /// The baseline's.
    pub baseline: Vec<f64>,
    /// P(ours > baseline) with its interval (0.5: no difference).
    pub improvement: Estimate,
    /// The exact one-sided Mann-Whitney p-value of ours above the baseline.
    pub p: Option<PValue>,
    /// Our median episodes to 0.9, with its interval.
    pub our_episodes: Option<Median>,
    /// The baseline's.
    pub baseline_episodes: Option<Median>,
    /// Our median over the baseline's, where both are reached (below 1: sooner).
    pub ratio: Option<f64>,
}

/// The scores of `cell`'s runs by `source` (every run has one: see [`against`]).
fn scores(cell: &Cell, source: Estimator) -> Vec<f64> {
    cell.runs.iter().filter_map(|r| r.by(source).map(Successes::rate)).collect()
}

/// Every cell of `ours` that `baseline` has too, against it.
#[must_use]
pub fn against(ours: &[Cell], baseline: &[Cell]) -> Vec<Against> {
    let mut rows = Vec::new();
    for cell in ours {
        let Some(base) =
            baseline.iter().find(|b| b.task == cell.task && b.algo == cell.algo && b.variant == cell.variant)
        else {
            continue;
        };
        if cell.runs.is_empty() || base.runs.is_empty() {
            continue;
        }
        let evaluated = cell.runs.iter().chain(&base.runs).all(|r| r.final_evaluation.is_some());
        let source = if evaluated { Estimator::FinalEvaluation } else { Estimator::LastEpochs };
        let (x, y) = (scores(cell, source), scores(base, source));
        let our_episodes = median_interval(&cell.times(), REPLICATES, SEED);
        let baseline_episodes = median_interval(&base.times(), REPLICATES, SEED);
        let ratio = match (our_episodes, baseline_episodes) {
            (Some(a), Some(b)) if a.point.is_finite() && b.point.is_finite() && b.point > 0.0 => {
                Some(a.point / b.point)
            }
            _ => None,
        };
        rows.push(Against {
            task: cell.task.clone(),
            algo: cell.algo.clone(),
            variant: cell.variant.clone(),
            source,
            improvement: bootstrap::improvement(std::slice::from_ref(&x), std::slice::from_ref(&y), REPLICATES, SEED),
            p: exact::mann_whitney(&x, &y),
            ours: x,
            baseline: y,
            our_episodes,
            baseline_episodes,
            ratio,
        });
    }
    rows
}

fn listed(scores: &[f64]) -> String {
    scores.iter().map(|s| format!("{s:.2}")).collect::<Vec<_>>().join(" / ")
}

/// The section of `report.md`.
#[must_use]
pub fn table(rows: &[Against], baseline_dir: &str) -> String {
    let mut out = format!("## Against the baseline runs in `{baseline_dir}`\n\n");
    out.push_str(
        "Each cell with finished runs here and there: P(here > baseline) on the final scores (ties count one half; \
         0.5 is no difference) with its 95 % bootstrap interval and the exact one-sided Mann-Whitney p-value, both \
         sides scored by one estimator (`eval` where every run of both has a final evaluation, else `last5`); and \
         each side's Kaplan-Meier median of episodes to 0.9 (the rule of the intervals above) with their ratio \
         (below 1: sooner here).\n\n",
    );
    out.push_str(
        "| task | algo | variant | source | scores here | scores baseline | P(here > baseline) [95 % CI] | p | \
         episodes to 0.9 here | baseline | ratio |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let median = |m: &Option<Median>| m.as_ref().map_or_else(|| "-".to_string(), median_text);
        let ratio = r.ratio.map_or_else(|| "-".to_string(), |x| format!("{x:.2}"));
        let p = r.p.as_ref().map_or_else(|| "-".to_string(), p_text);
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {p} | {} | {} | {ratio} |\n",
            r.task,
            r.algo,
            r.variant,
            r.source.label(),
            listed(&r.ours),
            listed(&r.baseline),
            estimate_text(&r.improvement),
            median(&r.our_episodes),
            median(&r.baseline_episodes),
        ));
    }
    if rows.is_empty() {
        out.push_str("\nNo cell has finished runs on both sides.\n");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::Time;
    use crate::scores::Score;

    fn run(seed: u64, evaluation: Option<u64>, last: u64, episodes: f64, censored: bool) -> Score {
        let last_epochs = Successes { successes: last, episodes: 150 };
        Score {
            seed,
            score: last_epochs.rate(),
            successes: last_epochs,
            source: Estimator::LastEpochs,
            last_epochs,
            final_evaluation: evaluation.map(|s| Successes { successes: s, episodes: 100 }),
            time: Time { episodes, censored },
            commit: None,
            processor: None,
        }
    }

    fn cell(variant: &str, runs: Vec<Score>) -> Cell {
        Cell { task: "chest-pick".into(), algo: "ddpg".into(), variant: variant.into(), runs }
    }

    #[test]
    fn a_cell_is_compared_with_the_same_cell_of_the_baseline_by_one_estimator() {
        let ours =
            [cell("ad", vec![run(101, Some(95), 140, 9_000.0, false), run(102, Some(92), 138, 11_000.0, false)])];
        let baseline = [
            cell("ad", vec![run(101, Some(80), 120, 20_000.0, false), run(102, Some(85), 125, 22_000.0, false)]),
            cell("vanilla", vec![run(101, Some(10), 10, 27_000.0, true)]),
        ];
        let rows = against(&ours, &baseline);
        assert_eq!(rows.len(), 1, "only the cells both have");
        let r = &rows[0];
        assert_eq!((r.variant.as_str(), r.source), ("ad", Estimator::FinalEvaluation));
        assert_eq!((r.ours.clone(), r.baseline.clone()), (vec![0.95, 0.92], vec![0.80, 0.85]));
        assert_eq!(r.improvement.point, 1.0, "every run here above every run there");
        let ratio = r.ratio.unwrap();
        assert!(
            (ratio - 9_000.0 / 20_000.0).abs() < 1e-9,
            "Kaplan-Meier medians of two runs: the first to reach; {ratio}"
        );

        // A baseline run without a final evaluation: both sides by the last epochs.
        let baseline =
            [cell("ad", vec![run(101, None, 120, 20_000.0, false), run(102, Some(85), 125, 22_000.0, false)])];
        let rows = against(&ours, &baseline);
        assert_eq!(rows[0].source, Estimator::LastEpochs);
        assert_eq!(rows[0].ours, vec![140.0 / 150.0, 138.0 / 150.0]);
        // A median never reached has no ratio.
        let baseline = [cell("ad", vec![run(101, Some(80), 120, 27_000.0, true)])];
        assert_eq!(against(&ours, &baseline)[0].ratio, None);
        let text = table(&against(&ours, &baseline), "docs/results/x");
        assert!(text.contains("| chest-pick | ddpg | ad | eval | 0.95 / 0.92 | 0.80 |"), "{text}");
    }
}
