//! An exploration strategy Cairn does not ship, written against `cairn-explore`'s public trait: epsilon-greedy
//! whose epsilon for subtask `k` is `1 - s_k`, floored, where `s_k` is the last chained test success of `k` (a
//! harsher adaptive exploration than the paper's, which averages `s_k` over epochs). Its state, the successes, is
//! checkpointed, it logs one column per subtask, `epsilon_k`, and its floor is set in its own configuration
//! table, `[last-test-epsilon]` (`--set last-test-epsilon.floor=0.1`).

use cairn_env::ActionSpace;
use cairn_explore::{Exploration, ExploreError, Strategy};
use cairn_train::{ExplorationTable, OwnExploration, TrainError};
use rand::{Rng, RngCore};
use serde::{Deserialize, Serialize};

/// The table `[last-test-epsilon]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LastTestEpsilonConfig {
    /// The lowest epsilon, in `[0, 1]`. Default 0.05, the paper's DQN floor.
    pub floor: f32,
}

impl Default for LastTestEpsilonConfig {
    fn default() -> Self {
        Self { floor: 0.05 }
    }
}

impl ExplorationTable for LastTestEpsilonConfig {
    fn validate(&self) -> Result<(), TrainError> {
        if (0.0..=1.0).contains(&self.floor) {
            Ok(())
        } else {
            Err(TrainError::OutOfRange {
                key: "last-test-epsilon.floor".into(),
                value: self.floor.to_string(),
                allowed: "0 to 1".into(),
            })
        }
    }
}

/// The strategy as a value an agent explores with (`agent.with_own_exploration(exploration::own())`).
///
/// # Panics
/// Never: the name is valid.
#[must_use]
pub fn own() -> OwnExploration {
    OwnExploration::new("last-test-epsilon", |config: LastTestEpsilonConfig, inputs| {
        Ok(Box::new(LastTestEpsilon::new(inputs.subtasks, config.floor)) as Box<dyn Exploration>)
    })
    .expect("a valid name")
}

/// Epsilon-greedy driven by the last test.
#[derive(Debug, Clone, PartialEq)]
pub struct LastTestEpsilon {
    successes: Vec<f32>,
    floor: f32,
}

impl LastTestEpsilon {
    /// For `subtasks` subtasks, never below `floor`; every subtask starts at epsilon 1.
    #[must_use]
    pub fn new(subtasks: usize, floor: f32) -> Self {
        Self { successes: vec![0.0; subtasks], floor }
    }

    fn epsilon(&self, subtask: usize) -> Result<f32, ExploreError> {
        let s = self
            .successes
            .get(subtask)
            .ok_or(ExploreError::SubtaskOutOfRange { index: subtask, num_subtasks: self.successes.len() })?;
        Ok((1.0 - s).max(self.floor))
    }
}

impl Exploration for LastTestEpsilon {
    fn columns(&self) -> Vec<String> {
        vec!["epsilon".into()]
    }

    fn parameters(&self, subtask: usize, _env_steps: u64) -> Result<Vec<f32>, ExploreError> {
        Ok(vec![self.epsilon(subtask)?])
    }

    fn std_scale(&self, subtask: usize) -> Result<f32, ExploreError> {
        self.epsilon(subtask).map(|_| 1.0)
    }

    fn explore(
        &self,
        actions: &mut [f32],
        space: &ActionSpace,
        subtasks: &[usize],
        _env_steps: u64,
        rng: &mut dyn RngCore,
    ) -> Result<(), ExploreError> {
        let ActionSpace::Discrete { n } = *space else {
            return Err(ExploreError::WrongActionKind {
                strategy: Strategy::EpsilonGreedy,
                handles: "discrete",
                asked: "continuous",
            });
        };
        if actions.len() != subtasks.len() {
            return Err(ExploreError::BatchLength { actions: actions.len(), subtasks: subtasks.len() });
        }
        let epsilons = subtasks.iter().map(|&k| self.epsilon(k)).collect::<Result<Vec<_>, _>>()?;
        for (action, epsilon) in actions.iter_mut().zip(epsilons) {
            if rng.random::<f32>() < epsilon {
                *action = rng.random_range(0..n) as f32;
            }
        }
        Ok(())
    }

    fn update(&mut self, chained: &[f32]) -> Result<(), ExploreError> {
        if chained.len() != self.successes.len() {
            return Err(ExploreError::SuccessCount { got: chained.len(), expected: self.successes.len() });
        }
        if let Some((index, &value)) = chained.iter().enumerate().find(|(_, s)| !(0.0..=1.0).contains(*s)) {
            return Err(ExploreError::InvalidSuccess { index, value });
        }
        self.successes.copy_from_slice(chained);
        Ok(())
    }

    fn state(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "successes": self.successes }))
    }

    fn restore(&mut self, state: serde_json::Value) -> Result<(), ExploreError> {
        let successes: Vec<f32> = serde_json::from_value(state["successes"].clone())
            .map_err(|e| ExploreError::RecordMismatch { reason: e.to_string() })?;
        if successes.len() != self.successes.len() {
            return Err(ExploreError::RecordMismatch {
                reason: format!("{} successes saved, {} subtasks here", successes.len(), self.successes.len()),
            });
        }
        self.successes = successes;
        Ok(())
    }
}
