//! The task families, one file each: what a task's scene holds, where its final goal lies, how its scripted solver
//! moves towards each subgoal, and its decomposition. A new rapier task is a file here implementing [`Family`], its
//! decomposition under `decompositions/`, and its entry in [`FAMILIES`]: [`ManipTask::all`](crate::ManipTask::all),
//! the catalogue (`cairn-tasks`), the profiles' budgets ([`Family::budgets`]) and Python's task ids follow from it.

use std::borrow::Cow;

use cairn_env::Layout;
use rand_chacha::ChaCha8Rng;

use crate::ManipError;
use crate::scene::{ChestKind, Scene};

pub(crate) mod block_stack;
pub(crate) mod chest_pick;
pub(crate) mod chest_push;
pub(crate) mod push;
pub(crate) mod reach;

/// Every task family, in the catalogue's order.
pub(crate) const FAMILIES: [&dyn Family; 5] =
    [&chest_push::ChestPush, &chest_pick::ChestPick, &block_stack::BlockStack, &reach::Reach, &push::Push];

/// What the scene of a family's tasks holds and where it starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Setup {
    /// The chest, if any (its door or lid coordinate leads the goal).
    pub chest: ChestKind,
    /// Whether the fourth action (finger width) exists and the goal ends with the finger width; the pushing tasks
    /// keep the fingers closed.
    pub fingers: bool,
    /// Whether the goal holds the gripper's position (every task but Push).
    pub gripper_in_goal: bool,
    /// The distance threshold on the whole goal vector (the reference's).
    pub threshold: f32,
    /// Where the tip starts, and the fingers' starting width.
    pub start: ([f32; 3], f32),
    /// The area the blocks start in (x range, y range).
    pub block_area: [[f32; 2]; 2],
}

/// One step of a scripted solver: the subgoal being pursued and the state it acts on.
pub(crate) struct Move<'a> {
    /// The subgoal's index in the task's decomposition.
    pub k: usize,
    /// The subgoal's goal vector, as the task's goal layout orders it.
    pub goal: &'a [f32],
    /// The env's goal layout, which names the goal's components.
    pub goal_layout: &'a Layout,
    /// The physical block playing each block role (BlockStack's random order).
    pub block_order: &'a [usize],
    /// The env's scene.
    pub scene: &'a Scene,
}

impl Move<'_> {
    /// The position the subgoal asks for of goal component `name` (a block, the gripper).
    pub fn part(&self, name: &str) -> Result<[f32; 3], ManipError> {
        Ok(crate::moves::v3(self.goal_layout.slice(self.goal, name)?))
    }

    /// The tip's position.
    pub fn tip(&self) -> [f32; 3] {
        self.scene.tip()
    }

    /// The fingers' width.
    pub fn width(&self) -> f32 {
        self.scene.finger_width()
    }
}

/// A family of manipulation tasks: one scene, goal, solver and decomposition, for each of its block counts.
pub(crate) trait Family: Sync + Send {
    /// The family's name: its task's name, or its tasks' stem (`block-stack`, whose tasks are `block-stack`,
    /// `block-stack-3`, ...).
    fn id(&self) -> &'static str;

    /// The block counts of its tasks (the first is the one the family's name alone means).
    fn blocks(&self) -> std::ops::RangeInclusive<usize> {
        1..=1
    }

    /// The name of its task of `blocks` blocks.
    fn name(&self, blocks: usize) -> String {
        let _ = blocks;
        self.id().to_string()
    }

    /// What the task is, in one line.
    fn description(&self, blocks: usize) -> String;

    /// What its scenes hold and where they start.
    fn setup(&self) -> Setup;

    /// Steps of an episode (the reference's 50).
    fn episode_steps(&self, blocks: usize) -> usize {
        let _ = blocks;
        crate::EPISODE_STEPS
    }

    /// Whether its tasks are sanity checks rather than the paper's.
    fn sanity(&self) -> bool {
        false
    }

    /// The epochs of the task under the built-in profiles where it sets them (`(profile, epochs)`; a profile's own
    /// `[epochs]` line wins).
    fn budgets(&self, blocks: usize) -> Vec<(&'static str, usize)> {
        let _ = blocks;
        Vec::new()
    }

    /// The final goal of an episode whose `blocks` blocks start at `starts` (after the tip's start), drawn from
    /// `rng` after the starts; `order` (the physical block of each goal role, identity on entry) may be permuted.
    fn final_goal(&self, blocks: usize, rng: &mut ChaCha8Rng, starts: &[[f32; 2]], order: &mut [usize]) -> Vec<f32>;

    /// The scripted solver's move: the tip's next target and the finger action (`-1` closed, `1` open; ignored
    /// without fingers).
    fn act(&self, step: &Move<'_>) -> Result<([f32; 3], f32), ManipError>;

    /// The text of its decomposition for `blocks` blocks.
    fn decomposition(&self, blocks: usize) -> Cow<'static, str>;
}
