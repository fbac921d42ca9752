//! A model of the kernel's page cache, for the crash test's power cuts (`fault-injection` builds only).
//!
//! A crash that aborts the process leaves the page cache to the kernel, which writes it out: no missing fsync can
//! fail such a test. A power cut loses what was not made durable. This model records every change [`Disk`] makes
//! until the fsync that makes it durable (a file's content: the file's fsync; a name created, renamed or removed:
//! its directory's fsync), and [`PageCache::lose`] undoes the ones still pending, newest first, as the drop of the
//! whole cache would (the worst case of LazyFS's "clear cache" fault; SQLite's crash-test VFS drops unsynced
//! writes the same way).
//!
//! [`Disk`]: crate::Disk

use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

/// One change not yet durable.
#[derive(Debug)]
enum Change {
    /// A name made (a file or directory created): gone after a power cut.
    Created(PathBuf),
    /// `from` renamed over `to`, whose former content (a file) was `old`.
    Renamed { from: PathBuf, to: PathBuf, old: Option<Vec<u8>> },
    /// A file or directory removed; `backup` holds a copy.
    Removed { path: PathBuf, backup: PathBuf },
    /// Bytes appended to an existing file past `len`, not yet fsynced.
    Appended { path: PathBuf, len: u64 },
    /// A file's content written, not yet fsynced; `old` is what it held before (`None`: a new file, empty after a
    /// power cut even where its name survives).
    Written { path: PathBuf, old: Option<Vec<u8>> },
}

impl Change {
    /// The directory whose fsync makes the change durable (`None`: the file's own fsync does).
    fn directory(&self) -> Option<&Path> {
        match self {
            Self::Created(path) | Self::Removed { path, .. } | Self::Renamed { to: path, .. } => path.parent(),
            Self::Appended { .. } | Self::Written { .. } => None,
        }
    }

    /// Undoes the change on disk.
    fn undo(&self) -> std::io::Result<()> {
        match self {
            Self::Created(path) => remove(path),
            Self::Renamed { from, to, old } => {
                if to.exists() {
                    fs::rename(to, from)?;
                }
                match old {
                    Some(bytes) => fs::write(to, bytes),
                    None => Ok(()),
                }
            }
            Self::Removed { path, backup } => {
                remove(path)?;
                copy_tree(backup, path)?;
                remove(backup)
            }
            Self::Appended { path, len } => fs::OpenOptions::new().write(true).open(path)?.set_len(*len),
            Self::Written { path, old } => match old {
                Some(bytes) => fs::write(path, bytes),
                None if path.exists() => fs::OpenOptions::new().write(true).open(path)?.set_len(0),
                None => Ok(()),
            },
        }
    }

    /// Forgets a durable change (a removal's backup is deleted).
    fn forget(self) {
        if let Self::Removed { backup, .. } = self {
            let _ = remove(&backup);
        }
    }
}

/// The changes of one process not yet durable, oldest first.
#[derive(Debug, Default)]
pub(crate) struct PageCache {
    changes: RefCell<Vec<Change>>,
    backups: std::cell::Cell<u64>,
}

impl PageCache {
    fn push(&self, change: Change) {
        self.changes.borrow_mut().push(change);
    }

    /// Before `path` is created and written (and fsynced): a new name, if it is one, and its content, which only
    /// the file's own fsync makes durable.
    pub(crate) fn writing(&self, path: &Path) {
        let old = if path.is_file() { fs::read(path).ok() } else { None };
        if !path.exists() {
            self.push(Change::Created(path.to_path_buf()));
        }
        self.push(Change::Written { path: path.to_path_buf(), old });
    }

    /// Before a line is appended to `path`.
    pub(crate) fn appending(&self, path: &Path, existed: bool) {
        if existed {
            let len = fs::metadata(path).map_or(0, |m| m.len());
            self.push(Change::Appended { path: path.to_path_buf(), len });
        } else {
            self.push(Change::Created(path.to_path_buf()));
        }
    }

    /// Before the directory `dir` is created.
    pub(crate) fn created(&self, dir: &Path) {
        self.push(Change::Created(dir.to_path_buf()));
    }

    /// Before `from` is renamed over `to`.
    pub(crate) fn renaming(&self, from: &Path, to: &Path) {
        let old = if to.is_file() { fs::read(to).ok() } else { None };
        self.push(Change::Renamed { from: from.to_path_buf(), to: to.to_path_buf(), old });
    }

    /// Before `path` (a file or a directory) is removed: a copy is kept to put back.
    pub(crate) fn removing(&self, path: &Path) {
        let n = self.backups.get() + 1;
        self.backups.set(n);
        let backup = std::env::temp_dir().join(format!("cairn-power-loss-{}-{n}", std::process::id()));
        let _ = remove(&backup);
        if copy_tree(path, &backup).is_ok() {
            self.push(Change::Removed { path: path.to_path_buf(), backup });
        }
    }

    /// After a writer that is not [`Disk`](crate::Disk)'s wrote under `root`, which held `before`: its new names.
    pub(crate) fn written_under(&self, root: &Path, before: &BTreeSet<PathBuf>) {
        for path in tree(root).difference(before) {
            self.push(Change::Created(path.clone()));
            if path.is_file() {
                self.push(Change::Written { path: path.clone(), old: None });
            }
        }
    }

    /// After `path`'s content was fsynced.
    pub(crate) fn synced_file(&self, path: &Path) {
        self.changes.borrow_mut().retain(
            |c| !matches!(c, Change::Appended { path: p, .. } | Change::Written { path: p, .. } if same(p, path)),
        );
    }

    /// After the directory `dir` was fsynced: the names made, renamed or removed in it are durable.
    pub(crate) fn synced_dir(&self, dir: &Path) {
        let changes = std::mem::take(&mut *self.changes.borrow_mut());
        let (durable, pending): (Vec<Change>, Vec<Change>) =
            changes.into_iter().partition(|c| c.directory().is_some_and(|d| same(d, dir)));
        *self.changes.borrow_mut() = pending;
        durable.into_iter().for_each(Change::forget);
    }

    /// The power cut: undoes every change not yet durable, newest first. Returns how many.
    pub(crate) fn lose(&self) -> usize {
        let changes = std::mem::take(&mut *self.changes.borrow_mut());
        for change in changes.iter().rev() {
            if let Err(error) = change.undo() {
                eprintln!("fault injection: cannot undo {change:?}: {error}");
                std::process::abort();
            }
        }
        changes.len()
    }
}

/// Whether two paths name one directory (`dir/.` and `dir` alike).
fn same(a: &Path, b: &Path) -> bool {
    a == b || a.components().eq(b.components())
}

/// Every path under `root` (not `root` itself).
pub(crate) fn tree(root: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let Ok(entries) = fs::read_dir(&dir) else { continue };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path.clone());
            }
            out.insert(path);
        }
    }
    out
}

fn remove(path: &Path) -> std::io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(meta) if meta.is_dir() => fs::remove_dir_all(path),
        Ok(_) => fs::remove_file(path),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

fn copy_tree(from: &Path, to: &Path) -> std::io::Result<()> {
    if from.is_dir() {
        fs::create_dir_all(to)?;
        for entry in fs::read_dir(from)? {
            let entry = entry?;
            copy_tree(&entry.path(), &to.join(entry.file_name()))?;
        }
        Ok(())
    } else {
        fs::copy(from, to).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_whose_directory_was_fsynced_but_not_itself_is_empty_after_a_power_cut() {
        let dir = tempfile::tempdir().unwrap();
        let (unsynced, synced) = (dir.path().join("unsynced"), dir.path().join("synced"));
        let cache = PageCache::default();
        for path in [&unsynced, &synced] {
            cache.writing(path);
            fs::write(path, b"the checkpoint").unwrap();
        }
        cache.synced_file(&synced);
        cache.synced_dir(dir.path());
        assert_eq!(cache.lose(), 1, "only the unsynced content was pending");
        assert_eq!(fs::read(&unsynced).unwrap(), b"", "its name survived, its content did not");
        assert_eq!(fs::read(&synced).unwrap(), b"the checkpoint");
    }

    #[test]
    fn an_overwrite_not_yet_fsynced_gives_the_old_content_back_and_a_name_not_yet_fsynced_goes() {
        let dir = tempfile::tempdir().unwrap();
        let (old, new) = (dir.path().join("old"), dir.path().join("new"));
        fs::write(&old, b"before").unwrap();
        let cache = PageCache::default();
        cache.writing(&old);
        fs::write(&old, b"after").unwrap();
        cache.writing(&new);
        fs::write(&new, b"fresh").unwrap();
        cache.synced_file(&new);
        assert_eq!(cache.lose(), 2, "the overwrite and the new name");
        assert_eq!(fs::read(&old).unwrap(), b"before");
        assert!(!new.exists(), "its directory was never fsynced");
    }
}
