//! The crate's error type.

/// What can go wrong building, configuring or rendering a manipulation task.
#[derive(Debug, thiserror::Error)]
pub enum ManipError {
    /// A configuration value is out of range.
    #[error("manipulation config `{key}` = {value} is out of range: {allowed}")]
    InvalidConfig {
        /// The configuration key.
        key: String,
        /// Its value.
        value: String,
        /// The allowed values.
        allowed: String,
    },
    /// A task name that is not known.
    #[error("unknown manipulation task `{name}` (known: {known})")]
    UnknownTask {
        /// The name asked for.
        name: String,
        /// The known names.
        known: String,
    },
    /// An error of the env contract.
    #[error(transparent)]
    Env(#[from] cairn_env::EnvError),
    /// A decomposition that does not parse or bind.
    #[error(transparent)]
    Demo(#[from] cairn_demo::DemoError),
    /// Encoding or writing an image failed.
    #[error("writing image `{path}`: {message}")]
    Image {
        /// The file written.
        path: String,
        /// What went wrong.
        message: String,
    },
}
