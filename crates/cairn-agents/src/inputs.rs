//! Turning flat `f32` rows into network input tensors: normalise observation and goal, append actions.

use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};

use crate::{AgentError, Normalizer, error::check_input};

/// The sizes every learner is built for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct AgentShapes {
    /// Entries of an observation.
    pub observation_dim: usize,
    /// Entries of a goal.
    pub goal_dim: usize,
    /// Entries of an action (continuous learners) or number of actions (DQN).
    pub action_dim: usize,
}

impl AgentShapes {
    /// Entries of the network input: observation and goal.
    #[must_use]
    pub fn state_dim(&self) -> usize {
        self.observation_dim + self.goal_dim
    }
}

/// A batch of transitions as flat row-major slices, `len` rows each.
///
/// This is what a replay buffer's sampled batch exposes (`cairn-her`'s `Batch` converts into it).
#[derive(Debug, Clone, Copy)]
pub struct TransitionBatch<'a> {
    /// Rows.
    pub len: usize,
    /// `len x observation_dim`.
    pub observations: &'a [f32],
    /// `len x goal_dim`: the goal input at `s_t`.
    pub goals: &'a [f32],
    /// `len x action_dim` (DQN: one entry, the action index).
    pub actions: &'a [f32],
    /// `len`.
    pub rewards: &'a [f32],
    /// `len x observation_dim`.
    pub next_observations: &'a [f32],
    /// `len x goal_dim`: the goal input at `s_{t+1}`.
    pub next_goals: &'a [f32],
    /// `len`: whether bootstrapping stops after the transition (a terminal state, never a time limit).
    pub dones: &'a [bool],
    /// How many of the rows, at the end of the batch, are demonstrations: the continuous learners add the
    /// behaviour-cloning term of their `cloning` configuration on them; 0 for none.
    pub demonstrations: usize,
    /// `len`, or empty for one step everywhere: the transitions `m` each row's reward sums (n-step returns, `cairn-her`'s
    /// `n_step`), so its bootstrap is discounted by `gamma^m`. At least 1.
    pub return_steps: &'a [u32],
}

impl<'a> From<&'a cairn_her::Batch> for TransitionBatch<'a> {
    fn from(batch: &'a cairn_her::Batch) -> Self {
        Self {
            len: batch.len(),
            observations: batch.observations(),
            goals: batch.goals(),
            actions: batch.actions(),
            rewards: batch.rewards(),
            next_observations: batch.next_observations(),
            next_goals: batch.next_goals(),
            dones: batch.dones(),
            demonstrations: 0,
            return_steps: batch.return_steps(),
        }
    }
}

impl TransitionBatch<'_> {
    /// Checks every slice against `shapes` (`action_entries`: entries per action row) and for finite values.
    pub(crate) fn validate(&self, shapes: &AgentShapes, action_entries: usize) -> Result<(), AgentError> {
        let n = self.len;
        if n == 0 {
            return Err(AgentError::Shape { what: "batch", expected: 1, got: 0 });
        }
        check_input("batch observations", self.observations, n * shapes.observation_dim)?;
        check_input("batch next observations", self.next_observations, n * shapes.observation_dim)?;
        check_input("batch goals", self.goals, n * shapes.goal_dim)?;
        check_input("batch next goals", self.next_goals, n * shapes.goal_dim)?;
        check_input("batch actions", self.actions, n * action_entries)?;
        check_input("batch rewards", self.rewards, n)?;
        if self.dones.len() != n {
            return Err(AgentError::Shape { what: "batch dones", expected: n, got: self.dones.len() });
        }
        if !self.return_steps.is_empty() && self.return_steps.len() != n {
            return Err(AgentError::Shape { what: "batch return steps", expected: n, got: self.return_steps.len() });
        }
        if let Some(&steps) = self.return_steps.iter().find(|&&m| m == 0) {
            return Err(AgentError::Shape {
                what: "batch return steps (each at least 1)",
                expected: 1,
                got: steps as usize,
            });
        }
        if self.demonstrations > n {
            return Err(AgentError::Shape {
                what: "batch demonstration rows (at most the batch's)",
                expected: n,
                got: self.demonstrations,
            });
        }
        Ok(())
    }
}

/// The observation and goal normalisers and a reusable staging buffer.
#[derive(Debug, Clone)]
pub(crate) struct InputStage {
    pub shapes: AgentShapes,
    pub observation: Normalizer,
    pub goal: Normalizer,
    buffer: Vec<f32>,
}

impl InputStage {
    pub fn new(shapes: AgentShapes, clip: f32, epsilon: f32) -> Self {
        Self {
            shapes,
            observation: Normalizer::new(shapes.observation_dim, clip, epsilon),
            goal: Normalizer::new(shapes.goal_dim, clip, epsilon),
            buffer: Vec::new(),
        }
    }

    /// `[rows, observation + goal (+ extra)]`: normalised observation, normalised goal, then `extra` rows verbatim.
    pub fn tensor(
        &mut self,
        observations: &[f32],
        goals: &[f32],
        extra: Option<(&[f32], usize)>,
        device: &Device,
    ) -> Tensor<2> {
        let width = self.fill(observations, goals, extra, None);
        let rows = self.buffer.len() / width.max(1);
        Tensor::from_data(TensorData::new(self.buffer.clone(), [rows, width]), device)
    }

    /// The rows [`Self::tensor`] makes, written into `out` (or the stage's own buffer when `None`); returns the
    /// width of a row.
    pub fn fill(
        &mut self,
        observations: &[f32],
        goals: &[f32],
        extra: Option<(&[f32], usize)>,
        out: Option<&mut Vec<f32>>,
    ) -> usize {
        let s = self.shapes;
        let rows = observations.len() / s.observation_dim.max(1);
        let width = s.state_dim() + extra.map_or(0, |(_, d)| d);
        let out = out.unwrap_or(&mut self.buffer);
        out.clear();
        out.resize(rows * width, 0.0);
        self.observation.normalize_into(observations, out, width, 0);
        self.goal.normalize_into(goals, out, width, s.observation_dim);
        if let Some((values, dim)) = extra {
            for (r, row) in values.chunks_exact(dim).enumerate() {
                out[r * width + s.state_dim()..(r + 1) * width].copy_from_slice(row);
            }
        }
        width
    }

    /// Adds an episode's observations and goals to the statistics.
    pub fn update(&mut self, observations: &[f32], goals: &[f32]) {
        self.observation.update(observations);
        self.goal.update(goals);
    }
}

/// `[rows, 1]`: the bootstrap's factor, 0 where the transition is terminal, else `gamma^m` for a row of `m` return
/// steps (`gamma` for a one-step row).
pub(crate) fn bootstrap_discounts(batch: &TransitionBatch<'_>, gamma: f32, device: &Device) -> Tensor<2> {
    let values: Vec<f32> = discounts(batch, gamma).collect();
    Tensor::from_data(TensorData::new(values, [batch.dones.len(), 1]), device)
}

/// Each row's bootstrap factor, as [`bootstrap_discounts`] lays them out.
pub(crate) fn discounts<'a>(batch: &'a TransitionBatch<'_>, gamma: f32) -> impl Iterator<Item = f32> + 'a {
    let steps = |i: usize| batch.return_steps.get(i).map_or(1, |&m| m as i32);
    batch.dones.iter().enumerate().map(move |(i, &d)| if d { 0.0 } else { gamma.powi(steps(i)) })
}

/// A column tensor `[rows, 1]` from a slice.
pub(crate) fn column(values: &[f32], device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values.to_vec(), [values.len(), 1]), device)
}

/// Reads a 2-D tensor back into a flat vector.
pub(crate) fn to_vec(t: Tensor<2>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().expect("float tensor")
}

/// Reads a one-element tensor.
pub(crate) fn scalar(t: Tensor<1>) -> f32 {
    t.into_data().try_to_vec::<f32>().expect("float tensor")[0]
}
