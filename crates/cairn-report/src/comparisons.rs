//! The comparisons of two variants of a task and algorithm: the probability of improvement with its exact p-value,
//! and the ratio of AD+AE's spread across seeds to AD's.

use serde::Serialize;

use crate::bootstrap::{self, Estimate, REPLICATES, SEED};
use crate::describe::deviation;
use crate::exact::{self, PValue};
use crate::scores::{Cell, find, pairs};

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

/// P(AD > vanilla) and P(AD+AE > AD) for every task and algorithm with both cells, and the spread ratio of AD+AE to
/// AD where each has two seeds or more.
pub fn compare(cells: &[Cell]) -> (Vec<Improvement>, Vec<SpreadRatio>) {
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
    (improvements, spreads)
}
