//! The tasks: names, layouts, thresholds and decompositions.

use cairn_demo::Decomposition;
use cairn_env::{ActionSpace, EnvError, Layout};
use serde::{Deserialize, Serialize};

use crate::ManipError;
use crate::scene::ChestKind;

/// The names of the blocks' roles in BlockStack's goal (the block that goes down first is `first_block`), up to
/// [`MAX_BLOCKS`].
pub const BLOCK_ROLES: [&str; MAX_BLOCKS] =
    ["first_block", "second_block", "third_block", "fourth_block", "fifth_block", "sixth_block"];
/// The most blocks a BlockStack has (Li et al., ICRA 2020, stack six).
pub const MAX_BLOCKS: usize = 6;
/// The ordinal words of the subgoal names (`grasp-first`, `place-sixth`).
const ORDINALS: [&str; MAX_BLOCKS] = ["first", "second", "third", "fourth", "fifth", "sixth"];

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
    /// Stack `blocks` blocks (2, the paper's, to 6) in a random order on a random target (4 actions, goal
    /// 3 n + 4, observation 8 + 16 n, threshold 0.03, [`ManipTask::episode_steps`] steps).
    BlockStack {
        /// Number of blocks, 2 to [`MAX_BLOCKS`].
        blocks: usize,
    },
    /// Sanity task: move the tip to a random point (3 actions, goal 3, observation 8, threshold 0.05).
    Reach,
    /// Sanity task: push one block to a random point on the table (3 actions, goal 3, observation 24, threshold
    /// 0.05).
    Push,
}

/// The task names [`ManipTask::from_name`] knows.
pub const TASK_NAMES: [&str; 9] = [
    "chest-push",
    "chest-pick",
    "block-stack",
    "block-stack-3",
    "block-stack-4",
    "block-stack-5",
    "block-stack-6",
    "reach",
    "push",
];

impl ManipTask {
    /// Every task of the crate, BlockStack with 2 to 6 blocks.
    pub const ALL: [ManipTask; 9] = [
        ManipTask::ChestPush,
        ManipTask::ChestPick,
        ManipTask::BlockStack { blocks: 2 },
        ManipTask::BlockStack { blocks: 3 },
        ManipTask::BlockStack { blocks: 4 },
        ManipTask::BlockStack { blocks: 5 },
        ManipTask::BlockStack { blocks: 6 },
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
            _ if let Some(n) = name.strip_prefix("block-stack-").and_then(|n| n.parse::<usize>().ok())
                && (3..=MAX_BLOCKS).contains(&n) =>
            {
                ManipTask::BlockStack { blocks: n }
            }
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
    /// [`ManipError::InvalidConfig`] for BlockStack with fewer than 2 or more than [`MAX_BLOCKS`] blocks.
    pub fn validate(&self) -> Result<(), ManipError> {
        match self {
            ManipTask::BlockStack { blocks } if !(2..=MAX_BLOCKS).contains(blocks) => Err(ManipError::InvalidConfig {
                key: "blocks".into(),
                value: blocks.to_string(),
                allowed: format!("2 to {MAX_BLOCKS}"),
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

    /// Steps of an episode: 50 (the reference's) for every task but BlockStack of more than 2 blocks, which gets
    /// 16 more per block beyond the paper's 2 (a grasp and a place take the scripted solver about 15 steps).
    #[must_use]
    pub fn episode_steps(&self) -> usize {
        match self {
            ManipTask::BlockStack { blocks } if *blocks > 2 => 50 + 16 * (blocks - 2),
            _ => 50,
        }
    }

    /// The text of the task's decomposition: one of this crate's files (`decompositions/`), or, for BlockStack of
    /// 4 to 6 blocks, [`block_stack_decomposition`]'s (the files of 2 and 3 blocks are what it writes for them).
    #[must_use]
    pub fn decomposition_source(&self) -> std::borrow::Cow<'static, str> {
        match self {
            ManipTask::ChestPush => CHEST_PUSH.into(),
            ManipTask::ChestPick => CHEST_PICK.into(),
            ManipTask::BlockStack { blocks: 2 } => BLOCK_STACK.into(),
            ManipTask::BlockStack { blocks: 3 } => BLOCK_STACK_3.into(),
            ManipTask::BlockStack { blocks } => block_stack_decomposition(*blocks).into(),
            ManipTask::Reach => REACH.into(),
            ManipTask::Push => PUSH.into(),
        }
    }

    /// The task's decomposition, parsed from [`ManipTask::decomposition_source`].
    ///
    /// # Errors
    /// A file that does not parse (a bug; tested).
    pub fn decomposition(&self) -> Result<Decomposition, ManipError> {
        Ok(Decomposition::from_toml_str(&self.decomposition_source())?)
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
        assert!(ManipTask::BlockStack { blocks: 7 }.validate().is_err());
        assert!(ManipTask::BlockStack { blocks: 1 }.validate().is_err());
        assert!(ManipTask::from_name("block-stack-7").is_err() && ManipTask::from_name("block-stack-1").is_err());
        assert_eq!(ManipTask::from_name("block-stack-6").unwrap(), ManipTask::BlockStack { blocks: 6 });
    }

    #[test]
    fn the_decomposition_made_from_n_is_the_shipped_file_for_two_and_three_blocks() {
        for (n, file) in [(2, BLOCK_STACK), (3, BLOCK_STACK_3)] {
            let made = Decomposition::from_toml_str(&block_stack_decomposition(n)).unwrap();
            assert_eq!(made, Decomposition::from_toml_str(file).unwrap(), "{n} blocks");
        }
        let six = ManipTask::BlockStack { blocks: 6 };
        let d = six.decomposition().unwrap();
        assert_eq!(d.subgoals.len(), 12);
        assert_eq!(d.subgoals[11].name.as_deref(), Some("place-sixth"));
        d.bind(&six.goal_layout().unwrap(), &six.observation_layout().unwrap()).unwrap();
    }
}
