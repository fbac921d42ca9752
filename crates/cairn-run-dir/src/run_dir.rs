//! One run directory: its paths, its writer's lock, and the writes its trainer makes besides checkpoints (events,
//! the settling of `metrics.csv` and `events.jsonl` on resume).

use std::fs;
use std::path::{Path, PathBuf};

use crate::checkpoints::POINTER;
use crate::disk::Disk;
use crate::lease::Lease;
use crate::refusal::Refusal;
use crate::{CHECKPOINTS, CONFIG, EVENTS, METRICS, ProcessLock, RunDirError, SUMMARY};

/// A run directory (`docs/run-directory.md`), which need not exist yet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    /// The directory.
    pub dir: PathBuf,
}

impl RunDir {
    /// The run directory `dir`.
    #[must_use]
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// `config.toml`.
    #[must_use]
    pub fn config(&self) -> PathBuf {
        self.dir.join(CONFIG)
    }
    /// `metrics.csv`.
    #[must_use]
    pub fn metrics(&self) -> PathBuf {
        self.dir.join(METRICS)
    }
    /// `events.jsonl`.
    #[must_use]
    pub fn events(&self) -> PathBuf {
        self.dir.join(EVENTS)
    }
    /// `summary.json`.
    #[must_use]
    pub fn summary(&self) -> PathBuf {
        self.dir.join(SUMMARY)
    }
    /// `checkpoints/`.
    #[must_use]
    pub fn checkpoints(&self) -> PathBuf {
        self.dir.join(CHECKPOINTS)
    }
    /// `checkpoints/LATEST`, the pointer to the checkpoint a resume starts from; a run has a checkpoint once it
    /// exists.
    #[must_use]
    pub fn pointer(&self) -> PathBuf {
        self.checkpoints().join(POINTER)
    }

    /// Whether the run has a committed checkpoint to resume, evaluate or render from (`checkpoints/LATEST`, or the
    /// layout before it, `checkpoints/latest/`).
    ///
    /// # Errors
    /// [`RunDirError::Refused`] when `checkpoints/LATEST` exists but cannot be used.
    pub fn has_checkpoint(&self) -> Result<bool, RunDirError> {
        Ok(crate::checkpoints::committed(&self.checkpoints())?.is_some())
    }

    /// Appends an event to `events.jsonl`.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn event(&self, disk: &Disk, time: f64, event: &str, fields: serde_json::Value) -> Result<(), RunDirError> {
        let mut object = serde_json::json!({ "time": (time * 1000.0).round() / 1000.0, "event": event });
        if let (Some(map), serde_json::Value::Object(extra)) = (object.as_object_mut(), fields) {
            map.extend(extra);
        }
        disk.append_line(&self.events(), &object.to_string())
    }

    /// Makes `metrics.csv` hold its header and exactly the first `epochs` rows, the rows a resume from a checkpoint
    /// after `epochs` epochs keeps (rows written after it, and half a row a crash left, are written again).
    ///
    /// Returns the file's header, which the run keeps: `header` (the trainer's) for a new file, else the one on
    /// disk, even where it differs from `header` (written by another version of Cairn).
    ///
    /// # Errors
    /// [`RunDirError::Refused`] ([`Refusal::Metrics`]) naming the file, which is left as it is: it cannot be read,
    /// its header lacks a column every reader needs, or it has fewer than `epochs` rows (or is missing while
    /// `epochs` > 0): rows were lost.
    pub fn settle_metrics(&self, disk: &Disk, epochs: usize, header: &str) -> Result<Vec<String>, RunDirError> {
        let path = self.metrics();
        let refuse = |detail: String| RunDirError::Refused {
            path: self.dir.clone(),
            refusal: Refusal::Metrics { detail: format!("{}: {detail}", path.display()) },
        };
        let text = match fs::read(&path) {
            Ok(bytes) => String::from_utf8(bytes).map_err(|e| refuse(format!("not UTF-8 text ({e})")))?,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound && epochs == 0 => String::new(),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(refuse(format!("missing, but the checkpoint has {epochs} epochs of rows")));
            }
            Err(e) => return Err(refuse(e.to_string())),
        };
        // Only whole lines count: a crash may have cut the last one.
        let whole = match text.rfind('\n') {
            Some(end) => &text[..=end],
            None => "",
        };
        let mut lines: Vec<&str> = whole.lines().collect();
        match lines.first() {
            None if epochs == 0 => lines.push(header),
            None => return Err(refuse(format!("empty, but the checkpoint has {epochs} epochs of rows"))),
            Some(found) => {
                if let Err(e) = crate::parse_metrics(found) {
                    return Err(refuse(format!("its header cannot be read back ({e}):\n  found: {found}")));
                }
            }
        }
        let columns = lines[0].split(',').map(str::to_string).collect();
        let rows = lines.len() - 1;
        if rows < epochs {
            return Err(refuse(format!("it has {rows} rows, but the checkpoint has {epochs} epochs: rows were lost")));
        }
        lines.truncate(epochs + 1);
        let mut out = lines.join("\n");
        out.push('\n');
        if out != text {
            disk.write_atomic(&path, out.as_bytes())?;
        }
        Ok(columns)
    }

    /// Drops the half line a crash may have left at the end of `events.jsonl`, so that every line is one event.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn settle_events(&self, disk: &Disk) -> Result<(), RunDirError> {
        let path = self.events();
        let text = match fs::read(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(RunDirError::file(&path, e)),
        };
        if text.last().is_some_and(|&b| b != b'\n') {
            let whole = text.iter().rposition(|&b| b == b'\n').map_or(0, |end| end + 1);
            disk.write_atomic(&path, &text[..whole])?;
        }
        Ok(())
    }
}

/// The one writer's hold on a run directory, while a process trains it: an exclusive OS lock (`.lock`; the
/// kernel drops it with its process, so a kill -9 never leaves a stale lock; the file keeps the holder's process
/// id for the refusal message) and a [`Lease`] (`.lease`: host, pid, heartbeat), which keeps out a writer on
/// another node where the filesystem does not share the lock (Lustre, some NFS setups; `docs/reliability.md`).
#[derive(Debug)]
pub struct RunLock {
    lease: Lease, // declared first, so dropped first: the lease is gone before the lock is free
    _file: Option<ProcessLock>,
}

impl RunLock {
    /// Takes the lock and the lease of `dir`.
    ///
    /// # Errors
    /// [`RunDirError::Busy`] naming the process (and host) that holds either; [`RunDirError::File`].
    pub fn acquire(dir: &Path) -> Result<Self, RunDirError> {
        let file = if cfg!(feature = "fault-injection") && std::env::var_os("CAIRN_FAULT_NO_FLOCK").is_some() {
            None // tests only: a filesystem whose lock another node does not see
        } else {
            Some(ProcessLock::acquire(dir, ".lock")?)
        };
        Ok(Self { lease: Lease::acquire(dir)?, _file: file })
    }

    /// Renews the lease (at most every [`lease::RENEW`](crate::lease::RENEW)), after checking it is still this
    /// process's.
    ///
    /// # Errors
    /// [`RunDirError::Busy`] when another process took the lease over (this one must stop writing).
    pub fn renew(&mut self) -> Result<(), RunDirError> {
        self.lease.renew()
    }

    /// Checks that the lease is still this process's, before a write that removes files.
    ///
    /// # Errors
    /// As [`RunLock::renew`].
    pub fn check(&self) -> Result<(), RunDirError> {
        self.lease.check()
    }
}
