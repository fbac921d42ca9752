//! SAC's actor: a squashed Gaussian, and its learned temperature.

use burn::module::{Module, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor, TensorData};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{Policy, PolicyParts, PolicyPartsMut, PolicyUpdate, finite_loss};
use crate::cloning::Demonstrations;
use crate::critic::Critics;
use crate::fused::{FusedPolicy, SacActor};
use crate::inputs::scalar;
use crate::{AgentError, AgentShapes, Mlp, MlpConfig, SacConfig};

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
