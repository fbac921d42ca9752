//! A learner Cairn does not ship, written only against the public API of `cairn-agents` and `cairn-train`: a
//! goal-conditioned tabular Q-learner for the lever corridor, with its own configuration table `[tabular-q]`.
//!
//! A state is (cell, lever) read from the observation, a goal the same from the goal: 62 x 62 states and goals,
//! 3 actions. Every update is one Q-learning step per transition of the HER batch the trainer samples, towards
//! `r + gamma max_a Q(s', g, a)` (no bootstrap past a terminal transition), clipped to the reachable returns.

use std::path::Path;

use cairn_agents::{ActMode, AgentError, AgentShapes, Learner, Normalizer, TransitionBatch, UpdateStats};
use cairn_explore::Strategy;
use cairn_train::{Actions, Agent, AgentConfig, TrainError};
use serde::{Deserialize, Serialize};

/// The agent's configuration table, `[tabular-q]` in a run's `config.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TabularConfig {
    /// The step towards each target (default 0.5).
    pub learning_rate: f32,
    /// The discount (default 0.98, the paper's).
    pub gamma: f32,
    /// Cells of the corridor: observation entry 0 is the cell divided by `cells - 1` (default 31).
    pub cells: usize,
}

impl Default for TabularConfig {
    fn default() -> Self {
        Self { learning_rate: 0.5, gamma: 0.98, cells: 31 }
    }
}

impl AgentConfig for TabularConfig {
    fn validate(&self) -> Result<(), TrainError> {
        let bad = |key: &str, value: String, allowed: &str| {
            Err(TrainError::OutOfRange { key: format!("tabular-q.{key}"), value, allowed: allowed.into() })
        };
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return bad("learning_rate", self.learning_rate.to_string(), "0 < learning_rate <= 1");
        }
        if !(self.gamma > 0.0 && self.gamma < 1.0) {
            return bad("gamma", self.gamma.to_string(), "0 < gamma < 1");
        }
        if !(2..=1000).contains(&self.cells) {
            return bad("cells", self.cells.to_string(), "2 to 1000");
        }
        Ok(())
    }
}

/// The agent: named `tabular-q`, discrete actions, epsilon-greedy exploration (the trainer's, as DQN's).
///
/// # Panics
/// Never: the name is valid.
#[must_use]
pub fn agent() -> Agent {
    let name = "tabular-q".parse().expect("a valid algorithm name");
    Agent::new(name, Actions::Discrete, Strategy::EpsilonGreedy, |config: TabularConfig, inputs| {
        Ok(Box::new(TabularQ::new(config, inputs.shapes)?))
    })
}

/// What a checkpoint holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Saved {
    q: Vec<f32>,
    updates: u64,
    observation: Normalizer,
    goal: Normalizer,
}

/// The Q table of (state, goal, action).
#[derive(Debug, Clone)]
pub struct TabularQ {
    config: TabularConfig,
    shapes: AgentShapes,
    q: Vec<f32>,
    updates: u64,
    observation: Normalizer,
    goal: Normalizer,
}

impl TabularQ {
    /// A table of zeros (optimistic: every return is at most 0).
    ///
    /// # Errors
    /// Shapes other than the lever corridor's (2 observation and 2 goal entries).
    pub fn new(config: TabularConfig, shapes: AgentShapes) -> Result<Self, AgentError> {
        for (what, expected, got) in [("observation", 2, shapes.observation_dim), ("goal", 2, shapes.goal_dim)] {
            if got != expected {
                return Err(AgentError::Shape { what, expected, got });
            }
        }
        let states = 2 * config.cells;
        Ok(Self {
            q: vec![0.0; states * states * shapes.action_dim],
            updates: 0,
            observation: Normalizer::new(2, 5.0, 0.01),
            goal: Normalizer::new(2, 5.0, 0.01),
            config,
            shapes,
        })
    }

    /// The (cell, lever) index of a 2-entry observation or goal.
    fn state(&self, entries: &[f32]) -> usize {
        let last = self.config.cells - 1;
        let cell = (entries[0] * last as f32).round().clamp(0.0, last as f32) as usize;
        2 * cell + usize::from(entries[1] > 0.5)
    }

    /// The table's row of Q values over actions for an observation and a goal.
    fn row(&self, observation: &[f32], goal: &[f32]) -> std::ops::Range<usize> {
        let states = 2 * self.config.cells;
        let start = (self.state(observation) * states + self.state(goal)) * self.shapes.action_dim;
        start..start + self.shapes.action_dim
    }

    fn check(&self, observations: &[f32], goals: &[f32]) -> Result<usize, AgentError> {
        let rows = observations.len() / 2;
        for (what, values, expected) in [("observations", observations, 2 * rows), ("goals", goals, 2 * rows)] {
            if values.len() != expected || rows == 0 {
                return Err(AgentError::Shape { what, expected: expected.max(2), got: values.len() });
            }
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(AgentError::NonFinite { what, index });
            }
        }
        Ok(rows)
    }
}

fn greedy(values: &[f32]) -> usize {
    values.iter().enumerate().fold(0, |best, (i, &v)| if v > values[best] { i } else { best })
}

impl Learner for TabularQ {
    fn shapes(&self) -> AgentShapes {
        self.shapes
    }

    fn act(&mut self, observations: &[f32], goals: &[f32], _mode: ActMode<'_>) -> Result<Vec<f32>, AgentError> {
        let rows = self.check(observations, goals)?;
        Ok((0..rows)
            .map(|r| {
                let row = self.row(&observations[2 * r..2 * r + 2], &goals[2 * r..2 * r + 2]);
                greedy(&self.q[row]) as f32
            })
            .collect())
    }

    fn observe(&mut self, observations: &[f32], goals: &[f32]) -> Result<(), AgentError> {
        if observations.is_empty() {
            return Ok(());
        }
        self.check(observations, goals)?;
        self.observation.update(observations);
        self.goal.update(goals);
        Ok(())
    }

    fn normalizers(&self) -> (&Normalizer, &Normalizer) {
        (&self.observation, &self.goal)
    }

    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<UpdateStats, AgentError> {
        self.check(batch.observations, batch.goals)?;
        self.check(batch.next_observations, batch.next_goals)?;
        let lowest = -1.0 / (1.0 - self.config.gamma);
        let (mut squared, mut q_sum) = (0.0f32, 0.0f32);
        for i in 0..batch.len {
            let pair = |values: &[f32]| values[2 * i..2 * i + 2].to_vec();
            let next = self.row(&pair(batch.next_observations), &pair(batch.next_goals));
            let best = self.q[next].iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let bootstrap = if batch.dones[i] { 0.0 } else { self.config.gamma * best };
            let target = (batch.rewards[i] + bootstrap).clamp(lowest, 0.0);
            let action = (batch.actions[i].round() as usize).min(self.shapes.action_dim - 1);
            let cell = self.row(&pair(batch.observations), &pair(batch.goals)).start + action;
            let error = target - self.q[cell];
            self.q[cell] += self.config.learning_rate * error;
            squared += error * error;
            q_sum += self.q[cell];
        }
        self.updates += 1;
        let n = batch.len.max(1) as f32;
        Ok(UpdateStats { critic_loss: squared / n, q_mean: q_sum / n, ..UpdateStats::default() })
    }

    fn updates(&self) -> u64 {
        self.updates
    }

    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        let io = |source| AgentError::Io { path: dir.display().to_string(), source };
        std::fs::create_dir_all(dir).map_err(io)?;
        let saved = Saved {
            q: self.q.clone(),
            updates: self.updates,
            observation: self.observation.clone(),
            goal: self.goal.clone(),
        };
        let text = serde_json::to_string(&saved).map_err(|e| io(e.into()))?;
        std::fs::write(dir.join("tabular-q.json"), text).map_err(io)
    }

    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        let path = dir.join("tabular-q.json");
        let refuse = |reason: String| AgentError::Checkpoint { path: path.display().to_string(), reason };
        let text = std::fs::read_to_string(&path).map_err(|e| refuse(e.to_string()))?;
        let saved: Saved = serde_json::from_str(&text).map_err(|e| refuse(e.to_string()))?;
        if saved.q.len() != self.q.len() {
            return Err(refuse(format!("a table of {} entries, this learner's has {}", saved.q.len(), self.q.len())));
        }
        (self.q, self.updates, self.observation, self.goal) = (saved.q, saved.updates, saved.observation, saved.goal);
        Ok(())
    }
}
