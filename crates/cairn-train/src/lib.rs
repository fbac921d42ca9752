//! The Cairn training loop: one run is one fully resolved configuration and seed.
//!
//! A [`Trainer`] runs the paper's schedule: every epoch, cycles of 16 episodes stepped in lockstep (one batched
//! `act` per step for all of them); in `ad` / `adae` runs the demonstrator hands 12 of each cycle's episodes their
//! subgoals in order and stores the nested prefix episodes; after each cycle, 40 updates per episode from the HER
//! replay; after each epoch, a test of every subgoal in two modes (chained from the reset state, and direct),
//! whose chained results feed adaptive exploration. Everything lands in a run directory (`docs/run-directory.md`):
//! the resolved `config.toml`, `metrics.csv`, `events.jsonl`, atomic `checkpoints/`, `summary.json`. A killed run
//! resumes from its last checkpoint and produces the same numbers as an uninterrupted one.
//!
//! # Training any goal env
//!
//! The trainer takes a [`Task`]: a factory of any [`GoalEnv`](cairn_env::GoalEnv) plus the
//! [`Decomposition`](cairn_demo::Decomposition) its demonstrations follow. The shipped tasks are in the
//! `cairn-tasks` crate (what the `cairn` command names); a user's own needs no entry anywhere. The
//! `lever_corridor` example (`crates/cairn-train/examples/lever_corridor/`) writes an env and its decomposition
//! file against the public API only and trains it with and without abstract demonstrations (`cargo run --release
//! --example lever_corridor`; AD reaches 1.0 by epoch 6, vanilla 0.00 in the same 7 epochs, `tests/own_env.rs`).
//!
//! # Training any learner
//!
//! The trainer takes its algorithm the same way, as an [`Agent`]: a name (`run.algo`), the actions its
//! [`Learner`](cairn_agents::Learner) acts in, its exploration strategy, its own configuration table (`[name]` in
//! `config.toml`, a typed [`AgentConfig`]) and a factory of the learner. DDPG, SAC and DQN are three such values
//! ([`agent::shipped`]); [`Trainer::create`] takes the one `run.algo` names, `Trainer::setup(task, agent)` any
//! other. The `own_learner` example (`crates/cairn-train/examples/own_learner/`) writes a tabular Q-learner with a
//! `[tabular-q]` table against the public API only and trains it on the lever corridor (`cargo run --release
//! --example own_learner`; `tests/own_learner.rs` checks that the trainer acts with it, updates it, checkpoints
//! and resumes it). An agent may explore with a strategy of its own too, any
//! [`Exploration`] made from its own table: `agent.with_own_exploration(own)` with an
//! [`OwnExploration`] (the example's `exploration.rs`, `[last-test-epsilon]`; its per-subtask parameters become the
//! run's `metrics.csv` columns and its state is checkpointed).
//!
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use cairn_demo::Decomposition;
//! use cairn_env::envs::PointReach;
//! use cairn_train::{Algo, Profile, RunConfig, Task, Trainer, Variant, resolve};
//!
//! let through_the_centre = Decomposition::from_toml_str(r#"
//!     [[subgoal]]
//!     goal = { position = { constant = [0.0, 0.0] } }
//!     [[subgoal]]
//!     goal = { position = "final" }
//! "#).unwrap();
//! let task = Task::new("my-reach", || Box::new(PointReach::new()), through_the_centre);
//! let run = RunConfig::new("my-reach", Algo::DDPG, Variant::Ad, 11, "");
//! // The paper's schedule, 5 epochs, a smaller network.
//! let sets = ["ddpg.learner.hidden=[64, 64]".to_string()];
//! let config = resolve(run, &Profile::builtin("paper").unwrap(), None, &sets, Some(5)).unwrap();
//! let mut trainer = Trainer::create(task.clone(), config, std::path::Path::new("runs")).unwrap();
//! let summary = trainer.run(&mut cairn_train::Quiet, &AtomicBool::new(false)).unwrap();
//! println!("final success {}", summary.final_success);
//!
//! // Resuming (once the first trainer is gone: it holds the run's lock): the caller hands the task in again; its
//! // name is checked against the run's `config.toml`, its env's spec against the checkpoint's.
//! let dir = trainer.dir().to_path_buf();
//! drop(trainer);
//! let resumed = Trainer::resume(task, &dir).unwrap();
//! # drop(resumed);
//! ```

#![warn(missing_docs)]

mod actions;
pub mod agent;
mod algo;
mod config;
mod demonstrations;
mod error;
mod exploration;
mod memory;
mod profile;
mod trainer;

pub use agent::{Actions, Agent, AgentConfig, LearnerInputs, Networks};
pub use algo::Algo;
pub use cairn_agents::FloatMode;
pub use cairn_demo::Task;
pub use cairn_explore::Exploration;
pub use cairn_run_dir::{EpochMetrics, Fallback, Refusal, Summary};
pub use config::{LearnerSection, MAX_TEST_EPISODES, RunConfig, ScheduleConfig, TrainConfig, Variant, read_config};
pub use demonstrations::{DemonstrationsConfig, MAX_DEMONSTRATION_EPISODES, StartsFrom};
pub use error::TrainError;
pub use exploration::{ExplorationInputs, ExplorationTable, OwnExploration};
pub use profile::{Profile, resolve, resolve_for};
pub use trainer::{Observer, Progress, Quiet, Setup, Trainer, run_dir};
