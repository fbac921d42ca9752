//! The tasks as values: a [`ManipTask`] is a family (`tasks/`: its scene, goal, solver and decomposition) and a
//! block count; names, layouts, thresholds and decompositions follow from them.

use std::borrow::Cow;

use cairn_demo::Decomposition;
use cairn_env::{ActionSpace, EnvError, Layout};
use serde::{Deserialize, Serialize};

use crate::ManipError;
use crate::scene::ChestKind;
use crate::tasks::{FAMILIES, Family, Setup, block_stack, chest_pick, chest_push, push, reach};

pub use crate::tasks::block_stack::{BLOCK_ROLES, MAX_BLOCKS, block_stack_decomposition};

/// One of the manipulation tasks: a family of `tasks/` (ChestPush, ChestPick, BlockStack, Reach, Push) with its
/// number of blocks. Made by the constants ([`ManipTask::CHEST_PUSH`], ...), [`ManipTask::block_stack`] or
/// [`ManipTask::from_name`]; listed by [`ManipTask::all`]; serialised as its name.
#[derive(Clone, Copy)]
pub struct ManipTask {
    family: &'static dyn Family,
    blocks: usize,
}

impl PartialEq for ManipTask {
    fn eq(&self, other: &Self) -> bool {
        self.family.id() == other.family.id() && self.blocks == other.blocks
    }
}

impl Eq for ManipTask {}

impl std::fmt::Debug for ManipTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "ManipTask({})", self.name())
    }
}

impl std::fmt::Display for ManipTask {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.name())
    }
}

impl Serialize for ManipTask {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.name())
    }
}

impl<'de> Deserialize<'de> for ManipTask {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let name = String::deserialize(deserializer)?;
        Self::from_name(&name).map_err(serde::de::Error::custom)
    }
}

impl ManipTask {
    /// Open the chest's sliding front door, push the block in (3 actions, goal 7, observation 44, threshold 0.05).
    pub const CHEST_PUSH: Self = Self { family: &chest_push::ChestPush, blocks: 1 };
    /// Slide the lid back, pick the block up and drop it in (4 actions, goal 8, observation 44, threshold 0.03).
    pub const CHEST_PICK: Self = Self { family: &chest_pick::ChestPick, blocks: 1 };
    /// Sanity task: move the tip to a random point (3 actions, goal 3, observation 8, threshold 0.05).
    pub const REACH: Self = Self { family: &reach::Reach, blocks: 0 };
    /// Sanity task: push one block to a random point on the table (3 actions, goal 3, observation 24, threshold
    /// 0.05).
    pub const PUSH: Self = Self { family: &push::Push, blocks: 1 };

    /// Stack `blocks` blocks (2, the paper's, to [`MAX_BLOCKS`]) in a random order on a random target (4 actions,
    /// goal 3 n + 4, observation 8 + 16 n, threshold 0.03, [`ManipTask::episode_steps`] steps); a count out of that
    /// range is refused by [`ManipTask::validate`] (and every env made of it).
    #[must_use]
    pub const fn block_stack(blocks: usize) -> Self {
        Self { family: &block_stack::BlockStack, blocks }
    }

    /// Every task of the crate, family by family (BlockStack with 2 to 6 blocks).
    #[must_use]
    pub fn all() -> Vec<Self> {
        FAMILIES.iter().flat_map(|&family| family.blocks().map(move |blocks| Self { family, blocks })).collect()
    }

    /// The names of every task, as [`ManipTask::all`] lists them (what [`ManipTask::from_name`] knows; it also
    /// takes `block-stack-2` for `block-stack`).
    #[must_use]
    pub fn names() -> Vec<String> {
        Self::all().iter().map(Self::name).collect()
    }

    /// The task's name: `chest-push`, `chest-pick`, `block-stack` (two blocks), `block-stack-3`, `reach`, `push`.
    #[must_use]
    pub fn name(&self) -> String {
        self.family.name(self.blocks)
    }

    /// The name of the task's family (`block-stack` for every BlockStack).
    #[must_use]
    pub fn family(&self) -> &'static str {
        self.family.id()
    }

    /// What the task is, in one line (what `cairn tasks` prints).
    #[must_use]
    pub fn description(&self) -> String {
        self.family.description(self.blocks)
    }

    /// The task of a name (see [`ManipTask::names`]; `block-stack-2` is `block-stack`).
    ///
    /// # Errors
    /// [`ManipError::UnknownTask`] naming the known ones.
    pub fn from_name(name: &str) -> Result<Self, ManipError> {
        let name = if name == "block-stack-2" { "block-stack" } else { name };
        Self::all()
            .into_iter()
            .find(|t| t.name() == name)
            .ok_or_else(|| ManipError::UnknownTask { name: name.into(), known: Self::names().join(", ") })
    }

    /// Checks the block count against the family's.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] for BlockStack with fewer than 2 or more than [`MAX_BLOCKS`] blocks.
    pub fn validate(&self) -> Result<(), ManipError> {
        let range = self.family.blocks();
        if range.contains(&self.blocks) {
            return Ok(());
        }
        Err(ManipError::InvalidConfig {
            key: "blocks".into(),
            value: self.blocks.to_string(),
            allowed: format!("{} to {}", range.start(), range.end()),
        })
    }

    pub(crate) fn setup(&self) -> Setup {
        self.family.setup()
    }

    pub(crate) fn definition(&self) -> &'static dyn Family {
        self.family
    }

    /// Number of blocks in the scene.
    #[must_use]
    pub fn num_blocks(&self) -> usize {
        self.blocks
    }

    /// The chest of the scene.
    #[must_use]
    pub fn chest(&self) -> ChestKind {
        self.setup().chest
    }

    /// Whether the fourth action (finger width) exists; the pushing tasks keep the fingers closed.
    #[must_use]
    pub fn uses_fingers(&self) -> bool {
        self.setup().fingers
    }

    /// Whether the task is a sanity check (Reach, Push) rather than one of the paper's or beyond.
    #[must_use]
    pub fn is_sanity(&self) -> bool {
        self.family.sanity()
    }

    /// The epochs the task sets under the built-in profiles (`(profile, epochs)`; a profile's own `[epochs]` line
    /// wins): BlockStack of 4 to 6 blocks has issue 41's.
    #[must_use]
    pub fn budgets(&self) -> Vec<(&'static str, usize)> {
        self.family.budgets(self.blocks)
    }

    /// The action space: a box of 3 or 4 entries in [-1, 1].
    #[must_use]
    pub fn action_space(&self) -> ActionSpace {
        ActionSpace::uniform_box(if self.uses_fingers() { 4 } else { 3 }, -1.0, 1.0)
    }

    /// The reference's distance threshold on the whole goal vector.
    #[must_use]
    pub fn threshold(&self) -> f32 {
        self.setup().threshold
    }

    /// The names of the blocks' goal components, in role order (`block` for a task of one block).
    #[must_use]
    pub fn block_names(&self) -> Vec<&'static str> {
        match self.blocks {
            0 => Vec::new(),
            1 => vec!["block"],
            n => BLOCK_ROLES[..n.min(MAX_BLOCKS)].to_vec(),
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
        if self.setup().gripper_in_goal {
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
        self.family.episode_steps(self.blocks)
    }

    /// The text of the task's decomposition: one of this crate's files (`decompositions/`), or, for BlockStack of
    /// 4 to 6 blocks, [`block_stack_decomposition`]'s (the files of 2 and 3 blocks are what it writes for them).
    #[must_use]
    pub fn decomposition_source(&self) -> Cow<'static, str> {
        self.family.decomposition(self.blocks)
    }

    /// The task's decomposition, parsed from [`ManipTask::decomposition_source`].
    ///
    /// # Errors
    /// A file that does not parse (a bug; tested).
    pub fn decomposition(&self) -> Result<Decomposition, ManipError> {
        Ok(Decomposition::from_toml_str(&self.decomposition_source())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_sizes() {
        let dims = |t: ManipTask| (t.observation_layout().unwrap().dim(), t.goal_layout().unwrap().dim());
        assert_eq!(dims(ManipTask::CHEST_PUSH), (44, 7));
        assert_eq!(dims(ManipTask::CHEST_PICK), (44, 8));
        assert_eq!(dims(ManipTask::block_stack(2)), (40, 10));
        assert_eq!(dims(ManipTask::block_stack(3)), (56, 13));
        assert_eq!(ManipTask::CHEST_PUSH.goal_layout().unwrap().to_string(), "door: 1, block: 3, gripper: 3");
        assert_eq!(
            ManipTask::CHEST_PICK.goal_layout().unwrap().to_string(),
            "door: 1, block: 3, gripper: 3, finger: 1"
        );
        assert_eq!(
            ManipTask::block_stack(2).goal_layout().unwrap().to_string(),
            "first_block: 3, second_block: 3, gripper: 3, finger: 1"
        );
    }

    #[test]
    fn names_round_trip_and_decompositions_bind() {
        for task in ManipTask::all() {
            assert_eq!(ManipTask::from_name(&task.name()).unwrap(), task);
            let d = task.decomposition().unwrap();
            d.bind(&task.goal_layout().unwrap(), &task.observation_layout().unwrap()).unwrap();
        }
        assert!(ManipTask::from_name("juggle").unwrap_err().to_string().contains("chest-pick"));
        assert!(ManipTask::block_stack(7).validate().is_err());
        assert!(ManipTask::block_stack(1).validate().is_err());
        assert!(ManipTask::from_name("block-stack-7").is_err() && ManipTask::from_name("block-stack-1").is_err());
        assert_eq!(ManipTask::from_name("block-stack-6").unwrap(), ManipTask::block_stack(6));
    }

    #[test]
    fn the_decomposition_made_from_n_is_the_shipped_file_for_two_and_three_blocks() {
        for (n, file) in [(2, block_stack::DECOMPOSITION), (3, block_stack::DECOMPOSITION_3)] {
            let made = Decomposition::from_toml_str(&block_stack_decomposition(n)).unwrap();
            assert_eq!(made, Decomposition::from_toml_str(file).unwrap(), "{n} blocks");
        }
        let six = ManipTask::block_stack(6);
        let d = six.decomposition().unwrap();
        assert_eq!(d.subgoals.len(), 12);
        assert_eq!(d.subgoals[11].name.as_deref(), Some("place-sixth"));
        d.bind(&six.goal_layout().unwrap(), &six.observation_layout().unwrap()).unwrap();
    }
}
