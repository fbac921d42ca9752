//! The DoorKey gridworld of the paper: a long-horizon, sparse-reward task for DQN.
//!
//! A square grid (sides 15, 25 or 35, walls included) has a wall down the middle with a locked door at a random row.
//! The agent and a key start in the left room, the goal cell lies in the right room. The agent turns left, turns
//! right or steps forward; stepping into the key picks it up, stepping into the locked door with the key opens it.
//! The goal is a cell; the reward is 0 on the goal cell and -1 elsewhere, so without help an agent must stumble on
//! key, door and goal in one episode to see a single success. The subgoal sequence (key, door, goal) is data: the
//! decomposition file `decompositions/door-key.toml` of this crate, read by [`decomposition`] (in `cairn-demo`'s
//! format), for every grid size.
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

/// The text of DoorKey's decomposition: fetch the key, go through the door, reach the goal cell.
pub const DECOMPOSITION: &str = include_str!("../decompositions/door-key.toml");

/// DoorKey's decomposition (key, door, goal), for every grid size; see [`DECOMPOSITION`].
///
/// ```
/// use cairn_env::GoalEnv;
/// use cairn_grid::{DoorKey, DoorKeyConfig};
///
/// let env = DoorKey::new(DoorKeyConfig::paper(25).unwrap()).unwrap();
/// let spec = env.spec();
/// let bound = cairn_grid::decomposition().unwrap().bind(&spec.goal_layout, &spec.observation_layout).unwrap();
/// assert_eq!(bound.labels(), ["key", "door", "goal"]);
/// ```
///
/// # Errors
/// None for the shipped file (tested); the type is the format's.
pub fn decomposition() -> Result<cairn_demo::Decomposition, GridError> {
    Ok(cairn_demo::Decomposition::from_toml_str(DECOMPOSITION)?)
}
