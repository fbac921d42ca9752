//! Exact tests for comparisons of a few seeds, and Holm's correction over a family of them.
//!
//! With five seeds a variant, a bootstrap interval of P(X > Y) collapses to `1.00 [1.00, 1.00]` whenever every run
//! of X beats every run of Y, which says nothing about how unlikely that is by chance. The exact one-sided
//! Mann-Whitney test does: under the null hypothesis that X's and Y's runs come from one distribution, every split
//! of the pooled runs into groups of X's and Y's sizes is equally likely, and the p-value is the share of splits
//! whose statistic is at least the observed one (1 / 252 for five runs against five, all X above all Y; 1 / 20 for
//! three against three). The statistic is the sum over pairs (x, y) of a pairwise score in {1, 0, -1}:
//! - [`mann_whitney`]: `x > y` scores 1, a tie 0 (so ties count one half in U = (S + nm) / 2);
//! - [`gehan`]: Gehan's generalisation to right-censored times (a run that never reached the threshold within its
//!   budget): 1 where x reached it sooner than y certainly did, -1 where later, 0 where the order is unknown;
//! - [`deviation_test`]: the same on absolute deviations from each group's mean (a rank test of spread).
//!
//! The splits are enumerated when there are at most [`EXACT_SPLITS`] of them, else drawn at random (seeded) and the
//! p-value is then a Monte-Carlo estimate ([`PValue::exact`] says which). A leaf: it imports nothing of the crate.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// The most splits enumerated exactly (C(20, 10) = 184,756 is well below it).
pub const EXACT_SPLITS: u64 = 2_000_000;
/// Random splits drawn where there are more.
const RANDOM_SPLITS: usize = 200_000;
/// The seed of those draws.
const SEED: u64 = 1979;

/// A one-sided p-value and how it was computed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PValue {
    /// P(statistic >= observed) under the null.
    pub p: f64,
    /// The observed statistic, the sum of pairwise scores.
    pub statistic: i64,
    /// The splits counted.
    pub splits: u64,
    /// Whether every split was enumerated (else a Monte-Carlo estimate over random splits).
    pub exact: bool,
}

/// The number of ways to choose `k` of `n`, saturating.
#[must_use]
pub fn choose(n: u64, k: u64) -> u64 {
    let k = k.min(n - k.min(n));
    (0..k).fold(1u64, |acc, i| acc.saturating_mul(n - i) / (i + 1))
}

/// The exact (or Monte-Carlo) one-sided permutation p-value of `sum over (x, y) of score(x, y)` being at least its
/// observed value. `None` when either group is empty.
pub fn permutation<T: Copy>(x: &[T], y: &[T], score: impl Fn(T, T) -> i64) -> Option<PValue> {
    if x.is_empty() || y.is_empty() {
        return None;
    }
    let pooled: Vec<T> = x.iter().chain(y).copied().collect();
    let n = pooled.len();
    // The pairwise scores of the pooled runs, once: score[i][j] for i in X, j in Y of a split.
    let table: Vec<Vec<i64>> = pooled.iter().map(|&a| pooled.iter().map(|&b| score(a, b)).collect()).collect();
    let statistic_of = |in_x: &[bool]| -> i64 {
        let mut s = 0;
        for i in (0..n).filter(|&i| in_x[i]) {
            for j in (0..n).filter(|&j| !in_x[j]) {
                s += table[i][j];
            }
        }
        s
    };
    let observed: Vec<bool> = (0..n).map(|i| i < x.len()).collect();
    let statistic = statistic_of(&observed);
    let total = choose(n as u64, x.len() as u64);
    if total <= EXACT_SPLITS {
        let mut at_least = 0u64;
        let mut chosen: Vec<usize> = (0..x.len()).collect();
        let mut in_x = vec![false; n];
        loop {
            in_x.iter_mut().for_each(|b| *b = false);
            chosen.iter().for_each(|&i| in_x[i] = true);
            if statistic_of(&in_x) >= statistic {
                at_least += 1;
            }
            if !next_combination(&mut chosen, n) {
                break;
            }
        }
        return Some(PValue { p: at_least as f64 / total as f64, statistic, splits: total, exact: true });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(SEED);
    let mut order: Vec<usize> = (0..n).collect();
    let mut in_x = vec![false; n];
    let mut at_least = 1u64; // the observed split itself, so the estimate is never 0
    for _ in 0..RANDOM_SPLITS {
        order.shuffle(&mut rng);
        in_x.iter_mut().for_each(|b| *b = false);
        order[..x.len()].iter().for_each(|&i| in_x[i] = true);
        if statistic_of(&in_x) >= statistic {
            at_least += 1;
        }
    }
    let splits = RANDOM_SPLITS as u64 + 1;
    Some(PValue { p: at_least as f64 / splits as f64, statistic, splits, exact: false })
}

/// Advances `chosen` (strictly increasing indices below `n`) to the next combination in lexicographic order;
/// false after the last.
fn next_combination(chosen: &mut [usize], n: usize) -> bool {
    let k = chosen.len();
    for i in (0..k).rev() {
        if chosen[i] < n - k + i {
            chosen[i] += 1;
            for j in i + 1..k {
                chosen[j] = chosen[j - 1] + 1;
            }
            return true;
        }
    }
    false
}

fn sign(ordering: std::cmp::Ordering) -> i64 {
    match ordering {
        std::cmp::Ordering::Greater => 1,
        std::cmp::Ordering::Equal => 0,
        std::cmp::Ordering::Less => -1,
    }
}

/// The exact one-sided Mann-Whitney test that X's scores are higher than Y's (ties count one half).
#[must_use]
pub fn mann_whitney(x: &[f64], y: &[f64]) -> Option<PValue> {
    permutation(x, y, |a: f64, b: f64| sign(a.total_cmp(&b)))
}

/// A time to a threshold: reached after `episodes`, or not reached within a budget of `episodes` (censored).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Time {
    /// Training episodes: when it was reached, or the budget.
    pub episodes: f64,
    /// Whether it was never reached (right-censored at `episodes`).
    pub censored: bool,
}

/// Gehan's pairwise score of "x reached the threshold sooner than y": 1 when certainly sooner, -1 when certainly
/// later, 0 when tied or unknown (both censored; or one censored before the other's time).
#[must_use]
pub fn sooner(x: Time, y: Time) -> i64 {
    match (x.censored, y.censored) {
        (false, false) => sign(y.episodes.total_cmp(&x.episodes)),
        // y never reached it by its budget: x, reached by then, was sooner.
        (false, true) => i64::from(x.episodes <= y.episodes),
        (true, false) => -i64::from(y.episodes <= x.episodes),
        (true, true) => 0,
    }
}

/// The exact one-sided Gehan test that X reaches the threshold sooner than Y.
#[must_use]
pub fn gehan(x: &[Time], y: &[Time]) -> Option<PValue> {
    permutation(x, y, sooner)
}

/// The one-sided test that X's scores spread less than Y's: the permutation test of the Mann-Whitney statistic
/// "X's absolute deviation is smaller" on each run's absolute deviation from its own group's mean (Levene's
/// centring, ranked). Exact over the splits of the deviations; as a test of spread it is approximate, because the
/// centres are estimated from the same few runs. `None` when either group has fewer than two runs.
#[must_use]
pub fn deviation_test(x: &[f64], y: &[f64]) -> Option<PValue> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let centre = |v: &[f64]| {
        let m = v.iter().sum::<f64>() / v.len() as f64;
        v.iter().map(|s| (s - m).abs()).collect::<Vec<f64>>()
    };
    // Round away float noise so that equal deviations tie.
    let round = |v: Vec<f64>| v.into_iter().map(|d| (d * 1e9).round() / 1e9).collect::<Vec<f64>>();
    let (dx, dy) = (round(centre(x)), round(centre(y)));
    permutation(&dx, &dy, |a: f64, b: f64| sign(b.total_cmp(&a)))
}

/// Holm's step-down adjustment of a family of p-values: sorted ascending, the i-th (from 0) becomes
/// `max over j <= i of min(1, (m - j) p_j)`. Returned in the input's order.
#[must_use]
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adjusted = vec![0.0; m];
    let mut running: f64 = 0.0;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn all_above_is_one_split_in_c_n_k() {
        let five = mann_whitney(&[0.9, 0.95, 0.97, 0.93, 1.0], &[0.0, 0.0, 0.1, 0.0, 0.2]).unwrap();
        assert!(close(five.p, 1.0 / 252.0) && five.exact && five.splits == 252, "{five:?}");
        let three = mann_whitney(&[0.9, 0.95, 0.97], &[0.0, 0.1, 0.2]).unwrap();
        assert!(close(three.p, 0.05), "{three:?}");
        // The other way round, every split is at least as large: p = 1.
        assert!(close(mann_whitney(&[0.0, 0.1, 0.2], &[0.9, 0.95, 0.97]).unwrap().p, 1.0));
        assert!(mann_whitney(&[], &[0.1]).is_none());
    }

    #[test]
    fn ties_count_one_half_and_all_ties_give_one() {
        // Every run tied: every split has statistic 0, so p = 1.
        let tied = mann_whitney(&[0.0, 0.0, 0.0], &[0.0, 0.0, 0.0]).unwrap();
        assert!(close(tied.p, 1.0) && tied.statistic == 0, "{tied:?}");
        // A tie at the boundary: x = (1, 0.5), y = (0.5, 0): statistic 1 + 1 + 0 + 1 = 3 of the pairs' 4.
        let one = mann_whitney(&[1.0, 0.5], &[0.5, 0.0]).unwrap();
        assert_eq!(one.statistic, 3);
        // Splits of {1, 0.5, 0.5, 0}: {1, .5} 3 (twice), {1, 0} 0, {.5, .5} 0, {.5, 0} -3 (twice): 2 of 6 >= 3.
        assert!(close(one.p, 2.0 / 6.0), "{one:?}");
    }

    #[test]
    fn the_permutation_p_value_matches_a_brute_force_count() {
        let x = [0.3, 0.8, 0.5, 0.9];
        let y = [0.2, 0.6, 0.1];
        let got = mann_whitney(&x, &y).unwrap();
        // Brute force over every 4-subset of the 7 pooled values.
        let pooled: Vec<f64> = x.iter().chain(&y).copied().collect();
        let u = |xs: &[f64], ys: &[f64]| -> i64 {
            xs.iter().map(|a| ys.iter().map(|b| sign(a.total_cmp(b))).sum::<i64>()).sum()
        };
        let observed = u(&x, &y);
        let (mut hits, mut total) = (0, 0);
        for mask in 0u32..(1 << 7) {
            if mask.count_ones() != 4 {
                continue;
            }
            let xs: Vec<f64> = (0..7).filter(|i| mask & (1 << i) != 0).map(|i| pooled[i]).collect();
            let ys: Vec<f64> = (0..7).filter(|i| mask & (1 << i) == 0).map(|i| pooled[i]).collect();
            total += 1;
            hits += i64::from(u(&xs, &ys) >= observed);
        }
        assert_eq!(got.splits, total);
        assert!(close(got.p, hits as f64 / total as f64), "{got:?} against {hits} / {total}");
    }

    #[test]
    fn large_groups_fall_back_to_seeded_random_splits() {
        let x: Vec<f64> = (0..15).map(|i| 0.5 + f64::from(i) / 30.0).collect();
        let y: Vec<f64> = (0..15).map(|i| f64::from(i) / 30.0).collect();
        let p = mann_whitney(&x, &y).unwrap();
        assert!(!p.exact && p.p < 1e-3, "{p:?}");
        assert_eq!(mann_whitney(&x, &y).unwrap(), p, "seeded");
        assert_eq!(choose(30, 15), 155_117_520);
        assert_eq!(choose(10, 5), 252);
        assert_eq!(choose(3, 0), 1);
    }

    #[test]
    fn gehan_orders_censored_times_only_where_the_order_is_known() {
        let at = |e: f64| Time { episodes: e, censored: false };
        let never = |e: f64| Time { episodes: e, censored: true };
        assert_eq!(sooner(at(1000.0), at(2000.0)), 1);
        assert_eq!(sooner(at(2000.0), at(2000.0)), 0);
        assert_eq!(sooner(at(2000.0), never(6400.0)), 1);
        assert_eq!(sooner(never(6400.0), at(2000.0)), -1);
        assert_eq!(sooner(never(3000.0), at(5000.0)), 0, "censored before the other's time: unknown");
        assert_eq!(sooner(never(6400.0), never(6400.0)), 0);
        // Three reached against three never: as strong as all above, 1 / 20.
        let p = gehan(&[at(1000.0), at(2000.0), at(1500.0)], &[never(6400.0); 3]).unwrap();
        assert!(close(p.p, 0.05), "{p:?}");
    }

    #[test]
    fn the_deviation_test_finds_the_narrower_group() {
        let narrow = [0.90, 0.91, 0.92, 0.93, 0.94];
        let wide = [0.0, 0.45, 1.0, 0.2, 0.8];
        assert!((deviation_test(&narrow, &wide).unwrap().p - 1.0 / 252.0).abs() < 1e-12);
        assert!(deviation_test(&wide, &narrow).unwrap().p > 0.5);
        assert!(deviation_test(&[0.9], &wide).is_none());
    }

    #[test]
    fn holm_multiplies_the_smallest_by_the_family_and_keeps_the_order() {
        let adjusted = holm(&[0.01, 0.04, 0.03, 0.5]);
        let expected = [0.04, 0.09, 0.09, 0.5];
        assert!(adjusted.iter().zip(expected).all(|(a, b)| close(*a, b)), "{adjusted:?}");
        assert_eq!(holm(&[]), Vec::<f64>::new());
        assert_eq!(holm(&[0.7, 0.9]), vec![1.0, 1.0]);
    }
}
