//! Which episodes of a cycle are demonstrated.

use serde::{Deserialize, Serialize};

use crate::DemoError;

/// The demonstrator's settings. Every field has a default (the paper's or the reference implementation's), and a
/// TOML table may give any subset of them; unknown keys are errors.
///
/// ```
/// use cairn_demo::DemonstratorConfig;
/// let config = DemonstratorConfig::default();
/// assert_eq!((config.eta, config.episodes_per_cycle), (0.75, 16));
/// assert_eq!(config.demonstrated_per_cycle(), 12);
/// assert!(!config.is_demonstrated(3) && config.is_demonstrated(4) && config.is_demonstrated(15));
///
/// let err = DemonstratorConfig::from_toml_str("eta = 1.5").unwrap_err();
/// assert!(err.to_string().contains("`eta` = 1.5"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DemonstratorConfig {
    /// Fraction of the episodes of each cycle that are demonstrated, in `[0, 1]`; `round(eta * episodes_per_cycle)`
    /// episodes, the last ones of the cycle, are. Default `0.75`: the paper's eta (12 of 16 in the reference).
    pub eta: f64,
    /// Episodes in one cycle, at least 1. Default `16`: the reference collects 16 episodes per cycle (50 cycles an
    /// epoch).
    pub episodes_per_cycle: usize,
}

impl Default for DemonstratorConfig {
    fn default() -> Self {
        Self { eta: 0.75, episodes_per_cycle: 16 }
    }
}

impl DemonstratorConfig {
    /// Parses a configuration from TOML (any subset of the keys) and validates it.
    ///
    /// # Errors
    /// [`DemoError::Parse`] naming an unknown key or a value of the wrong type, or an error of
    /// [`DemonstratorConfig::validate`].
    pub fn from_toml_str(text: &str) -> Result<Self, DemoError> {
        let config: Self = toml::from_str(text).map_err(|e| DemoError::from_toml(text, "<demonstrator config>", &e))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks the ranges of the fields.
    ///
    /// # Errors
    /// [`DemoError::InvalidConfig`] naming `eta` (not a number in `[0, 1]`) or `episodes_per_cycle` (0).
    pub fn validate(&self) -> Result<(), DemoError> {
        if !(0.0..=1.0).contains(&self.eta) {
            return Err(DemoError::InvalidConfig {
                key: "eta",
                value: self.eta.to_string(),
                allowed: "a number in [0, 1]",
            });
        }
        if self.episodes_per_cycle == 0 {
            return Err(DemoError::InvalidConfig {
                key: "episodes_per_cycle",
                value: "0".into(),
                allowed: "an integer of at least 1",
            });
        }
        Ok(())
    }

    /// Number of demonstrated episodes per cycle: `round(eta * episodes_per_cycle)` (an out-of-range `eta` is
    /// clamped to `[0, 1]`, NaN counts as 0).
    #[must_use]
    pub fn demonstrated_per_cycle(&self) -> usize {
        let n = self.episodes_per_cycle;
        let eta = if self.eta.is_nan() { 0.0 } else { self.eta.clamp(0.0, 1.0) };
        // `as` saturates, and the product is within [0, n].
        ((eta * n as f64).round() as usize).min(n)
    }

    /// Whether episode `episode_index_in_cycle` is demonstrated: the last [`demonstrated_per_cycle`] episodes of the
    /// cycle are, as in the reference (eta 0.75, 16 episodes: episodes 4 to 15). An index of `episodes_per_cycle` or
    /// more is taken modulo `episodes_per_cycle`, so a running episode counter works too.
    ///
    /// [`demonstrated_per_cycle`]: DemonstratorConfig::demonstrated_per_cycle
    #[must_use]
    pub fn is_demonstrated(&self, episode_index_in_cycle: usize) -> bool {
        let n = self.episodes_per_cycle.max(1);
        episode_index_in_cycle % n >= n - self.demonstrated_per_cycle().min(n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(eta: f64, n: usize) -> usize {
        let c = DemonstratorConfig { eta, episodes_per_cycle: n };
        (0..n).filter(|&i| c.is_demonstrated(i)).count()
    }

    #[test]
    fn the_reference_demonstrates_the_last_twelve_of_sixteen() {
        let c = DemonstratorConfig::default();
        let demonstrated: Vec<usize> = (0..16).filter(|&i| c.is_demonstrated(i)).collect();
        assert_eq!(demonstrated, (4..16).collect::<Vec<_>>());
        assert!(c.is_demonstrated(16 + 4) && !c.is_demonstrated(16 + 3));
    }

    #[test]
    fn extremes_and_rounding() {
        assert_eq!(count(0.0, 16), 0);
        assert_eq!(count(1.0, 16), 16);
        assert_eq!(count(0.75, 16), 12);
        assert_eq!(count(0.5, 3), 2); // round half away from zero: 1.5 -> 2
        assert_eq!(count(0.1, 4), 0);
        assert_eq!(count(1.0, 1), 1);
        assert_eq!(count(0.0, 1), 0);
        // Unvalidated values never panic.
        assert_eq!(count(f64::NAN, 4), 0);
        assert_eq!(count(7.0, 4), 4);
        let zero = DemonstratorConfig { eta: 1.0, episodes_per_cycle: 0 };
        assert_eq!(zero.demonstrated_per_cycle(), 0);
        assert!(!zero.is_demonstrated(3));
    }

    #[test]
    fn validation_names_the_key() {
        for eta in [-0.1, 1.01, f64::NAN, f64::INFINITY] {
            let e = DemonstratorConfig { eta, episodes_per_cycle: 16 }.validate().unwrap_err();
            assert!(e.to_string().starts_with("`eta` = "), "{e}");
        }
        let e = DemonstratorConfig { eta: 0.5, episodes_per_cycle: 0 }.validate().unwrap_err();
        assert_eq!(e.to_string(), "`episodes_per_cycle` = 0 is out of range: an integer of at least 1");
    }

    #[test]
    fn toml_takes_a_subset_and_rejects_unknown_keys() {
        assert_eq!(DemonstratorConfig::from_toml_str("").unwrap(), DemonstratorConfig::default());
        let c = DemonstratorConfig::from_toml_str("episodes_per_cycle = 8").unwrap();
        assert_eq!((c.eta, c.episodes_per_cycle), (0.75, 8));
        let e = DemonstratorConfig::from_toml_str("etta = 0.5").unwrap_err().to_string();
        assert!(e.contains("etta"), "{e}");
        let e = DemonstratorConfig::from_toml_str("episodes_per_cycle = 0").unwrap_err().to_string();
        assert!(e.contains("episodes_per_cycle"), "{e}");
        let text = toml::to_string(&DemonstratorConfig::default()).unwrap();
        assert_eq!(DemonstratorConfig::from_toml_str(&text).unwrap(), DemonstratorConfig::default());
    }
}
