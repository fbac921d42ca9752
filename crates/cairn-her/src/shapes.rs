//! The widths of the vectors a buffer stores, and the size of one state row.

use std::fmt;

use cairn_env::{EnvSpec, Episode};
use serde::{Deserialize, Serialize};

use crate::HerError;
use crate::buffer::RowMeta;

/// Largest width accepted for any vector (a guard against absurd sizes, far above any Cairn task).
pub const MAX_DIM: usize = 1 << 20;

/// The widths of the observation, goal and action vectors of every stored state.
///
/// ```
/// use cairn_her::Shapes;
/// let chest_push = Shapes::new(44, 7, 3);
/// assert_eq!(chest_push.to_string(), "observation 44, goal 7, action 3");
/// assert_eq!(chest_push.row_bytes(), 4 * (44 + 7 + 7 + 3) + 24);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shapes {
    /// Entries of one observation.
    pub observation_dim: usize,
    /// Entries of one goal (achieved and desired goals alike).
    pub goal_dim: usize,
    /// Entries of one action (1 for a discrete action index).
    pub action_dim: usize,
}

impl Shapes {
    /// Shapes with the given widths.
    #[must_use]
    pub const fn new(observation_dim: usize, goal_dim: usize, action_dim: usize) -> Self {
        Self { observation_dim, goal_dim, action_dim }
    }

    /// The shapes of an environment's vectors.
    #[must_use]
    pub fn of_spec(spec: &EnvSpec) -> Self {
        Self::new(spec.observation_dim(), spec.goal_dim(), spec.action_dim())
    }

    /// The shapes an episode declares.
    #[must_use]
    pub fn of_episode(episode: &Episode) -> Self {
        Self::new(episode.observation_dim, episode.goal_dim, episode.action_dim)
    }

    /// `f32` entries of one state row: observation, achieved goal, desired goal, action.
    #[must_use]
    pub const fn row_width(&self) -> usize {
        self.observation_dim + 2 * self.goal_dim + self.action_dim
    }

    /// Bytes of one state row: `4 * row_width()` for the vectors plus 24 for the row's bookkeeping (episode id `u64`,
    /// step `u32`, episode length `u32`, subtask `u16`, terminated flag, 5 bytes of padding).
    #[must_use]
    pub const fn row_bytes(&self) -> usize {
        4 * self.row_width() + size_of::<RowMeta>()
    }

    /// Checks every width is in `1..=MAX_DIM`.
    ///
    /// # Errors
    /// [`HerError::InvalidShape`] naming the field.
    pub fn validate(&self) -> Result<(), HerError> {
        let fields =
            [("observation_dim", self.observation_dim), ("goal_dim", self.goal_dim), ("action_dim", self.action_dim)];
        for (name, value) in fields {
            if !(1..=MAX_DIM).contains(&value) {
                return Err(HerError::InvalidShape { name, value, allowed: "1..=1048576 entries" });
            }
        }
        Ok(())
    }

    pub(crate) const fn achieved_offset(&self) -> usize {
        self.observation_dim
    }

    pub(crate) const fn desired_offset(&self) -> usize {
        self.observation_dim + self.goal_dim
    }

    pub(crate) const fn action_offset(&self) -> usize {
        self.observation_dim + 2 * self.goal_dim
    }
}

impl fmt::Display for Shapes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "observation {}, goal {}, action {}", self.observation_dim, self.goal_dim, self.action_dim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_widths_are_errors_naming_the_field() {
        let err = Shapes::new(4, 0, 1).validate().unwrap_err();
        assert!(err.to_string().contains("goal_dim"), "{err}");
        assert!(Shapes::new(0, 1, 1).validate().unwrap_err().to_string().contains("observation_dim"));
        assert!(Shapes::new(1, 1, MAX_DIM + 1).validate().unwrap_err().to_string().contains("action_dim"));
        assert!(Shapes::new(1, 1, 1).validate().is_ok());
    }

    #[test]
    fn row_bytes_counts_vectors_and_bookkeeping() {
        assert_eq!(size_of::<RowMeta>(), 24);
        assert_eq!(Shapes::new(44, 7, 3).row_bytes(), 268);
    }
}
