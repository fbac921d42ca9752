//! ChestPick: slide the lid back, pick the block up and drop it in (4 actions, goal 8, observation 44, threshold
//! 0.03).

use std::borrow::Cow;

use rand_chacha::ChaCha8Rng;

use super::{Family, Move, Setup};
use crate::geometry::{ABOVE_CHEST, CHEST_BLOCK_AREA, CHEST_TARGET, FINGER_HALF, GRIPPER_START, LID_TRAVEL, MAX_WIDTH};
use crate::moves::{ALIGN, carry, grasp, horizontal, width_action};
use crate::scene::ChestKind;
use crate::{ManipError, RELEASED_WIDTH};

/// The decomposition of ChestPick: open the lid, grasp the block, carry it above the chest, drop it in.
pub const DECOMPOSITION: &str = include_str!("../../decompositions/chest-pick.toml");

/// ChestPick's lid: the tip may be this far below the handle's height and still push it.
const LID_HEIGHT_SLACK: f32 = 0.006;
/// ChestPick's lid: where the tip waits in front of the handle before pushing it back.
const LID_STANDOFF: f32 = 0.012;
/// ChestPick's lid: the step back (-x) of every push.
const LID_PUSH: f32 = 0.05;

/// The family of ChestPick (one task).
pub(crate) struct ChestPick;

impl Family for ChestPick {
    fn id(&self) -> &'static str {
        "chest-pick"
    }

    fn description(&self, _: usize) -> String {
        "ChestPick (rapier3d): slide the lid open, pick the block, drop it in the chest (DDPG, SAC)".into()
    }

    fn setup(&self) -> Setup {
        Setup {
            chest: ChestKind::Lid,
            fingers: true,
            gripper_in_goal: true,
            threshold: 0.03,
            start: (GRIPPER_START, MAX_WIDTH),
            block_area: CHEST_BLOCK_AREA,
        }
    }

    fn final_goal(&self, _: usize, _: &mut ChaCha8Rng, _: &[[f32; 2]], _: &mut [usize]) -> Vec<f32> {
        let mut g = vec![LID_TRAVEL];
        g.extend(CHEST_TARGET);
        g.extend(ABOVE_CHEST);
        g.push(RELEASED_WIDTH);
        g
    }

    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError> {
        let (scene, tip, width) = (step.scene, step.tip(), step.width());
        let block = scene.block(0);
        Ok(match step.k {
            _ if !scene.door_latched() => (open_lid(tip, scene), -1.0),
            1 => grasp(tip, width, block),
            2 => (carry(tip, step.part("block")?), -1.0),
            _ => {
                // Open only once the block hangs still over the target, or it is flung off course.
                let g = step.part("gripper")?;
                let v = scene.tip_velocity();
                let still = horizontal(tip, g) < 0.003 && v[0].hypot(v[1]) < 0.02;
                (g, if still || width > 0.04 { width_action(RELEASED_WIDTH) } else { -1.0 })
            }
        })
    }

    fn decomposition(&self, _: usize) -> Cow<'static, str> {
        DECOMPOSITION.into()
    }
}

/// Steers the tip in front of the lid handle (closed fingers, at handle height), then pushes it back.
fn open_lid(tip: [f32; 3], scene: &crate::Scene) -> [f32; 3] {
    let Some(h) = scene.door_handle() else { return tip };
    let z = h.centre[2];
    let front = h.centre[0] + h.half[0] + FINGER_HALF[0];
    if tip[2] < z - LID_HEIGHT_SLACK || (tip[0] > front + ALIGN && (tip[1].abs() > ALIGN)) {
        return [front + LID_STANDOFF, 0.0, z];
    }
    [tip[0] - LID_PUSH, 0.0, z]
}
