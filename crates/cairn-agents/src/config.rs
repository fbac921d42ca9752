//! Learner configuration: every hyperparameter in one documented place, defaults from the paper's code.

use serde::{Deserialize, Serialize};

use crate::AgentError;

/// Settings shared by every learner. Defaults: `docs/paper-defaults.md`, "Learning setup".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnerConfig {
    /// Discount factor (reference: 0.98).
    pub gamma: f32,
    /// Target networks move this far towards the online ones each update (reference: 0.05).
    pub polyak: f32,
    /// Adam learning rate of every network (reference: 1e-3).
    pub learning_rate: f64,
    /// Hidden layer widths (reference: 3 x 256 for DDPG and SAC).
    pub hidden: Vec<usize>,
    /// Clip the bootstrapped target to `[-1 / (1 - gamma), 0]`, the return range of a -1/0 reward (reference: on).
    pub clip_target: bool,
    /// Normalised inputs are clipped to `[-clip, clip]` (reference: 5).
    pub normalizer_clip: f32,
    /// Lower bound of a normaliser's standard deviation (reference: 0.01).
    pub normalizer_epsilon: f32,
}

impl Default for LearnerConfig {
    fn default() -> Self {
        Self {
            gamma: 0.98,
            polyak: 0.05,
            learning_rate: 1e-3,
            hidden: vec![256, 256, 256],
            clip_target: true,
            normalizer_clip: 5.0,
            normalizer_epsilon: 0.01,
        }
    }
}

pub(crate) fn out_of_range(key: &str, value: impl std::fmt::Display, allowed: &str) -> AgentError {
    AgentError::Config { key: key.to_string(), value: value.to_string(), allowed: allowed.to_string() }
}

/// The most hidden layers a network may have (`hidden`'s length).
pub const MAX_HIDDEN_LAYERS: usize = 64;
/// The widest a hidden layer may be.
pub const MAX_HIDDEN_WIDTH: usize = 65_536;

impl LearnerConfig {
    /// Checks every range; `prefix` names the table in errors (e.g. `ddpg.learner`).
    ///
    /// # Errors
    /// [`AgentError::Config`] naming the key.
    pub fn validate(&self, prefix: &str) -> Result<(), AgentError> {
        let key = |k: &str| format!("{prefix}.{k}");
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return Err(out_of_range(&key("gamma"), self.gamma, "0 < gamma < 1"));
        }
        if !(0.0..=1.0).contains(&self.polyak) {
            return Err(out_of_range(&key("polyak"), self.polyak, "0 <= polyak <= 1"));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate.is_finite()) {
            return Err(out_of_range(&key("learning_rate"), self.learning_rate, "a positive number"));
        }
        if self.hidden.is_empty()
            || self.hidden.len() > MAX_HIDDEN_LAYERS
            || self.hidden.iter().any(|&w| w == 0 || w > MAX_HIDDEN_WIDTH)
        {
            return Err(out_of_range(
                &key("hidden"),
                format!("{:?}", self.hidden),
                &format!("1 to {MAX_HIDDEN_LAYERS} widths, each 1 to {MAX_HIDDEN_WIDTH}"),
            ));
        }
        if self.normalizer_clip.is_nan() || self.normalizer_clip <= 0.0 {
            return Err(out_of_range(&key("normalizer_clip"), self.normalizer_clip, "> 0"));
        }
        if self.normalizer_epsilon.is_nan() || self.normalizer_epsilon <= 0.0 {
            return Err(out_of_range(&key("normalizer_epsilon"), self.normalizer_epsilon, "> 0"));
        }
        Ok(())
    }

    /// The clip range of bootstrapped targets, when clipping is on.
    #[must_use]
    pub fn target_range(&self) -> Option<(f32, f32)> {
        self.clip_target.then(|| (-1.0 / (1.0 - self.gamma), 0.0))
    }
}

/// The behaviour-cloning term of the actor's loss on a batch's demonstration rows (motion-level demonstrations,
/// Nair et al. 2018, "Overcoming exploration in reinforcement learning with demonstrations"): `weight` times the
/// mean over those rows of `|pi(s) - a|^2`, counting only the rows where the critics value the demonstrated action
/// above the policy's (the Q-filter). It acts only on a batch with demonstration rows
/// ([`crate::TransitionBatch::demonstrations`]); without them the learner is unchanged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CloningConfig {
    /// Weight of the cloning term against the actor's `-mean Q`: 100, tuned on seeds 1 and 2 (ChestPush DDPG
    /// `admo`, `docs/results.md` "Motion-level demonstrations": the first test at 0.9 after 3 epochs on both,
    /// against 6 and 9 with AD alone; 1000, Nair et al.'s `lambda2 N_D / lambda1` = 0.0078 x 128 / 0.001, was
    /// slower than AD, 10 in between). 0 turns cloning off, leaving the demonstrations as replayed experience only.
    pub weight: f32,
    /// Clone only where `Q(s, a_demo) > Q(s, pi(s))` (Nair et al.'s Q-filter: on).
    pub q_filter: bool,
}

impl Default for CloningConfig {
    fn default() -> Self {
        Self { weight: 100.0, q_filter: true }
    }
}

impl CloningConfig {
    /// Checks the weight; `prefix` names the table in errors (e.g. `ddpg.cloning`).
    ///
    /// # Errors
    /// [`AgentError::Config`] naming the key.
    pub fn validate(&self, prefix: &str) -> Result<(), AgentError> {
        if !(self.weight >= 0.0 && self.weight.is_finite()) {
            return Err(out_of_range(&format!("{prefix}.weight"), self.weight, "a finite number >= 0"));
        }
        Ok(())
    }
}

/// Which value of the critic ensemble the actor's loss climbs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ActorValue {
    /// The minimum over the critics (the reference's, for DDPG and SAC).
    #[default]
    Min,
    /// The first critic alone (TD3's `Q1`, Fujimoto et al. 2018): the actor's pass goes through one critic, not
    /// all (issue 42's lever: a cheaper update).
    First,
}

/// DDPG (with a critic ensemble and its minimum, as the reference: TD3 without target smoothing or delay).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DdpgConfig {
    /// Shared settings.
    pub learner: LearnerConfig,
    /// Number of critics; their minimum is the target (reference: 2; 1 gives classic DDPG).
    pub critics: usize,
    /// Weight of the squared-action penalty in the actor's loss (reference: 0, none).
    pub action_l2: f32,
    /// Behaviour cloning on demonstration rows (acts only where a batch has them).
    pub cloning: CloningConfig,
    /// The actor (and its target) is updated every this many critic updates (reference: 1, every update; TD3's
    /// delayed policy updates: 2; issue 42's lever: fewer actor passes).
    pub actor_interval: u64,
    /// The value the actor climbs (reference: the critics' minimum).
    pub actor_value: ActorValue,
    /// Run the update's passes on flat buffers off burn's autodiff graph (issue 42's cheaper update,
    /// `docs/performance.md`): the same losses, gradients and Adam steps as the graph's, equal to float rounding,
    /// with the same networks and checkpoints, the cloning term on demonstration rows included. On burn-flex (other
    /// backends keep the graph's update). Off by default, so every earlier run reproduces bit for bit.
    pub fused: bool,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self {
            learner: LearnerConfig::default(),
            critics: 2,
            action_l2: 0.0,
            cloning: CloningConfig::default(),
            actor_interval: 1,
            actor_value: ActorValue::Min,
            fused: false,
        }
    }
}

impl DdpgConfig {
    /// Checks every range.
    ///
    /// # Errors
    /// [`AgentError::Config`] naming the key.
    pub fn validate(&self) -> Result<(), AgentError> {
        self.learner.validate("ddpg.learner")?;
        if self.critics == 0 || self.critics > 10 {
            return Err(out_of_range("ddpg.critics", self.critics, "1..=10"));
        }
        if !(self.action_l2 >= 0.0 && self.action_l2.is_finite()) {
            return Err(out_of_range("ddpg.action_l2", self.action_l2, ">= 0"));
        }
        if self.actor_interval == 0 {
            return Err(out_of_range("ddpg.actor_interval", 0, ">= 1"));
        }
        self.cloning.validate("ddpg.cloning")
    }
}

/// SAC with twin critics and a learned temperature.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    /// Shared settings.
    pub learner: LearnerConfig,
    /// Number of critics (reference: 2).
    pub critics: usize,
    /// Starting temperature alpha (reference: 1.0).
    pub initial_temperature: f32,
    /// Learn the temperature towards `target_entropy` (reference: on).
    pub learn_temperature: bool,
    /// Target entropy; `None` means minus the action dimension (reference).
    pub target_entropy: Option<f32>,
    /// Actor and temperature are updated every this many critic updates (reference: 2).
    pub actor_interval: u64,
    /// Lower clamp of the policy's log standard deviation (reference: -6).
    pub log_std_min: f32,
    /// Upper clamp of the policy's log standard deviation (reference: 1).
    pub log_std_max: f32,
    /// Behaviour cloning of the policy's mean action on demonstration rows (acts only where a batch has them).
    pub cloning: CloningConfig,
    /// The value the actor climbs (reference: the critics' minimum).
    pub actor_value: ActorValue,
    /// Run the update's passes off burn's autodiff graph, as `ddpg.fused` does for DDPG: the same update to float
    /// rounding, the same noise drawn. Off by default.
    pub fused: bool,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            learner: LearnerConfig::default(),
            critics: 2,
            initial_temperature: 1.0,
            learn_temperature: true,
            target_entropy: None,
            actor_interval: 2,
            log_std_min: -6.0,
            log_std_max: 1.0,
            cloning: CloningConfig::default(),
            actor_value: ActorValue::Min,
            fused: false,
        }
    }
}

impl SacConfig {
    /// Checks every range.
    ///
    /// # Errors
    /// [`AgentError::Config`] naming the key.
    pub fn validate(&self) -> Result<(), AgentError> {
        self.learner.validate("sac.learner")?;
        if self.critics == 0 || self.critics > 10 {
            return Err(out_of_range("sac.critics", self.critics, "1..=10"));
        }
        if !(self.initial_temperature > 0.0 && self.initial_temperature.is_finite()) {
            return Err(out_of_range("sac.initial_temperature", self.initial_temperature, "> 0"));
        }
        if self.actor_interval == 0 {
            return Err(out_of_range("sac.actor_interval", 0, ">= 1"));
        }
        if self.log_std_min.is_nan() || self.log_std_max.is_nan() || self.log_std_min >= self.log_std_max {
            return Err(out_of_range("sac.log_std_min", self.log_std_min, "below sac.log_std_max"));
        }
        if let Some(h) = self.target_entropy.filter(|h| !h.is_finite()) {
            return Err(out_of_range("sac.target_entropy", h, "a finite number"));
        }
        self.cloning.validate("sac.cloning")
    }
}

/// Double DQN with a target network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DqnConfig {
    /// Shared settings (hidden default for DQN: 64-128-64, the reference's).
    pub learner: LearnerConfig,
    /// Select the next action with the online network and value it with the target (double DQN; reference: on).
    pub double: bool,
}

impl Default for DqnConfig {
    fn default() -> Self {
        Self { learner: LearnerConfig { hidden: vec![64, 128, 64], ..LearnerConfig::default() }, double: true }
    }
}

impl DqnConfig {
    /// Checks every range.
    ///
    /// # Errors
    /// [`AgentError::Config`] naming the key.
    pub fn validate(&self) -> Result<(), AgentError> {
        self.learner.validate("dqn.learner")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers() {
        let d = DdpgConfig::default();
        assert_eq!((d.learner.gamma, d.learner.polyak, d.critics), (0.98, 0.05, 2));
        let (low, high) = d.learner.target_range().unwrap();
        assert!((low + 50.0).abs() < 1e-3 && high == 0.0);
        assert_eq!(DqnConfig::default().learner.hidden, vec![64, 128, 64]);
        d.validate().unwrap();
        SacConfig::default().validate().unwrap();
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut d = DdpgConfig::default();
        d.learner.gamma = 1.5;
        assert!(d.validate().unwrap_err().to_string().contains("ddpg.learner.gamma"));
        let s = SacConfig { actor_interval: 0, ..SacConfig::default() };
        assert!(s.validate().unwrap_err().to_string().contains("sac.actor_interval"));
        let err = toml::from_str::<DdpgConfig>("critcs = 3").unwrap_err().to_string();
        assert!(err.contains("critcs"), "{err}");
    }
}
