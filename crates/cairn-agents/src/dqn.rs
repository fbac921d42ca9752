//! Double DQN for discrete actions.

use std::path::Path;

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::tensor::{Device, Int, Tensor, TensorData};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::checkpoint::{self, Writer};
use crate::inputs::{InputStage, bootstrap_discounts, column, scalar};
use crate::learner::check_rows;
use crate::{
    ActMode, AgentError, AgentShapes, DqnConfig, Learner, Mlp, MlpConfig, Normalizer, TransitionBatch, UpdateStats,
    polyak_update,
};

/// Double DQN with a Polyak-averaged target network (`shapes.action_dim` is the number of actions).
pub struct Dqn {
    shapes: AgentShapes,
    config: DqnConfig,
    stage: InputStage,
    network: Mlp,
    target: Mlp,
    optimizer: ModuleOptimizer,
    rng: ChaCha8Rng,
    device: Device,
    train: Device,
    updates: u64,
}

impl Dqn {
    /// A DQN learner for `shapes` (`action_dim` = number of actions), initialised from `seed`.
    ///
    /// # Errors
    /// [`AgentError::Config`] for out-of-range settings.
    pub fn new(shapes: AgentShapes, config: DqnConfig, seed: u64, device: &Device) -> Result<Self, AgentError> {
        config.validate()?;
        if shapes.action_dim < 2 {
            return Err(crate::config::out_of_range("action_dim", shapes.action_dim, "at least 2 actions"));
        }
        let device = device.clone().without_autodiff();
        let train = device.clone().autodiff();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mlp = MlpConfig {
            input: shapes.state_dim(),
            hidden: config.learner.hidden.clone(),
            output: shapes.action_dim,
            output_gain: 1.0,
        };
        let network = mlp.init(&train, &mut rng);
        let target = network.valid();
        let stage = InputStage::new(shapes, config.learner.normalizer_clip, config.learner.normalizer_epsilon);
        Ok(Self {
            shapes,
            config,
            stage,
            network,
            target,
            optimizer: crate::optim::adam(),
            rng,
            device,
            train,
            updates: 0,
        })
    }

    /// Q values of every action, `rows x actions`, off the graph.
    ///
    /// # Errors
    /// Slices of the wrong length or with non-finite values.
    pub fn q_values(&mut self, observations: &[f32], goals: &[f32]) -> Result<Vec<f32>, AgentError> {
        check_rows(&self.shapes, observations, goals)?;
        let state = self.stage.tensor(observations, goals, None, &self.device);
        Ok(crate::inputs::to_vec(self.network.valid().forward(state)))
    }

    fn action_indices(actions: &[f32], n: usize, device: &Device) -> Result<Tensor<2, Int>, AgentError> {
        let mut indices = Vec::with_capacity(actions.len());
        for (index, &a) in actions.iter().enumerate() {
            if a < 0.0 || a.fract() != 0.0 || a as usize >= n {
                return Err(AgentError::NonFinite { what: "batch actions (not an action index)", index });
            }
            indices.push(a as i64);
        }
        Ok(Tensor::from_data(TensorData::new(indices, [actions.len(), 1]), device))
    }
}

impl Learner for Dqn {
    fn shapes(&self) -> AgentShapes {
        self.shapes
    }

    fn act(&mut self, observations: &[f32], goals: &[f32], _: ActMode<'_>) -> Result<Vec<f32>, AgentError> {
        let rows = check_rows(&self.shapes, observations, goals)?;
        let state = self.stage.tensor(observations, goals, None, &self.device);
        let best = self.network.valid().forward(state).argmax(1);
        let values = best.into_data().convert::<i64>().try_to_vec::<i64>().expect("int tensor");
        debug_assert_eq!(values.len(), rows);
        Ok(values.into_iter().map(|a| a as f32).collect())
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
        batch.validate(&self.shapes, 1)?;
        let n = self.shapes.action_dim;
        let actions = Self::action_indices(batch.actions, n, &self.train)?;
        let next_state = self.stage.tensor(batch.next_observations, batch.next_goals, None, &self.device);
        let next_target = self.target.forward(next_state.clone());
        let next_q = if self.config.double {
            let best = self.network.valid().forward(next_state).argmax(1);
            next_target.gather(1, best)
        } else {
            next_target.max_dim(1)
        };
        let mut target = column(batch.rewards, &self.device)
            + bootstrap_discounts(batch, self.config.learner.gamma, &self.device) * next_q;
        if let Some((low, high)) = self.config.learner.target_range() {
            target = target.clamp(low, high);
        }
        let state = self.stage.tensor(batch.observations, batch.goals, None, &self.train);
        let q = self.network.forward(state).gather(1, actions);
        let q_mean = scalar(q.clone().detach().mean().without_autodiff());
        let loss = (q - target).square().mean();
        let loss_value = scalar(loss.clone().without_autodiff());
        if !loss_value.is_finite() {
            return Err(AgentError::Diverged { what: "Q", value: loss_value });
        }
        let grads = GradientsParams::from_grads(loss.backward(), &self.network);
        let network = std::mem::replace(&mut self.network, Mlp::empty());
        self.network = self.optimizer.step(self.config.learner.learning_rate, network, grads);
        let target = std::mem::replace(&mut self.target, Mlp::empty());
        self.target = polyak_update(target, &self.network, self.config.learner.polyak);
        self.updates += 1;
        Ok(UpdateStats { critic_loss: loss_value, q_mean, ..UpdateStats::default() })
    }

    fn updates(&self) -> u64 {
        self.updates
    }

    fn discount(&self) -> Option<f32> {
        Some(self.config.learner.gamma)
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        let writer = Writer::new(dir)?;
        writer.module("network", &self.network)?;
        writer.module("target", &self.target)?;
        writer.optimizer("network", &self.optimizer)?;
        writer.finish(&checkpoint::meta(dir, "dqn", self.shapes, &self.config, &self.stage, self.updates, &self.rng)?)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        let (meta, rng) = checkpoint::read_checked(dir, "dqn", &self.shapes, &self.config)?;
        let mut network = self.network.clone();
        let mut target = self.target.clone();
        let mut optimizer = self.optimizer.clone();
        checkpoint::load_module(dir, "network", &mut network)?;
        checkpoint::load_module(dir, "target", &mut target)?;
        checkpoint::load_optimizer(dir, "network", &mut optimizer)?;
        self.network = network;
        self.target = target;
        self.optimizer = optimizer;
        self.stage.observation = meta.observation_normalizer;
        self.stage.goal = meta.goal_normalizer;
        self.updates = meta.updates;
        self.rng = rng;
        Ok(())
    }
}
