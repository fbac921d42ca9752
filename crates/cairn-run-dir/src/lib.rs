//! The run directory of Cairn (`docs/run-directory.md`) as one format, shared by the trainer that writes it and by
//! every tool that reads it (`cargo xtask ablate`, `cargo xtask report`, the tests).
//!
//! - The directory's name, `task__algo__variant__seed`, is a [`RunName`].
//! - `summary.json` is a [`Summary`], with the run's [`FinalEvaluation`] and the [`Provenance`] of every process
//!   that trained it.
//! - A row of `metrics.csv` is an [`EpochMetrics`], its header [`metrics_header`], as written; [`parse_metrics`]
//!   reads the file back, tolerant of what a live or resumed run leaves (a cut last line, repeated epochs).
//! - The file names: [`CONFIG`], [`METRICS`], [`EVENTS`], [`SUMMARY`], [`CHECKPOINTS`].
//!
//! It depends on serde only, so tools that read runs build without the learners.
//!
//! ```
//! use cairn_run_dir::{RunName, parse_metrics};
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
//! # Ok::<(), cairn_run_dir::RunDirError>(())
//! ```

#![warn(missing_docs)]

mod metrics;
mod name;
mod provenance;
mod summary;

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

/// What can go wrong reading a run directory's files.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunDirError {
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
