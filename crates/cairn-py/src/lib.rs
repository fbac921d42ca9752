//! Cairn from Python: the Rust side of the `cairn-rl` wheel (`import cairn_rl`).
//!
//! The wheel gives Python users Gymnasium goal envs of every shipped task (`gym.make("Cairn/ChestPush-v0")`), a
//! native vector env that steps its envs in Rust with the interpreter's lock released, a Stable-Baselines3
//! `VecEnv` adapter, and the trainer (`cairn_rl.train`, the same options and run directory as `cairn train`).
//! The PyO3 glue is behind the `python` feature (off by default, so `cargo test --workspace` needs no Python);
//! what it calls is plain Rust, here, and tested here:
//!
//! - [`EnvHandle`]: one env of a task with its decomposition (subgoal `k` for a state) and batched rewards;
//! - [`VecEnv`]: `num_envs` envs stepped together into flat arrays; a refused step steps none;
//! - [`gym_id`]: the Gymnasium id of a shipped task;
//! - [`training`]: a run made, resumed and read back as `cairn train` does.
//!
//! Build and install the wheel from a clone (`docs/python.md`):
//!
//! ```sh
//! python3 -m venv .venv && .venv/bin/pip install ./crates/cairn-py
//! ```
//!
//! The same calls from Rust:
//!
//! ```
//! use cairn_py::{EnvHandle, VecEnv, gym_id};
//!
//! assert_eq!(gym_id("chest-push"), "Cairn/ChestPush-v0");
//! assert_eq!(gym_id("door-key-15"), "Cairn/DoorKey-15-v0");
//!
//! let task = cairn_tasks::find("chest-push").unwrap();
//! let mut env = EnvHandle::new(&task).unwrap();
//! let start = env.reset(11);
//! let open_the_door = env.subgoal(0, &start.achieved_goal, &start.observation).unwrap();
//! env.set_desired_goal(&open_the_door).unwrap();
//!
//! let mut vector = VecEnv::new(&task, 4).unwrap();
//! vector.reset(&[0, 1, 2, 3], &[1, 2, 3, 4]).unwrap();
//! let step = vector.step(&[0.0; 12]).unwrap(); // 4 envs, ChestPush takes 3 action entries
//! assert_eq!(step.reward.len(), 4);
//! ```

#![warn(missing_docs)]

mod error;
#[cfg(feature = "python")]
mod python;
mod single;
pub mod training;
mod vector;

pub use error::BindingError;
pub use single::{EnvHandle, render_mode};
pub use vector::{Observations, VecEnv, VecStep};

/// The most envs of one vector env (each holds a simulator).
pub const MAX_ENVS: usize = 4096;
/// The most threads a vector env steps its envs on.
pub const MAX_THREADS: usize = 256;

/// The Gymnasium id of a shipped task: `Cairn/` and its name in words joined capitalised, a number kept apart by
/// a dash, and `-v0` (`door-key-15` is `Cairn/DoorKey-15-v0`, `block-stack-3` is `Cairn/BlockStack-3-v0`).
#[must_use]
pub fn gym_id(task: &str) -> String {
    let mut id = String::from("Cairn/");
    for word in task.split('-').filter(|w| !w.is_empty()) {
        if word.chars().all(|c| c.is_ascii_digit()) {
            id.push('-');
            id.push_str(word);
        } else {
            let mut chars = word.chars();
            if let Some(first) = chars.next() {
                id.extend(first.to_uppercase());
                id.push_str(chars.as_str());
            }
        }
    }
    id.push_str("-v0");
    id
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_shipped_task_has_its_own_id() {
        let ids: Vec<String> = cairn_tasks::names().iter().map(|name| gym_id(name)).collect();
        let mut unique = ids.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(unique.len(), ids.len(), "{ids:?}");
        for id in ["Cairn/ChestPush-v0", "Cairn/ChestPick-v0", "Cairn/BlockStack-v0", "Cairn/DoorKey-35-v0"] {
            assert!(ids.iter().any(|i| i == id), "{id} in {ids:?}");
        }
        assert_eq!(gym_id("bit-flip-10"), "Cairn/BitFlip-10-v0");
    }
}
