//! The two actors of the continuous learners: DDPG's deterministic tanh actor and SAC's squashed Gaussian.

use burn::module::{Module, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::cloning::{CloningUpdate, Demonstrations};
use crate::critic::Critics;
use crate::fused::{DdpgActor, FusedPolicy, SacActor};
use crate::inputs::scalar;
use crate::{AgentError, AgentShapes, DdpgConfig, Mlp, MlpConfig, SacConfig, polyak_update};

/// What an actor update measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PolicyUpdate {
    pub actor_loss: f32,
    pub temperature_loss: Option<f32>,
    pub cloning: Option<CloningUpdate>,
}

/// The part of a continuous learner that differs between DDPG and SAC: the actor, its loss, its contribution to
/// the bootstrapped target, and (SAC) the temperature.
pub(crate) trait Policy: Sized + Send {
    /// The learner's name in checkpoints.
    const KIND: &'static str;
    /// The learner's configuration.
    type Config: Send;

    fn new(config: &Self::Config, shapes: &AgentShapes, train: &Device, rng: &mut ChaCha8Rng) -> Self;

    /// The action at the next state and the value to subtract from the bootstrapped Q (SAC: `alpha log pi`),
    /// both off the autodiff graph.
    fn target_action(
        &self,
        next_state: &Tensor<2>,
        device: &Device,
        rng: &mut ChaCha8Rng,
    ) -> (Tensor<2>, Option<Tensor<2>>);

    /// One actor (and temperature) step on `state` through the frozen critics, if due at this update, with the
    /// behaviour-cloning term on the batch's last rows where they are `demonstrations`.
    fn update(
        &mut self,
        state: &Tensor<2>,
        critics: &Critics,
        demonstrations: Option<&Demonstrations>,
        update: u64,
        train: &Device,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<PolicyUpdate>, AgentError>;

    /// Actions for acting: deterministic, or (SAC) sampled with the policy's std scaled per row.
    fn act(&self, state: Tensor<2>, std_scale: Option<&[f32]>, device: &Device, rng: &mut ChaCha8Rng) -> Tensor<2>;

    /// The actor's part of the update off the graph ([`crate::fused`]) when the policy has one and it is switched
    /// on, marking whether the actor is stepped at `update`; `None` keeps the graph's update.
    fn fused(&mut self, _update: u64) -> Option<FusedPolicy<'_>> {
        None
    }

    /// Moves the actor's targets (if any).
    fn soft_update(&mut self, tau: f32);

    /// The current temperature (SAC).
    fn temperature(&self) -> Option<f32>;

    /// Named modules and optimisers for checkpoints.
    fn parts(&self) -> PolicyParts<'_>;

    /// Replaces the modules and optimisers by loaded ones.
    fn parts_mut(&mut self) -> PolicyPartsMut<'_>;
}

/// Borrowed modules of a policy, for saving.
pub(crate) struct PolicyParts<'a> {
    pub actor: &'a Mlp,
    pub target_actor: Option<&'a Mlp>,
    pub temperature: Option<&'a Temperature>,
    pub actor_optimizer: &'a ModuleOptimizer,
    pub temperature_optimizer: Option<&'a ModuleOptimizer>,
}

/// Mutably borrowed modules of a policy, for loading.
pub(crate) struct PolicyPartsMut<'a> {
    pub actor: &'a mut Mlp,
    pub target_actor: Option<&'a mut Mlp>,
    pub temperature: Option<&'a mut Temperature>,
    pub actor_optimizer: &'a mut ModuleOptimizer,
    pub temperature_optimizer: Option<&'a mut ModuleOptimizer>,
}

/// DDPG's actor: `tanh(mlp(state))`, with a target copy.
pub struct DeterministicPolicy {
    actor: Mlp,
    target: Mlp,
    optimizer: ModuleOptimizer,
    learning_rate: f64,
    action_l2: f32,
    actor_interval: u64,
    actor_value: crate::ActorValue,
    /// Whether the last update stepped the actor (its target then moves).
    stepped: bool,
    /// `ddpg.fused`.
    fused: bool,
}

impl Policy for DeterministicPolicy {
    const KIND: &'static str = "ddpg";
    type Config = DdpgConfig;

    fn new(config: &DdpgConfig, shapes: &AgentShapes, train: &Device, rng: &mut ChaCha8Rng) -> Self {
        let mlp = MlpConfig {
            input: shapes.state_dim(),
            hidden: config.learner.hidden.clone(),
            output: shapes.action_dim,
            output_gain: 1.0,
        };
        let actor = mlp.init(train, rng);
        let target = actor.valid();
        Self {
            actor,
            target,
            optimizer: crate::optim::adam(),
            learning_rate: config.learner.learning_rate,
            action_l2: config.action_l2,
            actor_interval: config.actor_interval,
            actor_value: config.actor_value,
            stepped: false,
            fused: config.fused,
        }
    }

    fn target_action(&self, next_state: &Tensor<2>, _: &Device, _: &mut ChaCha8Rng) -> (Tensor<2>, Option<Tensor<2>>) {
        (self.target.forward(next_state.clone()).tanh(), None)
    }

    fn update(
        &mut self,
        state: &Tensor<2>,
        critics: &Critics,
        demonstrations: Option<&Demonstrations>,
        update: u64,
        train: &Device,
        _: &mut ChaCha8Rng,
    ) -> Result<Option<PolicyUpdate>, AgentError> {
        self.stepped = update.is_multiple_of(self.actor_interval);
        if !self.stepped {
            return Ok(None);
        }
        let action = self.actor.forward(state.clone()).tanh();
        let q = critics.for_actor(&Tensor::cat(vec![state.clone(), action.clone()], 1), self.actor_value);
        let mut loss = q.clone().mean().neg();
        if self.action_l2 > 0.0 {
            loss = loss + action.clone().square().mean().mul_scalar(self.action_l2);
        }
        let cloning = demonstrations.map(|d| {
            let (term, measured) = d.term(state, &action, &q, (critics, self.actor_value), train);
            loss = loss.clone() + term;
            measured
        });
        let actor_loss = finite_loss("actor", &loss)?;
        let grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        let actor = std::mem::replace(&mut self.actor, Mlp::empty());
        self.actor = self.optimizer.step(self.learning_rate, actor, grads);
        Ok(Some(PolicyUpdate { actor_loss, temperature_loss: None, cloning }))
    }

    fn act(&self, state: Tensor<2>, _: Option<&[f32]>, _: &Device, _: &mut ChaCha8Rng) -> Tensor<2> {
        self.actor.valid().forward(state).tanh()
    }

    fn fused(&mut self, update: u64) -> Option<FusedPolicy<'_>> {
        if !self.fused {
            return None;
        }
        self.stepped = update.is_multiple_of(self.actor_interval);
        Some(FusedPolicy::Deterministic(DdpgActor {
            actor: &mut self.actor,
            target: &self.target,
            optimizer: &mut self.optimizer,
            learning_rate: self.learning_rate,
            action_l2: self.action_l2,
            value: self.actor_value,
            due: self.stepped,
        }))
    }

    /// Moves the target actor after an update that stepped the actor (TD3 moves it with the delayed policy).
    fn soft_update(&mut self, tau: f32) {
        if !self.stepped {
            return;
        }
        let target = std::mem::replace(&mut self.target, Mlp::empty());
        self.target = polyak_update(target, &self.actor, tau);
    }

    fn temperature(&self) -> Option<f32> {
        None
    }

    fn parts(&self) -> PolicyParts<'_> {
        PolicyParts {
            actor: &self.actor,
            target_actor: Some(&self.target),
            temperature: None,
            actor_optimizer: &self.optimizer,
            temperature_optimizer: None,
        }
    }

    fn parts_mut(&mut self) -> PolicyPartsMut<'_> {
        PolicyPartsMut {
            actor: &mut self.actor,
            target_actor: Some(&mut self.target),
            temperature: None,
            actor_optimizer: &mut self.optimizer,
            temperature_optimizer: None,
        }
    }
}

/// SAC's learned temperature, stored as its logarithm.
#[derive(Module, Debug)]
pub struct Temperature {
    pub(crate) log_alpha: Param<Tensor<1>>,
}

impl Temperature {
    fn new(initial: f32, device: &Device) -> Self {
        Self { log_alpha: Param::from_tensor(Tensor::from_data(TensorData::new(vec![initial.ln()], [1]), device)) }
    }

    pub(crate) fn alpha(&self) -> f32 {
        scalar(self.log_alpha.val().without_autodiff()).exp()
    }
}

/// SAC's actor: a Gaussian over pre-squash actions (mean and clamped log-std from one network), squashed by tanh.
pub struct GaussianPolicy {
    actor: Mlp,
    optimizer: ModuleOptimizer,
    temperature: Temperature,
    temperature_optimizer: ModuleOptimizer,
    learning_rate: f64,
    action_dim: usize,
    log_std_range: (f32, f32),
    target_entropy: f32,
    learn_temperature: bool,
    actor_interval: u64,
    actor_value: crate::ActorValue,
    /// `sac.fused`.
    fused: bool,
}

/// `log pi(tanh(u))` for `u = mean + exp(log_std) * noise`, with the tanh change-of-variables correction, summed
/// over action entries.
///
/// # Shapes
/// - mean, log_std, noise: `[batch, action]`
/// - output: (`tanh(u)` `[batch, action]`, log-probability `[batch, 1]`)
#[must_use]
pub fn squashed_gaussian(mean: Tensor<2>, log_std: Tensor<2>, noise: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
    let u = mean + log_std.clone().exp() * noise.clone();
    let half_log_two_pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let gaussian = (noise.square().mul_scalar(-0.5) - log_std).sub_scalar(half_log_two_pi);
    // log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)), stable for large |u|.
    let correction =
        u.clone().neg().add_scalar(std::f32::consts::LN_2).sub(softplus(u.clone().mul_scalar(-2.0))).mul_scalar(2.0);
    let log_prob = (gaussian - correction).sum_dim(1);
    (u.tanh(), log_prob)
}

/// `log(1 + exp(x))`, computed as `max(x, 0) + log(1 + exp(-|x|))`.
fn softplus(x: Tensor<2>) -> Tensor<2> {
    let positive = x.clone().clamp_min(0.0);
    positive + x.abs().neg().exp().add_scalar(1.0).log()
}

impl GaussianPolicy {
    fn mean_log_std(&self, actor: &Mlp, state: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = actor.forward(state);
        let mean = out.clone().narrow(1, 0, self.action_dim);
        let log_std = out.narrow(1, self.action_dim, self.action_dim).clamp(self.log_std_range.0, self.log_std_range.1);
        (mean, log_std)
    }

    fn noise(&self, rows: usize, device: &Device, rng: &mut ChaCha8Rng) -> Tensor<2> {
        let values: Vec<f32> = (0..rows * self.action_dim).map(|_| rng.sample(StandardNormal)).collect();
        Tensor::from_data(TensorData::new(values, [rows, self.action_dim]), device)
    }
}

impl Policy for GaussianPolicy {
    const KIND: &'static str = "sac";
    type Config = SacConfig;

    fn new(config: &SacConfig, shapes: &AgentShapes, train: &Device, rng: &mut ChaCha8Rng) -> Self {
        let mlp = MlpConfig {
            input: shapes.state_dim(),
            hidden: config.learner.hidden.clone(),
            output: 2 * shapes.action_dim,
            output_gain: 1.0,
        };
        Self {
            actor: mlp.init(train, rng),
            optimizer: crate::optim::adam(),
            temperature: Temperature::new(config.initial_temperature, train),
            temperature_optimizer: crate::optim::adam(),
            learning_rate: config.learner.learning_rate,
            action_dim: shapes.action_dim,
            log_std_range: (config.log_std_min, config.log_std_max),
            target_entropy: config.target_entropy.unwrap_or(-(shapes.action_dim as f32)),
            learn_temperature: config.learn_temperature,
            actor_interval: config.actor_interval,
            actor_value: config.actor_value,
            fused: config.fused,
        }
    }

    fn target_action(
        &self,
        next_state: &Tensor<2>,
        device: &Device,
        rng: &mut ChaCha8Rng,
    ) -> (Tensor<2>, Option<Tensor<2>>) {
        let actor = self.actor.valid();
        let (mean, log_std) = self.mean_log_std(&actor, next_state.clone());
        let noise = self.noise(next_state.dims()[0], device, rng);
        let (action, log_prob) = squashed_gaussian(mean, log_std, noise);
        (action, Some(log_prob.mul_scalar(self.temperature.alpha())))
    }

    fn update(
        &mut self,
        state: &Tensor<2>,
        critics: &Critics,
        demonstrations: Option<&Demonstrations>,
        update: u64,
        train: &Device,
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<PolicyUpdate>, AgentError> {
        if !update.is_multiple_of(self.actor_interval) {
            return Ok(None);
        }
        let alpha = self.temperature.alpha();
        let (mean, log_std) = self.mean_log_std(&self.actor, state.clone());
        let noise = self.noise(state.dims()[0], train, rng);
        let (action, log_prob) = squashed_gaussian(mean.clone(), log_std, noise);
        let q = critics.for_actor(&Tensor::cat(vec![state.clone(), action], 1), self.actor_value);
        let mut loss = (log_prob.clone().mul_scalar(alpha) - q.clone()).mean();
        // The policy's mean action is cloned; the filter weighs the demonstrated action against a sampled one.
        let cloning = demonstrations.map(|d| {
            let (term, measured) = d.term(state, &mean.tanh(), &q, (critics, self.actor_value), train);
            loss = loss.clone() + term;
            measured
        });
        let actor_loss = finite_loss("actor", &loss)?;
        let grads = GradientsParams::from_grads(loss.backward(), &self.actor);
        let actor = std::mem::replace(&mut self.actor, Mlp::empty());
        self.actor = self.optimizer.step(self.learning_rate, actor, grads);
        let temperature_loss = self.learn_temperature.then(|| {
            let entropy_gap = log_prob.without_autodiff().add_scalar(self.target_entropy);
            let log_alpha = self.temperature.log_alpha.val();
            let loss = (log_alpha.unsqueeze_dim::<2>(0) * Tensor::from_inner(entropy_gap)).mean().neg();
            let grads = GradientsParams::from_grads(loss.backward(), &self.temperature);
            self.temperature = self.temperature_optimizer.step(self.learning_rate, self.temperature.clone(), grads);
            scalar(loss.without_autodiff())
        });
        Ok(Some(PolicyUpdate { actor_loss, temperature_loss, cloning }))
    }

    fn act(&self, state: Tensor<2>, std_scale: Option<&[f32]>, device: &Device, rng: &mut ChaCha8Rng) -> Tensor<2> {
        let actor = self.actor.valid();
        let (mean, log_std) = self.mean_log_std(&actor, state);
        match std_scale {
            None => mean.tanh(),
            Some(scale) => {
                let rows = scale.len();
                let mut noise = self.noise(rows, device, rng);
                let scale = Tensor::<2>::from_data(TensorData::new(scale.to_vec(), [rows, 1]), device);
                noise = noise * scale;
                (mean + log_std.exp() * noise).tanh()
            }
        }
    }

    fn fused(&mut self, update: u64) -> Option<FusedPolicy<'_>> {
        if !self.fused {
            return None;
        }
        Some(FusedPolicy::Gaussian(SacActor {
            actor: &mut self.actor,
            optimizer: &mut self.optimizer,
            temperature: &mut self.temperature,
            temperature_optimizer: &mut self.temperature_optimizer,
            learning_rate: self.learning_rate,
            log_std_range: self.log_std_range,
            target_entropy: self.target_entropy,
            learn_temperature: self.learn_temperature,
            value: self.actor_value,
            due: update.is_multiple_of(self.actor_interval),
        }))
    }

    fn soft_update(&mut self, _: f32) {}

    fn temperature(&self) -> Option<f32> {
        Some(self.temperature.alpha())
    }

    fn parts(&self) -> PolicyParts<'_> {
        PolicyParts {
            actor: &self.actor,
            target_actor: None,
            temperature: Some(&self.temperature),
            actor_optimizer: &self.optimizer,
            temperature_optimizer: Some(&self.temperature_optimizer),
        }
    }

    fn parts_mut(&mut self) -> PolicyPartsMut<'_> {
        PolicyPartsMut {
            actor: &mut self.actor,
            target_actor: None,
            temperature: Some(&mut self.temperature),
            actor_optimizer: &mut self.optimizer,
            temperature_optimizer: Some(&mut self.temperature_optimizer),
        }
    }
}

/// The value of `loss`, or [`AgentError::Diverged`] naming `what` when it is not finite (before any step is taken).
fn finite_loss(what: &'static str, loss: &Tensor<1>) -> Result<f32, AgentError> {
    let value = scalar(loss.clone().without_autodiff());
    if value.is_finite() { Ok(value) } else { Err(AgentError::Diverged { what, value }) }
}
