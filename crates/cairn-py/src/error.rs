//! The one error type of the binding's Rust side.

use cairn_demo::DemoError;
use cairn_env::EnvError;
use cairn_run_dir::RunDirError;
use cairn_tasks::TasksError;
use cairn_train::TrainError;

/// What went wrong in a call of the binding; the Python layer raises it as `ValueError` (bad input) or `OSError`.
#[derive(Debug, thiserror::Error)]
pub enum BindingError {
    /// No shipped task has the name.
    #[error(transparent)]
    UnknownTask(#[from] TasksError),
    /// An env refused a call: a bad action or goal, a step before the first reset or after the episode ended.
    #[error("{}{source}", index.map_or_else(String::new, |i| format!("env {i}: ")))]
    Env {
        /// The env of a vector env that refused, `None` for a single env.
        index: Option<usize>,
        /// Why.
        source: EnvError,
    },
    /// A task's decomposition refused a call (a subgoal index out of range, a vector of the wrong length), or the
    /// task has no view of the name asked for.
    #[error(transparent)]
    Decomposition(#[from] DemoError),
    /// An array did not have the size the env needs.
    #[error("{what} has {got} entries, expected {expected}")]
    Size {
        /// Which argument.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// A vector env stepped on no threads, or on more than [`MAX_THREADS`](crate::MAX_THREADS).
    #[error("a vector env steps on 1 to {max} threads, not {got}", max = crate::MAX_THREADS)]
    Threads {
        /// The number asked for.
        got: usize,
    },
    /// A vector env of no envs, or of more than [`MAX_ENVS`](crate::MAX_ENVS).
    #[error("a vector env needs 1 to {max} envs, not {got}", max = crate::MAX_ENVS)]
    NumEnvs {
        /// The number asked for.
        got: usize,
    },
    /// An env index of a vector env out of range.
    #[error("env index {index} is out of range for a vector env of {count}")]
    EnvIndex {
        /// The index given.
        index: usize,
        /// The vector env's number of envs.
        count: usize,
    },
    /// A call that needs the episode's final goal, before the first reset.
    #[error("{call} called before the first reset")]
    NotReset {
        /// The call.
        call: &'static str,
    },
    /// Training failed (a configuration error names its key).
    #[error(transparent)]
    Train(#[from] TrainError),
    /// A run directory's file could not be read or parsed.
    #[error(transparent)]
    RunDir(#[from] RunDirError),
    /// A file of a run directory could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        source: std::io::Error,
    },
}

impl BindingError {
    /// An env error, of the env `index` of a vector env or of a single env (`None`).
    #[must_use]
    pub fn env(index: Option<usize>, source: EnvError) -> Self {
        Self::Env { index, source }
    }
}

/// The kind of a [`BindingError`], named after its Python class in `cairn_rl.errors`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `ConfigError` (a `ValueError`).
    Config,
    /// `InputError` (a `ValueError`).
    Input,
    /// `RunFileError` (an `OSError`).
    RunFile,
    /// `RunBusy` (an `OSError`).
    RunBusy,
    /// `RunExists` (a `FileExistsError`).
    RunExists,
    /// `ResumeRefused` (a `ValueError`).
    ResumeRefused,
    /// `Diverged` (a `FloatingPointError`).
    Diverged,
    /// `OutOfMemory` (a `MemoryError`).
    OutOfMemory,
}

impl Kind {
    /// The class name in `cairn_rl.errors`.
    #[must_use]
    pub fn class(self) -> &'static str {
        match self {
            Self::Config => "ConfigError",
            Self::Input => "InputError",
            Self::RunFile => "RunFileError",
            Self::RunBusy => "RunBusy",
            Self::RunExists => "RunExists",
            Self::ResumeRefused => "ResumeRefused",
            Self::Diverged => "Diverged",
            Self::OutOfMemory => "OutOfMemory",
        }
    }

    /// Whether the builtin it also is, is `OSError`.
    #[must_use]
    pub fn is_os(self) -> bool {
        matches!(self, Self::RunFile | Self::RunBusy | Self::RunExists)
    }
}

impl BindingError {
    /// Which Python exception it becomes.
    #[must_use]
    pub fn kind(&self) -> Kind {
        match self {
            Self::Io { .. } | Self::RunDir(RunDirError::File { .. } | RunDirError::Io { .. }) => Kind::RunFile,
            Self::RunDir(RunDirError::Busy { .. }) => Kind::RunBusy,
            Self::RunDir(RunDirError::Refused { .. }) => Kind::ResumeRefused,
            Self::UnknownTask(_) => Kind::Config,
            Self::Train(error) => train_kind(error),
            _ => Kind::Input,
        }
    }
}

fn train_kind(error: &TrainError) -> Kind {
    match error {
        TrainError::Io { .. } => Kind::RunFile,
        TrainError::Busy { .. } => Kind::RunBusy,
        TrainError::HoldsRun { .. } => Kind::RunExists,
        TrainError::Resume { .. } | TrainError::TaskMismatch { .. } | TrainError::ReadOnly { .. } => {
            Kind::ResumeRefused
        }
        TrainError::Diverged { .. } | TrainError::NonFiniteWeights { .. } | TrainError::NonFiniteObservation { .. } => {
            Kind::Diverged
        }
        TrainError::OutOfMemory { .. } => Kind::OutOfMemory,
        TrainError::RunDir(RunDirError::File { .. } | RunDirError::Io { .. }) => Kind::RunFile,
        TrainError::Env(_) | TrainError::Her(_) | TrainError::Explore(_) => Kind::Input,
        _ => Kind::Config,
    }
}
