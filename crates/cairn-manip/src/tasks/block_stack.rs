//! BlockStack: stack `n` blocks (2, the paper's, to [`MAX_BLOCKS`]) in a random order on a random target (4
//! actions, goal 3 n + 4, observation 8 + 16 n, threshold 0.03, 50 + 16 (n - 2) steps).

use std::borrow::Cow;

use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use super::{Family, Move, Setup};
use crate::ManipError;
use crate::geometry::{BLOCK_HALF, BLOCK_REST_Z, GRIPPER_START, MAX_WIDTH, STACK_BLOCK_AREA, TARGET_SEPARATION};
use crate::moves::{SAFE_Z, TOWER_CLEARANCE, grasp_from, place};
use crate::placement::sample_apart;
use crate::scene::ChestKind;

/// The names of the blocks' roles in BlockStack's goal (the block that goes down first is `first_block`), up to
/// [`MAX_BLOCKS`].
pub const BLOCK_ROLES: [&str; MAX_BLOCKS] =
    ["first_block", "second_block", "third_block", "fourth_block", "fifth_block", "sixth_block"];
/// The most blocks a BlockStack has (Li et al., ICRA 2020, stack six).
pub const MAX_BLOCKS: usize = 6;
/// The ordinal words of the subgoal names (`grasp-first`, `place-sixth`).
const ORDINALS: [&str; MAX_BLOCKS] = ["first", "second", "third", "fourth", "fifth", "sixth"];

/// The decomposition of BlockStack (two blocks): grasp the first, place it, grasp the second, place it on top.
pub const DECOMPOSITION: &str = include_str!("../../decompositions/block-stack.toml");
/// The decomposition of BlockStack with three blocks.
pub const DECOMPOSITION_3: &str = include_str!("../../decompositions/block-stack-3.toml");

/// The family of BlockStack, 2 to [`MAX_BLOCKS`] blocks.
pub(crate) struct BlockStack;

impl Family for BlockStack {
    fn id(&self) -> &'static str {
        "block-stack"
    }

    fn blocks(&self) -> std::ops::RangeInclusive<usize> {
        2..=MAX_BLOCKS
    }

    fn name(&self, blocks: usize) -> String {
        if blocks == 2 { "block-stack".into() } else { format!("block-stack-{blocks}") }
    }

    fn description(&self, blocks: usize) -> String {
        if blocks == 2 {
            "BlockStack (rapier3d): stack 2 blocks on a target, random order (DDPG, SAC)".into()
        } else {
            format!("BlockStack with {blocks} blocks (rapier3d)")
        }
    }

    fn setup(&self) -> Setup {
        Setup {
            chest: ChestKind::None,
            fingers: true,
            gripper_in_goal: true,
            threshold: 0.03,
            start: (GRIPPER_START, MAX_WIDTH),
            block_area: STACK_BLOCK_AREA,
        }
    }

    /// 16 more steps per block beyond the paper's 2 (a grasp and a place take the scripted solver about 15).
    fn episode_steps(&self, blocks: usize) -> usize {
        50 + 16 * blocks.saturating_sub(2)
    }

    /// Issue 41's budgets for 4 to 6 blocks, frozen before any run: the paper profile's 101 epochs of its
    /// BlockStack; under `fast` 50 epochs of 320 episodes per block (BlockStack-2 and -3 have 120, in
    /// `profiles/fast.toml`), the horizon growing with the stack.
    fn budgets(&self, blocks: usize) -> Vec<(&'static str, usize)> {
        if blocks > 3 { vec![("smoke", 2), ("quick", 10), ("paper", 101), ("fast", 50 * blocks)] } else { Vec::new() }
    }

    fn final_goal(&self, blocks: usize, rng: &mut ChaCha8Rng, starts: &[[f32; 2]], order: &mut [usize]) -> Vec<f32> {
        order.shuffle(rng);
        let t = sample_apart(rng, STACK_BLOCK_AREA, starts, TARGET_SEPARATION);
        let mut g = Vec::new();
        for k in 0..blocks {
            g.extend([t[0], t[1], BLOCK_REST_Z + 2.0 * BLOCK_HALF * k as f32]);
        }
        let top = &g[g.len() - 3..].to_vec();
        g.extend_from_slice(top);
        g.push(crate::GRASPED_WIDTH);
        g
    }

    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError> {
        let (scene, order) = (step.scene, step.block_order);
        let role = step.k / 2;
        let block = scene.block(order[role]);
        if step.k.is_multiple_of(2) {
            // Leaving a tower of three or more: rise clear of its top block before moving across.
            let travel_z = match role.checked_sub(1) {
                Some(below) => SAFE_Z.max(scene.block(order[below])[2] + TOWER_CLEARANCE),
                None => SAFE_Z,
            };
            Ok(grasp_from(step.tip(), step.width(), block, travel_z))
        } else {
            Ok((place(step.tip(), step.part(BLOCK_ROLES[role])?), -1.0))
        }
    }

    /// The files of 2 and 3 blocks (what [`block_stack_decomposition`] writes for them), else the one made from n.
    fn decomposition(&self, blocks: usize) -> Cow<'static, str> {
        match blocks {
            2 => DECOMPOSITION.into(),
            3 => DECOMPOSITION_3.into(),
            n => block_stack_decomposition(n).into(),
        }
    }
}

/// The decomposition of BlockStack with `n` blocks (2 to [`MAX_BLOCKS`]), as TOML: for each block in role order,
/// grasp it (the gripper at the block, the fingers closed on it) and place it (the block at its final place, the
/// gripper at that place); the blocks placed stay final, the others are free. The last place is the final task.
#[must_use]
pub fn block_stack_decomposition(n: usize) -> String {
    let n = n.clamp(2, MAX_BLOCKS);
    let name = if n == 2 { "block-stack".to_string() } else { format!("block-stack-{n}") };
    let mut text = format!(
        "# BlockStack with {n} blocks, made from n by cairn_manip::block_stack_decomposition: grasp and place each \
         block in turn.\ntask = \"{name}\"\n"
    );
    for k in 0..n {
        for place in [false, true] {
            let last = place && k == n - 1;
            let verb = if place { "place" } else { "grasp" };
            text.push_str(&format!("\n[[subgoal]]\nname = \"{verb}-{}\"\n[subgoal.goal]\n", ORDINALS[k]));
            for (j, role) in BLOCK_ROLES[..n].iter().enumerate() {
                let settled = j < k || (place && j == k);
                text.push_str(&format!("{role} = \"{}\"\n", if settled { "final" } else { "now" }));
            }
            let gripper = match (last, place) {
                (true, _) => "\"final\"".to_string(),
                (false, true) => format!("{{ final = \"{}\" }}", BLOCK_ROLES[k]),
                (false, false) => format!("{{ now = \"{}\" }}", BLOCK_ROLES[k]),
            };
            text.push_str(&format!("gripper = {gripper}\n"));
            text.push_str(if last { "finger = \"final\"\n" } else { "finger = { constant = [0.03] }\n" });
        }
    }
    text
}
