//! The rapier3d manipulation tasks of Cairn: ChestPush, ChestPick and BlockStack (the paper's long-horizon,
//! sparse-reward tasks), with Reach and Push as sanity tasks.
//!
//! The paper ran these tasks on a Kuka arm in PyBullet. Here the arm is replaced by a Cartesian two-finger
//! gripper in rapier3d (0.36): the palm moves towards the action's target (5 cm per unit action, clipped to the
//! reference's workspace) and two fingers on force-limited prismatic motors close on the blocks. Grasping is by
//! contact and friction only (nothing is welded, attached or teleported), so what a learner learns is physics.
//! Geometry, observation and goal layouts, thresholds, action scaling and the 50-step episodes follow
//! `docs/paper-defaults.md`; the physics parameters are in [`PhysicsConfig`], documented with their
//! sources.
//!
//! - [`ManipEnv`] implements [`cairn_env::GoalEnv`] for every [`ManipTask`]; goals are vectors with named components
//!   (`door`, `block`, `first_block`, `gripper`, `finger`, ...) that the task's decomposition
//!   ([`ManipTask::decomposition`], the same TOML data abstract demonstrations use) refers to.
//! - [`scripted`] solves each task by working through that decomposition's subgoals with hand-written controllers:
//!   proof that the physics is learnable and the decompositions lead to the goal.
//! - [`render`] draws episodes headless on the CPU to PNG frames and GIFs; [`robustness`] and [`bench`](mod@bench) hold the
//!   stress run and the step-rate measurement behind the README's figures.
//!
//! ```
//! use cairn_env::GoalEnv;
//! use cairn_manip::{ManipEnv, ManipTask, scripted::ScriptedSolver};
//!
//! let mut env = ManipEnv::new(ManipTask::block_stack(2))?;
//! let mut solver = ScriptedSolver::new(&env)?;
//! let first = env.reset(7);
//! assert_eq!((first.observation.len(), first.desired_goal.len()), (40, 10));
//! let mut last = None;
//! for _ in 0..env.spec().max_episode_steps {
//!     let action = solver.act(&env)?;
//!     last = Some(env.step(&action)?);
//! }
//! let last = last.unwrap();
//! assert!(last.truncated && last.success, "two blocks stacked by friction alone");
//! assert_eq!(solver.subgoal_index(), 3); // went through grasp, place, grasp, place
//! # Ok::<(), cairn_manip::ManipError>(())
//! ```

#![warn(missing_docs)]

pub mod bench;
mod config;
mod draw;
mod env;
mod error;
pub mod geometry;
mod moves;
mod placement;
pub mod render;
pub mod robustness;
pub mod scene;
pub mod scripted;
mod task;
mod tasks;

pub use config::PhysicsConfig;
pub use env::{
    EPISODE_STEPS, GRASPED_WIDTH, ManipConfig, ManipEnv, OBSERVATION_CLIP, RELEASED_WIDTH, RENDER_HEIGHT, RENDER_WIDTH,
};
pub use error::ManipError;
pub use scene::{ChestKind, Scene};
pub use task::{BLOCK_ROLES, MAX_BLOCKS, ManipTask, block_stack_decomposition};
