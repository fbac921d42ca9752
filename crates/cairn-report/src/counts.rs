//! Successes as integer counts out of test episodes, so that a threshold or a tie is decided exactly.
//!
//! `metrics.csv` stores a test's success as a float (29 of 30 episodes is `0.96666664`): averaging two of them in
//! floats can land a hair below a threshold they meet exactly (29/30 and 25/30 average to 0.9, summed in float32
//! to 0.89999997), and two runs with the same share of successes can compare unequal. Here a success is a count
//! out of episodes, recovered from the float and the run's `schedule.test_episodes`, and every comparison is a
//! comparison of integers. A leaf: it imports nothing of the crate.

use std::cmp::Ordering;

/// `successes` out of `episodes` (episodes > 0, successes <= episodes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
pub struct Successes {
    /// Episodes that succeeded.
    pub successes: u64,
    /// Episodes tested.
    pub episodes: u64,
}

/// How far (in counts) a stored rate times its episodes may be from a whole number: float32's rounding of k / n
/// for n up to 10,000 is far below it.
const WHOLE: f64 = 1e-3;

impl Successes {
    /// `successes` out of `episodes`; `None` when `episodes` is 0 or `successes` exceeds it.
    #[must_use]
    pub fn new(successes: u64, episodes: u64) -> Option<Self> {
        (episodes > 0 && successes <= episodes).then_some(Self { successes, episodes })
    }

    /// The count behind a stored `rate` of `episodes` test episodes; `None` when `rate * episodes` is not a whole
    /// number in `0..=episodes` (the rate was not measured on that many episodes).
    #[must_use]
    pub fn from_rate(rate: f64, episodes: u64) -> Option<Self> {
        let count = rate * episodes as f64;
        let whole = count.round();
        ((count - whole).abs() < WHOLE && whole >= 0.0).then(|| Self::new(whole as u64, episodes)).flatten()
    }

    /// The share of successes (for printing and for statistics on rates; never for deciding a threshold).
    #[must_use]
    pub fn rate(self) -> f64 {
        self.successes as f64 / self.episodes as f64
    }

    /// Whether the share is at or above `numerator / denominator`, decided in integers.
    #[must_use]
    pub fn at_least(self, numerator: u64, denominator: u64) -> bool {
        u128::from(self.successes) * u128::from(denominator) >= u128::from(numerator) * u128::from(self.episodes)
    }

    /// The sum of several tests: their successes out of their episodes together.
    #[must_use]
    pub fn pooled(tests: &[Self]) -> Option<Self> {
        let successes = tests.iter().map(|t| t.successes).sum();
        let episodes = tests.iter().map(|t| t.episodes).sum();
        Self::new(successes, episodes)
    }
}

impl PartialOrd for Successes {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Ordered by share, exactly (cross-multiplied); equal shares of different sizes (1 / 2 and 2 / 4) are
/// [`Ordering::Equal`], a tie, though the two values differ as structs.
impl Ord for Successes {
    fn cmp(&self, other: &Self) -> Ordering {
        (u128::from(self.successes) * u128::from(other.episodes))
            .cmp(&(u128::from(other.successes) * u128::from(self.episodes)))
    }
}

/// A threshold as a fraction, so `0.9` is exactly nine tenths.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Threshold {
    /// Numerator.
    pub numerator: u64,
    /// Denominator.
    pub denominator: u64,
}

impl Threshold {
    /// The fraction nearest `value` with denominator 1,000 (the report's thresholds are 0.5 and 0.9).
    #[must_use]
    pub fn of(value: f64) -> Self {
        Self { numerator: (value.clamp(0.0, 1.0) * 1000.0).round() as u64, denominator: 1000 }
    }

    /// As a float, for printing.
    #[must_use]
    pub fn value(self) -> f64 {
        self.numerator as f64 / self.denominator as f64
    }
}

/// The trailing windows of `tests`: element `i` pools tests `i + 1 - window ..= i` (fewer at the start). A
/// window of 0 is taken as 1.
#[must_use]
pub fn trailing(tests: &[Successes], window: usize) -> Vec<Successes> {
    let window = window.max(1);
    (0..tests.len())
        .map(|i| {
            let recent = &tests[(i + 1).saturating_sub(window)..=i];
            // Every test has episodes > 0, so the pool has too.
            Successes::pooled(recent).unwrap()
        })
        .collect()
}

/// The first index whose trailing window of `window` tests reaches `threshold`, decided in integers.
#[must_use]
pub fn first_reaching(tests: &[Successes], window: usize, threshold: Threshold) -> Option<usize> {
    trailing(tests, window).iter().position(|t| t.at_least(threshold.numerator, threshold.denominator))
}

/// The number of test episodes behind every rate of `rates`: `hint` (a run's `schedule.test_episodes`) when every
/// rate is a whole count of it, else the smallest count in 1..=10,000 that makes every rate whole; `None` when
/// none does.
#[must_use]
pub fn episodes_behind(rates: &[f64], hint: Option<u64>) -> Option<u64> {
    let fits = |n: u64| rates.iter().all(|&rate| Successes::from_rate(rate, n).is_some());
    hint.filter(|&n| n > 0 && fits(n)).or_else(|| (1..=10_000).find(|&n| fits(n)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn of(k: u64, n: u64) -> Successes {
        Successes::new(k, n).unwrap()
    }

    #[test]
    fn the_float_tie_of_the_audit_is_a_tie_in_counts() {
        // 29/30 and 25/30 as metrics.csv stores them (float32), read as f64 and averaged: just below 0.9.
        let (a, b) = (f64::from(29.0f32 / 30.0), f64::from(25.0f32 / 30.0));
        assert!((a + b) / 2.0 < 0.9, "the float mean misses the threshold");
        let (a, b) = (Successes::from_rate(a, 30).unwrap(), Successes::from_rate(b, 30).unwrap());
        assert_eq!((a, b), (of(29, 30), of(25, 30)));
        let pooled = Successes::pooled(&[a, b]).unwrap();
        assert_eq!(pooled, of(54, 60));
        let ninety = Threshold::of(0.9);
        assert!(pooled.at_least(ninety.numerator, ninety.denominator));
        assert_eq!(first_reaching(&[of(0, 30), a, b], 2, ninety), Some(2));
        assert_eq!(first_reaching(&[of(0, 30), a, b], 1, ninety), Some(1));
        assert_eq!(first_reaching(&[of(0, 30), b], 1, ninety), None);
    }

    #[test]
    fn equal_shares_tie_and_order_is_exact() {
        assert_eq!(of(1, 2).cmp(&of(2, 4)), Ordering::Equal);
        assert!(of(29, 30) > of(28, 30));
        assert!(of(97, 100) > of(29, 30));
        // Two last-5 means that are one share, summed in different float orders, still tie.
        let x = Successes::pooled(&[of(28, 30), of(29, 30), of(30, 30), of(29, 30), of(29, 30)]).unwrap();
        let y = Successes::pooled(&[of(30, 30), of(28, 30), of(29, 30), of(29, 30), of(29, 30)]).unwrap();
        assert_eq!(x.cmp(&y), Ordering::Equal);
    }

    #[test]
    fn a_rate_that_is_no_count_of_its_episodes_is_refused() {
        assert_eq!(Successes::from_rate(0.5, 30), Some(of(15, 30)));
        assert_eq!(Successes::from_rate(0.51, 30), None);
        assert_eq!(Successes::from_rate(1.2, 10), None);
        assert_eq!(Successes::from_rate(-0.1, 10), None);
        assert_eq!(Successes::new(3, 0), None);
        assert_eq!(episodes_behind(&[0.96666664, 0.5, 0.1], Some(30)), Some(30));
        assert_eq!(episodes_behind(&[0.25, 0.5], Some(30)), Some(4), "the hint does not fit: the smallest that does");
        assert_eq!(episodes_behind(&[0.25, 0.5], None), Some(4));
        assert_eq!(episodes_behind(&[], Some(30)), Some(30));
    }

    #[test]
    fn trailing_windows_pool_counts_and_are_shorter_at_the_start() {
        let tests = [of(0, 30), of(15, 30), of(30, 30)];
        assert_eq!(trailing(&tests, 2), vec![of(0, 30), of(15, 60), of(45, 60)]);
        assert_eq!(trailing(&tests, 0), tests.to_vec());
        assert!(trailing(&[], 3).is_empty());
        assert_eq!(Threshold::of(0.9), Threshold { numerator: 900, denominator: 1000 });
    }
}
