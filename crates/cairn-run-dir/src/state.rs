//! The one decision on a run directory: start it fresh, resume it from a checkpoint, leave it finished, or refuse
//! it, weighing every file that shows how far it got. The trainer, the `cairn` command, `cargo xtask ablate`, the
//! Slurm script (through `cairn train --continue`) and Python all go through [`RunDir::state`].

use std::path::PathBuf;

use crate::checkpoints::{self, Committed};
use crate::refusal::Refusal;
use crate::{RunDir, RunDirError, Summary};

/// Whether a resume may fall back to an older checkpoint when the latest is damaged or its pointer lost.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fallback {
    /// Refuse, naming the checkpoint a fallback would use (the default: nothing is trained again unasked).
    #[default]
    Refuse,
    /// Resume from the newest older checkpoint whose files all verify (`--fallback`); the trainer logs a
    /// `fallback` event.
    Previous,
}

/// What a run directory's files show of how far it got, each read on its own (a missing or unreadable file shows
/// nothing).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Evidence {
    /// `config.toml` exists.
    pub config: bool,
    /// The sealed checkpoint directories (written whole, with a manifest), in order.
    pub sealed: Vec<u64>,
    /// `summary.json`'s completed epochs, when it can be read.
    pub summary_epochs: Option<usize>,
    /// Whole rows of `metrics.csv`.
    pub metrics_rows: usize,
    /// `checkpoint` events in `events.jsonl`.
    pub checkpoint_events: usize,
}

impl Evidence {
    /// Reads what `run` shows.
    #[must_use]
    pub fn read(run: &RunDir) -> Self {
        let lines = |path: PathBuf| std::fs::read_to_string(path).unwrap_or_default();
        let metrics = lines(run.metrics());
        let whole = metrics.rfind('\n').map_or("", |end| &metrics[..end]);
        let checkpoint_events = lines(run.events())
            .lines()
            .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
            .filter(|event| event["event"] == "checkpoint")
            .count();
        Self {
            config: run.config().is_file(),
            sealed: checkpoints::sealed(&run.checkpoints()),
            summary_epochs: Summary::read(&run.dir).ok().map(|s| s.epochs_done),
            metrics_rows: whole.lines().count().saturating_sub(1),
            checkpoint_events,
        }
    }

    /// What shows that a checkpoint was committed, in words; `None` when nothing does. `summary.json` with epochs
    /// done, a `checkpoint` event and a second metrics row are written after a commit; two sealed checkpoints mean
    /// the older was committed when the newer was begun. (One metrics row, or one sealed checkpoint alone, can be
    /// what a crash before the first commit left.)
    #[must_use]
    pub fn commits(&self) -> Option<String> {
        let mut shown = Vec::new();
        if let Some(epochs) = self.summary_epochs.filter(|&e| e > 0) {
            shown.push(format!("summary.json counts {epochs} epochs"));
        }
        if self.checkpoint_events > 0 {
            shown.push(format!("events.jsonl logs {} checkpoints", self.checkpoint_events));
        }
        if self.metrics_rows >= 2 {
            shown.push(format!("metrics.csv has {} rows", self.metrics_rows));
        }
        if self.sealed.len() >= 2 {
            shown.push(format!("{} sealed checkpoints remain", self.sealed.len()));
        }
        (!shown.is_empty()).then(|| shown.join(", "))
    }
}

/// What to do with a run directory.
#[derive(Debug, Clone, PartialEq)]
pub enum State {
    /// No run, or one killed before its first checkpoint: train from the start (what such a run left is cleared
    /// under the lock).
    Fresh,
    /// Resume from this committed checkpoint (or, with [`Fallback::Previous`], the one the fallback chose:
    /// `fallback_from` names the checkpoint passed over, `None` for the pointer's own).
    Resume {
        /// The checkpoint to load.
        checkpoint: Committed,
        /// The damaged or lost checkpoint the fallback passed over.
        fallback_from: Option<String>,
    },
    /// `summary.json` says finished: leave it (or extend it from its checkpoint, when it has one; finished runs
    /// whose `checkpoints/` was removed to save space have none, and cannot be extended).
    Finished {
        /// The checkpoint to load, for an extension.
        checkpoint: Option<Committed>,
        /// The finished run's summary.
        summary: Box<Summary>,
    },
    /// It cannot be opened as it is.
    Refused(Refusal),
}

impl RunDir {
    /// The one decision on this run directory, from every file that shows how far it got; it never opens as fresh
    /// a directory whose files show a committed checkpoint. The latest checkpoint's files are verified by the
    /// loader, not here (a [`Refusal::Damaged`] comes from [`checkpoints::verify`]).
    ///
    /// # Errors
    /// An I/O error reading the checkpoints directory (a [`State::Refused`] is no error).
    pub fn state(&self, fallback: Fallback) -> Result<State, RunDirError> {
        let checkpoints = self.checkpoints();
        // `newest`: the newest checkpoint that verifies, looked for once (it reads every file of it).
        let lost = |refusal: Refusal, newest: Option<Committed>| match (fallback, newest) {
            (Fallback::Previous, Some(checkpoint)) => {
                State::Resume { checkpoint, fallback_from: Some(refusal.to_string()) }
            }
            _ => State::Refused(refusal),
        };
        let finished = Summary::read(&self.dir).ok().filter(|s| s.finished && s.epochs_done > 0).map(Box::new);
        match checkpoints::committed(&checkpoints) {
            Ok(Some(checkpoint)) => Ok(match finished {
                Some(summary) => State::Finished { checkpoint: Some(checkpoint), summary },
                None => State::Resume { checkpoint, fallback_from: None },
            }),
            Ok(None) if let Some(summary) = finished => {
                Ok(match (fallback, checkpoints::fallback(&checkpoints, u64::MAX)) {
                    (Fallback::Previous, Some(checkpoint)) => {
                        let lost = format!(
                            "checkpoints/LATEST is missing, summary.json says the run finished {} epochs",
                            summary.epochs_done
                        );
                        State::Resume { checkpoint, fallback_from: Some(lost) }
                    }
                    _ => State::Finished { checkpoint: None, summary },
                })
            }
            Ok(None) => {
                let evidence = Evidence::read(self);
                Ok(match evidence.commits() {
                    None => State::Fresh,
                    Some(evidence) => {
                        let newest = checkpoints::fallback(&checkpoints, u64::MAX);
                        let number = newest.as_ref().map(|c| c.number);
                        lost(Refusal::Lost { evidence, newest: number }, newest)
                    }
                })
            }
            Err(RunDirError::Refused { refusal, .. }) => {
                let newest = match fallback {
                    Fallback::Previous => checkpoints::fallback(&checkpoints, u64::MAX),
                    Fallback::Refuse => None,
                };
                Ok(lost(refusal, newest))
            }
            Err(other) => Err(other),
        }
    }
}
