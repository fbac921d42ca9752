//! DDPG's actor: `tanh(mlp(state))`, with a target copy.

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Tensor};
use rand_chacha::ChaCha8Rng;

use super::{Policy, PolicyParts, PolicyPartsMut, PolicyUpdate, finite_loss};
use crate::cloning::Demonstrations;
use crate::critic::Critics;
use crate::fused::{DdpgActor, FusedPolicy};
use crate::{AgentError, AgentShapes, DdpgConfig, Mlp, MlpConfig, polyak_update};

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
