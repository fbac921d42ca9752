//! Exploration as a value: what a trainer asks of any exploration strategy, so a user's own trains through the
//! trainer as the shipped [`Explorer`] does.

use cairn_env::ActionSpace;
use rand::RngCore;

use crate::{AdaptiveRecord, ExploreError, Explorer};

/// An exploration strategy as the trainer drives it: behaviour actions from the policy's, a std factor for
/// stochastic policies, the per-subtask parameters it logs (its own `metrics.csv` columns), an update from each
/// epoch's chained test success, and its state for checkpoints.
///
/// Every method names the subtask each action pursues (`0..K`; episodes that are not demonstrated pursue the
/// last). Randomness comes only from the generator passed in.
pub trait Exploration: Send {
    /// The names of the parameters it logs per subtask (`metrics.csv` gets `NAME_k` for every subtask `k`), in the
    /// order of [`Exploration::parameters`]. The shipped explorer's: `epsilon`, `sigma`, `std_scale`.
    fn columns(&self) -> Vec<String>;

    /// Its parameters in force for `subtask` after `env_steps` env steps, one per column.
    ///
    /// # Errors
    /// A subtask out of range.
    fn parameters(&self, subtask: usize, env_steps: u64) -> Result<Vec<f32>, ExploreError>;

    /// The factor on a stochastic policy's std for `subtask` (1: the policy's own).
    ///
    /// # Errors
    /// A subtask out of range.
    fn std_scale(&self, subtask: usize) -> Result<f32, ExploreError>;

    /// Turns the policy's actions of a batch into behaviour actions, in place: `actions` holds one action per
    /// entry of `subtasks` (a box action's entries, or one discrete index as a float), action `i` pursuing
    /// `subtasks[i]`. On an error the actions are left as they were.
    ///
    /// # Errors
    /// Actions of the wrong length, kind or value, or a subtask out of range.
    fn explore(
        &self,
        actions: &mut [f32],
        space: &ActionSpace,
        subtasks: &[usize],
        env_steps: u64,
        rng: &mut dyn RngCore,
    ) -> Result<(), ExploreError>;

    /// Takes in one epoch's chained test success rate of every subtask (adaptive exploration's input).
    ///
    /// # Errors
    /// Rates of the wrong count or out of `[0, 1]`.
    fn update(&mut self, chained: &[f32]) -> Result<(), ExploreError>;

    /// Its state for a checkpoint (`None`: nothing changes as it runs).
    fn state(&self) -> Option<serde_json::Value>;

    /// Puts back a state that [`Exploration::state`] of its twin gave.
    ///
    /// # Errors
    /// A state that does not fit; `self` is unchanged then.
    fn restore(&mut self, state: serde_json::Value) -> Result<(), ExploreError>;
}

impl Exploration for Explorer {
    fn columns(&self) -> Vec<String> {
        ["epsilon", "sigma", "std_scale"].map(String::from).into()
    }

    fn parameters(&self, subtask: usize, env_steps: u64) -> Result<Vec<f32>, ExploreError> {
        let p = Explorer::parameters(self, subtask, env_steps)?;
        Ok(vec![p.epsilon, p.sigma, p.std_scale])
    }

    fn std_scale(&self, subtask: usize) -> Result<f32, ExploreError> {
        Explorer::std_scale(self, subtask)
    }

    fn explore(
        &self,
        actions: &mut [f32],
        space: &ActionSpace,
        subtasks: &[usize],
        env_steps: u64,
        mut rng: &mut dyn RngCore,
    ) -> Result<(), ExploreError> {
        match space {
            ActionSpace::Discrete { n } => {
                if let Some((index, &value)) = actions.iter().enumerate().find(|(_, a)| !a.is_finite()) {
                    return Err(ExploreError::NonFiniteAction { index, value });
                }
                let mut chosen: Vec<usize> = actions.iter().map(|&a| a as usize).collect();
                self.choose_discrete_batch(&mut chosen, *n, subtasks, env_steps, &mut rng)?;
                for (action, index) in actions.iter_mut().zip(chosen) {
                    *action = index as f32;
                }
                Ok(())
            }
            ActionSpace::Box { .. } => self.perturb_batch(actions, space, subtasks, &mut rng),
        }
    }

    fn update(&mut self, chained: &[f32]) -> Result<(), ExploreError> {
        Explorer::update(self, chained)
    }

    fn state(&self) -> Option<serde_json::Value> {
        self.record().and_then(|record| serde_json::to_value(record).ok())
    }

    fn restore(&mut self, state: serde_json::Value) -> Result<(), ExploreError> {
        let record: AdaptiveRecord = serde_json::from_value(state)
            .map_err(|e| ExploreError::RecordMismatch { reason: format!("not an adaptive record: {e}") })?;
        self.restore_record(record)
    }
}
