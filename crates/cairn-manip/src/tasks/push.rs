//! Push, a sanity task: push one block to a random point on the table (3 actions, goal 3, observation 24,
//! threshold 0.05).

use std::borrow::Cow;

use rand_chacha::ChaCha8Rng;

use super::{Family, Move, Setup};
use crate::ManipError;
use crate::geometry::{BLOCK_REST_Z, CHEST_BLOCK_AREA, GRIPPER_START_LOW};
use crate::placement::sample_apart;
use crate::scene::ChestKind;

/// The decomposition of Push (one subgoal: the final goal).
pub const DECOMPOSITION: &str = include_str!("../../decompositions/push.toml");

/// The family of Push (one task, one block; its goal is the block's position alone).
pub(crate) struct Push;

impl Family for Push {
    fn id(&self) -> &'static str {
        "push"
    }

    fn description(&self, _: usize) -> String {
        "Push (rapier3d): push a block to a point, a sanity task".into()
    }

    fn setup(&self) -> Setup {
        Setup {
            chest: ChestKind::None,
            fingers: false,
            gripper_in_goal: false,
            threshold: 0.05,
            start: (GRIPPER_START_LOW, 0.0),
            block_area: CHEST_BLOCK_AREA,
        }
    }

    fn sanity(&self) -> bool {
        true
    }

    fn final_goal(&self, _: usize, rng: &mut ChaCha8Rng, starts: &[[f32; 2]], _: &mut [usize]) -> Vec<f32> {
        let t = sample_apart(rng, CHEST_BLOCK_AREA, starts, 0.05);
        vec![t[0], t[1], BLOCK_REST_Z]
    }

    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError> {
        Ok((crate::moves::push(step.tip(), step.scene.block(0), step.part("block")?), 0.0))
    }

    fn decomposition(&self, _: usize) -> Cow<'static, str> {
        DECOMPOSITION.into()
    }
}
