//! The trainer's error type.

use std::path::PathBuf;

/// What can stop a run before or during training.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A configuration value is out of range, or does not fit the rest of the run.
    #[error("`{key}` = {value} is out of range: {allowed}")]
    OutOfRange {
        /// The dotted key (`schedule.batch_size`).
        key: String,
        /// The value given, in words.
        value: String,
        /// What is allowed, in words.
        allowed: String,
    },
    /// A configuration key that no section or agent table has.
    #[error("{origin}: unknown key `{key}`{hint}")]
    UnknownKey {
        /// Where the key came from (`--set schedule.bogus`, a file's path, a profile's `[train]`).
        origin: String,
        /// The dotted key.
        key: String,
        /// What is known instead, in words (may be empty).
        hint: String,
    },
    /// Configuration text that does not parse (TOML syntax, a value of the wrong type, a `--set` pair that is not
    /// `key=value`).
    #[error("{origin}: {message}")]
    Malformed {
        /// Where the text came from.
        origin: String,
        /// What the parser said.
        message: String,
    },
    /// The motion-level demonstrations of a `mo` or `admo` run could not be recorded or read.
    #[error("motion-level demonstrations: {message}")]
    Demonstrations {
        /// Why, naming the file or the solver.
        message: String,
    },
    /// No built-in profile has this name.
    #[error("unknown profile `{name}` (built in: {known}; or give a path to a .toml file)")]
    UnknownProfile {
        /// The name asked for.
        name: String,
        /// The built-in names, comma separated.
        known: String,
    },
    /// The profile gives no epochs for the task.
    #[error("profile `{profile}` gives no epochs for task `{task}` (add it to its [epochs] table or pass --epochs)")]
    NoEpochs {
        /// The profile's name or path.
        profile: String,
        /// The task.
        task: String,
    },
    /// `run.variant` names no variant.
    #[error("`run.variant` = `{name}` is not one of vanilla, ad, adae, ae, mo, admo")]
    UnknownVariant {
        /// The name given.
        name: String,
    },
    /// `run.algo` is not an algorithm's name.
    #[error(
        "`run.algo` = `{name}` is not an algorithm's name: lowercase letters and digits, words joined by single \
         dashes, at most 64 characters (shipped: dqn, ddpg, sac)"
    )]
    InvalidAlgorithmName {
        /// The name given.
        name: String,
    },
    /// An own exploration strategy's name cannot name its configuration table.
    #[error("`{name}` cannot name an exploration strategy's table: {why}")]
    InvalidTableName {
        /// The name given.
        name: String,
        /// Why not.
        why: String,
    },
    /// The agent handed to the trainer is not the one the configuration's `run.algo` names.
    #[error("`run.algo` = `{configured}`, but the run was handed agent `{agent}`")]
    AgentMismatch {
        /// `run.algo`.
        configured: String,
        /// The agent's name.
        agent: String,
    },
    /// The agent's learner acts in another kind of actions than the task's env.
    #[error(
        "`run.algo` = `{algo}` learns {learns} actions and does not fit task `{task}`, whose actions are {actions}"
    )]
    ActionsMismatch {
        /// The algorithm.
        algo: String,
        /// The actions it learns.
        learns: crate::actions::Actions,
        /// The task.
        task: String,
        /// The env's action space, in words.
        actions: String,
    },
    /// The run would not fit in this machine's memory; nothing was allocated.
    #[error(
        "`{key}` = {value} is out of range for this machine: it takes {} of the run's estimated {}, and {} is \
         available", gib(*bytes), gib(*total), gib(*available)
    )]
    OutOfMemory {
        /// The key of the largest part.
        key: String,
        /// Its value.
        value: String,
        /// Bytes of the largest part.
        bytes: u64,
        /// Bytes of the whole run.
        total: u64,
        /// Bytes available.
        available: u64,
    },
    /// A run opened read-only ([`Trainer::open`](crate::Trainer::open)) was asked to change.
    #[error("{path} was opened read-only (Trainer::open); {action} through Trainer::resume")]
    ReadOnly {
        /// The run directory.
        path: PathBuf,
        /// What was asked, in words (`train it`).
        action: &'static str,
    },
    /// A new run was asked for in a directory that already holds one.
    #[error("{path} already holds a run ({reason}); continue it with `cairn train --resume {path}` or remove it")]
    HoldsRun {
        /// The run directory.
        path: PathBuf,
        /// How it shows.
        reason: &'static str,
    },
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
    /// Reading or writing a file failed (the run directory, a profile, a configuration file).
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A checkpoint or run directory cannot be used (corrupt, truncated, lost, another configuration); nothing
    /// was changed.
    #[error("cannot resume {path}: {reason}")]
    Resume {
        /// The run directory.
        path: PathBuf,
        /// Why, typed: [`Refusal::Damaged`](cairn_run_dir::Refusal::Damaged) names the checkpoint a fallback would
        /// use.
        reason: cairn_run_dir::Refusal,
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
    /// A run directory's file is not what its format says (a summary that does not parse, a metrics header).
    #[error(transparent)]
    RunDir(cairn_run_dir::RunDirError),
}

impl From<cairn_run_dir::RunDirError> for TrainError {
    fn from(error: cairn_run_dir::RunDirError) -> Self {
        use cairn_run_dir::RunDirError;
        match error {
            RunDirError::File { path, source } => Self::Io { path, source },
            RunDirError::Busy { path, holder } => Self::Busy { path, holder },
            RunDirError::Refused { path, refusal } => Self::Resume { path, reason: refusal },
            other => Self::RunDir(other),
        }
    }
}

impl TrainError {
    /// A refusal to open the run in `path` for `reason`.
    pub(crate) fn refused(path: &std::path::Path, reason: cairn_run_dir::Refusal) -> Self {
        Self::Resume { path: path.to_path_buf(), reason }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, error: impl Into<std::io::Error>) -> Self {
        Self::Io { path: path.into(), source: error.into() }
    }

    /// A value out of range.
    pub(crate) fn out_of_range(key: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        Self::OutOfRange { key: key.into(), value: value.to_string(), allowed: allowed.into() }
    }

    /// Text that does not parse.
    pub(crate) fn malformed(origin: impl Into<String>, message: impl ToString) -> Self {
        Self::Malformed { origin: origin.into(), message: message.to_string().trim_end().to_string() }
    }
}

fn gib(bytes: u64) -> String {
    format!("{:.1} GiB", bytes as f64 / f64::from(1u32 << 30))
}
