//! The goal-conditioned environment contract of Cairn.
//!
//! Every Cairn task (the DoorKey gridworld, the rapier manipulation tasks, your own) implements [`GoalEnv`]: an
//! observation split into the observation proper, the achieved goal and the desired goal; a bounded-box or discrete
//! [`ActionSpace`]; a goal [`Layout`] that names the components of the goal vector; and the paper's sparse reward
//! ([`SparseReward`]: 0 within a Euclidean threshold of the whole goal, else -1), a pure function of (achieved,
//! desired) so that hindsight relabelling can recompute it.
//!
//! The crate is deliberately small (serde, thiserror, rand): the replay buffer, the exploration strategies and the
//! decomposition crate depend on it without pulling in a physics engine or a tensor library.
//!
//! ```
//! use cairn_env::{GoalEnv, RewardFunction, envs::PointReach};
//!
//! let mut env = PointReach::new();
//! let mut obs = env.reset(42);
//! for _ in 0..env.spec().max_episode_steps {
//!     // Move straight at the goal.
//!     let action: Vec<f32> = (0..2).map(|i| (obs.desired_goal[i] - obs.achieved_goal[i]) * 10.0).collect();
//!     let step = env.step(&action).unwrap();
//!     assert_eq!(step.reward, env.spec().reward.reward(&step.observation.achieved_goal, &step.observation.desired_goal));
//!     obs = step.observation;
//!     if step.success { break; }
//! }
//! assert!(env.spec().reward.is_success(&obs.achieved_goal, &obs.desired_goal));
//! assert!(env.step(&[f32::NAN, 0.0]).is_err()); // bad input is an error, never a panic
//! ```
//!
//! Two small tasks ship here ([`envs`]): bit flipping, the classic HER test, and a 2-D point reach; they are the
//! catalogue's sanity tasks (`bit-flip-10`, `point-reach`) and the envs every learner and buffer is tested on.

#![warn(missing_docs)]

pub mod conformance;
mod env;
mod episode;
mod error;
mod layout;
mod reward;
mod space;

pub mod envs;

pub use env::{EnvSpec, EpisodeClock, Frame, GoalEnv, GoalObservation, Step, make_step};
pub use episode::Episode;
pub use error::EnvError;
pub use layout::{Component, Layout};
pub use reward::{RewardFunction, SparseReward};
pub use space::ActionSpace;
