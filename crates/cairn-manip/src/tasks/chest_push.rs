//! ChestPush: open the chest's sliding front door, push the block in (3 actions, goal 7, observation 44,
//! threshold 0.05).

use std::borrow::Cow;

use rand_chacha::ChaCha8Rng;

use super::{Family, Move, Setup};
use crate::ManipError;
use crate::geometry::{CHEST_BLOCK_AREA, CHEST_TARGET, DOOR_TRAVEL, FINGER_HALF, GRIPPER_START_LOW};
use crate::moves::{ALIGN, behind, contact_offset, direction, push};
use crate::scene::ChestKind;

/// The decomposition of ChestPush: open the door, get behind the block, push it in.
pub const DECOMPOSITION: &str = include_str!("../../decompositions/chest-push.toml");

/// ChestPush's door: the height at which the tip pushes the handle.
const DOOR_PUSH_Z: f32 = 0.175;
/// ChestPush's door: the gap kept between the finger and the handle's -y side while lining up.
const DOOR_CLEARANCE: f32 = 0.008;
/// ChestPush's door: an x clear of every block, where the tip goes first on its way to the handle's side.
const CLEAR_X: f32 = -0.575;
/// ChestPush's door: a tip at x below this is already at [`CLEAR_X`] (5 mm of slack).
const CLEAR_X_REACHED: f32 = -0.57;
/// ChestPush's door: beyond this in y from the handle's side, the tip is not yet on its way to it.
const SIDE_APPROACH: f32 = 0.02;
/// ChestPush's door: how far past the handle's centre (in +y) the push aims, so the door slides to its latch.
const DOOR_PUSH: f32 = 0.04;

/// The family of ChestPush (one task).
pub(crate) struct ChestPush;

impl Family for ChestPush {
    fn id(&self) -> &'static str {
        "chest-push"
    }

    fn description(&self, _: usize) -> String {
        "ChestPush (rapier3d): open the sliding door, push the block into the chest (DDPG, SAC)".into()
    }

    fn setup(&self) -> Setup {
        Setup {
            chest: ChestKind::Door,
            fingers: false,
            gripper_in_goal: true,
            threshold: 0.05,
            start: (GRIPPER_START_LOW, 0.0),
            block_area: CHEST_BLOCK_AREA,
        }
    }

    fn final_goal(&self, _: usize, _: &mut ChaCha8Rng, _: &[[f32; 2]], _: &mut [usize]) -> Vec<f32> {
        vec![DOOR_TRAVEL, CHEST_TARGET[0], CHEST_TARGET[1], CHEST_TARGET[2]]
            .into_iter()
            .chain([CHEST_TARGET[0] + 0.03, CHEST_TARGET[1], CHEST_TARGET[2]])
            .collect()
    }

    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError> {
        let (scene, tip) = (step.scene, step.tip());
        let block = scene.block(0);
        Ok(match step.k {
            // The subgoal's threshold counts the door as open a few centimetres early; keep pushing until
            // it latches.
            _ if !scene.door_latched() => (open_door(tip, scene), 0.0),
            // Back off from the latched door's handle first, or going round the block catches on it.
            1 if tip[0] < -0.57 && block[0] > -0.57 => ([-0.56, tip[1], tip[2]], 0.0),
            1 => (behind(tip, block, push_direction(block)), 0.0),
            _ if block[0] < -0.638 => {
                // In the chest: no room to manoeuvre; take the final gripper position in front of it.
                let g = step.part("gripper")?;
                ([g[0].max(block[0] + contact_offset([1.0, 0.0])), g[1], g[2]], 0.0)
            }
            _ => (push(tip, block, chest_waypoint(block)), 0.0),
        })
    }

    fn decomposition(&self, _: usize) -> Cow<'static, str> {
        DECOMPOSITION.into()
    }
}

/// Steers the tip to the door handle's -y side, then pushes it towards +y until it latches.
fn open_door(tip: [f32; 3], scene: &crate::Scene) -> [f32; 3] {
    let Some(h) = scene.door_handle() else { return tip };
    let z = DOOR_PUSH_Z;
    let side_y = h.centre[1] - h.half[1] - FINGER_HALF[0] - DOOR_CLEARANCE;
    let hx = h.centre[0];
    if tip[1] > side_y + ALIGN && tip[0] > hx + ALIGN {
        // Not yet beside the handle: first to x = CLEAR_X (clear of every block), then over to its side.
        if tip[0] > CLEAR_X_REACHED && tip[1] > side_y + SIDE_APPROACH {
            return [CLEAR_X, tip[1], z];
        }
        return [tip[0].min(CLEAR_X), side_y, z];
    }
    if (tip[0] - hx).abs() > ALIGN {
        return [hx, side_y, z];
    }
    [hx, h.centre[1] + DOOR_PUSH, z]
}

/// The direction ChestPush pushes its block: at the opening first, then into the chest.
fn push_direction(block: [f32; 3]) -> [f32; 2] {
    direction(block, chest_waypoint(block))
}

fn chest_waypoint(block: [f32; 3]) -> [f32; 3] {
    let t = crate::geometry::CHEST_TARGET;
    // The opening is 10 cm wide: line the block up with it (|y| < 2 cm) before it reaches the door plane, always
    // aiming ahead of the block so the push keeps going towards the chest.
    if block[0] > -0.61 && block[1].abs() > 0.02 {
        [(block[0] - block[1].abs()).max(-0.585).min(block[0]), 0.0, t[2]]
    } else {
        t
    }
}
