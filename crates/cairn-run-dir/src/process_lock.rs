//! An exclusive lock on a file, held by this process until dropped: the run directory's `.lock` and the ablation
//! scheduler's `.ablate.lock`.
//!
//! The kernel drops the lock with its process, so a kill -9 never leaves a stale lock; the file keeps the holder's
//! process id for the refusal message. Dropping the lock releases it at once, explicitly: a `flock` belongs to the
//! open file description, which a child forked by another thread shares until its `exec`, so closing the file
//! alone could leave the lock held for that moment (seen as a second lock refused right after the first was
//! dropped).

use std::fs;
use std::io::{Read, Seek, Write};
use std::path::Path;

use crate::RunDirError;

/// An exclusive OS lock on one file, released when dropped.
#[derive(Debug)]
pub struct ProcessLock {
    file: fs::File,
}

impl ProcessLock {
    /// Takes the lock on the file `name` in `dir` (creating the file) without waiting, and writes this process's id
    /// into it.
    ///
    /// # Errors
    /// [`RunDirError::Busy`] naming `dir` and the holder's process id when another process holds it;
    /// [`RunDirError::File`].
    pub fn acquire(dir: &Path, name: &str) -> Result<Self, RunDirError> {
        let path = &dir.join(name);
        let file_error = |source| RunDirError::file(path, source);
        let mut file = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(path)
            .map_err(file_error)?;
        match file.try_lock() {
            Ok(()) => {
                let pid = std::process::id().to_string();
                file.set_len(0)
                    .and_then(|()| file.seek(std::io::SeekFrom::Start(0)))
                    .and_then(|_| file.write_all(pid.as_bytes()))
                    .and_then(|()| file.flush())
                    .map_err(file_error)?;
                Ok(Self { file })
            }
            Err(fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                Err(RunDirError::Busy { path: dir.to_path_buf(), holder: holder.trim().to_string() })
            }
            Err(fs::TryLockError::Error(e)) => Err(file_error(e)),
        }
    }
}

impl Drop for ProcessLock {
    fn drop(&mut self) {
        // Releases the lock of the open file description, also where a forked child still shares it.
        let _ = self.file.unlock();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_naming_the_holder_and_taken_once_the_first_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = ProcessLock::acquire(dir.path(), ".lock").unwrap();
        match ProcessLock::acquire(dir.path(), ".lock") {
            Err(RunDirError::Busy { holder, .. }) => assert_eq!(holder, std::process::id().to_string()),
            other => panic!("expected a refusal, got {other:?}"),
        }
        drop(first);
        ProcessLock::acquire(dir.path(), ".lock").unwrap();
    }

    #[test]
    fn dropping_releases_the_lock_while_a_forked_child_still_shares_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let first = ProcessLock::acquire(dir.path(), ".lock").unwrap();
        // A child holding a duplicate of the open file description, as a fork between another thread's fork and
        // exec does: `sleep` inherits the descriptor made inheritable here.
        let duplicate = first.file.try_clone().unwrap();
        let child = std::process::Command::new("sleep").arg("5").stdin(std::process::Stdio::from(duplicate)).spawn();
        let Ok(mut child) = child else { return }; // no `sleep`: nothing to test
        drop(first);
        let second = ProcessLock::acquire(dir.path(), ".lock");
        let _ = child.kill();
        let _ = child.wait();
        second.unwrap();
    }
}
