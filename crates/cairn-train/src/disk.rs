//! Every write the trainer makes to a run directory, as durable steps in a fixed order: a file is written and
//! fsynced before it is renamed into place, and the directory that holds a new name is fsynced after it.
//!
//! Each step is counted. Built with the `fault-injection` feature (tests only), the process aborts just before
//! step `$CAIRN_FAULT_CRASH_AT` (counted from 1), and `$CAIRN_FAULT_TRACE` names a file that gets one line per step
//! (`number<TAB>label`): how `tests/crash.rs` crashes a run at every step in turn (`docs/reliability.md`).

use std::cell::Cell;
use std::fs;
use std::io::Write;
use std::path::Path;

use crate::TrainError;

/// The file-system steps of one process's writes to a run directory.
#[derive(Debug, Default)]
pub(crate) struct Disk {
    steps: Cell<u64>,
    #[cfg(feature = "fault-injection")]
    faults: Faults,
}

/// Where to crash, and where to trace the steps (from the environment, in `fault-injection` builds only).
#[cfg(feature = "fault-injection")]
#[derive(Debug, Default)]
struct Faults {
    crash_at: Option<u64>,
    trace: Option<std::path::PathBuf>,
}

#[cfg(feature = "fault-injection")]
impl Faults {
    fn from_env() -> Self {
        Self {
            crash_at: std::env::var("CAIRN_FAULT_CRASH_AT").ok().and_then(|n| n.trim().parse().ok()),
            trace: std::env::var_os("CAIRN_FAULT_TRACE").map(Into::into),
        }
    }

    fn before(&self, step: u64, label: &str) {
        if let Some(trace) = &self.trace {
            let line = format!("{step}\t{label}\n");
            let written =
                fs::OpenOptions::new().create(true).append(true).open(trace).map(|mut f| f.write_all(line.as_bytes()));
            if !matches!(written, Ok(Ok(()))) {
                eprintln!("fault injection: cannot write the trace {}", trace.display());
                std::process::abort();
            }
        }
        if self.crash_at == Some(step) {
            eprintln!("fault injection: crashing before step {step} ({label})");
            std::process::abort();
        }
    }
}

impl Disk {
    /// A fresh count (and, in `fault-injection` builds, the environment's fault plan).
    pub(crate) fn new() -> Self {
        Self {
            steps: Cell::new(0),
            #[cfg(feature = "fault-injection")]
            faults: Faults::from_env(),
        }
    }

    /// Counts one step, labelled for the trace; in `fault-injection` builds, crashes here when told to.
    pub(crate) fn step(&self, label: &str) {
        let step = self.steps.get() + 1;
        self.steps.set(step);
        #[cfg(feature = "fault-injection")]
        self.faults.before(step, label);
        #[cfg(not(feature = "fault-injection"))]
        let _ = label;
    }

    /// Writes `bytes` to `path` through `path.tmp`: written and fsynced, renamed over `path`, the directory
    /// fsynced. `path` holds the old file or the whole new one, also after a power loss.
    pub(crate) fn write_atomic(&self, path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
        let tmp = path.with_extension("tmp");
        self.step(&format!("write {}", tail(&tmp)));
        write_synced(&tmp, bytes)?;
        self.step(&format!("rename {} to {}", tail(&tmp), tail(path)));
        fs::rename(&tmp, path).map_err(|e| TrainError::io(path, e))?;
        self.sync_parent(path)
    }

    /// Writes a new file `path` (in a directory no reader trusts yet) and fsyncs it.
    pub(crate) fn write_new(&self, path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
        self.step(&format!("write {}", tail(path)));
        write_synced(path, bytes)
    }

    /// Appends `line` and a newline to `path` and fsyncs it, in two steps, so that a crash can leave half a line
    /// (what a torn write leaves); readers and resumes must cope with it.
    pub(crate) fn append_line(&self, path: &Path, line: &str) -> Result<(), TrainError> {
        let text = format!("{line}\n");
        let (head, rest) = text.split_at(text.len() / 2);
        let mut file =
            fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| TrainError::io(path, e))?;
        self.step(&format!("append to {} (first half)", tail(path)));
        file.write_all(head.as_bytes()).map_err(|e| TrainError::io(path, e))?;
        self.step(&format!("append to {} (second half) and fsync", tail(path)));
        file.write_all(rest.as_bytes()).and_then(|()| file.sync_data()).map_err(|e| TrainError::io(path, e))
    }

    /// Creates the directory `path` (and its parents) and fsyncs its parent.
    pub(crate) fn create_dir(&self, path: &Path) -> Result<(), TrainError> {
        self.step(&format!("create {}/", tail(path)));
        fs::create_dir_all(path).map_err(|e| TrainError::io(path, e))?;
        self.sync_parent(path)
    }

    /// Removes the directory `path` and everything in it, and fsyncs its parent.
    pub(crate) fn remove_dir(&self, path: &Path) -> Result<(), TrainError> {
        self.step(&format!("remove {}/", tail(path)));
        fs::remove_dir_all(path).map_err(|e| TrainError::io(path, e))?;
        self.sync_parent(path)
    }

    /// Removes the file `path`, if there is one, and fsyncs its parent.
    pub(crate) fn remove_file(&self, path: &Path) -> Result<(), TrainError> {
        if !path.exists() {
            return Ok(());
        }
        self.step(&format!("remove {}", tail(path)));
        fs::remove_file(path).map_err(|e| TrainError::io(path, e))?;
        self.sync_parent(path)
    }

    /// Runs `write`, a writer of files under `dir` that is not this module's (a learner's or the replay's
    /// `save`), as one step, then fsyncs every file and directory under `dir`.
    pub(crate) fn external<E>(
        &self,
        label: &str,
        dir: &Path,
        write: impl FnOnce() -> Result<(), E>,
    ) -> Result<(), TrainError>
    where
        TrainError: From<E>,
    {
        self.step(label);
        write()?;
        self.step(&format!("fsync {}", tail(dir)));
        sync_tree(dir)
    }

    /// Fsyncs the directory that holds `path`, so that a new, renamed or removed name in it survives a power loss.
    fn sync_parent(&self, path: &Path) -> Result<(), TrainError> {
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        self.step(&format!("fsync {}/", tail(parent)));
        sync_dir(parent)
    }

    /// Fsyncs the directory `dir` itself (its entries).
    pub(crate) fn sync_dir(&self, dir: &Path) -> Result<(), TrainError> {
        self.step(&format!("fsync {}/", tail(dir)));
        sync_dir(dir)
    }
}

/// Creates `path`, writes `bytes` and fsyncs it.
fn write_synced(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    let mut file = fs::File::create(path).map_err(|e| TrainError::io(path, e))?;
    file.write_all(bytes).and_then(|()| file.sync_all()).map_err(|e| TrainError::io(path, e))
}

/// Fsyncs a directory (on Unix, through a read-only handle; elsewhere directories are not opened).
pub(crate) fn sync_dir(dir: &Path) -> Result<(), TrainError> {
    #[cfg(unix)]
    fs::File::open(dir).and_then(|d| d.sync_all()).map_err(|e| TrainError::io(dir, e))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Fsyncs every file and directory under `dir`, and `dir` itself.
fn sync_tree(dir: &Path) -> Result<(), TrainError> {
    for entry in fs::read_dir(dir).map_err(|e| TrainError::io(dir, e))? {
        let path = entry.map_err(|e| TrainError::io(dir, e))?.path();
        if path.is_dir() {
            sync_tree(&path)?;
        } else {
            fs::File::open(&path).and_then(|f| f.sync_all()).map_err(|e| TrainError::io(&path, e))?;
        }
    }
    sync_dir(dir)
}

/// The last two components of a path, for trace labels (`checkpoints/LATEST`).
fn tail(path: &Path) -> String {
    let parts: Vec<_> = path.components().rev().take(2).collect();
    parts.iter().rev().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
}
