//! The paper's decompositions, shipped as TOML files inside the crate.
//!
//! Each constant is the text of a file in `crates/cairn-demo/decompositions/`, with comments explaining the
//! subgoals. The goal layouts they are written against (the task crates provide them):
//!
//! | task | goal layout | subgoals |
//! |---|---|---|
//! | `door-key` | `cell: 2` (observation: `agent: 2, direction: 1, has_key: 1, door_open: 1, door: 2, key: 2`) | key, door, goal |
//! | `chest-push` | `door: 1, block: 3, gripper: 3` | open-door, reach-block, push-in |
//! | `chest-pick` | `door: 1, block: 3, gripper: 3, finger: 1` | open-lid, grasp, carry, release |
//! | `block-stack` | `first_block: 3, second_block: 3, gripper: 3, finger: 1` | grasp-first, place-first, grasp-second, place-second |
//!
//! ```
//! use cairn_demo::builtin;
//! let d = builtin::decomposition("door-key-25").unwrap(); // a trailing size is ignored
//! assert_eq!(d.subgoals.len(), 3);
//! assert!(builtin::decomposition("juggle").unwrap_err().to_string().contains("chest-pick"));
//! ```

use crate::{Decomposition, DemoError};

/// DoorKey: key, door, goal cell.
pub const DOOR_KEY: &str = include_str!("../decompositions/door-key.toml");
/// ChestPush: open the door, get behind the block, push it into the chest.
pub const CHEST_PUSH: &str = include_str!("../decompositions/chest-push.toml");
/// ChestPick: open the lid, grasp the block, carry it above the chest, drop it in.
pub const CHEST_PICK: &str = include_str!("../decompositions/chest-pick.toml");
/// BlockStack (two blocks): grasp the first, place it, grasp the second, place it on top.
pub const BLOCK_STACK: &str = include_str!("../decompositions/block-stack.toml");

/// Every built-in decomposition as `(task name, TOML text)`.
pub const ALL: &[(&str, &str)] =
    &[("door-key", DOOR_KEY), ("chest-push", CHEST_PUSH), ("chest-pick", CHEST_PICK), ("block-stack", BLOCK_STACK)];

/// The task names that have a built-in decomposition.
pub fn names() -> impl Iterator<Item = &'static str> {
    ALL.iter().map(|(name, _)| *name)
}

/// The TOML text of the built-in decomposition of `task`. A trailing `-<digits>` (a size, as in `door-key-15`) is
/// ignored when the name itself is not found.
#[must_use]
pub fn source(task: &str) -> Option<&'static str> {
    let find = |name: &str| ALL.iter().find(|(n, _)| *n == name).map(|(_, text)| *text);
    find(task).or_else(|| {
        let (base, size) = task.rsplit_once('-')?;
        if !size.is_empty() && size.bytes().all(|b| b.is_ascii_digit()) { find(base) } else { None }
    })
}

/// The parsed built-in decomposition of `task` (see [`source`] for the names accepted).
///
/// # Errors
/// [`DemoError::UnknownTask`] naming the task and the known ones.
pub fn decomposition(task: &str) -> Result<Decomposition, DemoError> {
    let text = source(task).ok_or_else(|| DemoError::UnknownTask {
        name: task.to_string(),
        known: names().collect::<Vec<_>>().join(", "),
    })?;
    Decomposition::parse_named(text, &format!("built-in decomposition `{task}`"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_parses_and_names_its_task() {
        for (name, text) in ALL {
            let d = Decomposition::from_toml_str(text).unwrap();
            assert_eq!(d.task.as_deref(), Some(*name));
            assert!(d.subgoals.iter().all(|s| s.name.is_some()), "{name}: every built-in subgoal has a name");
        }
    }

    #[test]
    fn lookup_accepts_a_size_suffix_only() {
        assert_eq!(source("chest-pick"), Some(CHEST_PICK));
        assert_eq!(source("door-key-35"), Some(DOOR_KEY));
        assert_eq!(source("door-key-"), None);
        assert_eq!(source("door-key-x1"), None);
        assert_eq!(source("door"), None);
        assert_eq!(source(""), None);
        let e = decomposition("juggle-3").unwrap_err();
        assert_eq!(
            e.to_string(),
            "no built-in decomposition for task `juggle-3` (known: door-key, chest-push, chest-pick, block-stack)"
        );
    }
}
