//! The paper's claims, a row per task and algorithm, each with its exact one-sided p-value and Holm's correction
//! within the claim (its family) and over every row.

use serde::Serialize;

use crate::cell_estimates::CellEstimates;
use crate::comparisons::{Improvement, SpreadRatio};
use crate::exact::{self, PValue};
use crate::scores::{ALPHA, Estimator, Score, TARGET, estimate_text, median_text, processors};

/// The claims of the paper that the report tests, each a row per task and algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Claim {
    /// 1. AD ends above vanilla (final score).
    AdAboveVanilla,
    /// 2. AD reaches 0.9 sooner than vanilla (the gap that grows with difficulty).
    AdSoonerThanVanilla,
    /// 3. Adaptive exploration lowers the spread across seeds (AD+AE against AD).
    AeLowersSpread,
    /// 3b. Adaptive exploration reaches 0.9 sooner (AD+AE against AD), the paper's "less obvious" gain.
    AeSooner,
}

impl Claim {
    /// Every claim, in order.
    pub const ALL: [Self; 4] = [Self::AdAboveVanilla, Self::AdSoonerThanVanilla, Self::AeLowersSpread, Self::AeSooner];

    /// Its number and words.
    #[must_use]
    pub fn text(self) -> &'static str {
        match self {
            Self::AdAboveVanilla => "1. AD > vanilla (final score)",
            Self::AdSoonerThanVanilla => "2. AD sooner to 0.9 than vanilla",
            Self::AeLowersSpread => "3. AE lowers the spread across seeds",
            Self::AeSooner => "3b. AD+AE sooner to 0.9 than AD",
        }
    }

    fn variants(self) -> (&'static str, &'static str) {
        match self {
            Self::AdAboveVanilla | Self::AdSoonerThanVanilla => ("ad", "vanilla"),
            Self::AeLowersSpread | Self::AeSooner => ("adae", "ad"),
        }
    }
}

/// One claim on one task and algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct ClaimRow {
    /// The claim.
    pub claim: Claim,
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// Seeds of X and of Y.
    pub seeds: (usize, usize),
    /// The estimator of the final scores.
    pub source: Estimator,
    /// What was measured, in words (the estimate with its interval).
    pub measured: String,
    /// The one-sided exact p-value (Mann-Whitney on scores, Gehan on censored times, the deviation test on spread).
    pub p: PValue,
    /// The p-value after Holm's correction over the rows of the same claim (its tasks and algorithms).
    pub holm: f64,
    /// The p-value after Holm's correction over every row of every claim.
    pub holm_all: f64,
    /// Whether the claim holds on this task and algorithm at [`ALPHA`] after the correction within its claim.
    pub holds: bool,
    /// The processors the runs of both cells were created on.
    pub processors: Vec<(String, usize)>,
}

fn claim_row(
    claim: Claim,
    ex: &CellEstimates,
    ey: &CellEstimates,
    spreads: &[SpreadRatio],
    improvements: &[Improvement],
) -> Option<ClaimRow> {
    let (x, y) = (&ex.cell, &ey.cell);
    let (xs, ys) = (x.scores(), y.scores());
    let (measured, p) = match claim {
        Claim::AdAboveVanilla => {
            let i = improvements.iter().find(|i| i.task == x.task && i.algo == x.algo && i.x == x.variant)?;
            (
                format!(
                    "P(AD > vanilla) = {}; mean AD {} against vanilla {}",
                    estimate_text(&i.estimate),
                    estimate_text(&ex.mean),
                    estimate_text(&ey.mean)
                ),
                i.p,
            )
        }
        Claim::AdSoonerThanVanilla | Claim::AeSooner => {
            let (mx, my) = (ex.median_time?, ey.median_time?);
            let names = claim.variants();
            (
                format!(
                    "median episodes to {TARGET} (Kaplan-Meier): {} {} against {} {}",
                    label(names.0),
                    median_text(&mx),
                    label(names.1),
                    median_text(&my)
                ),
                exact::gehan(&x.times(), &y.times())?,
            )
        }
        Claim::AeLowersSpread => {
            let s = spreads.iter().find(|s| s.task == x.task && s.algo == x.algo)?;
            (
                format!("std AD+AE {:.3} against AD {:.3}; ratio {}", s.std_adae, s.std_ad, estimate_text(&s.ratio)),
                exact::deviation_test(&xs, &ys)?,
            )
        }
    };
    let runs: Vec<&Score> = x.runs.iter().chain(&y.runs).collect();
    Some(ClaimRow {
        claim,
        task: x.task.clone(),
        algo: x.algo.clone(),
        seeds: (xs.len(), ys.len()),
        source: x.runs[0].source,
        measured,
        p,
        holm: p.p,
        holm_all: p.p,
        holds: false,
        processors: processors(&runs),
    })
}

/// The words of a variant in the claims table.
fn label(variant: &str) -> &str {
    match variant {
        "ad" => "AD",
        "adae" => "AD+AE",
        "mo" => "MO",
        "admo" => "AD+MO",
        other => other,
    }
}

/// Every claim on every task and algorithm with both cells, Holm-corrected within each claim and over all rows.
pub(crate) fn claims(
    estimates: &[CellEstimates],
    spreads: &[SpreadRatio],
    improvements: &[Improvement],
) -> Vec<ClaimRow> {
    let find = |task: &str, algo: &str, variant: &str| {
        estimates.iter().find(|e| e.cell.task == task && e.cell.algo == algo && e.cell.variant == variant)
    };
    let mut pairs: Vec<(&str, &str)> = estimates.iter().map(|e| (e.cell.task.as_str(), e.cell.algo.as_str())).collect();
    pairs.dedup();
    let mut claims = Vec::new();
    for claim in Claim::ALL {
        for &(task, algo) in &pairs {
            let (x, y) = claim.variants();
            if let (Some(a), Some(b)) = (find(task, algo, x), find(task, algo, y))
                && let Some(row) = claim_row(claim, a, b, spreads, improvements)
            {
                claims.push(row);
            }
        }
    }
    let all = exact::holm(&claims.iter().map(|c| c.p.p).collect::<Vec<_>>());
    for (row, holm) in claims.iter_mut().zip(all) {
        row.holm_all = holm;
    }
    for claim in Claim::ALL {
        let family: Vec<usize> = (0..claims.len()).filter(|&i| claims[i].claim == claim).collect();
        let adjusted = exact::holm(&family.iter().map(|&i| claims[i].p.p).collect::<Vec<_>>());
        for (&i, holm) in family.iter().zip(adjusted) {
            (claims[i].holm, claims[i].holds) = (holm, holm < ALPHA);
        }
    }
    claims
}
