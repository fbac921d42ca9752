//! The files of a run directory (`docs/run-directory.md`): metrics, events, summary, atomic writes.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use cairn_run_dir::{CHECKPOINTS, CONFIG, EVENTS, METRICS, SUMMARY};

use crate::TrainError;
use crate::checkpoints::POINTER;
use crate::disk::Disk;

/// Writes `bytes` to `path` through a temporary file, fsynced, and a rename, then fsyncs the directory: `path`
/// holds the old file or the whole new one, after a kill or a power loss.
///
/// # Errors
/// [`TrainError::Io`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    Disk::new().write_atomic(path, bytes)
}

/// The resolved configuration of the run in `dir` (its `config.toml`): how a caller learns which task to hand
/// [`Trainer::resume`](crate::Trainer::resume) or [`Trainer::open`](crate::Trainer::open).
///
/// # Errors
/// [`TrainError::Resume`] when `dir` has no readable or valid `config.toml`.
pub fn read_config(dir: &Path) -> Result<crate::TrainConfig, TrainError> {
    let refuse = |reason: String| TrainError::Resume { path: dir.to_path_buf(), reason };
    let text = fs::read_to_string(dir.join(CONFIG)).map_err(|e| refuse(format!("config.toml: {e}")))?;
    crate::TrainConfig::from_toml(&text).map_err(|e| refuse(e.to_string()))
}

/// Whether the run in `dir` has a committed checkpoint to resume, evaluate or render from (`checkpoints/LATEST`,
/// or the layout before it, `checkpoints/latest/`).
///
/// # Errors
/// [`TrainError::Resume`] when `checkpoints/LATEST` exists but cannot be used.
pub fn has_checkpoint(dir: &Path) -> Result<bool, TrainError> {
    Ok(crate::checkpoints::committed(&dir.join(CHECKPOINTS))?.is_some())
}

/// An exclusive OS lock on a run directory (`.lock`), held while a process trains it. The kernel drops it with its
/// process, so a kill -9 never leaves a stale lock; the file keeps the holder's process id for the refusal message.
#[derive(Debug)]
pub(crate) struct RunLock {
    _file: fs::File,
}

impl RunLock {
    /// Takes the lock of `dir`, or refuses with [`TrainError::Busy`] naming the process that holds it.
    pub(crate) fn acquire(dir: &Path) -> Result<Self, TrainError> {
        use std::io::{Read, Seek};
        let path = dir.join(".lock");
        let mut file = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|e| TrainError::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {
                let pid = std::process::id().to_string();
                file.set_len(0)
                    .and_then(|()| file.seek(std::io::SeekFrom::Start(0)))
                    .and_then(|_| file.write_all(pid.as_bytes()))
                    .and_then(|()| file.flush())
                    .map_err(|e| TrainError::io(&path, e))?;
                Ok(Self { _file: file })
            }
            Err(fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                Err(TrainError::Busy { path: dir.to_path_buf(), holder: holder.trim().to_string() })
            }
            Err(fs::TryLockError::Error(e)) => Err(TrainError::io(&path, e)),
        }
    }
}

/// The paths of a run directory.
#[derive(Debug, Clone)]
pub struct RunPaths {
    /// The directory.
    pub dir: PathBuf,
}

impl RunPaths {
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
    /// `checkpoints/LATEST`, the pointer to the checkpoint a resume starts from (`docs/run-directory.md`); a run
    /// has a checkpoint once it exists.
    #[must_use]
    pub fn pointer(&self) -> PathBuf {
        self.checkpoints().join(POINTER)
    }

    /// Appends an event to `events.jsonl`.
    pub(crate) fn event(
        &self,
        disk: &Disk,
        time: f64,
        event: &str,
        fields: serde_json::Value,
    ) -> Result<(), TrainError> {
        let mut object = serde_json::json!({ "time": (time * 1000.0).round() / 1000.0, "event": event });
        if let (Some(map), serde_json::Value::Object(extra)) = (object.as_object_mut(), fields) {
            map.extend(extra);
        }
        disk.append_line(&self.events(), &object.to_string())
    }

    /// Makes `metrics.csv` hold its header and exactly the first `epochs` rows, the rows a resume from a checkpoint
    /// after `epochs` epochs keeps (rows written after it, and half a row a crash left, are written again).
    ///
    /// # Errors
    /// [`TrainError::Resume`] naming the file, which is left as it is: it cannot be read, its header lacks a
    /// column every reader needs, or it has fewer than `epochs` rows (or is missing while `epochs` > 0): rows were
    /// lost.
    ///
    /// Returns the file's header, which the run keeps: `header` (this trainer's) for a new file, else the one on
    /// disk, even where it differs from `header` (written by another version of Cairn).
    pub(crate) fn settle_metrics(&self, disk: &Disk, epochs: usize, header: &str) -> Result<Vec<String>, TrainError> {
        let path = self.metrics();
        let refuse = |reason: String| TrainError::Resume {
            path: self.dir.clone(),
            reason: format!("{}: {reason}; nothing was changed", path.display()),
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
                if let Err(e) = cairn_run_dir::parse_metrics(found) {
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
    pub(crate) fn settle_events(&self, disk: &Disk) -> Result<(), TrainError> {
        let path = self.events();
        let text = match fs::read(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(e) => return Err(TrainError::io(&path, e)),
        };
        if text.last().is_some_and(|&b| b != b'\n') {
            let whole = text.iter().rposition(|&b| b == b'\n').map_or(0, |end| end + 1);
            disk.write_atomic(&path, &text[..whole])?;
        }
        Ok(())
    }
}
