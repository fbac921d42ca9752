//! The interface every learner offers to a trainer.

use std::path::Path;

use serde::{Deserialize, Serialize};

use cairn_env::Episode;

use crate::{AgentError, AgentShapes, Normalizer, TransitionBatch};

/// How to act.
#[derive(Debug, Clone, Copy)]
pub enum ActMode<'a> {
    /// The deterministic policy: DDPG's actor, SAC's `tanh(mean)`, DQN's greedy action. Used for tests.
    Deterministic,
    /// The behaviour policy. SAC samples with its std multiplied by `std_scale[row]` (adaptive exploration; 1 is the
    /// unscaled policy); DDPG and DQN return their deterministic action, to which the trainer's exploration
    /// strategy (`cairn-explore`) adds noise or random actions.
    Behaviour {
        /// One factor per row of the batch.
        std_scale: &'a [f32],
    },
}

/// What one update measured.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct UpdateStats {
    /// Sum over critics of the mean squared TD error (DQN: of the Q network).
    pub critic_loss: f32,
    /// Mean Q value of the batch's actions under the first critic.
    pub q_mean: f32,
    /// The actor's loss, when the actor was updated.
    pub actor_loss: Option<f32>,
    /// SAC's temperature after the update.
    pub temperature: Option<f32>,
    /// SAC's temperature loss, when the temperature was updated.
    pub temperature_loss: Option<f32>,
    /// The behaviour-cloning loss (before its weight), when the actor was updated on demonstration rows.
    pub cloning_loss: Option<f32>,
    /// The share of demonstration rows the Q-filter kept, when the actor was updated on them.
    pub cloning_accepted: Option<f32>,
}

/// A goal-conditioned learner: acts on batches of (observation, goal), learns from sampled transitions, and saves
/// and loads itself. A learner is `Send`, so a run can train on another thread than the one that made it.
pub trait Learner: Send {
    /// The sizes the learner was built for.
    fn shapes(&self) -> AgentShapes;

    /// Actions for `observations` / `goals` (`rows x observation_dim`, `rows x goal_dim`), one forward pass for the
    /// whole batch. Continuous learners return `rows x action_dim` entries in `[-1, 1]`; DQN returns one entry per
    /// row, the action index.
    ///
    /// # Errors
    /// Slices of the wrong length or with non-finite values.
    fn act(&mut self, observations: &[f32], goals: &[f32], mode: ActMode<'_>) -> Result<Vec<f32>, AgentError>;

    /// Adds observations and goals (e.g. of a finished episode) to the input normalisers.
    ///
    /// # Errors
    /// Slices whose lengths are not multiples of the shapes, or with non-finite values.
    fn observe(&mut self, observations: &[f32], goals: &[f32]) -> Result<(), AgentError>;

    /// Adds a finished training episode to the input normalisers, as the reference does: the observation and the
    /// *achieved* goal of every state after the reset.
    ///
    /// The goal normaliser must see achieved goals, not the episode's desired goals: the goals a learner is trained
    /// on are mostly hindsight goals (achieved goals of later states), and a task whose final goal is a constant
    /// would otherwise give the goal statistics no spread, so every relabelled goal more than a few `epsilon` away
    /// would be clipped at the network input.
    ///
    /// # Errors
    /// An episode of other shapes, or with non-finite values.
    fn observe_episode(&mut self, episode: &Episode) -> Result<(), AgentError> {
        if episode.is_empty() {
            return Ok(());
        }
        self.observe(&episode.observations[episode.observation_dim..], &episode.achieved_goals[episode.goal_dim..])
    }

    /// The observation and goal normalisers the network inputs go through.
    fn normalizers(&self) -> (&Normalizer, &Normalizer);

    /// One optimisation step on a batch.
    ///
    /// # Errors
    /// A malformed batch, or a diverged loss (the networks are left as they were).
    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<UpdateStats, AgentError>;

    /// Updates done so far.
    fn updates(&self) -> u64;

    /// The discount `gamma` of the learner's targets, which an n-step replay (`cairn-her`'s `n_step`) must sum its
    /// rewards with; `None` (the default) for a learner that does not say, which then trains on one-step rows only.
    fn discount(&self) -> Option<f32> {
        None
    }

    /// Writes a checkpoint directory (replacing an existing one only once the new one is complete).
    ///
    /// # Errors
    /// I/O errors.
    fn save(&self, dir: &Path) -> Result<(), AgentError>;

    /// Restores a checkpoint written by [`Learner::save`] of a learner of the same kind, configuration and shapes.
    ///
    /// # Errors
    /// A missing, corrupt or truncated checkpoint, or one of another learner or task; `self` is unchanged then.
    fn load(&mut self, dir: &Path) -> Result<(), AgentError>;
}

pub(crate) fn check_rows(shapes: &AgentShapes, observations: &[f32], goals: &[f32]) -> Result<usize, AgentError> {
    let rows = observations.len() / shapes.observation_dim.max(1);
    crate::error::check_input("observations", observations, rows * shapes.observation_dim)?;
    crate::error::check_input("goals", goals, rows * shapes.goal_dim)?;
    if rows == 0 {
        return Err(AgentError::Shape { what: "observations", expected: shapes.observation_dim, got: 0 });
    }
    Ok(rows)
}
