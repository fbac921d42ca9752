//! Time to a threshold as survival: the Kaplan-Meier estimate over runs that reached it and runs censored at their
//! own budget, its median, and a bootstrap interval of the median.
//!
//! A plain median over runs, counting a run that never reached the threshold at its budget, ranks such runs by their
//! budgets: two cells with other budgets then compare by their budgets, not by their runs. The product-limit
//! estimate uses a censored run only while it is known not to have reached the threshold. The median is the first
//! time at which the estimated share still below the threshold falls to one half or under; where it never does, the
//! median is not reached, and is only known to lie beyond the largest time observed. Ties of a reach and a censoring
//! at one time count the reach first (the usual convention).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::exact::Time;

/// One step of the Kaplan-Meier curve: at `episodes`, the estimated share of runs that have not yet reached the
/// threshold falls to `surviving`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Step {
    /// The time of the step.
    pub episodes: f64,
    /// The share still below the threshold after it.
    pub surviving: f64,
}

/// The product-limit estimate: one step per distinct time at which some run reached the threshold.
#[must_use]
pub fn kaplan_meier(times: &[Time]) -> Vec<Step> {
    let mut sorted = times.to_vec();
    // Reaches before censorings at the same time.
    sorted.sort_by(|a, b| a.episodes.total_cmp(&b.episodes).then(a.censored.cmp(&b.censored)));
    let mut at_risk = sorted.len();
    let mut surviving = 1.0;
    let mut steps = Vec::new();
    let mut i = 0;
    while i < sorted.len() {
        let t = sorted[i].episodes;
        let same: Vec<&Time> = sorted[i..].iter().take_while(|x| x.episodes == t).collect();
        let reached = same.iter().filter(|x| !x.censored).count();
        if reached > 0 {
            surviving *= 1.0 - reached as f64 / at_risk as f64;
            steps.push(Step { episodes: t, surviving });
        }
        at_risk -= same.len();
        i += same.len();
    }
    steps
}

/// The Kaplan-Meier median: the first time at which the share still below the threshold is at most one half, or
/// infinity when it never falls that far (the median is not reached).
#[must_use]
pub fn median(times: &[Time]) -> f64 {
    // A float tolerance, so that 1 - 1/2 counts as one half.
    kaplan_meier(times).iter().find(|step| step.surviving <= 0.5 + 1e-12).map_or(f64::INFINITY, |step| step.episodes)
}

/// A median with its 95 % bootstrap percentile interval (runs resampled with replacement); infinite ends where the
/// median is not reached.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Median {
    /// The median of the runs themselves.
    pub point: f64,
    /// The 2.5th percentile over replicates.
    pub low: f64,
    /// The 97.5th percentile.
    pub high: f64,
    /// The largest time observed (a median that is not reached lies beyond it).
    pub longest: f64,
}

/// [`median`] with its interval over `replicates` resamples drawn from `seed`. `None` for no runs.
#[must_use]
pub fn median_interval(times: &[Time], replicates: usize, seed: u64) -> Option<Median> {
    if times.is_empty() {
        return None;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut values: Vec<f64> = (0..replicates.max(1))
        .map(|_| {
            let resample: Vec<Time> = (0..times.len()).map(|_| times[rng.random_range(0..times.len())]).collect();
            median(&resample)
        })
        .collect();
    values.sort_by(f64::total_cmp);
    // Lower-percentile order statistics (no interpolation, which is undefined next to an infinite replicate).
    let at = |q: f64| values[((q * (values.len() - 1) as f64).round() as usize).min(values.len() - 1)];
    let longest = times.iter().map(|t| t.episodes).fold(0.0, f64::max);
    Some(Median { point: median(times), low: at(0.025), high: at(0.975), longest })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(e: f64) -> Time {
        Time { episodes: e, censored: false }
    }

    fn never(e: f64) -> Time {
        Time { episodes: e, censored: true }
    }

    #[test]
    fn without_censoring_it_is_the_empirical_curve() {
        let steps = kaplan_meier(&[at(3.0), at(1.0), at(2.0), at(2.0)]);
        assert_eq!(
            steps,
            vec![
                Step { episodes: 1.0, surviving: 0.75 },
                Step { episodes: 2.0, surviving: 0.25 },
                Step { episodes: 3.0, surviving: 0.0 }
            ]
        );
        assert_eq!(median(&[at(1.0), at(2.0), at(3.0)]), 2.0);
        // An even count: the first time the curve reaches one half.
        assert_eq!(median(&[at(1.0), at(2.0), at(3.0), at(4.0)]), 2.0);
    }

    #[test]
    fn a_censored_run_leaves_the_risk_set_without_a_step() {
        // 4 runs: reached at 1, censored at 2, reached at 3 and 4. S(1) = 3/4; at 3, 2 at risk: S = 3/8; at 4, 0.
        let steps = kaplan_meier(&[at(1.0), never(2.0), at(3.0), at(4.0)]);
        assert_eq!(steps.len(), 3);
        assert!((steps[1].surviving - 0.375).abs() < 1e-12, "{steps:?}");
        assert_eq!(median(&[at(1.0), never(2.0), at(3.0), at(4.0)]), 3.0);
    }

    #[test]
    fn budgets_do_not_rank_runs_that_never_reached_it() {
        // Two cells that differ only in their budgets: the same median, where a plain median counting budgets
        // would give 6,400 against 27,200.
        let short = [at(1000.0), never(6400.0), never(6400.0)];
        let long = [at(1000.0), never(27_200.0), never(27_200.0)];
        assert_eq!(median(&short), f64::INFINITY);
        assert_eq!(median(&long), f64::INFINITY);
        let half = [at(1000.0), at(2000.0), never(6400.0), never(6400.0)];
        assert_eq!(median(&half), 2000.0);
    }

    #[test]
    fn the_interval_holds_the_median_and_is_unbounded_when_it_may_not_be_reached() {
        let times = [at(2560.0), at(3200.0), at(2880.0), at(1600.0), at(2240.0)];
        let m = median_interval(&times, 4000, 7).unwrap();
        assert_eq!(m.point, 2560.0);
        assert!(m.low <= m.point && m.point <= m.high && m.high.is_finite(), "{m:?}");
        let some_never = [at(1000.0), never(6400.0), at(3000.0), never(6400.0), at(2000.0)];
        let m = median_interval(&some_never, 4000, 7).unwrap();
        assert_eq!((m.point, m.high, m.longest), (3000.0, f64::INFINITY, 6400.0));
        assert!(median_interval(&[], 10, 1).is_none());
    }
}
