//! The trainer's error type.

use std::path::PathBuf;

/// What can stop a run before or during training.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A configuration key is unknown, malformed or out of range.
    #[error("configuration: {0}")]
    Config(String),
    /// `run.algo` names no agent the trainer was given (the shipped ones, or a user's through
    /// [`Trainer::setup`](crate::Trainer::setup)).
    #[error(
        "`run.algo` = `{name}` is not an algorithm Cairn ships ({known}); a user's own trains through \
             Trainer::setup with its Agent"
    )]
    UnknownAlgorithm {
        /// The name asked for.
        name: String,
        /// The shipped ones, comma separated.
        known: String,
    },
    /// The task handed to the trainer is not the run's: another name, or an env whose spec differs from the one
    /// the run's checkpoint was written with.
    #[error("{path} is a run of task `{expected}`, but it was handed {got}")]
    TaskMismatch {
        /// The run directory.
        path: PathBuf,
        /// The run's task, from its configuration.
        expected: String,
        /// What was handed over instead, in words.
        got: String,
    },
    /// Reading or writing the run directory failed.
    #[error("{path}: {message}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A checkpoint or run directory cannot be used (corrupt, truncated, another configuration).
    #[error("cannot resume {path}: {reason}")]
    Resume {
        /// The run directory.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Another process is training this run directory (it holds the directory's lock).
    #[error("{path} is being trained by another process (pid {holder}); wait for it or stop it first")]
    Busy {
        /// The run directory.
        path: PathBuf,
        /// The process id the lock file names.
        holder: String,
    },
    /// The run was interrupted (Ctrl-C); a checkpoint was written and `--resume` continues it.
    #[error("interrupted after epoch {epoch}, cycle {cycle}; resume with `cairn train --resume {path}`")]
    Interrupted {
        /// The run directory.
        path: PathBuf,
        /// Completed epochs.
        epoch: usize,
        /// Completed cycles of the running epoch.
        cycle: usize,
    },
    /// An update diverged (a non-finite loss or value); the run stopped, and its last checkpoint, written at the
    /// end of the last complete epoch (or at an interrupt), is untouched.
    #[error(
        "training diverged in epoch {epoch}, cycle {cycle} (update {update}): {source}; the last good checkpoint is \
         {path}/checkpoints/LATEST"
    )]
    Diverged {
        /// The run directory.
        path: PathBuf,
        /// The epoch in which it happened, from 1.
        epoch: usize,
        /// The cycle of that epoch, from 1.
        cycle: usize,
        /// Updates done before the one that diverged.
        update: u64,
        /// What the learner reported: the quantity and its value.
        source: cairn_agents::AgentError,
    },
    /// The learner's weights turned non-finite during training: the checkpoint that would have held them was not
    /// committed, and the last good one is untouched.
    #[error(
        "a non-finite weight after epoch {epoch}, cycle {cycle}: {source}; no checkpoint was written, the last good \
         one is {path}/checkpoints/LATEST"
    )]
    NonFiniteWeights {
        /// The run directory.
        path: PathBuf,
        /// Completed epochs.
        epoch: usize,
        /// Completed cycles of the running epoch.
        cycle: usize,
        /// The module and the value.
        source: cairn_agents::AgentError,
    },
    /// An env returned a NaN or an infinity (a simulator's blow-up); the run stopped before it reached the learner
    /// or the replay, and the last checkpoint is untouched.
    #[error(
        "env {env} returned a non-finite {what} (entry {index} is {value}) in epoch {epoch}, cycle {cycle} ({phase}); \
         the last good checkpoint is untouched"
    )]
    NonFiniteObservation {
        /// The epoch, from 1.
        epoch: usize,
        /// The cycle of that epoch, from 1 (past the last cycle in the epoch's tests).
        cycle: usize,
        /// `training` or `test`.
        phase: &'static str,
        /// Which of the lockstep (or test) envs, from 0.
        env: usize,
        /// `observation`, `achieved_goal` or `desired_goal`.
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// An environment refused an action or a goal.
    #[error(transparent)]
    Env(#[from] cairn_env::EnvError),
    /// The decomposition does not fit the task.
    #[error(transparent)]
    Demo(#[from] cairn_demo::DemoError),
    /// The replay buffer refused an episode or a file.
    #[error(transparent)]
    Her(#[from] cairn_her::HerError),
    /// An exploration strategy refused its input.
    #[error(transparent)]
    Explore(#[from] cairn_explore::ExploreError),
    /// A learner failed (bad input, divergence, checkpoint).
    #[error(transparent)]
    Agent(#[from] cairn_agents::AgentError),
}

impl TrainError {
    pub(crate) fn io(path: impl Into<PathBuf>, error: impl std::fmt::Display) -> Self {
        Self::Io { path: path.into(), message: error.to_string() }
    }
}
