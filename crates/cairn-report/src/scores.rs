//! Each finished run's scores and its time to the target, grouped into cells, one estimator per task and
//! algorithm; and the texts of estimates that every table prints.
//!
//! **One estimator per comparison.** A run's final score is either its final evaluation (`summary.json`, 100
//! episodes of the last policy) or the pooled successes of its last [`LAST_EPOCHS`] tests. Within one task and
//! algorithm every run is scored the same way: by its final evaluation when every finished run of every variant
//! there has one, else by its last epochs; the other estimator is given in a second table.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::bootstrap::Estimate;
use crate::counts::{self, Successes, Threshold};
use crate::exact::{PValue, Time};
use crate::runs::{ALGO_ORDER, Run, TASK_ORDER, VARIANT_ORDER, compare_names};
use crate::survival::Median;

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

    /// The estimator a comparison by this one leaves out.
    #[must_use]
    pub fn other(self) -> Self {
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
    /// The run's score by `estimator`, where it has one.
    #[must_use]
    pub fn by(&self, estimator: Estimator) -> Option<Successes> {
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

    pub(crate) fn times(&self) -> Vec<Time> {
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
pub(crate) fn pairs(cells: &[Cell]) -> Vec<(String, String)> {
    let mut pairs: Vec<(String, String)> = cells.iter().map(|c| (c.task.clone(), c.algo.clone())).collect();
    pairs.dedup();
    pairs
}

pub(crate) fn processors(runs: &[&Score]) -> Vec<(String, usize)> {
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for run in runs {
        *counts.entry(run.processor.clone().unwrap_or_else(|| "unrecorded".into())).or_default() += 1;
    }
    counts.into_iter().collect()
}

pub(crate) fn find<'a>(cells: &'a [Cell], task: &str, algo: &str, variant: &str) -> Option<&'a Cell> {
    cells.iter().find(|c| c.task == task && c.algo == algo && c.variant == variant)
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

/// The cells whose runs come from more than one commit.
#[must_use]
pub fn mixed_commits(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .filter(|c| c.runs.windows(2).any(|w| w[0].commit != w[1].commit))
        .map(|c| format!("{} {} {}", c.task, c.algo, c.variant))
        .collect()
}
