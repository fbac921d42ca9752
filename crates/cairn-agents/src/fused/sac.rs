//! SAC's parts of the fused update: the next state's sampled action with its penalty, and the actor's and the
//! temperature's steps. The squashed Gaussian's terms are `policy::squashed_gaussian`'s, written out with their
//! derivatives.

use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Tensor, TensorData};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use super::{Cloning, Workspace};
use crate::cloning::CloningUpdate;
use crate::dense::Net;
use crate::policy::Temperature;
use crate::{ActorValue, AgentError, Mlp};

/// What SAC's policy lends the fused update: its actor and temperature with their optimisers, and its settings.
pub(crate) struct SacActor<'a> {
    pub actor: &'a mut Mlp,
    pub optimizer: &'a mut ModuleOptimizer,
    pub temperature: &'a mut Temperature,
    pub temperature_optimizer: &'a mut ModuleOptimizer,
    pub learning_rate: f64,
    pub log_std_range: (f32, f32),
    pub target_entropy: f32,
    pub learn_temperature: bool,
    pub value: ActorValue,
    /// Whether the actor and temperature are stepped at this update (`sac.actor_interval`).
    pub due: bool,
}

/// `log(1 + exp(x))` as `policy::softplus` computes it.
fn softplus(x: f32) -> f32 {
    x.max(0.0) + ((-x.abs()).exp() + 1.0).ln()
}

/// One row-entry of the squashed Gaussian: `u = mean + exp(log_std) noise`, and its term of `log pi(tanh u)`.
fn squashed(mean: f32, log_std: f32, noise: f32) -> (f32, f32) {
    let u = mean + log_std.exp() * noise;
    let half_log_two_pi = 0.5 * (2.0 * std::f32::consts::PI).ln();
    let gaussian = (noise * noise * -0.5 - log_std) - half_log_two_pi;
    let correction = (-u + std::f32::consts::LN_2 - softplus(u * -2.0)) * 2.0;
    (u, gaussian - correction)
}

impl Workspace {
    /// The actor's `rows` outputs in `self.actor_trace` split into mean and clamped log-std, and a standard normal
    /// per entry from `rng`: fills `self.action` with `tanh(u)`, `self.values` with `log pi` per row, and keeps
    /// `u`'s noise in `self.input_grad` (as scratch) for the gradient.
    fn sample(&mut self, rows: usize, action_dim: usize, log_std_range: (f32, f32), rng: &mut ChaCha8Rng) {
        self.input_grad.clear();
        self.input_grad.extend((0..rows * action_dim).map(|_| rng.sample::<f32, _>(StandardNormal)));
        self.action.clear();
        self.penalty.clear();
        let out = self.actor_trace.output();
        for (r, row) in out.chunks_exact(2 * action_dim).enumerate() {
            let mut log_prob = 0.0;
            for a in 0..action_dim {
                let log_std = row[action_dim + a].clamp(log_std_range.0, log_std_range.1);
                let (u, term) = squashed(row[a], log_std, self.input_grad[r * action_dim + a]);
                self.action.push(u.tanh());
                log_prob += term;
            }
            self.penalty.push(log_prob);
        }
    }

    /// The next state's sampled action into `self.action` and `alpha log pi` into `self.penalty`, drawing the
    /// noise the graph's `target_action` draws.
    pub(super) fn gaussian_next_action(&mut self, actor: &Net, p: &SacActor<'_>, rows: usize, rng: &mut ChaCha8Rng) {
        actor.forward(&self.next_state, rows, &mut self.actor_trace);
        let action_dim = actor.outputs() / 2;
        self.sample(rows, action_dim, p.log_std_range, rng);
        let alpha = p.temperature.alpha();
        self.penalty.iter_mut().for_each(|l| *l *= alpha);
    }

    /// One step of the actor on `mean(alpha log pi(a|s) - Q(s, a))`, `a` sampled (the reparameterised draw), plus
    /// the cloning term of the mean action `tanh(mean)` on demonstration rows, then of the temperature on
    /// `-mean(log alpha (log pi + target entropy))` when it is learned. Returns both losses and what cloning measured.
    pub(super) fn sac_actor_step(
        &mut self,
        critics: &[Net],
        (net, p): (Net, SacActor<'_>),
        cloning: Option<Cloning>,
        (state_dim, action_dim): (usize, usize),
        rng: &mut ChaCha8Rng,
    ) -> Result<(f32, Option<f32>, Option<CloningUpdate>), AgentError> {
        let rows = self.state.len() / state_dim.max(1);
        let alpha = p.temperature.alpha();
        net.forward(&self.state, rows, &mut self.actor_trace);
        self.sample(rows, action_dim, p.log_std_range, rng);
        let log_probs = std::mem::take(&mut self.penalty);
        let noise = std::mem::take(&mut self.input_grad);
        self.action_grad.clear();
        self.action_grad.resize(rows * action_dim, 0.0);
        self.climb(critics, p.value, (state_dim, action_dim));
        let mut loss = log_probs.iter().zip(&self.values).map(|(l, q)| alpha * l - q).sum::<f32>() / rows as f32;
        // The policy's mean action is cloned; the filter weighs the demonstrated action against the sampled one.
        let mean_action: Vec<f32> = match cloning {
            Some(_) => self
                .actor_trace
                .output()
                .chunks_exact(2 * action_dim)
                .flat_map(|row| row[..action_dim].iter().map(|m| m.tanh()))
                .collect(),
            None => Vec::new(),
        };
        let measured = cloning.map(|cloning| {
            let values = std::mem::take(&mut self.values);
            let measured =
                self.cloning_term(critics, p.value, (cloning, &mean_action, &values), (state_dim, action_dim));
            self.values = values;
            loss += cloning.config.weight * measured.loss;
            measured
        });
        if !loss.is_finite() {
            (self.penalty, self.input_grad) = (log_probs, noise);
            return Err(AgentError::Diverged { what: "actor", value: loss });
        }
        // d loss / d (mean, raw log-std), per entry: through u (tanh and the squash correction), and log-std's own.
        let share = alpha / rows as f32;
        self.output_grad.clear();
        self.output_grad.resize(rows * 2 * action_dim, 0.0);
        let out = self.actor_trace.output();
        for r in 0..rows {
            for a in 0..action_dim {
                let i = r * action_dim + a;
                let action = self.action[i];
                // d log pi / du = 2 tanh(u); d tanh(u) / du = 1 - tanh(u)^2.
                let du = self.action_grad[i] * (1.0 - action * action) + share * 2.0 * action;
                let raw = out[r * 2 * action_dim + action_dim + a];
                let (low, high) = p.log_std_range;
                let log_std = raw.clamp(low, high);
                let inside = if (low..=high).contains(&raw) { 1.0 } else { 0.0 };
                // Cloning pulls the mean action: d tanh(mean) / d mean = 1 - tanh(mean)^2.
                let cloned = match mean_action.get(i) {
                    Some(m) => self.cloning_grad[i] * (1.0 - m * m),
                    None => 0.0,
                };
                self.output_grad[r * 2 * action_dim + a] = du + cloned;
                self.output_grad[r * 2 * action_dim + action_dim + a] =
                    inside * (du * log_std.exp() * noise[i] - share);
            }
        }
        let grad = std::mem::take(&mut self.output_grad);
        self.step_actor(net, &grad, (p.actor, p.optimizer, p.learning_rate));
        self.output_grad = grad;
        let temperature_loss = p.learn_temperature.then(|| {
            let gap = log_probs.iter().map(|l| l + p.target_entropy).sum::<f32>() / rows as f32;
            let log_alpha = p.temperature.log_alpha.val();
            let value = crate::inputs::scalar(log_alpha.clone().without_autodiff());
            let mut grads = GradientsParams::new();
            let grad = TensorData::new(vec![-gap], [1]);
            grads.register(p.temperature.log_alpha.id, Tensor::<1>::from_data(grad, &log_alpha.device()));
            let stepped = p.temperature.clone();
            *p.temperature = p.temperature_optimizer.step(p.learning_rate, stepped, grads);
            -(value * gap)
        });
        (self.penalty, self.input_grad) = (log_probs, noise);
        Ok((loss, temperature_loss, measured))
    }
}
