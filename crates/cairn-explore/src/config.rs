//! The exploration configuration: which strategy, its parameters, and whether the adaptive record scales them.

use serde::{Deserialize, Serialize};

use crate::{AdaptiveRecord, ExploreError, Explorer};

/// The exploration strategies.
///
/// Each one acts on one kind of action: [`Strategy::EpsilonGreedy`] on discrete actions, the others on continuous
/// (box) actions. In configuration files they are written in snake case: `strategy = "epsilon_gaussian"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    /// The policy action plus Gaussian noise of std `sigma_k`, clipped to the action box.
    Gaussian,
    /// With probability `eps_k` a uniformly random action in the box, else the policy action plus Gaussian noise of
    /// std `sigma_k`, clipped to the box (the reference's DDPG exploration).
    #[default]
    EpsilonGaussian,
    /// With probability `eps_k` a uniformly random discrete action, else the greedy one (the reference's DQN
    /// exploration).
    EpsilonGreedy,
    /// For stochastic policies (SAC): the behaviour policy's std is multiplied by a factor, which this crate returns
    /// ([`Explorer::std_scale`]); actions are otherwise only clipped to the box.
    PolicyStd,
}

impl Strategy {
    /// Whether the strategy acts on discrete actions (else on continuous box actions).
    #[must_use]
    pub fn is_discrete(self) -> bool {
        matches!(self, Self::EpsilonGreedy)
    }

    /// The name used in configuration files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Gaussian => "gaussian",
            Self::EpsilonGaussian => "epsilon_gaussian",
            Self::EpsilonGreedy => "epsilon_greedy",
            Self::PolicyStd => "policy_std",
        }
    }
}

impl std::fmt::Display for Strategy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Every exploration hyperparameter, with the reference implementation's defaults
/// (`docs/paper-defaults.md`, "Abstract demonstrations and adaptive exploration").
///
/// Each field is read only by the strategies named in its documentation; the others ignore it. Unknown keys are
/// errors when deserialising; out-of-range values are errors from [`ExplorationConfig::validate`] and
/// [`ExplorationConfig::init`], naming the key.
///
/// ```toml
/// strategy = "epsilon_gaussian"
/// epsilon = 0.2
/// sigma = 0.05
/// adaptive = true
/// tau = 0.3
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExplorationConfig {
    /// The strategy. Default `epsilon_gaussian`, the reference's DDPG exploration; the reference uses
    /// `epsilon_greedy` for DQN and `policy_std` for SAC.
    pub strategy: Strategy,
    /// Probability of a uniformly random action (`epsilon_gaussian`), in `[0, 1]`. Default 0.2, the reference's
    /// DDPG `eps0`.
    pub epsilon: f32,
    /// Std of the Gaussian noise added to the policy action (`gaussian`, `epsilon_gaussian`), `>= 0`, in the units
    /// of the action box. Default 0.05, the reference's DDPG `sigma0`, which is in units of the normalised action in
    /// `[-1, 1]` (the tanh output of the actor); every Cairn task's box is `[-1, 1]`, so the two agree there. For
    /// another box, scale `sigma` by the half-width yourself.
    pub sigma: f32,
    /// Epsilon at step 0 and with success 0 (`epsilon_greedy`), in `[0, 1]`. Default 1.0, the reference's DQN
    /// (`0.05 + 0.95`).
    pub greedy_epsilon_start: f32,
    /// Epsilon that the decay tends to and that success 1 gives (`epsilon_greedy`), in `[0, 1]`. Default 0.05, the
    /// reference's DQN floor.
    pub greedy_epsilon_end: f32,
    /// Environment steps of the exponential decay (`epsilon_greedy` without the adaptive record):
    /// `eps = end + (start - end) exp(-steps / greedy_decay_steps)`, `> 0` (`inf`: no decay). Default 5e5, the
    /// reference's DQN.
    pub greedy_decay_steps: f64,
    /// Whether the adaptive record scales the strategy per subtask (adaptive exploration, AE). Default `false`: the
    /// plain strategy, as in the paper's runs without AE; the AE variants set it. With it, epsilon-greedy uses
    /// `end + (start - end) (1 - s_k)` instead of the time decay.
    pub adaptive: bool,
    /// Polyak rate of the adaptive record, `s_k <- (1 - tau) s_k + tau success_k`, in `[0, 1]`. Default 0.3, the
    /// reference's AE `tau`. Read only when `adaptive` is set.
    pub tau: f32,
}

/// Default of [`ExplorationConfig::epsilon`]: the reference's DDPG `eps0`.
pub const DEFAULT_EPSILON: f32 = 0.2;
/// Default of [`ExplorationConfig::sigma`]: the reference's DDPG `sigma0`.
pub const DEFAULT_SIGMA: f32 = 0.05;
/// Default of [`ExplorationConfig::tau`]: the reference's AE Polyak rate.
pub const DEFAULT_TAU: f32 = 0.3;

impl Default for ExplorationConfig {
    fn default() -> Self {
        Self {
            strategy: Strategy::default(),
            epsilon: DEFAULT_EPSILON,
            sigma: DEFAULT_SIGMA,
            greedy_epsilon_start: 1.0,
            greedy_epsilon_end: 0.05,
            greedy_decay_steps: 5e5,
            adaptive: false,
            tau: DEFAULT_TAU,
        }
    }
}

impl ExplorationConfig {
    /// The reference defaults with the given strategy.
    #[must_use]
    pub fn new(strategy: Strategy) -> Self {
        Self { strategy, ..Self::default() }
    }

    /// The same configuration with the adaptive record switched on or off.
    #[must_use]
    pub fn with_adaptive(mut self, adaptive: bool) -> Self {
        self.adaptive = adaptive;
        self
    }

    /// Checks every field's range (all of them, whichever strategy is chosen).
    ///
    /// # Errors
    /// [`ExploreError::InvalidParameter`] naming the first key out of range.
    pub fn validate(&self) -> Result<(), ExploreError> {
        check_unit("epsilon", self.epsilon)?;
        if !(self.sigma >= 0.0 && self.sigma.is_finite()) {
            return Err(ExploreError::InvalidParameter {
                key: "sigma",
                value: f64::from(self.sigma),
                allowed: "a finite number >= 0",
            });
        }
        check_unit("greedy_epsilon_start", self.greedy_epsilon_start)?;
        check_unit("greedy_epsilon_end", self.greedy_epsilon_end)?;
        if self.greedy_decay_steps.is_nan() || self.greedy_decay_steps <= 0.0 {
            return Err(ExploreError::InvalidParameter {
                key: "greedy_decay_steps",
                value: self.greedy_decay_steps,
                allowed: "a number > 0",
            });
        }
        check_unit("tau", self.tau)
    }

    /// Builds the explorer for a task with `num_subtasks` subtasks (1 for a task without a decomposition), with a
    /// fresh adaptive record (every `s_k = 0`) when [`ExplorationConfig::adaptive`] is set.
    ///
    /// # Errors
    /// As [`ExplorationConfig::validate`]; [`ExploreError::InvalidParameter`] for `num_subtasks` = 0.
    pub fn init(&self, num_subtasks: usize) -> Result<Explorer, ExploreError> {
        self.validate()?;
        check_num_subtasks(num_subtasks)?;
        let record = if self.adaptive { Some(AdaptiveRecord::new(num_subtasks, self.tau)?) } else { None };
        Ok(Explorer::from_parts(self.clone(), num_subtasks, record))
    }
}

/// Checks that `value` is a number in `[0, 1]`.
pub(crate) fn check_unit(key: &'static str, value: f32) -> Result<(), ExploreError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ExploreError::InvalidParameter { key, value: f64::from(value), allowed: "a number in [0, 1]" })
    }
}

pub(crate) fn check_num_subtasks(num_subtasks: usize) -> Result<(), ExploreError> {
    if num_subtasks == 0 {
        return Err(ExploreError::InvalidParameter { key: "num_subtasks", value: 0.0, allowed: "at least 1" });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_reference() {
        let c = ExplorationConfig::default();
        assert_eq!(c.strategy, Strategy::EpsilonGaussian);
        assert_eq!((c.epsilon, c.sigma, c.tau), (0.2, 0.05, 0.3));
        assert_eq!((c.greedy_epsilon_start, c.greedy_epsilon_end, c.greedy_decay_steps), (1.0, 0.05, 5e5));
        assert!(!c.adaptive);
        c.validate().unwrap();
    }

    #[test]
    fn validation_names_the_key() {
        let cases: [(&str, ExplorationConfig); 7] = [
            ("epsilon", ExplorationConfig { epsilon: 1.5, ..Default::default() }),
            ("sigma", ExplorationConfig { sigma: -0.1, ..Default::default() }),
            ("sigma", ExplorationConfig { sigma: f32::INFINITY, ..Default::default() }),
            ("greedy_epsilon_start", ExplorationConfig { greedy_epsilon_start: f32::NAN, ..Default::default() }),
            ("greedy_epsilon_end", ExplorationConfig { greedy_epsilon_end: -0.01, ..Default::default() }),
            ("greedy_decay_steps", ExplorationConfig { greedy_decay_steps: 0.0, ..Default::default() }),
            ("tau", ExplorationConfig { tau: 2.0, ..Default::default() }),
        ];
        for (key, config) in cases {
            match config.validate() {
                Err(ExploreError::InvalidParameter { key: k, .. }) => assert_eq!(k, key),
                other => panic!("{key}: {other:?}"),
            }
            assert!(config.init(1).is_err());
        }
    }

    #[test]
    fn names_round_trip_through_serde() {
        for s in [Strategy::Gaussian, Strategy::EpsilonGaussian, Strategy::EpsilonGreedy, Strategy::PolicyStd] {
            let json = serde_json::to_string(&s).unwrap();
            assert_eq!(json, format!("\"{s}\""));
            assert_eq!(serde_json::from_str::<Strategy>(&json).unwrap(), s);
        }
    }
}
