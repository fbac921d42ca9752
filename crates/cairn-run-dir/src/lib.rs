//! The run directory of Cairn (`docs/run-directory.md`) as one format, shared by the trainer that writes it and by
//! every tool that reads it (`cargo xtask ablate`, `cargo xtask report`, the tests).
//!
//! - The directory's name, `task__algo__variant__seed`, is a [`RunName`].
//! - `summary.json` is a [`Summary`], with the run's [`FinalEvaluation`] and the [`Provenance`] of every process
//!   that trained it.
//! - A row of `metrics.csv` is an [`EpochMetrics`], its header [`metrics_header`], as written; [`parse_metrics`]
//!   reads the file back, tolerant of what a live or resumed run leaves (a cut last line, repeated epochs).
//! - The file names: [`CONFIG`], [`METRICS`], [`EVENTS`], [`SUMMARY`], [`CHECKPOINTS`].
//! - Writing: every write goes through a [`Disk`], durable steps in order and counted (the crash test aborts, or
//!   cuts the power, before each in turn); the checkpoints are numbered directories with manifests of checksums
//!   and one pointer ([`checkpoints`]); a [`RunLock`] keeps one writer (a [`ProcessLock`] and a [`Lease`]).
//! - The one decision on a directory, [`RunDir::state`]: fresh, resume from checkpoint N, finished, or refused
//!   with a typed [`Refusal`], weighing every file that shows how far the run got ([`Evidence`]).
//!
//! It depends on serde and a checksum only, so tools that read runs build without the learners.
//!
//! ```
//! use cairn_run_dir::{Fallback, RunDir, RunName, State, parse_metrics};
//!
//! let name: RunName = "chest-pick__ddpg__ad__11".parse()?;
//! assert_eq!((name.task.as_str(), name.seed), ("chest-pick", 11));
//! assert_eq!(name.to_string(), "chest-pick__ddpg__ad__11");
//!
//! let (metrics, notes) = parse_metrics(
//!     "epoch,episodes,env_steps,wall_seconds,final_success,chained_success_0,direct_success_0\n\
//!      1,320,16000,30.5,0.25,1,0.25\n",
//! )?;
//! assert_eq!(metrics.rows[0].final_success, 0.25);
//! assert!(notes.is_empty());
//!
//! let dir = tempfile::tempdir()?;
//! let run = RunDir::new(dir.path().join("chest-pick__ddpg__ad__11"));
//! assert_eq!(run.state(Fallback::Refuse)?, State::Fresh, "no run yet");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod checkpoints;
mod disk;
pub mod lease;
mod metrics;
mod name;
#[cfg(feature = "fault-injection")]
mod powerloss;
mod process_lock;
mod provenance;
mod refusal;
mod run_dir;
mod state;
mod summary;

use std::path::{Path, PathBuf};

pub use checkpoints::Committed;
pub use disk::Disk;
pub use lease::{Holder, Lease};
pub use process_lock::ProcessLock;
pub use refusal::Refusal;
pub use run_dir::{RunDir, RunLock};
pub use state::{Evidence, Fallback, State};

pub use metrics::{
    EpochMetrics, ExplorationColumns, Metrics, Row, TrainingEpisodes, WALL_CLOCK_COLUMNS, metrics_header,
    metrics_header_with, parse_metrics, without_wall_clock,
};
pub use name::RunName;
pub use provenance::{Provenance, kernels, processor};
pub use summary::{FinalEvaluation, Summary};

/// The resolved configuration of the run.
pub const CONFIG: &str = "config.toml";
/// One row per epoch.
pub const METRICS: &str = "metrics.csv";
/// One JSON object per line: start, resume, epoch, checkpoint, interrupted, finished.
pub const EVENTS: &str = "events.jsonl";
/// Where the run stands, rewritten after every epoch.
pub const SUMMARY: &str = "summary.json";
/// The checkpoints; `latest/` is the one a resume starts from.
pub const CHECKPOINTS: &str = "checkpoints";

/// What can go wrong reading or writing a run directory's files.
#[derive(Debug, thiserror::Error)]
pub enum RunDirError {
    /// Writing (or reading, while writing) a file or directory failed.
    #[error("{path}: {source}")]
    File {
        /// The file or directory.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// Another process trains the run (it holds the directory's lock).
    #[error("{path} is being trained by another process (pid {holder}); wait for it or stop it first")]
    Busy {
        /// The run directory.
        path: PathBuf,
        /// The process id the lock file names.
        holder: String,
    },
    /// The run directory cannot be opened as it is; nothing was changed.
    #[error("cannot resume {path}: {refusal}")]
    Refused {
        /// The run directory.
        path: PathBuf,
        /// Why.
        refusal: Refusal,
    },
    /// A file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// `summary.json` is not a summary.
    #[error("{path}: not a run summary: {message}")]
    Json {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A directory name that is not `task__algo__variant__seed`.
    #[error("`{name}` is not a run name (`task__algo__variant__seed`, the seed a number)")]
    Name {
        /// The name given.
        name: String,
    },
    /// `metrics.csv`'s header lacks a column every row needs.
    #[error("metrics.csv header has no `{column}` column")]
    MissingColumn {
        /// The column.
        column: &'static str,
    },
}

impl RunDirError {
    pub(crate) fn file(path: &Path, source: impl Into<std::io::Error>) -> Self {
        Self::File { path: path.to_path_buf(), source: source.into() }
    }
}
