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
//! ```no_run
//! use std::sync::atomic::AtomicBool;
//! use cairn_train::{Algo, Profile, RunConfig, Trainer, Variant, resolve};
//!
//! let run = RunConfig { task: "door-key-15".into(), algo: Algo::Dqn, variant: Variant::Ad, seed: 11,
//!     profile: "smoke".into(), epochs: 0, decomposition: None };
//! let config = resolve(run, &Profile::builtin("smoke").unwrap(), None, &[], None).unwrap();
//! let mut trainer = Trainer::create(config, std::path::Path::new("runs")).unwrap();
//! let summary = trainer.run(&mut cairn_train::Quiet, &AtomicBool::new(false)).unwrap();
//! println!("final success {}", summary.final_success);
//! ```

#![warn(missing_docs)]

mod config;
mod error;
mod profile;
pub mod run_dir;
pub mod tasks;
mod trainer;

pub use config::{Algo, RunConfig, ScheduleConfig, TrainConfig, Variant};
pub use error::TrainError;
pub use profile::{Profile, resolve};
pub use run_dir::{EpochMetrics, Summary};
pub use trainer::{Observer, Progress, Quiet, Trainer, run_dir};
