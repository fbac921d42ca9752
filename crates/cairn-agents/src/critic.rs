//! The critic ensemble shared by DDPG and SAC: `n` Q networks, their targets, one optimiser.

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand::Rng;

use crate::inputs::scalar;
use crate::{AgentError, Mlp, MlpConfig, polyak_update};

/// `n` independent Q networks over `[observation, goal, action]`; their minimum is the value estimate.
#[derive(Module, Debug)]
pub struct Critics {
    nets: Vec<Mlp>,
}

impl Critics {
    /// `count` critics of the given sizes (input = state + action, output 1).
    pub fn new(count: usize, input: usize, hidden: &[usize], device: &Device, rng: &mut impl Rng) -> Self {
        let config = MlpConfig { input, hidden: hidden.to_vec(), output: 1, output_gain: 1.0 };
        Self { nets: (0..count).map(|_| config.init(device, rng)).collect() }
    }

    /// A placeholder with no critics, for moving an ensemble out of a field while it is stepped.
    pub(crate) fn empty() -> Self {
        Self { nets: Vec::new() }
    }

    /// The Q networks.
    pub(crate) fn nets(&self) -> &[Mlp] {
        &self.nets
    }

    /// Every critic's value.
    ///
    /// # Shapes
    /// - input: `[batch, state + action]`
    /// - output: `count` tensors `[batch, 1]`
    #[must_use]
    pub fn forward_all(&self, input: &Tensor<2>) -> Vec<Tensor<2>> {
        self.nets.iter().map(|net| net.forward(input.clone())).collect()
    }

    /// The value the actor climbs: the minimum over critics ([`ActorValue::Min`](crate::ActorValue::Min)), or the first critic's
    /// ([`ActorValue::First`](crate::ActorValue::First), TD3's), `[batch, 1]`.
    #[must_use]
    pub fn for_actor(&self, input: &Tensor<2>, value: crate::ActorValue) -> Tensor<2> {
        match value {
            crate::ActorValue::Min => self.min(input),
            crate::ActorValue::First => self.nets[0].forward(input.clone()),
        }
    }

    /// The minimum over critics, `[batch, 1]`.
    #[must_use]
    pub fn min(&self, input: &Tensor<2>) -> Tensor<2> {
        let mut values = self.forward_all(input).into_iter();
        let first = values.next().expect("at least one critic");
        values.fold(first, Tensor::min_pair)
    }
}

/// Critics on the autodiff device, their targets off it, and the critics' Adam.
pub(crate) struct CriticCore {
    pub critics: Critics,
    pub targets: Critics,
    pub optimizer: ModuleOptimizer,
    pub learning_rate: f64,
}

/// What one critic update measured.
pub(crate) struct CriticUpdate {
    pub loss: f32,
    pub q_mean: f32,
}

impl CriticCore {
    pub fn new(
        count: usize,
        input: usize,
        hidden: &[usize],
        learning_rate: f64,
        train: &Device,
        rng: &mut impl Rng,
    ) -> Self {
        let critics = Critics::new(count, input, hidden, train, rng);
        let targets = critics.valid();
        Self { critics, targets, optimizer: crate::optim::adam(), learning_rate }
    }

    /// One gradient step of every critic towards `target` (`[batch, 1]`, off the graph) on `input` (`[batch,
    /// state + action]`): the loss is the sum over critics of the mean squared error.
    pub fn update(&mut self, input: &Tensor<2>, target: &Tensor<2>) -> Result<CriticUpdate, AgentError> {
        let values = self.critics.forward_all(input);
        let q_mean = values[0].clone().detach().mean();
        let loss = values
            .into_iter()
            .map(|q| (q - target.clone()).square().mean())
            .reduce(|a, b| a + b)
            .expect("at least one critic");
        let loss_value = scalar(loss.clone().without_autodiff());
        if !loss_value.is_finite() {
            return Err(AgentError::Diverged { what: "critic", value: loss_value });
        }
        let grads = GradientsParams::from_grads(loss.backward(), &self.critics);
        // Moved out (not cloned) so the optimiser holds the only handle to each weight and updates it in place.
        let critics = std::mem::replace(&mut self.critics, Critics::empty());
        self.critics = self.optimizer.step(self.learning_rate, critics, grads);
        Ok(CriticUpdate { loss: loss_value, q_mean: scalar(q_mean.without_autodiff()) })
    }

    /// The critics without gradients for their own weights (the actor's loss flows through them).
    pub fn frozen(&self) -> Critics {
        self.critics.clone().no_grad()
    }

    pub fn soft_update(&mut self, tau: f32) {
        let targets = std::mem::replace(&mut self.targets, Critics::empty());
        self.targets = polyak_update(targets, &self.critics, tau);
    }
}
