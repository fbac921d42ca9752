//! The buffer's configuration: capacity and relabelling strategy, with the reference's defaults.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::HerError;

/// Which state of the same episode a relabelled goal is taken from, for a transition `t` of an episode of `T`
/// transitions (states `s_0 ..= s_T`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GoalStrategy {
    /// The achieved goal of a state uniform in `t+1 ..= T` (Andrychowicz et al. 2017; the reference's choice).
    #[default]
    Future,
    /// The achieved goal of the last state `s_T`.
    Final,
    /// The achieved goal of a state uniform in `1 ..= T`, before or after `t`.
    Episode,
    /// Never relabel: every transition keeps its original goal.
    None,
}

impl GoalStrategy {
    /// The index of the state whose achieved goal replaces the goal of transition `t` (of `len` transitions), drawn
    /// from `rng`; `None` for [`GoalStrategy::None`]. `t < len` is required.
    pub(crate) fn relabel_source(self, t: usize, len: usize, rng: &mut (impl rand::Rng + ?Sized)) -> Option<usize> {
        match self {
            Self::Future => Some(rng.random_range(t + 1..=len)),
            Self::Final => Some(len),
            Self::Episode => Some(rng.random_range(1..=len)),
            Self::None => None,
        }
    }

    pub(crate) const fn code(self) -> u8 {
        match self {
            Self::Future => 0,
            Self::Final => 1,
            Self::Episode => 2,
            Self::None => 3,
        }
    }

    pub(crate) const fn from_code(code: u8) -> Option<Self> {
        match code {
            0 => Some(Self::Future),
            1 => Some(Self::Final),
            2 => Some(Self::Episode),
            3 => Some(Self::None),
            _ => None,
        }
    }
}

impl fmt::Display for GoalStrategy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Future => "future",
            Self::Final => "final",
            Self::Episode => "episode",
            Self::None => "none",
        })
    }
}

/// Largest capacity accepted: step indices are stored as `u32`.
pub const MAX_CAPACITY: usize = u32::MAX as usize;

/// Every setting of a [`crate::ReplayBuffer`], with the reference implementation's defaults.
///
/// Missing keys take their defaults; unknown keys are errors.
///
/// ```
/// use cairn_her::{GoalStrategy, HerConfig};
/// let config: HerConfig = serde_json::from_str(r#"{ "k": 8, "strategy": "final" }"#).unwrap();
/// assert_eq!((config.capacity, config.k, config.strategy), (204_000, 8, GoalStrategy::Final));
/// assert!(serde_json::from_str::<HerConfig>(r#"{ "kk": 8 }"#).is_err());
/// assert!(HerConfig { capacity: 0, ..HerConfig::default() }.validate().unwrap_err().to_string().contains("capacity"));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HerConfig {
    /// State rows the buffer preallocates, the bound on stored transitions. Default 204 000: the reference's window
    /// of recent experience. Its replay holds 1e6 transitions, but it stores each transition 5 times (the original
    /// and `k = 4` relabelled copies, see the crate docs), so it keeps the last 200 000 distinct transitions; an
    /// episode of `T` transitions takes `T + 1` rows here (its last state has no action of its own), so 200 000
    /// transitions of 50-step episodes take 204 000 rows. Set 1 000 000 for five times that history. Allowed:
    /// `2 ..= 4294967295`.
    pub capacity: usize,
    /// How relabelled goals are chosen. Default `future`, the reference's strategy.
    pub strategy: GoalStrategy,
    /// Relabelled goals per original one: a fraction `k / (k + 1)` of sampled transitions is relabelled. Default 4,
    /// the reference's (relabelled fraction 0.8). Allowed: `1 ..= 1000000`; use strategy `none` to turn relabelling
    /// off.
    pub k: u32,
    /// Whether a transition whose recomputed reward is 0 (the goal reached) is terminal for bootstrapping. Default
    /// true, the reference's choice. A time limit is never terminal either way.
    pub terminal_on_success: bool,
    /// Steps of reward a sampled row sums before it bootstraps: the row's reward is `r_t + gamma r_{t+1} + ... +
    /// gamma^(m-1) r_{t+m-1}` and its next state `s_{t+m}`, with `m = n_step`, or fewer where the episode ends or a
    /// step is terminal first ([`crate::Batch::return_steps`] says how many; `gamma` is the buffer's
    /// [`crate::ReplayBuffer::discount`]). Every step's reward is recomputed for the row's goal, the relabelled one
    /// or each step's own desired goal. Default 1, the paper's and the reference's one-step target; n-step targets in
    /// HER are Yang et al.'s (2021) "multi-step HER": a faster spread of the sparse reward, biased off-policy. A
    /// sampling setting: a saved buffer does not store it, and [`crate::ReplayBuffer::load_expecting`] takes the
    /// expected one. Allowed: `1 ..= 100`.
    pub n_step: u32,
}

impl Default for HerConfig {
    fn default() -> Self {
        Self { capacity: 204_000, strategy: GoalStrategy::Future, k: 4, terminal_on_success: true, n_step: 1 }
    }
}

impl HerConfig {
    /// The fraction of sampled transitions that are relabelled: `k / (k + 1)`, or 0 for strategy `none`.
    #[must_use]
    pub fn relabel_fraction(&self) -> f64 {
        match self.strategy {
            GoalStrategy::None => 0.0,
            _ => f64::from(self.k) / (f64::from(self.k) + 1.0),
        }
    }

    /// Checks every value is in range.
    ///
    /// # Errors
    /// [`HerError::InvalidConfig`] naming the first key out of range.
    pub fn validate(&self) -> Result<(), HerError> {
        if !(2..=MAX_CAPACITY).contains(&self.capacity) {
            return Err(HerError::InvalidConfig {
                key: "capacity",
                value: self.capacity.to_string(),
                allowed: "2..=4294967295 state rows (an episode of one transition takes two)",
            });
        }
        if !(1..=1_000_000).contains(&self.k) {
            return Err(HerError::InvalidConfig {
                key: "k",
                value: self.k.to_string(),
                allowed: "1..=1000000 relabelled goals per original (use strategy `none` to turn relabelling off)",
            });
        }
        if !(1..=100).contains(&self.n_step) {
            return Err(HerError::InvalidConfig {
                key: "n_step",
                value: self.n_step.to_string(),
                allowed: "1..=100 steps of reward before the bootstrap (1: the paper's one-step target)",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reference() {
        let config = HerConfig::default();
        assert_eq!(config.capacity, 204_000); // the reference's window: 200 000 transitions of 50-step episodes
        assert_eq!(config.strategy, GoalStrategy::Future);
        assert_eq!(config.k, 4);
        assert!(config.terminal_on_success);
        assert_eq!(config.n_step, 1);
        assert!((config.relabel_fraction() - 0.8).abs() < 1e-12);
        config.validate().unwrap();
    }

    #[test]
    fn out_of_range_values_name_the_key() {
        for (config, key) in [
            (HerConfig { capacity: 0, ..HerConfig::default() }, "`capacity` = 0"),
            (HerConfig { capacity: 1, ..HerConfig::default() }, "`capacity` = 1"),
            (HerConfig { k: 0, ..HerConfig::default() }, "`k` = 0"),
            (HerConfig { k: 1_000_001, ..HerConfig::default() }, "`k` = 1000001"),
            (HerConfig { n_step: 0, ..HerConfig::default() }, "`n_step` = 0"),
            (HerConfig { n_step: 101, ..HerConfig::default() }, "`n_step` = 101"),
        ] {
            let message = config.validate().unwrap_err().to_string();
            assert!(message.contains(key), "{message}");
            assert!(!message.ends_with('.'), "{message}");
        }
    }

    #[test]
    fn serde_round_trip_and_unknown_keys() {
        let config =
            HerConfig { capacity: 1000, strategy: GoalStrategy::Episode, k: 2, terminal_on_success: false, n_step: 3 };
        let text = serde_json::to_string(&config).unwrap();
        assert_eq!(serde_json::from_str::<HerConfig>(&text).unwrap(), config);
        assert_eq!(serde_json::from_str::<HerConfig>("{}").unwrap(), HerConfig::default());
        let err = serde_json::from_str::<HerConfig>(r#"{"capcity": 5}"#).unwrap_err().to_string();
        assert!(err.contains("capcity"), "{err}");
        assert!(serde_json::from_str::<HerConfig>(r#"{"strategy": "later"}"#).is_err());
    }

    #[test]
    fn strategy_codes_round_trip() {
        for s in [GoalStrategy::Future, GoalStrategy::Final, GoalStrategy::Episode, GoalStrategy::None] {
            assert_eq!(GoalStrategy::from_code(s.code()), Some(s));
        }
        assert_eq!(GoalStrategy::from_code(4), None);
    }
}
