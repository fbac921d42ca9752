//! The continuous learners: one actor-critic plumbing, two policies.

use std::path::Path;

use burn::tensor::{Device, Tensor};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::checkpoint::{self, Writer};
use crate::cloning::Demonstrations;
use crate::critic::CriticCore;
use crate::fused::{Cloning, Workspace};
use crate::inputs::{InputStage, bootstrap_discounts, column, to_vec};
use crate::learner::check_rows;
use crate::policy::{DeterministicPolicy, GaussianPolicy, Policy};
use crate::{
    ActMode, AgentError, AgentShapes, CloningConfig, DdpgConfig, Learner, LearnerConfig, Normalizer, SacConfig,
    TransitionBatch, UpdateStats,
};

/// A continuous-action learner: a critic ensemble with targets, input normalisers, counters, and a policy
/// (DDPG's deterministic actor or SAC's Gaussian). Use the aliases [`Ddpg`] and [`Sac`]; the policy trait is
/// internal, so the set of policies is closed.
#[allow(private_bounds)]
pub struct ActorCritic<P: Policy> {
    shapes: AgentShapes,
    config: P::Config,
    learner: LearnerConfig,
    cloning: CloningConfig,
    stage: InputStage,
    core: CriticCore,
    policy: P,
    rng: ChaCha8Rng,
    device: Device,
    train: Device,
    updates: u64,
    /// The fused update's buffers, made at its first update.
    workspace: Option<Box<Workspace>>,
}

/// DDPG with a critic ensemble (the reference's TD3-like DDPG).
pub type Ddpg = ActorCritic<DeterministicPolicy>;
/// Soft actor-critic with a learned temperature.
pub type Sac = ActorCritic<GaussianPolicy>;

impl Ddpg {
    /// A DDPG learner for `shapes`, initialised from `seed`, on `device` (gradients on its autodiff twin).
    ///
    /// # Errors
    /// [`AgentError::Config`] for out-of-range settings.
    pub fn new(shapes: AgentShapes, config: DdpgConfig, seed: u64, device: &Device) -> Result<Self, AgentError> {
        config.validate()?;
        let (learner, critics, cloning) = (config.learner.clone(), config.critics, config.cloning);
        Ok(Self::build(shapes, config, learner, (critics, cloning), seed, device))
    }
}

impl Sac {
    /// A SAC learner for `shapes`, initialised from `seed`, on `device` (gradients on its autodiff twin).
    ///
    /// # Errors
    /// [`AgentError::Config`] for out-of-range settings.
    pub fn new(shapes: AgentShapes, config: SacConfig, seed: u64, device: &Device) -> Result<Self, AgentError> {
        config.validate()?;
        let (learner, critics, cloning) = (config.learner.clone(), config.critics, config.cloning);
        Ok(Self::build(shapes, config, learner, (critics, cloning), seed, device))
    }
}

#[allow(private_bounds, private_interfaces)]
impl<P: Policy> ActorCritic<P>
where
    P::Config: Serialize,
{
    fn build(
        shapes: AgentShapes,
        config: P::Config,
        learner: LearnerConfig,
        (critics, cloning): (usize, CloningConfig),
        seed: u64,
        device: &Device,
    ) -> Self {
        let device = device.clone().without_autodiff();
        let train = device.clone().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let input = shapes.state_dim() + shapes.action_dim;
        let core = CriticCore::new(critics, input, &learner.hidden, learner.learning_rate, &train, &mut rng);
        let policy = P::new(&config, &shapes, &train, &mut rng);
        let stage = InputStage::new(shapes, learner.normalizer_clip, learner.normalizer_epsilon);
        Self { shapes, config, learner, cloning, stage, core, policy, rng, device, train, updates: 0, workspace: None }
    }

    /// The learner's configuration.
    pub fn config(&self) -> &P::Config {
        &self.config
    }

    /// SAC's temperature (`None` for DDPG).
    pub fn temperature(&self) -> Option<f32> {
        self.policy.temperature()
    }

    /// The update off the graph (`ddpg.fused`, `sac.fused`), when the policy has it on; `None` when the graph's
    /// update is to run.
    fn update_fused(&mut self, batch: &TransitionBatch<'_>) -> Result<Option<UpdateStats>, AgentError> {
        let cloning = (batch.demonstrations > 0 && self.cloning.weight > 0.0)
            .then_some(Cloning { rows: batch.demonstrations, config: self.cloning });
        let Some(policy) = self.policy.fused(self.updates) else {
            return Ok(None);
        };
        let workspace = self.workspace.get_or_insert_with(Box::default);
        let learner = (&mut self.stage, &self.learner);
        let Some(update) = workspace.update(learner, &mut self.core, policy, (batch, cloning), &mut self.rng)? else {
            return Ok(None);
        };
        self.core.soft_update(self.learner.polyak);
        self.policy.soft_update(self.learner.polyak);
        self.updates += 1;
        // burn-autodiff frees its bookkeeping of dropped tensors (every step's replaced weights: about 30 KB an
        // update) only in a backward pass, which the fused update never runs: one of a single element does.
        let _ = Tensor::<1>::zeros([1], &self.train).require_grad().sum().backward();
        Ok(Some(UpdateStats {
            critic_loss: update.critic.loss,
            q_mean: update.critic.q_mean,
            actor_loss: update.actor_loss,
            temperature: self.policy.temperature(),
            temperature_loss: update.temperature_loss,
            cloning_loss: update.cloning.map(|c| c.loss),
            cloning_accepted: update.cloning.map(|c| c.accepted),
        }))
    }

    fn bootstrap_target(&mut self, batch: &TransitionBatch<'_>) -> Tensor<2> {
        let next_state = self.stage.tensor(batch.next_observations, batch.next_goals, None, &self.device);
        let (next_action, penalty) = self.policy.target_action(&next_state, &self.device, &mut self.rng);
        let mut next_q = self.core.targets.min(&Tensor::cat(vec![next_state, next_action], 1));
        if let Some(penalty) = penalty {
            next_q = next_q - penalty;
        }
        let rewards = column(batch.rewards, &self.device);
        let target = rewards + bootstrap_discounts(batch, self.learner.gamma, &self.device) * next_q;
        match self.learner.target_range() {
            Some((low, high)) => target.clamp(low, high),
            None => target,
        }
    }
}

#[allow(private_bounds)]
impl<P: Policy> Learner for ActorCritic<P>
where
    P::Config: Serialize + serde::de::DeserializeOwned + PartialEq,
{
    fn shapes(&self) -> AgentShapes {
        self.shapes
    }

    fn act(&mut self, observations: &[f32], goals: &[f32], mode: ActMode<'_>) -> Result<Vec<f32>, AgentError> {
        let rows = check_rows(&self.shapes, observations, goals)?;
        let scale = match mode {
            ActMode::Deterministic => None,
            ActMode::Behaviour { std_scale } => {
                crate::error::check_input("std_scale", std_scale, rows)?;
                Some(std_scale)
            }
        };
        let state = self.stage.tensor(observations, goals, None, &self.device);
        Ok(to_vec(self.policy.act(state, scale, &self.device, &mut self.rng)))
    }

    fn observe(&mut self, observations: &[f32], goals: &[f32]) -> Result<(), AgentError> {
        check_rows(&self.shapes, observations, goals)?;
        self.stage.update(observations, goals);
        Ok(())
    }

    fn normalizers(&self) -> (&Normalizer, &Normalizer) {
        (&self.stage.observation, &self.stage.goal)
    }

    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<UpdateStats, AgentError> {
        batch.validate(&self.shapes, self.shapes.action_dim)?;
        if let Some(stats) = self.update_fused(batch)? {
            return Ok(stats);
        }
        let target = self.bootstrap_target(batch);
        let state_action = self.stage.tensor(
            batch.observations,
            batch.goals,
            Some((batch.actions, self.shapes.action_dim)),
            &self.train,
        );
        let critic = self.core.update(&state_action, &target)?;
        let state = state_action.clone().narrow(1, 0, self.shapes.state_dim());
        let frozen = self.core.frozen();
        let demonstrations = (batch.demonstrations > 0).then(|| Demonstrations {
            rows: batch.demonstrations,
            actions: state_action.narrow(0, batch.len - batch.demonstrations, batch.demonstrations).narrow(
                1,
                self.shapes.state_dim(),
                self.shapes.action_dim,
            ),
            config: self.cloning,
        });
        let demonstrations = demonstrations.filter(|d| d.config.weight > 0.0);
        let policy =
            self.policy.update(&state, &frozen, demonstrations.as_ref(), self.updates, &self.train, &mut self.rng)?;
        self.core.soft_update(self.learner.polyak);
        self.policy.soft_update(self.learner.polyak);
        self.updates += 1;
        Ok(UpdateStats {
            critic_loss: critic.loss,
            q_mean: critic.q_mean,
            actor_loss: policy.map(|p| p.actor_loss),
            temperature: self.policy.temperature(),
            temperature_loss: policy.and_then(|p| p.temperature_loss),
            cloning_loss: policy.and_then(|p| p.cloning.map(|c| c.loss)),
            cloning_accepted: policy.and_then(|p| p.cloning.map(|c| c.accepted)),
        })
    }

    fn updates(&self) -> u64 {
        self.updates
    }

    fn discount(&self) -> Option<f32> {
        Some(self.learner.gamma)
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        let writer = Writer::new(dir)?;
        writer.module("critics", &self.core.critics)?;
        writer.module("target_critics", &self.core.targets)?;
        writer.optimizer("critics", &self.core.optimizer)?;
        let parts = self.policy.parts();
        writer.module("actor", parts.actor)?;
        writer.optimizer("actor", parts.actor_optimizer)?;
        if let Some(target) = parts.target_actor {
            writer.module("target_actor", target)?;
        }
        if let Some(temperature) = parts.temperature {
            writer.module("temperature", temperature)?;
        }
        if let Some(optimizer) = parts.temperature_optimizer {
            writer.optimizer("temperature", optimizer)?;
        }
        writer.finish(&checkpoint::meta(dir, P::KIND, self.shapes, &self.config, &self.stage, self.updates, &self.rng)?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        let (meta, rng) = checkpoint::read_checked(dir, P::KIND, &self.shapes, &self.config)?;
        // Load into copies, so that a failure half way leaves `self` untouched.
        let mut critics = self.core.critics.clone();
        let mut targets = self.core.targets.clone();
        let mut critic_optimizer = self.core.optimizer.clone();
        checkpoint::load_module(dir, "critics", &mut critics)?;
        checkpoint::load_module(dir, "target_critics", &mut targets)?;
        checkpoint::load_optimizer(dir, "critics", &mut critic_optimizer)?;
        let mut policy = P::new(&self.config, &self.shapes, &self.train, &mut ChaCha8Rng::seed_from_u64(0));
        {
            let parts = policy.parts_mut();
            checkpoint::load_module(dir, "actor", parts.actor)?;
            checkpoint::load_optimizer(dir, "actor", parts.actor_optimizer)?;
            if let Some(target) = parts.target_actor {
                checkpoint::load_module(dir, "target_actor", target)?;
            }
            if let Some(temperature) = parts.temperature {
                checkpoint::load_module(dir, "temperature", temperature)?;
            }
            if let Some(optimizer) = parts.temperature_optimizer {
                checkpoint::load_optimizer(dir, "temperature", optimizer)?;
            }
        }
        self.core.critics = critics;
        self.core.targets = targets;
        self.core.optimizer = critic_optimizer;
        self.policy = policy;
        self.stage.observation = meta.observation_normalizer;
        self.stage.goal = meta.goal_normalizer;
        self.updates = meta.updates;
        self.rng = rng;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::Device;

    use super::*;

    fn update_on(learner: &mut impl Learner) {
        update_with(learner, 0);
    }

    fn update_with(learner: &mut impl Learner, demonstrations: usize) {
        let batch = TransitionBatch {
            len: 2,
            observations: &[0.1, 0.2, -0.3, 0.4],
            goals: &[1.0, -1.0],
            actions: &[0.5, -0.5],
            rewards: &[-1.0, 0.0],
            next_observations: &[0.15, 0.15, -0.2, 0.3],
            next_goals: &[1.0, -1.0],
            dones: &[false, false],
            demonstrations,
            return_steps: &[],
        };
        learner.update(&batch).unwrap();
    }

    /// The side-by-side tests in `tests/fused.rs` would pass if the fused update quietly fell back to the graph's:
    /// this one checks that it ran, and only when asked for.
    #[test]
    fn the_fused_update_runs_when_switched_on_and_only_then() {
        let shapes = AgentShapes { observation_dim: 2, goal_dim: 1, action_dim: 1 };
        let mut config = DdpgConfig { fused: true, ..DdpgConfig::default() };
        config.learner.hidden = vec![8];
        let mut fused = Ddpg::new(shapes, config.clone(), 3, &Device::flex()).unwrap();
        for _ in 0..3 {
            update_on(&mut fused);
        }
        // A batch with a demonstration row (the cloning term due) too.
        update_with(&mut fused, 1);
        assert_eq!(fused.workspace.as_ref().map(|w| w.updates), Some(4));
        let mut graph = Ddpg::new(shapes, DdpgConfig { fused: false, ..config }, 3, &Device::flex()).unwrap();
        update_on(&mut graph);
        assert!(graph.workspace.is_none());
        let mut sac = SacConfig { fused: true, ..SacConfig::default() };
        sac.learner.hidden = vec![8];
        let mut fused = Sac::new(shapes, sac.clone(), 3, &Device::flex()).unwrap();
        update_on(&mut fused);
        update_on(&mut fused);
        assert_eq!(fused.workspace.as_ref().map(|w| w.updates), Some(2));
        let mut graph = Sac::new(shapes, SacConfig { fused: false, ..sac }, 3, &Device::flex()).unwrap();
        update_on(&mut graph);
        assert!(graph.workspace.is_none());
    }
}
