//! The sparse goal-conditioned reward, as a pure function of (achieved goal, desired goal).

use serde::{Deserialize, Serialize};

/// A reward that depends only on the achieved and the desired goal.
///
/// Hindsight relabelling recomputes rewards with it, so it must be pure: the same inputs always give the same reward.
pub trait RewardFunction {
    /// The reward of reaching `achieved` when `desired` was asked for.
    fn reward(&self, achieved: &[f32], desired: &[f32]) -> f32;

    /// Whether `achieved` counts as reaching `desired`.
    fn is_success(&self, achieved: &[f32], desired: &[f32]) -> bool;

    /// The rewards of a batch: `achieved` and `desired` hold `out.len()` goals of `goal_dim` entries each, row after row.
    ///
    /// # Panics
    /// When the slice lengths do not match `out.len() * goal_dim`: this is a programming error of the caller.
    fn reward_batch(&self, achieved: &[f32], desired: &[f32], goal_dim: usize, out: &mut [f32]) {
        assert_eq!(achieved.len(), out.len() * goal_dim, "achieved goals do not match the batch");
        assert_eq!(desired.len(), out.len() * goal_dim, "desired goals do not match the batch");
        for (i, r) in out.iter_mut().enumerate() {
            let row = i * goal_dim..(i + 1) * goal_dim;
            *r = self.reward(&achieved[row.clone()], &desired[row]);
        }
    }
}

/// The paper's reward: 0 when the Euclidean distance between the *whole* achieved and desired goal is under the
/// threshold, else -1.
///
/// ```
/// use cairn_env::{RewardFunction, SparseReward};
/// let reward = SparseReward::new(0.05);
/// assert_eq!(reward.reward(&[0.0, 0.0], &[0.03, 0.0]), 0.0);
/// assert_eq!(reward.reward(&[0.0, 0.0], &[0.03, 0.05]), -1.0); // distance 0.058 is not under 0.05
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SparseReward {
    /// Distance under which the goal counts as reached.
    pub threshold: f32,
}

impl SparseReward {
    /// A sparse reward with the given distance threshold.
    #[must_use]
    pub fn new(threshold: f32) -> Self {
        Self { threshold }
    }

    /// The squared Euclidean distance between two goals.
    #[must_use]
    pub fn squared_distance(achieved: &[f32], desired: &[f32]) -> f32 {
        achieved.iter().zip(desired).map(|(a, d)| (a - d) * (a - d)).sum()
    }
}

impl RewardFunction for SparseReward {
    fn reward(&self, achieved: &[f32], desired: &[f32]) -> f32 {
        if self.is_success(achieved, desired) { 0.0 } else { -1.0 }
    }

    fn is_success(&self, achieved: &[f32], desired: &[f32]) -> bool {
        debug_assert_eq!(achieved.len(), desired.len());
        Self::squared_distance(achieved, desired) < self.threshold * self.threshold
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn reward_is_zero_exactly_within_threshold(
            a in proptest::collection::vec(-1.0f32..1.0, 1..8),
            shift in proptest::collection::vec(-0.2f32..0.2, 8),
            threshold in 0.01f32..0.5,
        ) {
            let d: Vec<f32> = a.iter().zip(&shift).map(|(x, s)| x + s).collect();
            let dist = SparseReward::squared_distance(&a, &d).sqrt();
            let r = SparseReward::new(threshold).reward(&a, &d);
            if dist < threshold * 0.999 { prop_assert_eq!(r, 0.0); }
            if dist > threshold * 1.001 { prop_assert_eq!(r, -1.0); }
            prop_assert!(r == 0.0 || r == -1.0);
        }

        #[test]
        fn batched_equals_single(
            rows in proptest::collection::vec(proptest::collection::vec(-1.0f32..1.0, 6), 1..20),
            threshold in 0.05f32..2.0,
        ) {
            let reward = SparseReward::new(threshold);
            let achieved: Vec<f32> = rows.iter().flat_map(|r| r[..3].to_vec()).collect();
            let desired: Vec<f32> = rows.iter().flat_map(|r| r[3..].to_vec()).collect();
            let mut out = vec![0.0; rows.len()];
            reward.reward_batch(&achieved, &desired, 3, &mut out);
            for (i, r) in rows.iter().enumerate() {
                prop_assert_eq!(out[i], reward.reward(&r[..3], &r[3..]));
            }
        }
    }
}
