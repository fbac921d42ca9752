//! Reach, a sanity task: move the tip to a random point (3 actions, goal 3, observation 8, threshold 0.05).

use std::borrow::Cow;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{Family, Move, Setup};
use crate::ManipError;
use crate::geometry::{CHEST_BLOCK_AREA, GRIPPER_START, WORKSPACE};
use crate::scene::ChestKind;

/// The decomposition of Reach (one subgoal: the final goal).
pub const DECOMPOSITION: &str = include_str!("../../decompositions/reach.toml");

/// The family of Reach (one task, no block).
pub(crate) struct Reach;

impl Family for Reach {
    fn id(&self) -> &'static str {
        "reach"
    }

    fn blocks(&self) -> std::ops::RangeInclusive<usize> {
        0..=0
    }

    fn description(&self, _: usize) -> String {
        "Reach (rapier3d): move the gripper to a point, a sanity task".into()
    }

    fn setup(&self) -> Setup {
        Setup {
            chest: ChestKind::None,
            fingers: false,
            gripper_in_goal: true,
            threshold: 0.05,
            start: (GRIPPER_START, 0.0),
            block_area: CHEST_BLOCK_AREA,
        }
    }

    fn sanity(&self) -> bool {
        true
    }

    fn final_goal(&self, _: usize, rng: &mut ChaCha8Rng, _: &[[f32; 2]], _: &mut [usize]) -> Vec<f32> {
        (0..3).map(|i| rng.random_range(WORKSPACE[i][0]..WORKSPACE[i][1])).collect()
    }

    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError> {
        Ok((step.part("gripper")?, 0.0))
    }

    fn decomposition(&self, _: usize) -> Cow<'static, str> {
        DECOMPOSITION.into()
    }
}
