//! Why a run directory cannot be opened as it is ([`Refusal`]), the reason [`crate::RunDir::state`] and the
//! checkpoint readers give.

use std::fmt;

/// Why a run directory cannot be opened as it is. Every refusal leaves the directory as it was.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Refusal {
    /// `config.toml` is missing or is no valid configuration.
    Config {
        /// What is wrong, in words.
        detail: String,
    },
    /// `checkpoints/LATEST` cannot be read, names no checkpoint directory, or names one that is missing.
    Pointer {
        /// What is wrong, in words.
        detail: String,
    },
    /// A file of the latest checkpoint is missing, or has another size or checksum than its manifest says.
    Damaged {
        /// The damaged checkpoint's number.
        checkpoint: u64,
        /// The file and how it differs.
        detail: String,
        /// The newest older checkpoint whose files all verify, which `--fallback` resumes from.
        previous: Option<u64>,
    },
    /// The files show committed epochs but no checkpoint is committed: `checkpoints/LATEST` was lost, and with it
    /// the way back into the run.
    Lost {
        /// What shows the committed epochs, in words.
        evidence: String,
        /// The newest sealed checkpoint whose files all verify, which `--fallback` resumes from.
        newest: Option<u64>,
    },
    /// `metrics.csv` does not hold the rows the checkpoint counts.
    Metrics {
        /// What is wrong, in words.
        detail: String,
    },
    /// The checkpoint is not this run's: another configuration, decomposition or format.
    Mismatch {
        /// What differs, in words.
        detail: String,
    },
}

const UNCHANGED: &str = "nothing was changed or deleted";

impl Refusal {
    /// The refusal's kind in one word: `config`, `pointer`, `damaged`, `lost`, `metrics` or `mismatch`.
    #[must_use]
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Config { .. } => "config",
            Self::Pointer { .. } => "pointer",
            Self::Damaged { .. } => "damaged",
            Self::Lost { .. } => "lost",
            Self::Metrics { .. } => "metrics",
            Self::Mismatch { .. } => "mismatch",
        }
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Config { detail }
            | Self::Pointer { detail }
            | Self::Metrics { detail }
            | Self::Mismatch { detail } => {
                write!(f, "{detail}; {UNCHANGED}")
            }
            Self::Damaged { checkpoint, detail, previous } => {
                write!(f, "checkpoint {checkpoint}: {detail}; {UNCHANGED}")?;
                match previous {
                    Some(n) => {
                        write!(f, " (checkpoint {n} before it verifies: resume with --fallback to train on from it)")
                    }
                    None => write!(f, " (no older checkpoint verifies)"),
                }
            }
            Self::Lost { evidence, newest } => {
                write!(f, "{evidence}, but no checkpoint is committed (checkpoints/LATEST is missing); {UNCHANGED}")?;
                match newest {
                    Some(n) => write!(f, " (checkpoint {n} verifies: resume with --fallback to train on from it)"),
                    None => write!(f, ": restore the checkpoint, or remove the directory to train the run again"),
                }
            }
        }
    }
}
