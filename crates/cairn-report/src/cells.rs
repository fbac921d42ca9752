//! Grouping runs into cells (task x algorithm x variant, over seeds), the statistics of each cell, and what is
//! missing from the matrix.

use std::collections::{BTreeMap, BTreeSet};

use crate::counts::{self, Successes, Threshold};
use crate::curves::{BandPoint, SeedCurve, band, normalised_area, smooth};
use crate::describe::Spread;
use crate::runs::{ALGO_ORDER, Run, Status, TASK_ORDER, VARIANT_ORDER, compare_ids, compare_names};

/// The success thresholds whose first crossing the report gives.
pub const THRESHOLDS: [f64; 2] = [0.5, 0.9];

/// How far apart the seeds' final values must be for a cell to be drawn seed by seed rather than as a mean.
pub const SPLIT: f64 = 0.5;

/// One cell's key: task, algorithm, variant.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellKey {
    /// The task.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
}

/// A subgoal's success at the end of training, mean over seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SubgoalEnd {
    /// The subgoal's name.
    pub name: String,
    /// Chained-mode success (subgoals given in order), smoothed, at each seed's last epoch, mean over seeds.
    pub chained: Option<f64>,
    /// Direct-mode success (the subgoal given from the reset state), likewise.
    pub direct: Option<f64>,
}

/// The statistics of one cell, over the seeds that have at least one metrics row.
#[derive(Debug, Clone)]
pub struct CellStats {
    /// Which cell.
    pub key: CellKey,
    /// Seeds with data, in order.
    pub seeds: Vec<u64>,
    /// How many of them are finished.
    pub finished: usize,
    /// Seeds whose directory exists but has no metrics row yet.
    pub seeds_without_data: Vec<u64>,
    /// Epochs planned (the largest any run's summary gives).
    pub epochs_planned: Option<u32>,
    /// Epochs done: spread over seeds.
    pub epochs_done: Spread,
    /// The smoothing window its curves used: the report's, the same for every cell.
    pub window: usize,
    /// The smoothed curves aggregated over seeds, epoch by epoch.
    pub band: Vec<BandPoint>,
    /// Each seed's smoothed curve, in seed order.
    pub curves: Vec<SeedCurve>,
    /// Final success (smoothed, at each seed's last epoch): spread over seeds.
    pub final_success: Spread,
    /// Where the seeds' smoothed tests, pooled as counts, first reach each of [`THRESHOLDS`]: `(epoch, mean episodes
    /// of the seeds there)` ([`pooled_reach`]).
    pub reach: [Option<(u32, f64)>; 2],
    /// Normalised area under each seed's raw curve: spread over seeds.
    pub area: Spread,
    /// Per-subgoal success at the end.
    pub subgoals: Vec<SubgoalEnd>,
    /// Training wall time of each seed so far: spread over seeds.
    pub wall_seconds: Spread,
    /// Wall time of each seed's first raw test at or above the last of [`THRESHOLDS`], over the seeds that reached
    /// it (`None` when none did); [`Spread::n`] says how many.
    pub wall_to_target: Option<Spread>,
}

impl CellStats {
    /// Computes a cell's statistics from its runs with `window`-epoch smoothing; `None` when no run has data.
    pub fn compute(key: CellKey, runs: &[&Run], window: usize) -> Option<Self> {
        let mut with_data: Vec<&Run> = runs.iter().copied().filter(|run| !run.rows().is_empty()).collect();
        with_data.sort_by(|a, b| compare_ids(&a.id, &b.id));
        if with_data.is_empty() {
            return None;
        }
        let seeds_without_data =
            runs.iter().filter(|run| run.rows().is_empty()).map(|run| run.id.seed).collect::<Vec<_>>();
        let curves: Vec<SeedCurve> = with_data
            .iter()
            .map(|run| {
                let rows = run.rows();
                let raw: Vec<f64> = rows.iter().map(|row| row.final_success).collect();
                let smoothed = smooth(&raw, window);
                rows.iter().zip(smoothed).map(|(row, value)| (row.epoch, row.episodes, value)).collect()
            })
            .collect();
        // A finished run's final evaluation where it has one, else its smoothed last test.
        let finals: Vec<f64> = with_data
            .iter()
            .zip(&curves)
            .map(|(run, curve)| run.final_evaluation().map_or(curve[curve.len() - 1].2, Successes::rate))
            .collect();
        let areas: Vec<f64> = with_data
            .iter()
            .filter_map(|run| {
                let xs: Vec<f64> = run.rows().iter().map(|row| f64::from(row.epoch)).collect();
                let ys: Vec<f64> = run.rows().iter().map(|row| row.final_success).collect();
                normalised_area(&xs, &ys)
            })
            .collect();
        let walls: Vec<f64> = with_data.iter().map(|run| run.rows()[run.rows().len() - 1].wall_seconds).collect();
        let walls_to_target: Vec<f64> = with_data.iter().filter_map(|run| wall_to(run, THRESHOLDS[1])).collect();
        let epochs: Vec<f64> = with_data.iter().map(|run| f64::from(run.rows()[run.rows().len() - 1].epoch)).collect();
        let band = band(&curves);
        let reach = THRESHOLDS.map(|threshold| pooled_reach(&with_data, window, Threshold::of(threshold)));
        Some(Self {
            key,
            seeds: with_data.iter().map(|run| run.id.seed).collect(),
            finished: with_data.iter().filter(|run| run.status() == Status::Finished).count(),
            seeds_without_data,
            epochs_planned: runs.iter().filter_map(|run| run.epochs_planned()).max(),
            epochs_done: Spread::of(&epochs)?,
            window,
            final_success: Spread::of(&finals)?,
            // Epochs strictly increase (`parse_metrics` sees to it), so every run with data has an area.
            area: Spread::of(&areas)?,
            wall_seconds: Spread::of(&walls)?,
            wall_to_target: Spread::of(&walls_to_target),
            subgoals: subgoal_ends(&with_data, window),
            band,
            curves,
            reach,
        })
    }

    /// Whether the seeds split into outcomes too far apart for a mean to describe (their final smoothed values
    /// span at least [`SPLIT`]): such a cell is drawn seed by seed.
    pub fn split(&self) -> bool {
        self.final_success.n > 1 && self.final_success.max - self.final_success.min >= SPLIT
    }

    /// True when every seed with data is finished and no seed lacks data.
    pub fn complete(&self) -> bool {
        self.finished == self.seeds.len() && self.seeds_without_data.is_empty()
    }
}

/// Where a cell's curve first reaches `threshold`, decided in counts: at each epoch, the trailing windows of
/// `window` tests of every seed that has the epoch are pooled (for seeds of equal test episodes, their mean
/// smoothed share exactly); `(epoch, mean episodes over those seeds)`.
pub fn pooled_reach(runs: &[&Run], window: usize, threshold: Threshold) -> Option<(u32, f64)> {
    let trailing: Vec<(&Run, Vec<Successes>)> =
        runs.iter().filter_map(|run| Some((*run, counts::trailing(run.tests.as_ref()?, window)))).collect();
    let mut epochs: Vec<u32> = runs.iter().flat_map(|run| run.rows().iter().map(|row| row.epoch)).collect();
    epochs.sort_unstable();
    epochs.dedup();
    epochs.into_iter().find_map(|epoch| {
        let at: Vec<(f64, Successes)> = trailing
            .iter()
            .filter_map(|(run, tests)| {
                let i = run.rows().iter().position(|row| row.epoch == epoch)?;
                Some((run.rows()[i].episodes, *tests.get(i)?))
            })
            .collect();
        let pooled = Successes::pooled(&at.iter().map(|a| a.1).collect::<Vec<_>>())?;
        pooled
            .at_least(threshold.numerator, threshold.denominator)
            .then(|| (epoch, at.iter().map(|a| a.0).sum::<f64>() / at.len() as f64))
    })
}

/// The `wall_seconds` of a run's first epoch whose test reached `threshold` (in counts).
fn wall_to(run: &Run, threshold: f64) -> Option<f64> {
    let threshold = Threshold::of(threshold);
    let i = run.tests.as_ref()?.iter().position(|t| t.at_least(threshold.numerator, threshold.denominator))?;
    Some(run.rows()[i].wall_seconds)
}

/// The last smoothed value of a subgoal's success column, or `None` when it has no values.
fn last_smoothed(run: &Run, column: impl Fn(&crate::runs::Row) -> Option<f64>, window: usize) -> Option<f64> {
    let values: Vec<f64> = run.rows().iter().filter_map(column).collect();
    smooth(&values, window).last().copied()
}

fn subgoal_ends(runs: &[&Run], window: usize) -> Vec<SubgoalEnd> {
    let Some(named) = runs.iter().max_by_key(|run| run.metrics.as_ref().map_or(0, |metrics| metrics.subgoals)) else {
        return Vec::new();
    };
    let mean = |values: Vec<f64>| Spread::of(&values).map(|spread| spread.mean);
    named
        .subgoal_names()
        .into_iter()
        .enumerate()
        .map(|(k, name)| {
            let chained = runs
                .iter()
                .filter_map(|run| last_smoothed(run, |row| row.chained.get(k).copied().flatten(), window))
                .collect();
            let direct = runs
                .iter()
                .filter_map(|run| last_smoothed(run, |row| row.direct.get(k).copied().flatten(), window))
                .collect();
            SubgoalEnd { name, chained: mean(chained), direct: mean(direct) }
        })
        .collect()
}

/// Every cell with data, and what the matrix lacks.
#[derive(Debug, Default)]
pub struct Matrix {
    /// The cells with data, in the paper's order (task, algorithm, variant).
    pub cells: Vec<CellStats>,
    /// Tasks, in order.
    pub tasks: Vec<String>,
    /// Algorithms, in order.
    pub algos: Vec<String>,
    /// Variants, in order.
    pub variants: Vec<String>,
    /// Seeds seen in any run.
    pub seeds: Vec<u64>,
    /// Runs expected but without a directory, by cell: every (task, algorithm) pair seen, crossed with every
    /// variant seen and every seed seen on that task (a design may give its tasks different seeds: five on one,
    /// three on another).
    pub missing: Vec<(CellKey, Vec<u64>)>,
}

impl Matrix {
    /// Groups `runs` into cells and computes their statistics.
    pub fn build(runs: &[Run], window: usize) -> Self {
        let mut by_cell: BTreeMap<CellKey, Vec<&Run>> = BTreeMap::new();
        for run in runs {
            let key = CellKey { task: run.id.task.clone(), algo: run.id.algo.clone(), variant: run.id.variant.clone() };
            by_cell.entry(key).or_default().push(run);
        }
        let sorted = |names: BTreeSet<String>, order: &[&str]| {
            let mut names: Vec<String> = names.into_iter().collect();
            names.sort_by(|a, b| compare_names(order, a, b));
            names
        };
        let tasks = sorted(runs.iter().map(|run| run.id.task.clone()).collect(), &TASK_ORDER);
        let algos = sorted(runs.iter().map(|run| run.id.algo.clone()).collect(), &ALGO_ORDER);
        let variants = sorted(runs.iter().map(|run| run.id.variant.clone()).collect(), &VARIANT_ORDER);
        let seeds: Vec<u64> = runs.iter().map(|run| run.id.seed).collect::<BTreeSet<_>>().into_iter().collect();
        let pairs: BTreeSet<(String, String)> =
            runs.iter().map(|run| (run.id.task.clone(), run.id.algo.clone())).collect();
        let mut task_seeds: BTreeMap<&str, BTreeSet<u64>> = BTreeMap::new();
        for run in runs {
            task_seeds.entry(run.id.task.as_str()).or_default().insert(run.id.seed);
        }

        let mut missing = Vec::new();
        for task in &tasks {
            let expected = &task_seeds[task.as_str()];
            for algo in &algos {
                if !pairs.contains(&(task.clone(), algo.clone())) {
                    continue;
                }
                for variant in &variants {
                    let key = CellKey { task: task.clone(), algo: algo.clone(), variant: variant.clone() };
                    let present: BTreeSet<u64> =
                        by_cell.get(&key).map(|runs| runs.iter().map(|run| run.id.seed).collect()).unwrap_or_default();
                    let absent: Vec<u64> = expected.difference(&present).copied().collect();
                    if !absent.is_empty() {
                        missing.push((key, absent));
                    }
                }
            }
        }

        let mut cells: Vec<CellStats> =
            by_cell.into_iter().filter_map(|(key, runs)| CellStats::compute(key, &runs, window)).collect();
        cells.sort_by(|a, b| {
            compare_names(&TASK_ORDER, &a.key.task, &b.key.task)
                .then_with(|| compare_names(&ALGO_ORDER, &a.key.algo, &b.key.algo))
                .then_with(|| compare_names(&VARIANT_ORDER, &a.key.variant, &b.key.variant))
        });
        Self { cells, tasks, algos, variants, seeds, missing }
    }

    /// The cells of one task and algorithm, in variant order.
    pub fn cells_of(&self, task: &str, algo: &str) -> Vec<&CellStats> {
        self.cells.iter().filter(|cell| cell.key.task == task && cell.key.algo == algo).collect()
    }
}
