//! One cell's estimates over its seeds: the mean and IQM of its final scores with their intervals, the
//! Kaplan-Meier median of its episodes to 0.9, its performance profile and its processors. Computed once, read by
//! the claims, the tables and the profiles figure.

use serde::Serialize;

use crate::bootstrap::{self, Estimate, REPLICATES, SEED};
use crate::scores::{Cell, processors};
use crate::survival::{self, Median};

/// A cell's estimates over its seeds.
#[derive(Debug, Clone, Serialize)]
pub struct CellEstimates {
    /// The cell.
    #[serde(flatten)]
    pub cell: Cell,
    /// The mean of the final scores.
    pub mean: Estimate,
    /// Their interquartile mean.
    pub iqm: Estimate,
    /// The Kaplan-Meier median of the episodes to [`TARGET`](crate::scores::TARGET), with its interval.
    pub median_time: Option<Median>,
    /// The processors its runs were created on, with how many runs each (`unrecorded` before provenance).
    pub processors: Vec<(String, usize)>,
    /// Its performance profile: at each of [`taus`], the share of its runs scoring above tau, with its 95 %
    /// bootstrap interval over [`PROFILE_REPLICATES`] replicates.
    pub profile: Vec<ProfilePoint>,
}

/// One point of a performance profile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProfilePoint {
    /// The threshold.
    pub tau: f64,
    /// The share of runs above it, with its interval.
    pub share: Estimate,
}

/// Bootstrap replicates of a profile's band (a tenth of the tables': a drawn band, at 51 thresholds).
pub const PROFILE_REPLICATES: usize = REPLICATES / 10;

/// The thresholds of a performance profile: 0 to 1 in steps of 0.02.
#[must_use]
pub fn taus() -> Vec<f64> {
    (0..=50).map(|i| f64::from(i) / 50.0).collect()
}

/// The estimates of `cell`.
#[must_use]
pub fn estimate_cell(cell: &Cell) -> CellEstimates {
    let strata = [cell.scores()];
    CellEstimates {
        cell: cell.clone(),
        mean: bootstrap::interval(&strata, bootstrap::mean, REPLICATES, SEED),
        iqm: bootstrap::interval(&strata, bootstrap::iqm, REPLICATES, SEED),
        median_time: survival::median_interval(&cell.times(), REPLICATES, SEED),
        processors: processors(&cell.runs.iter().collect::<Vec<_>>()),
        profile: bootstrap::profile(&strata, &taus(), PROFILE_REPLICATES, SEED)
            .into_iter()
            .map(|(tau, share)| ProfilePoint { tau, share })
            .collect(),
    }
}
