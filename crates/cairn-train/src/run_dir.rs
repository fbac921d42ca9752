//! The files of a run directory (`docs/run-directory.md`): metrics, events, summary, atomic writes.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use cairn_run_dir::{CHECKPOINTS, CONFIG, EVENTS, METRICS, SUMMARY};

use crate::TrainError;

/// Writes `bytes` to `path` through a temporary file and a rename, so a kill never leaves half a file.
///
/// # Errors
/// [`TrainError::Io`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    let tmp = path.with_extension("tmp");
    let mut file = fs::File::create(&tmp).map_err(|e| TrainError::io(&tmp, e))?;
    file.write_all(bytes).and_then(|()| file.sync_all()).map_err(|e| TrainError::io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| TrainError::io(path, e))
}

/// Appends lines to a file, flushing each.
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

pub(crate) fn append_line(path: &Path, line: &str) -> Result<(), TrainError> {
    let mut file = fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| TrainError::io(path, e))?;
    writeln!(file, "{line}").and_then(|()| file.flush()).map_err(|e| TrainError::io(path, e))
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
    /// `checkpoints/latest`, the checkpoint a resume starts from.
    #[must_use]
    pub fn latest(&self) -> PathBuf {
        self.checkpoints().join("latest")
    }

    /// Appends an event to `events.jsonl`.
    ///
    /// # Errors
    /// [`TrainError::Io`].
    pub fn event(&self, time: f64, event: &str, fields: serde_json::Value) -> Result<(), TrainError> {
        let mut object = serde_json::json!({ "time": (time * 1000.0).round() / 1000.0, "event": event });
        if let (Some(map), serde_json::Value::Object(extra)) = (object.as_object_mut(), fields) {
            map.extend(extra);
        }
        append_line(&self.events(), &object.to_string())
    }

    /// Keeps the header and the first `epochs` rows of `metrics.csv` (rows written after the checkpoint a resume
    /// starts from are written again).
    ///
    /// # Errors
    /// [`TrainError::Io`].
    pub fn truncate_metrics(&self, epochs: usize, header: &str) -> Result<(), TrainError> {
        let path = self.metrics();
        let text = fs::read_to_string(&path).unwrap_or_default();
        let mut lines: Vec<&str> = text.lines().collect();
        if lines.first() != Some(&header) {
            lines = vec![header];
        }
        lines.truncate(epochs + 1);
        let mut out = lines.join("\n");
        out.push('\n');
        write_atomic(&path, out.as_bytes())
    }
}
