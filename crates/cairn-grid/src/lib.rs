//! The DoorKey gridworld of the paper: a long-horizon, sparse-reward task for DQN.
//!
//! A square grid (sides 15, 25 or 35, walls included) has a wall down the middle with a locked door at a random row.
//! The agent and a key start in the left room, the goal cell lies in the right room. The agent turns left, turns
//! right or steps forward; stepping into the key picks it up, stepping into the locked door with the key opens it.
//! The goal is a cell; the reward is 0 on the goal cell and -1 elsewhere, so without help an agent must stumble on
//! key, door and goal in one episode to see a single success. The subgoal sequence (key, door, goal) is data: the
//! `door-key` decomposition of `cairn-demo`.
//!
//! ```
//! use cairn_env::GoalEnv;
//! use cairn_grid::{DoorKey, DoorKeyConfig, scripted};
//!
//! let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
//! env.reset(3);
//! let plan = scripted::plan(env.world().unwrap()).unwrap();
//! let mut last = None;
//! for action in &plan {
//!     last = Some(env.step(&[action.index() as f32]).unwrap());
//! }
//! if plan.len() <= 40 {
//!     assert!(last.unwrap().terminated);
//! }
//! ```

#![warn(missing_docs)]

mod door_key;
mod error;
pub mod scripted;
mod world;

pub use door_key::{DoorKey, DoorKeyConfig, PAPER_SIZES};
pub use error::GridError;
pub use world::{Cell, Direction, GridAction, Tile, World, wall_column};
