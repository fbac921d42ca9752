//! The report's evidence across seeds: each finished run's final score and its time to 0.9, each cell's mean and IQM
//! with 95 % bootstrap intervals, the probabilities of improvement with their exact p-values, the spread ratio of
//! AD+AE to AD, time to 0.9 as survival, and the paper's claims a row per task and algorithm with Holm's correction.
//!
//! **One estimator per comparison.** A run's final score is either its final evaluation (`summary.json`, 100
//! episodes of the last policy) or the pooled successes of its last [`LAST_EPOCHS`] tests. Within one task and
//! algorithm every run is scored the same way: by its final evaluation when every finished run of every variant
//! there has one, else by its last epochs; the other estimator is given in a second table.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::bootstrap::{self, Estimate, REPLICATES, SEED};
use crate::counts::{self, Successes, Threshold};
use crate::describe::deviation;
use crate::exact::{self, PValue, Time};
use crate::runs::{ALGO_ORDER, Run, TASK_ORDER, VARIANT_ORDER, compare_names};
use crate::survival::{self, Median};

/// Epochs whose tests are pooled into a run's final score where it has no final evaluation.
pub const LAST_EPOCHS: usize = 5;
/// The threshold of "episodes to".
pub const TARGET: f64 = 0.9;
/// The level of the claims' verdicts, after Holm's correction.
pub const ALPHA: f64 = 0.05;

/// How a run's final score is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Estimator {
    /// `summary.json`'s final evaluation (`schedule.final_test_episodes` episodes of the last policy).
    FinalEvaluation,
    /// The pooled successes of the last [`LAST_EPOCHS`] epochs' tests.
    LastEpochs,
}

impl Estimator {
    /// The short name the tables print.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::FinalEvaluation => "eval",
            Self::LastEpochs => "last5",
        }
    }

    fn other(self) -> Self {
        match self {
            Self::FinalEvaluation => Self::LastEpochs,
            Self::LastEpochs => Self::FinalEvaluation,
        }
    }
}

/// One finished run's scores and its time to the target.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// The seed.
    pub seed: u64,
    /// The score of the estimator its comparison uses, in [0, 1] (`successes` as a share).
    pub score: f64,
    /// That score as a count.
    pub successes: Successes,
    /// The estimator that gave it.
    pub source: Estimator,
    /// The pooled successes of the last [`LAST_EPOCHS`] tests.
    pub last_epochs: Successes,
    /// The final evaluation, where the run has one at its last epoch.
    pub final_evaluation: Option<Successes>,
    /// Training episodes to [`TARGET`] (the trailing window of tests, in counts), or the budget run without
    /// reaching it.
    pub time: Time,
    /// The commit of the code that created the run (`None` for runs written before provenance).
    pub commit: Option<String>,
    /// The processor that created the run, with its kernel path (`None` before provenance).
    pub processor: Option<String>,
}

impl Score {
    fn by(&self, estimator: Estimator) -> Option<Successes> {
        match estimator {
            Estimator::FinalEvaluation => self.final_evaluation,
            Estimator::LastEpochs => Some(self.last_epochs),
        }
    }
}

/// The finished runs of one cell.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
    /// One score per finished seed, in seed order.
    pub runs: Vec<Score>,
}

impl Cell {
    /// The scores of its runs.
    #[must_use]
    pub fn scores(&self) -> Vec<f64> {
        self.runs.iter().map(|r| r.score).collect()
    }

    fn times(&self) -> Vec<Time> {
        self.runs.iter().map(|r| r.time).collect()
    }
}

/// A finished run's scores, or `None` for an unfinished one (or one whose tests are no counts).
fn score(run: &Run, window: usize) -> Option<Score> {
    run.summary.as_ref().filter(|s| s.finished)?;
    let tests = run.tests.as_ref().filter(|t| !t.is_empty())?;
    let rows = run.rows();
    let last_epochs = Successes::pooled(&tests[tests.len().saturating_sub(LAST_EPOCHS)..])?;
    let time = match counts::first_reaching(tests, window, Threshold::of(TARGET)) {
        Some(i) => Time { episodes: rows[i].episodes, censored: false },
        None => Time { episodes: rows[rows.len() - 1].episodes, censored: true },
    };
    let commit = run.summary.as_ref()?.provenance.first().filter(|p| p.role == "created").map(|p| p.short_commit());
    Some(Score {
        seed: run.id.seed,
        score: last_epochs.rate(),
        successes: last_epochs,
        source: Estimator::LastEpochs,
        last_epochs,
        final_evaluation: run.final_evaluation(),
        time,
        commit,
        processor: run.processor(),
    })
}

/// The estimator a task and algorithm's comparisons use: the final evaluation when every run has one.
fn estimator_of(cells: &[&Cell]) -> Estimator {
    if cells.iter().flat_map(|c| &c.runs).all(|r| r.final_evaluation.is_some()) {
        Estimator::FinalEvaluation
    } else {
        Estimator::LastEpochs
    }
}

/// The cells of the finished runs, in the report's order, every run scored by its task and algorithm's estimator.
#[must_use]
pub fn cells(runs: &[Run], window: usize) -> Vec<Cell> {
    let mut by_key: BTreeMap<(String, String, String), Vec<Score>> = BTreeMap::new();
    for run in runs {
        if let Some(score) = score(run, window) {
            let key = (run.id.task.clone(), run.id.algo.clone(), run.id.variant.clone());
            by_key.entry(key).or_default().push(score);
        }
    }
    let mut cells: Vec<Cell> = by_key
        .into_iter()
        .map(|((task, algo, variant), mut runs)| {
            runs.sort_by_key(|s| s.seed);
            Cell { task, algo, variant, runs }
        })
        .collect();
    cells.sort_by(|a, b| {
        compare_names(&TASK_ORDER, &a.task, &b.task)
            .then_with(|| compare_names(&ALGO_ORDER, &a.algo, &b.algo))
            .then_with(|| compare_names(&VARIANT_ORDER, &a.variant, &b.variant))
    });
    for (task, algo) in pairs(&cells) {
        let group: Vec<&Cell> = cells.iter().filter(|c| c.task == task && c.algo == algo).collect();
        let estimator = estimator_of(&group);
        for cell in cells.iter_mut().filter(|c| c.task == task && c.algo == algo) {
            for run in &mut cell.runs {
                // `estimator_of` chose one every run has.
                let successes = run.by(estimator).unwrap_or(run.last_epochs);
                (run.successes, run.score, run.source) = (successes, successes.rate(), estimator);
            }
        }
    }
    cells
}

/// The (task, algorithm) pairs of `cells`, in order.
fn pairs(cells: &[Cell]) -> Vec<(String, String)> {
    let mut pairs: Vec<(String, String)> = cells.iter().map(|c| (c.task.clone(), c.algo.clone())).collect();
    pairs.dedup();
    pairs
}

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
    /// The Kaplan-Meier median of the episodes to [`TARGET`], with its interval.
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

/// P(X > Y) of two variants of one task and algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct Improvement {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant that may be better.
    pub x: String,
    /// The variant it is compared with.
    pub y: String,
    /// The estimate.
    pub estimate: Estimate,
    /// The exact one-sided Mann-Whitney p-value of X above Y.
    pub p: PValue,
}

/// The spread across seeds of AD+AE's final scores against AD's, for one task and algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct SpreadRatio {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// AD+AE's sample standard deviation over seeds.
    pub std_adae: f64,
    /// AD's.
    pub std_ad: f64,
    /// std(AD+AE) / std(AD) with its interval (infinite where AD's replicates can have no spread).
    pub ratio: Estimate,
}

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

fn processors(runs: &[&Score]) -> Vec<(String, usize)> {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for run in runs {
        *counts.entry(run.processor.clone().unwrap_or_else(|| "unrecorded".into())).or_default() += 1;
    }
    counts.into_iter().collect()
}

fn find<'a>(cells: &'a [Cell], task: &str, algo: &str, variant: &str) -> Option<&'a Cell> {
    cells.iter().find(|c| c.task == task && c.algo == algo && c.variant == variant)
}

fn estimate_cell(cell: &Cell) -> CellEstimates {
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

/// Text of a Kaplan-Meier median with its interval.
#[must_use]
pub fn median_text(m: &Median) -> String {
    let end = |v: f64| if v.is_finite() { crate::table::episodes_text(v) } else { "inf".into() };
    if m.point.is_finite() {
        format!("{} [{}, {}]", end(m.point), end(m.low), end(m.high))
    } else {
        format!("not reached (> {}) [{}, inf]", crate::table::episodes_text(m.longest), end(m.low))
    }
}

fn claim_row(
    claim: Claim,
    x: &Cell,
    y: &Cell,
    spreads: &[SpreadRatio],
    improvements: &[Improvement],
) -> Option<ClaimRow> {
    let (xs, ys) = (x.scores(), y.scores());
    let (measured, p) = match claim {
        Claim::AdAboveVanilla => {
            let i = improvements.iter().find(|i| i.task == x.task && i.algo == x.algo && i.x == x.variant)?;
            let mean = |c: &Cell| estimate_text(&bootstrap::interval(&[c.scores()], bootstrap::mean, REPLICATES, SEED));
            (
                format!(
                    "P(AD > vanilla) = {}; mean AD {} against vanilla {}",
                    estimate_text(&i.estimate),
                    mean(x),
                    mean(y)
                ),
                i.p,
            )
        }
        Claim::AdSoonerThanVanilla | Claim::AeSooner => {
            let (mx, my) = (
                survival::median_interval(&x.times(), REPLICATES, SEED)?,
                survival::median_interval(&y.times(), REPLICATES, SEED)?,
            );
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
        other => other,
    }
}

/// The estimates of `cells`, `window` being the trailing window that decided their times.
#[must_use]
pub fn estimate(cells: &[Cell], window: usize) -> Estimates {
    let with_estimates = cells.iter().map(estimate_cell).collect();
    let other = cells.iter().filter_map(other_estimate).collect();
    let mut improvements = Vec::new();
    let mut spreads = Vec::new();
    for (task, algo) in pairs(cells) {
        // A spread needs two seeds a variant: with one, both deviations are 0 and the ratio says nothing.
        if let (Some(adae), Some(ad)) = (find(cells, &task, &algo, "adae"), find(cells, &task, &algo, "ad"))
            && adae.runs.len() >= 2
            && ad.runs.len() >= 2
        {
            let (x, y) = (adae.scores(), ad.scores());
            spreads.push(SpreadRatio {
                task: task.clone(),
                algo: algo.clone(),
                std_adae: deviation(&x),
                std_ad: deviation(&y),
                ratio: bootstrap::spread(&x, &y, REPLICATES, SEED),
            });
        }
        for (x, y) in [("ad", "vanilla"), ("adae", "ad")] {
            if let (Some(a), Some(b)) = (find(cells, &task, &algo, x), find(cells, &task, &algo, y))
                && let Some(p) = exact::mann_whitney(&a.scores(), &b.scores())
            {
                improvements.push(Improvement {
                    task: task.clone(),
                    algo: algo.clone(),
                    x: x.into(),
                    y: y.into(),
                    estimate: bootstrap::improvement(&[a.scores()], &[b.scores()], REPLICATES, SEED),
                    p,
                });
            }
        }
    }
    let mut claims = Vec::new();
    for claim in Claim::ALL {
        for (task, algo) in pairs(cells) {
            let (x, y) = claim.variants();
            if let (Some(a), Some(b)) = (find(cells, &task, &algo, x), find(cells, &task, &algo, y))
                && let Some(row) = claim_row(claim, a, b, &spreads, &improvements)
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

/// An estimate as `0.95 [0.90, 0.98]` (`inf` for an unbounded end).
#[must_use]
pub fn estimate_text(e: &Estimate) -> String {
    let number = |v: f64| if v.is_finite() { format!("{v:.2}") } else { "inf".into() };
    format!("{} [{}, {}]", number(e.point), number(e.low), number(e.high))
}

/// A p-value as `0.004 (1/252)` where exact and small, else to three decimals.
#[must_use]
pub fn p_text(p: &PValue) -> String {
    let hits = (p.p * p.splits as f64).round() as u64;
    if p.exact && p.splits <= 10_000 {
        format!("{:.3} ({hits}/{})", p.p, p.splits)
    } else if p.exact {
        format!("{:.4}", p.p)
    } else {
        format!("{:.4} (of {} random splits)", p.p, p.splits)
    }
}

/// The scores and estimates as JSON (`scores.json`), for `docs/stats/check_rliable.py` and `cairn_rl.report`.
#[must_use]
pub fn to_json(estimates: &Estimates) -> String {
    serde_json::to_string_pretty(estimates).unwrap_or_else(|_| "{}".into())
}

/// The cells whose runs come from more than one commit.
#[must_use]
pub fn mixed_commits(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .filter(|c| c.runs.windows(2).any(|w| w[0].commit != w[1].commit))
        .map(|c| format!("{} {} {}", c.task, c.algo, c.variant))
        .collect()
}
