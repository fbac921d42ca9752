//! Describing a sample: its size, mean, sample standard deviation and range. A leaf: it imports nothing of the
//! crate.

/// Mean, spread and range of a sample.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Spread {
    /// Sample size.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation (divisor n - 1); `None` for a single value.
    pub std: Option<f64>,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// Describes `values`; `None` when empty.
    #[must_use]
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std =
            (values.len() > 1).then(|| (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
        let min = values.iter().copied().fold(f64::INFINITY, f64::min);
        let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Some(Self { n: values.len(), mean, std, min, max })
    }
}

/// The sample standard deviation (divisor n - 1) of `values`, as the report's tables give it; 0 for fewer than two.
#[must_use]
pub fn deviation(values: &[f64]) -> f64 {
    Spread::of(values).and_then(|spread| spread.std).unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-12
    }

    #[test]
    fn spread_uses_the_sample_standard_deviation() {
        let spread = Spread::of(&[0.2, 0.4, 0.6]).unwrap();
        assert!(close(spread.mean, 0.4));
        assert!(close(spread.std.unwrap(), 0.2));
        assert_eq!((spread.min, spread.max, spread.n), (0.2, 0.6, 3));
        let one = Spread::of(&[0.7]).unwrap();
        assert_eq!((one.mean, one.std), (0.7, None));
        assert!(Spread::of(&[]).is_none());
        assert!((deviation(&[0.0, 1.0]) - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(deviation(&[0.7]), 0.0);
    }
}
