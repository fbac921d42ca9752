//! The tasks: names, layouts, thresholds and decompositions.

use cairn_demo::Decomposition;
use cairn_env::{ActionSpace, EnvError, Layout};
use serde::{Deserialize, Serialize};

use crate::ManipError;
use crate::scene::ChestKind;

/// The names of the blocks' roles in BlockStack's goal (the block that goes down first is `first_block`).
pub const BLOCK_ROLES: [&str; 3] = ["first_block", "second_block", "third_block"];

/// The decomposition of ChestPush: open the door, get behind the block, push it in.
pub const CHEST_PUSH: &str = include_str!("../decompositions/chest-push.toml");
/// The decomposition of ChestPick: open the lid, grasp the block, carry it above the chest, drop it in.
pub const CHEST_PICK: &str = include_str!("../decompositions/chest-pick.toml");
/// The decomposition of BlockStack (two blocks): grasp the first, place it, grasp the second, place it on top.
pub const BLOCK_STACK: &str = include_str!("../decompositions/block-stack.toml");
/// The decomposition of BlockStack with three blocks.
pub const BLOCK_STACK_3: &str = include_str!("../decompositions/block-stack-3.toml");
/// The decomposition of Reach (one subgoal: the final goal).
pub const REACH: &str = include_str!("../decompositions/reach.toml");
/// The decomposition of Push (one subgoal: the final goal).
pub const PUSH: &str = include_str!("../decompositions/push.toml");

/// One of the manipulation tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ManipTask {
    /// Open the chest's sliding front door, push the block in (3 actions, goal 7, observation 44, threshold 0.05).
    ChestPush,
    /// Slide the lid back, pick the block up and drop it in (4 actions, goal 8, observation 44, threshold 0.03).
    ChestPick,
    /// Stack `blocks` blocks (2, the paper's, or 3) in a random order on a random target (4 actions, goal
    /// 3 n + 4, observation 8 + 16 n, threshold 0.03).
    BlockStack {
        /// Number of blocks, 2 or 3.
        blocks: usize,
    },
    /// Sanity task: move the tip to a random point (3 actions, goal 3, observation 8, threshold 0.05).
    Reach,
    /// Sanity task: push one block to a random point on the table (3 actions, goal 3, observation 24, threshold
    /// 0.05).
    Push,
}

/// The task names [`ManipTask::from_name`] knows.
pub const TASK_NAMES: [&str; 6] = ["chest-push", "chest-pick", "block-stack", "block-stack-3", "reach", "push"];

impl ManipTask {
    /// Every task of the crate, BlockStack with 2 and 3 blocks.
    pub const ALL: [ManipTask; 6] = [
        ManipTask::ChestPush,
        ManipTask::ChestPick,
        ManipTask::BlockStack { blocks: 2 },
        ManipTask::BlockStack { blocks: 3 },
        ManipTask::Reach,
        ManipTask::Push,
    ];

    /// The task's name: `chest-push`, `chest-pick`, `block-stack` (two blocks), `block-stack-3`, `reach`, `push`.
    #[must_use]
    pub fn name(&self) -> String {
        match self {
            ManipTask::ChestPush => "chest-push".into(),
            ManipTask::ChestPick => "chest-pick".into(),
            ManipTask::BlockStack { blocks: 2 } => "block-stack".into(),
            ManipTask::BlockStack { blocks } => format!("block-stack-{blocks}"),
            ManipTask::Reach => "reach".into(),
            ManipTask::Push => "push".into(),
        }
    }

    /// What the task is, in one line (what `cairn tasks` prints).
    #[must_use]
    pub fn description(&self) -> String {
        match self {
            ManipTask::ChestPush => {
                "ChestPush (rapier3d): open the sliding door, push the block into the chest (DDPG, SAC)".into()
            }
            ManipTask::ChestPick => {
                "ChestPick (rapier3d): slide the lid open, pick the block, drop it in the chest (DDPG, SAC)".into()
            }
            ManipTask::BlockStack { blocks: 2 } => {
                "BlockStack (rapier3d): stack 2 blocks on a target, random order (DDPG, SAC)".into()
            }
            ManipTask::BlockStack { blocks } => format!("BlockStack with {blocks} blocks (rapier3d)"),
            ManipTask::Reach => "Reach (rapier3d): move the gripper to a point, a sanity task".into(),
            ManipTask::Push => "Push (rapier3d): push a block to a point, a sanity task".into(),
        }
    }

    /// The task of a name (see [`TASK_NAMES`]; `block-stack-2` is `block-stack`).
    ///
    /// # Errors
    /// [`ManipError::UnknownTask`] naming the known ones.
    pub fn from_name(name: &str) -> Result<Self, ManipError> {
        let task = match name {
            "chest-push" => ManipTask::ChestPush,
            "chest-pick" => ManipTask::ChestPick,
            "block-stack" | "block-stack-2" => ManipTask::BlockStack { blocks: 2 },
            "block-stack-3" => ManipTask::BlockStack { blocks: 3 },
            "reach" => ManipTask::Reach,
            "push" => ManipTask::Push,
            _ => {
                return Err(ManipError::UnknownTask { name: name.into(), known: TASK_NAMES.join(", ") });
            }
        };
        Ok(task)
    }

    /// Checks the block count.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] for BlockStack with other than 2 or 3 blocks.
    pub fn validate(&self) -> Result<(), ManipError> {
        match self {
            ManipTask::BlockStack { blocks } if !(2..=3).contains(blocks) => Err(ManipError::InvalidConfig {
                key: "blocks".into(),
                value: blocks.to_string(),
                allowed: "2 or 3".into(),
            }),
            _ => Ok(()),
        }
    }

    /// Number of blocks in the scene.
    #[must_use]
    pub fn num_blocks(&self) -> usize {
        match self {
            ManipTask::ChestPush | ManipTask::ChestPick | ManipTask::Push => 1,
            ManipTask::BlockStack { blocks } => *blocks,
            ManipTask::Reach => 0,
        }
    }

    /// The chest of the scene.
    #[must_use]
    pub fn chest(&self) -> ChestKind {
        match self {
            ManipTask::ChestPush => ChestKind::Door,
            ManipTask::ChestPick => ChestKind::Lid,
            _ => ChestKind::None,
        }
    }

    /// Whether the fourth action (finger width) exists; the pushing tasks keep the fingers closed.
    #[must_use]
    pub fn uses_fingers(&self) -> bool {
        matches!(self, ManipTask::ChestPick | ManipTask::BlockStack { .. })
    }

    /// The action space: a box of 3 or 4 entries in [-1, 1].
    #[must_use]
    pub fn action_space(&self) -> ActionSpace {
        ActionSpace::uniform_box(if self.uses_fingers() { 4 } else { 3 }, -1.0, 1.0)
    }

    /// The reference's distance threshold on the whole goal vector.
    #[must_use]
    pub fn threshold(&self) -> f32 {
        match self {
            ManipTask::ChestPush | ManipTask::Reach | ManipTask::Push => 0.05,
            ManipTask::ChestPick | ManipTask::BlockStack { .. } => 0.03,
        }
    }

    /// The names of the blocks' goal components, in role order.
    #[must_use]
    pub fn block_names(&self) -> Vec<&'static str> {
        match self {
            ManipTask::BlockStack { blocks } => BLOCK_ROLES[..*blocks].to_vec(),
            ManipTask::Reach => Vec::new(),
            _ => vec!["block"],
        }
    }

    /// The goal layout (chest-push `door: 1, block: 3, gripper: 3`; chest-pick adds `finger: 1`; block-stack
    /// `first_block: 3, second_block: 3, gripper: 3, finger: 1`; reach `gripper: 3`; push `block: 3`).
    ///
    /// # Errors
    /// Never for the crate's tasks; [`EnvError::InvalidLayout`] guards the construction.
    pub fn goal_layout(&self) -> Result<Layout, EnvError> {
        let mut parts: Vec<(String, usize)> = Vec::new();
        if self.chest() != ChestKind::None {
            parts.push(("door".into(), 1));
        }
        parts.extend(self.block_names().into_iter().map(|b| (b.to_string(), 3)));
        if !matches!(self, ManipTask::Push) {
            parts.push(("gripper".into(), 3));
        }
        if self.uses_fingers() {
            parts.push(("finger".into(), 1));
        }
        Layout::new(parts)
    }

    /// The observation layout: gripper xyz, finger width, gripper velocity, finger velocity; per block (in role
    /// order) xyz, position relative to the gripper, orientation quaternion, velocity and angular velocity relative
    /// to the gripper; with a chest the door coordinate, its velocity and three door keypoints with velocities.
    ///
    /// # Errors
    /// Never for the crate's tasks.
    pub fn observation_layout(&self) -> Result<Layout, EnvError> {
        let mut parts: Vec<(String, usize)> = vec![
            ("gripper".into(), 3),
            ("finger_width".into(), 1),
            ("gripper_velocity".into(), 3),
            ("finger_velocity".into(), 1),
        ];
        for b in self.block_names() {
            for (suffix, width) in
                [("", 3), ("_relative", 3), ("_rotation", 4), ("_velocity", 3), ("_angular_velocity", 3)]
            {
                parts.push((format!("{b}{suffix}"), width));
            }
        }
        if self.chest() != ChestKind::None {
            parts.push(("door".into(), 1));
            parts.push(("door_velocity".into(), 1));
            for k in 0..3 {
                parts.push((format!("door_keypoint_{k}"), 3));
                parts.push((format!("door_keypoint_{k}_velocity"), 3));
            }
        }
        Layout::new(parts)
    }

    /// The text of the task's decomposition: one of this crate's files (`decompositions/`).
    #[must_use]
    pub fn decomposition_source(&self) -> &'static str {
        match self {
            ManipTask::ChestPush => CHEST_PUSH,
            ManipTask::ChestPick => CHEST_PICK,
            ManipTask::BlockStack { blocks: 3 } => BLOCK_STACK_3,
            ManipTask::BlockStack { .. } => BLOCK_STACK,
            ManipTask::Reach => REACH,
            ManipTask::Push => PUSH,
        }
    }

    /// The task's decomposition, parsed from [`ManipTask::decomposition_source`].
    ///
    /// # Errors
    /// A file that does not parse (a bug; tested).
    pub fn decomposition(&self) -> Result<Decomposition, ManipError> {
        Ok(Decomposition::from_toml_str(self.decomposition_source())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_sizes() {
        let dims = |t: ManipTask| (t.observation_layout().unwrap().dim(), t.goal_layout().unwrap().dim());
        assert_eq!(dims(ManipTask::ChestPush), (44, 7));
        assert_eq!(dims(ManipTask::ChestPick), (44, 8));
        assert_eq!(dims(ManipTask::BlockStack { blocks: 2 }), (40, 10));
        assert_eq!(dims(ManipTask::BlockStack { blocks: 3 }), (56, 13));
        assert_eq!(ManipTask::ChestPush.goal_layout().unwrap().to_string(), "door: 1, block: 3, gripper: 3");
        assert_eq!(ManipTask::ChestPick.goal_layout().unwrap().to_string(), "door: 1, block: 3, gripper: 3, finger: 1");
        assert_eq!(
            ManipTask::BlockStack { blocks: 2 }.goal_layout().unwrap().to_string(),
            "first_block: 3, second_block: 3, gripper: 3, finger: 1"
        );
    }

    #[test]
    fn names_round_trip_and_decompositions_bind() {
        for task in ManipTask::ALL {
            assert_eq!(ManipTask::from_name(&task.name()).unwrap(), task);
            let d = task.decomposition().unwrap();
            d.bind(&task.goal_layout().unwrap(), &task.observation_layout().unwrap()).unwrap();
        }
        assert!(ManipTask::from_name("juggle").unwrap_err().to_string().contains("chest-pick"));
        assert!(ManipTask::BlockStack { blocks: 4 }.validate().is_err());
    }
}
