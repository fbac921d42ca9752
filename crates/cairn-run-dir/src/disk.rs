//! Every write to a run directory, as durable steps in a fixed order: a file is written and fsynced before it is
//! renamed into place, and every directory that gains, loses or renames a name is fsynced after it.
//!
//! Each step is counted. Built with the `fault-injection` feature (tests only), the process aborts just before
//! step `$CAIRN_FAULT_CRASH_AT` (counted from 1), and `$CAIRN_FAULT_TRACE` names a file that gets one line per step
//! (`number<TAB>label`): how the trainer's crash test crashes a run at every step in turn (`docs/reliability.md`).
//! With `$CAIRN_FAULT_POWER_LOSS=1` the crash is a power cut: before aborting, every change not yet made durable
//! is undone, as a kernel's page cache would lose it ([`crate::powerloss`]).

use std::cell::Cell;
use std::fs;
use std::io::Write;
use std::path::Path;

use crate::RunDirError;

/// The file-system steps of one process's writes to a run directory.
#[derive(Debug, Default)]
pub struct Disk {
    steps: Cell<u64>,
    #[cfg(feature = "fault-injection")]
    faults: Faults,
    #[cfg(feature = "fault-injection")]
    cache: crate::powerloss::PageCache,
}

/// Where to crash, and where to trace the steps (from the environment, in `fault-injection` builds only).
#[cfg(feature = "fault-injection")]
#[derive(Debug, Default)]
struct Faults {
    crash_at: Option<u64>,
    trace: Option<std::path::PathBuf>,
    power_loss: bool,
}

#[cfg(feature = "fault-injection")]
impl Faults {
    fn from_env() -> Self {
        Self {
            crash_at: std::env::var("CAIRN_FAULT_CRASH_AT").ok().and_then(|n| n.trim().parse().ok()),
            trace: std::env::var_os("CAIRN_FAULT_TRACE").map(Into::into),
            power_loss: std::env::var("CAIRN_FAULT_POWER_LOSS").is_ok_and(|v| v.trim() == "1"),
        }
    }

    fn trace(&self, step: u64, label: &str) {
        if let Some(trace) = &self.trace {
            let line = format!("{step}\t{label}\n");
            let written =
                fs::OpenOptions::new().create(true).append(true).open(trace).map(|mut f| f.write_all(line.as_bytes()));
            if !matches!(written, Ok(Ok(()))) {
                eprintln!("fault injection: cannot write the trace {}", trace.display());
                std::process::abort();
            }
        }
    }
}

impl Disk {
    /// A fresh count (and, in `fault-injection` builds, the environment's fault plan).
    #[must_use]
    pub fn new() -> Self {
        Self {
            steps: Cell::new(0),
            #[cfg(feature = "fault-injection")]
            faults: Faults::from_env(),
            #[cfg(feature = "fault-injection")]
            cache: crate::powerloss::PageCache::default(),
        }
    }

    /// Counts one step, labelled for the trace; in `fault-injection` builds, crashes here when told to (losing
    /// what is not durable first, for a power cut).
    pub fn step(&self, label: &str) {
        let step = self.steps.get() + 1;
        self.steps.set(step);
        #[cfg(feature = "fault-injection")]
        {
            self.faults.trace(step, label);
            if self.faults.crash_at == Some(step) {
                if self.faults.power_loss {
                    let lost = self.cache.lose();
                    eprintln!("fault injection: power cut before step {step} ({label}): {lost} changes lost");
                }
                eprintln!("fault injection: crashing before step {step} ({label})");
                std::process::abort();
            }
        }
        #[cfg(not(feature = "fault-injection"))]
        let _ = label;
    }

    /// Writes `bytes` to `path` through `path.tmp`: written and fsynced, renamed over `path`, the directory
    /// fsynced. `path` holds the old file or the whole new one, also after a power loss.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn write_atomic(&self, path: &Path, bytes: &[u8]) -> Result<(), RunDirError> {
        let tmp = path.with_extension("tmp");
        self.step(&format!("write {}", tail(&tmp)));
        self.write_synced(&tmp, bytes)?;
        self.step(&format!("rename {} to {}", tail(&tmp), tail(path)));
        #[cfg(feature = "fault-injection")]
        self.cache.renaming(&tmp, path);
        fs::rename(&tmp, path).map_err(|e| RunDirError::file(path, e))?;
        self.sync_parent(path)
    }

    /// Writes a new file `path` (in a directory no reader trusts yet) and fsyncs it; its name is durable once its
    /// directory is fsynced.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn write_new(&self, path: &Path, bytes: &[u8]) -> Result<(), RunDirError> {
        self.step(&format!("write {}", tail(path)));
        self.write_synced(path, bytes)
    }

    /// Appends `line` and a newline to `path` and fsyncs it, in two steps, so that a crash can leave half a line
    /// (what a torn write leaves); readers and resumes must cope with it. A file it creates has its directory
    /// fsynced too.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn append_line(&self, path: &Path, line: &str) -> Result<(), RunDirError> {
        let text = format!("{line}\n");
        let (head, rest) = text.split_at(text.len() / 2);
        let existed = path.exists();
        #[cfg(feature = "fault-injection")]
        self.cache.appending(path, existed);
        let mut file =
            fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| RunDirError::file(path, e))?;
        self.step(&format!("append to {} (first half)", tail(path)));
        file.write_all(head.as_bytes()).map_err(|e| RunDirError::file(path, e))?;
        self.step(&format!("append to {} (second half) and fsync", tail(path)));
        file.write_all(rest.as_bytes()).map_err(|e| RunDirError::file(path, e))?;
        self.fsync_file(&file, path)?;
        if existed { Ok(()) } else { self.sync_parent(path) }
    }

    /// Creates the directory `path` and any missing parents, fsyncing the parent of each one it creates.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn create_dir(&self, path: &Path) -> Result<(), RunDirError> {
        let mut missing: Vec<&Path> =
            path.ancestors().take_while(|p| !p.as_os_str().is_empty() && !p.exists()).collect();
        missing.reverse();
        self.step(&format!("create {}/", tail(path)));
        for dir in &missing {
            #[cfg(feature = "fault-injection")]
            self.cache.created(dir);
            fs::create_dir(dir)
                .or_else(|e| if dir.is_dir() { Ok(()) } else { Err(e) })
                .map_err(|e| RunDirError::file(dir, e))?;
        }
        for dir in &missing {
            self.sync_parent(dir)?;
        }
        Ok(())
    }

    /// Removes the directory `path` and everything in it, and fsyncs its parent.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn remove_dir(&self, path: &Path) -> Result<(), RunDirError> {
        self.step(&format!("remove {}/", tail(path)));
        #[cfg(feature = "fault-injection")]
        self.cache.removing(path);
        fs::remove_dir_all(path).map_err(|e| RunDirError::file(path, e))?;
        self.sync_parent(path)
    }

    /// Removes the file `path`, if there is one, and fsyncs its parent.
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn remove_file(&self, path: &Path) -> Result<(), RunDirError> {
        if !path.exists() {
            return Ok(());
        }
        self.step(&format!("remove {}", tail(path)));
        #[cfg(feature = "fault-injection")]
        self.cache.removing(path);
        fs::remove_file(path).map_err(|e| RunDirError::file(path, e))?;
        self.sync_parent(path)
    }

    /// Runs `write`, a writer of files under `dir` that is not this module's (a learner's or the replay's
    /// `save`), as one step, then fsyncs every file and directory under `dir` (a name `write` made in `dir`'s
    /// parent is durable once the caller fsyncs that, as a checkpoint's commit does).
    ///
    /// # Errors
    /// `write`'s error, or [`RunDirError::File`] converted.
    pub fn external<E>(&self, label: &str, dir: &Path, write: impl FnOnce() -> Result<(), E>) -> Result<(), E>
    where
        E: From<RunDirError>,
    {
        self.step(label);
        #[cfg(feature = "fault-injection")]
        let before = crate::powerloss::tree(dir.parent().unwrap_or(dir));
        let written = write();
        #[cfg(feature = "fault-injection")]
        self.cache.written_under(dir.parent().unwrap_or(dir), &before);
        written?;
        self.step(&format!("fsync {}", tail(dir)));
        Ok(self.sync_tree(dir)?)
    }

    /// Fsyncs the directory that holds `path`, so that a new, renamed or removed name in it survives a power loss.
    fn sync_parent(&self, path: &Path) -> Result<(), RunDirError> {
        let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        self.sync_dir(parent)
    }

    /// Fsyncs the directory `dir` itself (its entries).
    ///
    /// # Errors
    /// [`RunDirError::File`].
    pub fn sync_dir(&self, dir: &Path) -> Result<(), RunDirError> {
        self.step(&format!("fsync {}/", tail(dir)));
        sync_dir(dir)?;
        #[cfg(feature = "fault-injection")]
        self.cache.synced_dir(dir);
        Ok(())
    }

    /// Creates `path`, writes `bytes` and fsyncs it.
    fn write_synced(&self, path: &Path, bytes: &[u8]) -> Result<(), RunDirError> {
        #[cfg(feature = "fault-injection")]
        self.cache.writing(path);
        let mut file = fs::File::create(path).map_err(|e| RunDirError::file(path, e))?;
        file.write_all(bytes).map_err(|e| RunDirError::file(path, e))?;
        self.fsync_file(&file, path)
    }

    /// Fsyncs an open file's content (and tells the page-cache model, in `fault-injection` builds: a write whose
    /// fsync is left out stays pending there, and a power cut empties it).
    fn fsync_file(&self, file: &fs::File, path: &Path) -> Result<(), RunDirError> {
        file.sync_all().map_err(|e| RunDirError::file(path, e))?;
        #[cfg(feature = "fault-injection")]
        self.cache.synced_file(path);
        Ok(())
    }

    /// Fsyncs every file and directory under `dir`, and `dir` itself.
    fn sync_tree(&self, dir: &Path) -> Result<(), RunDirError> {
        for entry in fs::read_dir(dir).map_err(|e| RunDirError::file(dir, e))? {
            let path = entry.map_err(|e| RunDirError::file(dir, e))?.path();
            if path.is_dir() {
                self.sync_tree(&path)?;
            } else {
                let file = fs::File::open(&path).map_err(|e| RunDirError::file(&path, e))?;
                self.fsync_file(&file, &path)?;
            }
        }
        sync_dir(dir)?;
        #[cfg(feature = "fault-injection")]
        self.cache.synced_dir(dir);
        Ok(())
    }
}

/// Fsyncs a directory (on Unix, through a read-only handle; elsewhere directories are not opened).
fn sync_dir(dir: &Path) -> Result<(), RunDirError> {
    #[cfg(unix)]
    fs::File::open(dir).and_then(|d| d.sync_all()).map_err(|e| RunDirError::file(dir, e))?;
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// The last two components of a path, for trace labels (`checkpoints/LATEST`).
fn tail(path: &Path) -> String {
    let parts: Vec<_> = path.components().rev().take(2).collect();
    parts.iter().rev().map(|c| c.as_os_str().to_string_lossy()).collect::<Vec<_>>().join("/")
}
