//! The gridworld's error type.

/// What can go wrong building or using a DoorKey world.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A configuration value is out of range.
    #[error("DoorKey `{key}` = {value} is out of range: {allowed}")]
    InvalidConfig {
        /// The configuration key.
        key: String,
        /// Its value.
        value: String,
        /// The allowed values.
        allowed: String,
    },
    /// An error of the env contract.
    #[error(transparent)]
    Env(#[from] cairn_env::EnvError),
    /// The shipped decomposition does not parse (a bug; tested).
    #[error(transparent)]
    Demo(#[from] cairn_demo::DemoError),
}
