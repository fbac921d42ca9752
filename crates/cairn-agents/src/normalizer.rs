//! Running mean and standard deviation of network inputs.

use serde::{Deserialize, Serialize};

/// Running statistics of a vector input, updated from whole episodes, used to standardise and clip the input.
///
/// As in the reference: `(x - mean) / max(std, eps)` clipped to `[-clip, clip]`, statistics accumulated over every
/// value seen (sums in `f64`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    sum: Vec<f64>,
    sum_squares: Vec<f64>,
    count: u64,
    mean: Vec<f32>,
    inverse_std: Vec<f32>,
    /// Clip range of normalised values (reference: 5).
    pub clip: f32,
    /// Lower bound of the standard deviation (reference: 0.01).
    pub epsilon: f32,
}

impl Normalizer {
    /// A normaliser of `dim` entries: mean 0 and std 1 until updated.
    #[must_use]
    pub fn new(dim: usize, clip: f32, epsilon: f32) -> Self {
        Self {
            sum: vec![0.0; dim],
            sum_squares: vec![0.0; dim],
            count: 0,
            mean: vec![0.0; dim],
            inverse_std: vec![1.0; dim],
            clip,
            epsilon,
        }
    }

    /// Number of entries.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Rows seen so far.
    #[must_use]
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The current mean.
    #[must_use]
    pub fn mean(&self) -> &[f32] {
        &self.mean
    }

    /// The current standard deviation (after the `epsilon` floor).
    #[must_use]
    pub fn std(&self) -> Vec<f32> {
        self.inverse_std.iter().map(|s| 1.0 / s).collect()
    }

    /// Adds rows (`values.len()` a multiple of `dim`) to the statistics.
    pub fn update(&mut self, values: &[f32]) {
        let dim = self.dim();
        if dim == 0 {
            return;
        }
        for row in values.chunks_exact(dim) {
            for ((s, q), &v) in self.sum.iter_mut().zip(&mut self.sum_squares).zip(row) {
                *s += f64::from(v);
                *q += f64::from(v) * f64::from(v);
            }
            self.count += 1;
        }
        if self.count == 0 {
            return;
        }
        let n = self.count as f64;
        for i in 0..dim {
            let mean = self.sum[i] / n;
            let var = (self.sum_squares[i] / n - mean * mean).max(0.0);
            self.mean[i] = mean as f32;
            self.inverse_std[i] = 1.0 / (var.sqrt() as f32).max(self.epsilon);
        }
    }

    /// Writes the normalised rows of `values` into `out`, row `r` at `out[r * stride + offset ..]`.
    pub(crate) fn normalize_into(&self, values: &[f32], out: &mut [f32], stride: usize, offset: usize) {
        let dim = self.dim();
        if dim == 0 {
            return;
        }
        for (r, row) in values.chunks_exact(dim).enumerate() {
            let dst = &mut out[r * stride + offset..r * stride + offset + dim];
            for (((d, &v), &m), &s) in dst.iter_mut().zip(row).zip(&self.mean).zip(&self.inverse_std) {
                *d = ((v - m) * s).clamp(-self.clip, self.clip);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn statistics_match_a_direct_computation(rows in proptest::collection::vec(proptest::collection::vec(-10.0f32..10.0, 3), 2..60)) {
            let mut n = Normalizer::new(3, 5.0, 0.01);
            let (a, b) = rows.split_at(rows.len() / 2);
            n.update(&a.concat());
            n.update(&b.concat());
            for i in 0..3 {
                let xs: Vec<f64> = rows.iter().map(|r| f64::from(r[i])).collect();
                let mean = xs.iter().sum::<f64>() / xs.len() as f64;
                let std = (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64).sqrt().max(0.01);
                prop_assert!((f64::from(n.mean()[i]) - mean).abs() < 1e-3);
                prop_assert!((f64::from(n.std()[i]) - std).abs() < 1e-3 * std.max(1.0));
            }
        }
    }

    #[test]
    fn normalised_values_are_standardised_and_clipped() {
        let mut n = Normalizer::new(1, 5.0, 0.01);
        n.update(&[1.0, 3.0]);
        let mut out = [0.0; 3];
        n.normalize_into(&[2.0, 3.0, 1000.0], &mut out, 1, 0);
        assert_eq!(out, [0.0, 1.0, 5.0]);
    }
}
