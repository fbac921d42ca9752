//! The report's interval estimates (`intervals`): each run's final score, each cell's mean and IQM with 95 %
//! bootstrap intervals, the probability that AD beats vanilla and that AD+AE beats AD, the ratio of AD+AE's spread
//! across seeds to AD's (the paper's claim that AE lowers the variance), episodes to 0.9 with runs that never got
//! there censored at their budget, and the scores as JSON for the `rliable` cross-check.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::intervals::{self, Estimate, REPLICATES, Reach, SEED};
use super::runs::{ALGO_ORDER, Run, TASK_ORDER, VARIANT_ORDER, compare_names};
use super::stats::{effective_window, smooth};

/// Epochs the final score averages where a run has no final evaluation.
pub const LAST_EPOCHS: usize = 5;
/// The threshold of "episodes to".
const TARGET: f64 = 0.9;

/// Where a run's final score comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// `summary.json`'s final evaluation (`schedule.final_test_episodes` episodes of the last policy).
    FinalEvaluation,
    /// The mean of the last [`LAST_EPOCHS`] epochs' tests (runs without a final evaluation).
    LastEpochs,
}

/// One run's final score and its episodes to the target.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// The seed.
    pub seed: u64,
    /// The final score in [0, 1].
    pub score: f64,
    /// Where it came from.
    pub source: Source,
    /// Episodes to [`TARGET`] on the smoothed curve, or the budget run without reaching it.
    #[serde(skip)]
    pub reach: Reach,
    /// The commit of the code that created the run (`None` for runs written before provenance).
    pub commit: Option<String>,
}

/// The finished runs of one cell.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Task, algorithm, variant.
    pub task: String,
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
    /// One score per finished seed, in seed order.
    pub runs: Vec<Score>,
}

/// The final score of a finished run, or `None` for an unfinished one (or one without rows).
fn score(run: &Run, window: usize) -> Option<Score> {
    let summary = run.summary.as_ref().filter(|s| s.finished)?;
    let rows = run.rows();
    let last = rows.last()?;
    let (score, source) = match super::cells::final_evaluation(run) {
        Some(evaluation) => (evaluation, Source::FinalEvaluation),
        None => {
            let tail = &rows[rows.len().saturating_sub(LAST_EPOCHS)..];
            (tail.iter().map(|r| r.final_success).sum::<f64>() / tail.len() as f64, Source::LastEpochs)
        }
    };
    let raw: Vec<f64> = rows.iter().map(|r| r.final_success).collect();
    let window = effective_window(window, summary.epochs_planned.max(rows.len()));
    let reach = smooth(&raw, window)
        .iter()
        .position(|&v| v >= TARGET)
        .map_or(Reach::Censored(last.episodes), |i| Reach::At(rows[i].episodes));
    let commit = summary.provenance.first().filter(|p| p.role == "created").map(|p| p.short_commit());
    Some(Score { seed: run.id.seed, score, source, reach, commit })
}

/// The cells of the finished runs, in the report's order.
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
    cells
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

/// Every estimate of the section: each cell's, P(AD > vanilla) and P(AD+AE > AD), and the spread ratio of AD+AE to
/// AD, for each task and algorithm.
#[derive(Debug, Clone, Serialize)]
pub struct Estimates {
    /// Bootstrap replicates of every interval.
    pub replicates: usize,
    /// The cells.
    pub cells: Vec<CellEstimates>,
    /// The comparisons.
    pub improvements: Vec<Improvement>,
    /// The spread ratios.
    pub spreads: Vec<SpreadRatio>,
}

/// The estimates of `cells`.
pub fn estimate(cells: &[Cell]) -> Estimates {
    let with_estimates = cells
        .iter()
        .map(|cell| {
            let strata = [scores(cell)];
            CellEstimates {
                cell: cell.clone(),
                mean: intervals::interval(&strata, intervals::mean, REPLICATES, SEED),
                iqm: intervals::interval(&strata, intervals::iqm, REPLICATES, SEED),
            }
        })
        .collect();
    let mut pairs: Vec<(&str, &str)> = cells.iter().map(|c| (c.task.as_str(), c.algo.as_str())).collect();
    pairs.dedup();
    let mut improvements = Vec::new();
    let mut spreads = Vec::new();
    for (task, algo) in pairs {
        // A spread needs two seeds a variant: with one, both deviations are 0 and the ratio says nothing.
        if let (Some(adae), Some(ad)) = (find(cells, task, algo, "adae"), find(cells, task, algo, "ad"))
            && adae.runs.len() >= 2
            && ad.runs.len() >= 2
        {
            let (x, y) = (scores(adae), scores(ad));
            spreads.push(SpreadRatio {
                task: task.into(),
                algo: algo.into(),
                std_adae: intervals::deviation(&x),
                std_ad: intervals::deviation(&y),
                ratio: intervals::spread(&x, &y, REPLICATES, SEED),
            });
        }
        for (x, y) in [("ad", "vanilla"), ("adae", "ad")] {
            if let (Some(a), Some(b)) = (find(cells, task, algo, x), find(cells, task, algo, y)) {
                improvements.push(Improvement {
                    task: task.into(),
                    algo: algo.into(),
                    x: x.into(),
                    y: y.into(),
                    estimate: intervals::improvement(&[scores(a)], &[scores(b)], REPLICATES, SEED),
                });
            }
        }
    }
    Estimates { replicates: REPLICATES, cells: with_estimates, improvements, spreads }
}

fn scores(cell: &Cell) -> Vec<f64> {
    cell.runs.iter().map(|r| r.score).collect()
}

fn estimate_text(e: &Estimate) -> String {
    let number = |v: f64| if v.is_finite() { format!("{v:.2}") } else { "inf".into() };
    format!("{} [{}, {}]", number(e.point), number(e.low), number(e.high))
}

fn find<'a>(cells: &'a [Cell], task: &str, algo: &str, variant: &str) -> Option<&'a Cell> {
    cells.iter().find(|c| c.task == task && c.algo == algo && c.variant == variant)
}

fn reach_text(reaches: &[Reach]) -> String {
    let each: Vec<String> = reaches
        .iter()
        .map(|r| match r {
            Reach::At(e) => format!("{e:.0}"),
            Reach::Censored(e) => format!(">{e:.0}"),
        })
        .collect();
    match intervals::median_reach(reaches) {
        Some((median, censored)) => format!("{}{median:.0} ({})", if censored { ">" } else { "" }, each.join(", ")),
        None => "-".into(),
    }
}

/// The markdown section of the interval estimates.
pub fn render(estimates: &Estimates) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Intervals over seeds\n");
    let _ = writeln!(
        s,
        "Final score of a run: its final evaluation (`summary.json`, `final_test_episodes` episodes of the last policy) \
         where it has one (source `eval`), else the mean of its last {LAST_EPOCHS} epochs' tests (`last{LAST_EPOCHS}`). \
         Mean and IQM over seeds with 95 % stratified-bootstrap percentile intervals ({REPLICATES} replicates, seed \
         {SEED}); with one seed the interval is the point. Episodes to {TARGET} on the smoothed curve: the median over \
         seeds, runs that never reached it counted at their budget (`>`), and each seed's. Only finished runs count; \
         `commits` are those that created the runs.\n"
    );
    let _ = writeln!(
        s,
        "| task | algo | variant | seeds | source | scores | mean [95 % CI] | IQM [95 % CI] | episodes to {TARGET} | commits |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for e in &estimates.cells {
        let cell = &e.cell;
        let sources: Vec<&str> =
            cell.runs.iter().map(|r| if r.source == Source::FinalEvaluation { "eval" } else { "last5" }).collect();
        let mut commits: Vec<String> =
            cell.runs.iter().map(|r| r.commit.clone().unwrap_or_else(|| "unrecorded".into())).collect();
        commits.dedup();
        let reaches: Vec<Reach> = cell.runs.iter().map(|r| r.reach).collect();
        let values: Vec<String> = cell.runs.iter().map(|r| format!("{:.2}", r.score)).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell.task,
            cell.algo,
            cell.variant,
            cell.runs.len(),
            if sources.iter().all(|&x| x == sources[0]) { sources[0].to_string() } else { sources.join(" / ") },
            values.join(" / "),
            estimate_text(&e.mean),
            estimate_text(&e.iqm),
            reach_text(&reaches),
            commits.join(", "),
        );
    }
    let _ = writeln!(s, "\n### Probability of improvement\n");
    let _ = writeln!(
        s,
        "P(X > Y): the chance that a run of X ends with a higher final score than a run of Y (ties count one half), \
         with its 95 % interval (X's and Y's seeds resampled independently). 0.5 is no difference.\n"
    );
    let _ = writeln!(s, "| task | algo | comparison | P(X > Y) [95 % CI] | seeds (X / Y) |");
    let _ = writeln!(s, "|---|---|---|---|---|");
    for i in &estimates.improvements {
        let seeds = |v: &str| seed_count(estimates, &i.task, &i.algo, v);
        let _ = writeln!(
            s,
            "| {} | {} | {} > {} | {} | {} / {} |",
            i.task,
            i.algo,
            i.x,
            i.y,
            estimate_text(&i.estimate),
            seeds(&i.x),
            seeds(&i.y)
        );
    }
    if !estimates.spreads.is_empty() {
        render_spreads(&mut s, estimates);
    }
    let cells: Vec<Cell> = estimates.cells.iter().map(|c| c.cell.clone()).collect();
    let mixed = mixed_commits(&cells);
    if !mixed.is_empty() {
        let _ = writeln!(
            s,
            "\n**Mixed code versions**: these cells' runs were created by different commits (or some before \
             provenance was recorded): {}.",
            mixed.join(", ")
        );
    }
    s
}

/// The finished seeds of one cell (0 where it has none).
fn seed_count(estimates: &Estimates, task: &str, algo: &str, variant: &str) -> usize {
    estimates
        .cells
        .iter()
        .find(|c| c.cell.task == task && c.cell.algo == algo && c.cell.variant == variant)
        .map_or(0, |c| c.cell.runs.len())
}

/// The subsection of the spread ratios.
fn render_spreads(s: &mut String, estimates: &Estimates) {
    let _ = writeln!(s, "\n### Spread across seeds: AD+AE against AD\n");
    let _ = writeln!(
        s,
        "The paper's claim that adaptive exploration lowers the variance, read across seeds: the sample standard \
         deviation (n − 1) of AD+AE's final scores over its seeds divided by AD's, with its 95 % interval (each \
         variant's seeds resampled independently; a replicate in which AD's seeds are one seed drawn every time has \
         no spread, so its ratio is infinite, and the interval's high end is `inf` when more than 2.5 % of them do: \
         with three seeds 1 in 9). Below 1 is a narrower spread with AD+AE; an interval holding 1 is no evidence \
         either way.\n"
    );
    let _ = writeln!(s, "| task | algo | std AD+AE | std AD | std ratio AD+AE / AD [95 % CI] | seeds (AD+AE / AD) |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for spread in &estimates.spreads {
        let seeds = |v: &str| seed_count(estimates, &spread.task, &spread.algo, v);
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {:.3} | {} | {} / {} |",
            spread.task,
            spread.algo,
            spread.std_adae,
            spread.std_ad,
            estimate_text(&spread.ratio),
            seeds("adae"),
            seeds("ad")
        );
    }
}

/// The cells whose runs come from more than one commit.
pub fn mixed_commits(cells: &[Cell]) -> Vec<String> {
    cells
        .iter()
        .filter(|c| c.runs.windows(2).any(|w| w[0].commit != w[1].commit))
        .map(|c| format!("{} {} {}", c.task, c.algo, c.variant))
        .collect()
}

/// The scores and estimates as JSON (`scores.json`), for `docs/stats/check_rliable.py`.
pub fn to_json(estimates: &Estimates) -> String {
    serde_json::to_string_pretty(estimates).unwrap_or_else(|_| "{}".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(variant: &str, scores: &[f64]) -> Cell {
        Cell {
            task: "chest-pick".into(),
            algo: "ddpg".into(),
            variant: variant.into(),
            runs: scores
                .iter()
                .enumerate()
                .map(|(i, &score)| Score {
                    seed: 11 * (i as u64 + 1),
                    score,
                    source: Source::LastEpochs,
                    reach: if score >= 0.9 { Reach::At(1000.0) } else { Reach::Censored(27200.0) },
                    commit: None,
                })
                .collect(),
        }
    }

    #[test]
    fn the_section_gives_intervals_and_improvements() {
        let cells = vec![cell("vanilla", &[0.0, 0.0, 0.0]), cell("ad", &[0.97, 0.97, 0.93]), cell("adae", &[0.9, 1.0])];
        let text = render(&estimate(&cells));
        assert!(text.contains("| chest-pick | ddpg | ad | 3 | last5 | 0.97 / 0.97 / 0.93 | 0.96 ["), "{text}");
        assert!(
            text.contains("| chest-pick | ddpg | vanilla | 3 | last5 | 0.00 / 0.00 / 0.00 | 0.00 [0.00, 0.00]"),
            "{text}"
        );
        assert!(text.contains("| chest-pick | ddpg | ad > vanilla | 1.00 [1.00, 1.00] | 3 / 3 |"), "{text}");
        assert!(text.contains(">27200 (>27200, >27200, >27200)"), "{text}");
        // Two AD+AE seeds against three of AD: a spread ratio whose high end is unbounded.
        assert!(text.contains("### Spread across seeds: AD+AE against AD"), "{text}");
        let row = text.lines().find(|l| l.starts_with("| chest-pick | ddpg | 0.")).expect("a spread row");
        assert!(row.starts_with("| chest-pick | ddpg | 0.071 | 0.023 | 3.06 ["), "{row}");
        assert!(row.ends_with(", inf] | 2 / 3 |"), "{row}");
        let one_seed = vec![cell("ad", &[0.97]), cell("adae", &[0.9])];
        assert!(estimate(&one_seed).spreads.is_empty(), "one seed a variant has no spread to compare");
        assert!(mixed_commits(&cells).is_empty());
    }
}
