//! The learners' error type.

/// What can go wrong building, running, saving or loading a learner.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// A configuration value is out of range.
    #[error("`{key}` = {value} is out of range: {allowed}")]
    Config {
        /// The configuration key.
        key: String,
        /// Its value.
        value: String,
        /// The allowed values.
        allowed: String,
    },
    /// An input slice does not have the size the learner's shapes imply.
    #[error("{what} has {got} entries, expected {expected}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// Entries expected.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// An input holds NaN or an infinity.
    #[error("{what} holds a non-finite value at index {index}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// Index of the first bad entry.
        index: usize,
    },
    /// A module to be saved holds a NaN or an infinity in its weights; nothing of it was written.
    #[error("module `{module}` holds a non-finite weight ({value}); it was not saved")]
    NonFiniteWeights {
        /// The module's name in the checkpoint (`critics`, `actor`, ...).
        module: String,
        /// The first non-finite weight found.
        value: f32,
    },
    /// A checkpoint cannot be read: missing, corrupt, truncated, or of another learner or task.
    #[error("checkpoint {path}: {reason}")]
    Checkpoint {
        /// The file or directory.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// An I/O error while writing a checkpoint.
    #[error("writing {path}: {source}")]
    Io {
        /// The file or directory.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The update produced a non-finite loss (diverged); the network whose loss it is was not stepped.
    #[error("the {what} loss is not finite ({value}); that network's step was discarded")]
    Diverged {
        /// Which loss.
        what: &'static str,
        /// Its value.
        value: f32,
    },
}

/// Checks that `values` has `expected` entries, all finite.
pub(crate) fn check_input(what: &'static str, values: &[f32], expected: usize) -> Result<(), AgentError> {
    if values.len() != expected {
        return Err(AgentError::Shape { what, expected, got: values.len() });
    }
    if let Some(index) = values.iter().position(|v| !v.is_finite()) {
        return Err(AgentError::NonFinite { what, index });
    }
    Ok(())
}
