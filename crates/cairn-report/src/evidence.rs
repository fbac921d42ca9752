//! The report's evidence across seeds, assembled: each cell's mean and IQM with 95 % bootstrap intervals, its
//! Kaplan-Meier median time to 0.9, its performance profile and processors, the cells by the other estimator, the
//! comparisons (`comparisons`) and the claims (`claims`).

use serde::Serialize;

use crate::bootstrap::{self, Estimate, REPLICATES, SEED};
use crate::claims::ClaimRow;
use crate::comparisons::{Improvement, SpreadRatio};
use crate::counts::Successes;
use crate::scores::Cell;

pub use crate::cell_estimates::{CellEstimates, PROFILE_REPLICATES, ProfilePoint, estimate_cell, taus};
pub use crate::claims::Claim;
pub use crate::comparisons::compare;
pub use crate::scores::{
    ALPHA, Estimator, LAST_EPOCHS, Score, TARGET, cells, estimate_text, median_text, mixed_commits, p_text,
};

/// The same cell scored by the other estimator.
#[derive(Debug, Clone, Serialize)]
pub struct OtherEstimate {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
    /// The estimator.
    pub source: Estimator,
    /// Each seed's score by it (`None` where the run lacks it).
    pub scores: Vec<(u64, Option<f64>)>,
    /// The mean with its interval, where every seed has the score.
    pub mean: Option<Estimate>,
}

/// Every estimate of the section.
#[derive(Debug, Clone, Serialize)]
pub struct Estimates {
    /// Bootstrap replicates of every interval.
    pub replicates: usize,
    /// Bootstrap replicates of the performance profiles' bands.
    pub profile_replicates: usize,
    /// The trailing window of tests that decides the time to [`TARGET`].
    pub window: usize,
    /// The cells.
    pub cells: Vec<CellEstimates>,
    /// The cells scored by the other estimator.
    pub other: Vec<OtherEstimate>,
    /// The comparisons.
    pub improvements: Vec<Improvement>,
    /// The spread ratios.
    pub spreads: Vec<SpreadRatio>,
    /// The claims, a row per task and algorithm where both cells have runs.
    pub claims: Vec<ClaimRow>,
}

fn other_estimate(cell: &Cell) -> Option<OtherEstimate> {
    let source = cell.runs.first()?.source.other();
    let scores: Vec<(u64, Option<f64>)> =
        cell.runs.iter().map(|r| (r.seed, r.by(source).map(Successes::rate))).collect();
    let all: Option<Vec<f64>> = scores.iter().map(|s| s.1).collect();
    let mean = all.map(|all| bootstrap::interval(&[all], bootstrap::mean, REPLICATES, SEED));
    Some(OtherEstimate {
        task: cell.task.clone(),
        algo: cell.algo.clone(),
        variant: cell.variant.clone(),
        source,
        scores,
        mean,
    })
}

/// The estimates of `cells`, `window` being the trailing window that decided their times.
#[must_use]
pub fn estimate(cells: &[Cell], window: usize) -> Estimates {
    let with_estimates: Vec<CellEstimates> = cells.iter().map(estimate_cell).collect();
    let other = cells.iter().filter_map(other_estimate).collect();
    let (improvements, spreads) = crate::comparisons::compare(cells);
    let claims = crate::claims::claims(&with_estimates, &spreads, &improvements);
    Estimates {
        replicates: REPLICATES,
        profile_replicates: PROFILE_REPLICATES,
        window,
        cells: with_estimates,
        other,
        improvements,
        spreads,
        claims,
    }
}

/// The scores and estimates as JSON (`scores.json`), for `docs/stats/check_rliable.py` and `cairn_rl.report`.
#[must_use]
pub fn to_json(estimates: &Estimates) -> String {
    serde_json::to_string_pretty(estimates).unwrap_or_else(|_| "{}".into())
}
