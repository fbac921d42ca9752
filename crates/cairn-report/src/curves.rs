//! Curves: smoothing, areas, thresholds and bands over seeds, on plain numbers so they can be tested on hand-made
//! ones. Thresholds are not decided here but on counts (`counts`).
//!
//! Definitions (also printed in `report.md`):
//! - smoothing: trailing moving average over the last `window` epochs (fewer at the start), so a smoothed value never
//!   uses a later test; window 1 is no smoothing;
//! - area under the curve: trapezoid rule on (epoch, raw success), divided by the epoch range, so it is the mean
//!   success over the run, in [0, 1].

use crate::describe::Spread;

/// Trailing moving average: `out[i]` is the mean of `values[i + 1 - window ..= i]` (from 0 near the start).
/// A window of 0 is taken as 1.
pub fn smooth(values: &[f64], window: usize) -> Vec<f64> {
    let window = window.max(1);
    (0..values.len())
        .map(|i| {
            let recent = &values[(i + 1).saturating_sub(window)..=i];
            let count = recent.len() as f64;
            recent.iter().sum::<f64>() / count
        })
        .collect()
}

/// Area under the piecewise-linear curve through `(xs[i], ys[i])` (trapezoid rule), divided by the x range: the
/// curve's mean value. One point gives its value; no points, or x not increasing, give `None`.
pub fn normalised_area(xs: &[f64], ys: &[f64]) -> Option<f64> {
    if xs.len() != ys.len() || xs.is_empty() {
        return None;
    }
    if xs.len() == 1 {
        return Some(ys[0]);
    }
    if xs.windows(2).any(|pair| pair[1] <= pair[0]) {
        return None;
    }
    let area: f64 = xs.windows(2).zip(ys.windows(2)).map(|(x, y)| (x[1] - x[0]) * (y[0] + y[1]) / 2.0).sum();
    Some(area / (xs[xs.len() - 1] - xs[0]))
}

/// One epoch of a curve aggregated over seeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Epoch.
    pub epoch: u32,
    /// Mean over the seeds of their `episodes` at this epoch.
    pub episodes: f64,
    /// Mean over seeds.
    pub mean: f64,
    /// Minimum over seeds.
    pub min: f64,
    /// Maximum over seeds.
    pub max: f64,
    /// The 95 % stratified-bootstrap interval of the mean over seeds (the point itself for one seed).
    pub low: f64,
    /// Its upper end.
    pub high: f64,
    /// How many seeds have this epoch.
    pub n: usize,
}

/// Bootstrap replicates of a band's interval at each epoch (a tenth of the tables', enough for a drawn band).
pub const BAND_REPLICATES: usize = crate::bootstrap::REPLICATES / 10;

/// One seed's curve: `(epoch, episodes, value)` in increasing epoch order.
pub type SeedCurve = Vec<(u32, f64, f64)>;

/// Aggregates seed curves epoch by epoch over the seeds that have reached that epoch (so a run still going
/// contributes to the epochs it has done).
pub fn band(curves: &[SeedCurve]) -> Vec<BandPoint> {
    let mut epochs: Vec<u32> = curves.iter().flatten().map(|point| point.0).collect();
    epochs.sort_unstable();
    epochs.dedup();
    epochs
        .into_iter()
        .map(|epoch| {
            let points: Vec<(f64, f64)> = curves
                .iter()
                .filter_map(|curve| curve.iter().find(|point| point.0 == epoch).map(|point| (point.1, point.2)))
                .collect();
            let values: Vec<f64> = points.iter().map(|point| point.1).collect();
            let episodes: Vec<f64> = points.iter().map(|point| point.0).collect();
            // `values` is not empty: the epoch came from one of the curves.
            let spread = Spread::of(&values).unwrap();
            let interval =
                crate::bootstrap::interval(&[values], crate::bootstrap::mean, BAND_REPLICATES, crate::bootstrap::SEED);
            BandPoint {
                epoch,
                episodes: Spread::of(&episodes).unwrap().mean,
                mean: spread.mean,
                min: spread.min,
                max: spread.max,
                low: interval.low,
                high: interval.high,
                n: spread.n,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn smoothing_is_a_trailing_window_shorter_at_the_start() {
        let out = smooth(&[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 5);
        let expected = [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0];
        assert!(out.iter().zip(expected).all(|(a, b)| close(*a, b)), "{out:?}");
        assert_eq!(smooth(&[0.3, 0.9, 0.1], 1), vec![0.3, 0.9, 0.1]);
        assert_eq!(smooth(&[0.3, 0.9], 0), vec![0.3, 0.9]);
        assert!(smooth(&[], 5).is_empty());
        // A step from 0 to 1 takes `window` points to come through fully.
        let step = smooth(&[0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0], 5);
        assert!(close(step[4], 0.6) && close(step[6], 1.0), "{step:?}");
    }

    #[test]
    fn area_is_the_mean_of_the_piecewise_linear_curve() {
        // A ramp from 0 to 1 over epochs 1..=5: half the box.
        assert!(close(normalised_area(&[1.0, 2.0, 3.0, 4.0, 5.0], &[0.0, 0.25, 0.5, 0.75, 1.0]).unwrap(), 0.5));
        // Constant curves give their value.
        assert!(close(normalised_area(&[1.0, 2.0, 3.0], &[0.8, 0.8, 0.8]).unwrap(), 0.8));
        // Uneven spacing: 0 on [1, 2], then 0 -> 1 on [2, 4]: area 1, range 3.
        assert!(close(normalised_area(&[1.0, 2.0, 4.0], &[0.0, 0.0, 1.0]).unwrap(), 1.0 / 3.0));
        assert_eq!(normalised_area(&[3.0], &[0.4]), Some(0.4));
        assert_eq!(normalised_area(&[], &[]), None);
        assert_eq!(normalised_area(&[1.0, 1.0], &[0.0, 1.0]), None);
        assert_eq!(normalised_area(&[1.0, 2.0], &[0.0]), None);
    }

    #[test]
    fn bands_use_the_seeds_present_at_each_epoch() {
        let a: SeedCurve = vec![(1, 800.0, 0.2), (2, 1600.0, 0.6), (3, 2400.0, 1.0)];
        let b: SeedCurve = vec![(1, 800.0, 0.4), (2, 1600.0, 0.8)];
        let points = band(&[a, b]);
        assert_eq!(points.len(), 3);
        assert!(close(points[0].mean, 0.3) && points[0].min == 0.2 && points[0].max == 0.4 && points[0].n == 2);
        assert!(points[0].low >= 0.2 && points[0].low <= 0.3 && points[0].high >= 0.3 && points[0].high <= 0.4);
        assert_eq!((points[2].low, points[2].high), (1.0, 1.0), "one seed: the interval is the point");
        assert!(close(points[1].mean, 0.7));
        assert_eq!((points[2].mean, points[2].n), (1.0, 1));
        assert!(band(&[]).is_empty());
    }
}
