//! The two actors of the continuous learners: DDPG's deterministic tanh actor (`deterministic`) and SAC's squashed
//! Gaussian with its learned temperature (`gaussian`), behind one internal trait.

mod deterministic;
mod gaussian;

use burn::optim::ModuleOptimizer;
use burn::tensor::{Device, Tensor};
use rand_chacha::ChaCha8Rng;

pub use deterministic::DeterministicPolicy;
pub use gaussian::{GaussianPolicy, Temperature, squashed_gaussian};

use crate::cloning::{CloningUpdate, Demonstrations};
use crate::critic::Critics;
use crate::fused::FusedPolicy;
use crate::inputs::scalar;
use crate::{AgentError, AgentShapes, Mlp};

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

/// The value of `loss`, or [`AgentError::Diverged`] naming `what` when it is not finite (before any step is taken).
pub(super) fn finite_loss(what: &'static str, loss: &Tensor<1>) -> Result<f32, AgentError> {
    let value = scalar(loss.clone().without_autodiff());
    if value.is_finite() { Ok(value) } else { Err(AgentError::Diverged { what, value }) }
}
