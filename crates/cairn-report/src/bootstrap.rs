//! Interval estimates across seeds, as Agarwal et al. (NeurIPS 2021, "Deep RL at the edge of the statistical
//! precipice") recommend and their `rliable` library computes: the interquartile mean (IQM) and the mean of final
//! scores with 95 % stratified-bootstrap percentile intervals, the probability of improvement with its interval,
//! and performance profiles; and, beyond `rliable`, the ratio of two variants' spreads across seeds with its
//! interval. Scores come in strata, one per task, each a list of runs (seeds).
//!
//! Definitions, matching `rliable` 1.2 (checked by `docs/stats/check_rliable.py`, output in `docs/statistics.md`):
//! - IQM: `scipy.stats.trim_mean(all scores, 0.25)`: sort, drop `floor(0.25 n)` scores at each end, take the mean;
//! - stratified bootstrap: each replicate resamples every stratum's runs with replacement, keeping its size; the
//!   interval is the 2.5th and 97.5th percentiles of the statistic over the replicates;
//! - probability of improvement P(X > Y): per task, the Mann-Whitney statistic (the share of pairs (x, y) of runs
//!   with x > y, ties counting one half), averaged over tasks; its replicates resample X and Y independently;
//! - performance profile: the share of all runs whose score is above `tau`, for `tau` from 0 to 1.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::describe::deviation;

/// Bootstrap replicates by default (`rliable`'s default is 50,000; 10,000 keeps a report to seconds and moves
/// an interval's end by about 0.005 on these scores).
pub const REPLICATES: usize = 10_000;
/// The seed of the report's bootstrap, so a report is the same every time it is drawn.
pub const SEED: u64 = 2021;

/// A point estimate with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// The statistic on the scores themselves.
    pub point: f64,
    /// The 2.5th percentile over bootstrap replicates.
    pub low: f64,
    /// The 97.5th percentile.
    pub high: f64,
}

/// The interquartile mean of every score of every stratum.
#[must_use]
pub fn iqm(strata: &[Vec<f64>]) -> f64 {
    let mut all: Vec<f64> = strata.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    let cut = (all.len() as f64 * 0.25).floor() as usize;
    let kept = &all[cut..all.len() - cut];
    kept.iter().sum::<f64>() / kept.len() as f64
}

/// The mean over strata of each stratum's mean (`rliable`'s `aggregate_mean`).
#[must_use]
pub fn mean(strata: &[Vec<f64>]) -> f64 {
    strata.iter().map(|s| s.iter().sum::<f64>() / s.len() as f64).sum::<f64>() / strata.len() as f64
}

/// P(X > Y): per stratum, the share of pairs with x > y (ties one half), averaged over strata.
#[must_use]
pub fn probability_of_improvement(x: &[Vec<f64>], y: &[Vec<f64>]) -> f64 {
    let per_task = x.iter().zip(y).map(|(xs, ys)| {
        let wins: f64 = xs
            .iter()
            .flat_map(|a| {
                ys.iter().map(move |b| {
                    if a > b {
                        1.0
                    } else if a == b {
                        0.5
                    } else {
                        0.0
                    }
                })
            })
            .sum();
        wins / (xs.len() * ys.len()) as f64
    });
    per_task.sum::<f64>() / x.len() as f64
}

/// The share of all runs whose score is above `tau`.
#[must_use]
pub fn above(strata: &[Vec<f64>], tau: f64) -> f64 {
    let all: Vec<f64> = strata.iter().flatten().copied().collect();
    all.iter().filter(|&&s| s > tau).count() as f64 / all.len() as f64
}

/// One stratified resample of `strata`.
fn resample(strata: &[Vec<f64>], rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    strata.iter().map(|s| (0..s.len()).map(|_| s[rng.random_range(0..s.len())]).collect()).collect()
}

/// The `q`-th quantile of sorted `values` with linear interpolation (numpy's default).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let at = q * (sorted.len() - 1) as f64;
    let (below, above) = (at.floor() as usize, at.ceil() as usize);
    if sorted[above] == sorted[below] || sorted[above].is_infinite() {
        // Equal ends, or an infinite one (a spread ratio), where interpolating would give NaN.
        return if at > below as f64 { sorted[above] } else { sorted[below] };
    }
    sorted[below] + (sorted[above] - sorted[below]) * (at - below as f64)
}

fn estimate(point: f64, mut replicates: Vec<f64>) -> Estimate {
    replicates.sort_by(f64::total_cmp);
    Estimate { point, low: quantile(&replicates, 0.025), high: quantile(&replicates, 0.975) }
}

/// `statistic` on `strata` with its 95 % stratified-bootstrap interval over `replicates` replicates drawn from
/// `seed`. Every stratum must hold at least one score.
pub fn interval(strata: &[Vec<f64>], statistic: impl Fn(&[Vec<f64>]) -> f64, replicates: usize, seed: u64) -> Estimate {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let values = (0..replicates).map(|_| statistic(&resample(strata, &mut rng))).collect();
    estimate(statistic(strata), values)
}

/// P(X > Y) with its 95 % interval, X's and Y's runs resampled independently within each stratum.
pub fn improvement(x: &[Vec<f64>], y: &[Vec<f64>], replicates: usize, seed: u64) -> Estimate {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let values =
        (0..replicates).map(|_| probability_of_improvement(&resample(x, &mut rng), &resample(y, &mut rng))).collect();
    estimate(probability_of_improvement(x, y), values)
}

/// Below this a standard deviation is no spread (rounding of equal scores).
const NO_SPREAD: f64 = 1e-9;

/// `std(x) / std(y)`: infinite where `y` has no spread and `x` has, 1 where neither has.
#[must_use]
pub fn spread_ratio(x: &[f64], y: &[f64]) -> f64 {
    let (sx, sy) = (deviation(x), deviation(y));
    match (sx > NO_SPREAD, sy > NO_SPREAD) {
        (_, true) => sx / sy,
        (true, false) => f64::INFINITY,
        (false, false) => 1.0,
    }
}

/// [`spread_ratio`] across seeds with its 95 % interval, X's and Y's runs resampled independently. A replicate that
/// draws one of Y's runs every time has no spread in Y, so its ratio is infinite: the interval's high end is infinite
/// when that happens in more than 2.5 % of the replicates (with three runs, 1 in 9; with five, 1 in 625).
pub fn spread(x: &[f64], y: &[f64], replicates: usize, seed: u64) -> Estimate {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (xs, ys) = ([x.to_vec()], [y.to_vec()]);
    let values =
        (0..replicates).map(|_| spread_ratio(&resample(&xs, &mut rng)[0], &resample(&ys, &mut rng)[0])).collect();
    estimate(spread_ratio(x, y), values)
}

/// A performance profile: for each `tau`, the share of runs above it with its 95 % interval.
pub fn profile(strata: &[Vec<f64>], taus: &[f64], replicates: usize, seed: u64) -> Vec<(f64, Estimate)> {
    taus.iter().map(|&tau| (tau, interval(strata, |s| above(s, tau), replicates, seed))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_trims_a_quarter_at_each_end_as_scipy_does() {
        // n = 3: floor(0.75) = 0 trimmed, the plain mean.
        assert!((iqm(&[vec![0.0, 0.3, 0.9]]) - 0.4).abs() < 1e-12);
        // n = 5: one trimmed at each end.
        assert!((iqm(&[vec![0.0, 1.0, 0.2, 0.4, 0.6]]) - 0.4).abs() < 1e-12);
        // Across strata, the scores are pooled: 8 scores, 2 trimmed at each end.
        let pooled = iqm(&[vec![0.0, 0.1, 0.2, 0.3], vec![0.4, 0.5, 0.6, 0.7]]);
        assert!((pooled - 0.35).abs() < 1e-12, "{pooled}");
    }

    #[test]
    fn probability_of_improvement_counts_pairs_and_ties_half() {
        assert_eq!(probability_of_improvement(&[vec![1.0, 1.0]], &[vec![0.0, 0.0]]), 1.0);
        assert_eq!(probability_of_improvement(&[vec![0.5]], &[vec![0.5]]), 0.5);
        // (0.9 > 0.1, 0.9 > 0.5, 0.4 > 0.1, 0.4 < 0.5): 3 of 4; a second task of ties: 0.5; mean 0.625.
        let p = probability_of_improvement(&[vec![0.9, 0.4], vec![1.0]], &[vec![0.1, 0.5], vec![1.0]]);
        assert!((p - 0.625).abs() < 1e-12, "{p}");
    }

    #[test]
    fn intervals_contain_the_point_and_collapse_on_identical_scores() {
        let same = interval(&[vec![0.9; 5]], iqm, 2000, 1);
        assert_eq!((same.low, same.point, same.high), (0.9, 0.9, 0.9));
        let spread = interval(&[vec![0.0, 0.2, 0.5, 0.8, 1.0]], mean, 5000, 1);
        assert!(spread.low < spread.point && spread.point < spread.high, "{spread:?}");
        assert!(spread.low >= 0.0 && spread.high <= 1.0);
        // The same seed gives the same interval.
        assert_eq!(interval(&[vec![0.0, 0.2, 0.5, 0.8, 1.0]], mean, 5000, 1), spread);
        let all_better = improvement(&[vec![0.9, 1.0]], &[vec![0.0, 0.1]], 1000, 3);
        assert_eq!((all_better.low, all_better.point, all_better.high), (1.0, 1.0, 1.0));
    }

    #[test]
    fn the_spread_ratio_is_a_ratio_of_sample_deviations_and_unbounded_on_three_seeds() {
        assert!((spread_ratio(&[0.0, 2.0], &[0.0, 1.0]) - 2.0).abs() < 1e-12);
        assert_eq!(spread_ratio(&[0.1, 0.2], &[0.5, 0.5]), f64::INFINITY);
        assert_eq!(spread_ratio(&[0.1, 0.2], &[0.93, 0.93, 0.93]), f64::INFINITY, "rounding is no spread");
        assert_eq!(spread_ratio(&[0.5, 0.5], &[0.5, 0.5]), 1.0);
        // Three runs of Y: 1 replicate in 9 draws one of them three times, so the high end is infinite.
        let three = spread(&[0.89, 0.92, 0.84], &[0.93, 0.93, 0.92], 4000, 5);
        assert_eq!(three.high, f64::INFINITY, "{three:?}");
        // Five runs each: 1 in 625, so the interval is finite, and holds the point.
        let five = spread(&[0.89, 0.92, 0.84, 0.96, 0.76], &[0.93, 0.93, 0.92, 0.79, 0.96], 4000, 5);
        assert!(five.high.is_finite() && five.low < five.point && five.point < five.high, "{five:?}");
        // A clearly wider X: the whole interval above 1.
        let wider = spread(&[0.0, 0.5, 1.0, 0.2, 0.8], &[0.90, 0.91, 0.92, 0.93, 0.94], 4000, 5);
        assert!(wider.low > 1.0, "{wider:?}");
    }

    #[test]
    fn profiles_fall_from_one_to_zero() {
        let points = profile(&[vec![0.0, 0.5, 1.0]], &[0.0, 0.25, 0.75, 1.0], 500, 2);
        let shares: Vec<f64> = points.iter().map(|(_, e)| e.point).collect();
        assert_eq!(shares, [2.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0, 0.0]);
    }
}
