//! The checkpoints of a run directory (`docs/run-directory.md`, "Checkpoints"): numbered directories, a manifest of
//! checksums in each, and the pointer `checkpoints/LATEST`, whose one rename is the switch from one checkpoint to
//! the next.
//!
//! ```text
//! checkpoints/
//!   LATEST              "ckpt-000012": the committed checkpoint
//!   ckpt-000012/        state.json, replay.bin, learner/..., manifest.json (size and CRC-32 of every other file)
//!   ckpt-000011/        the one before, kept until the next save so a reader that is loading it can finish
//! ```
//!
//! A save writes `ckpt-N` whole and fsyncs every file and directory in it, writes its manifest (the checksums read
//! back from the files written), then replaces `LATEST` (a temporary file, fsynced, renamed, the directory
//! fsynced). A directory numbered above the one `LATEST` names was never committed: a crash left it, and the next
//! save removes it. Older ones are removed only once a newer one is committed, and the one before the latest is
//! kept: a reader loading it can finish, and a damaged latest has a fallback ([`fallback`]). `LATEST` is never
//! removed, so a run whose `checkpoints/` has no `LATEST` has never committed a checkpoint, unless the layout is the
//! one before it (`checkpoints/latest/`, read as a legacy checkpoint without checksums) or the pointer was lost
//! ([`crate::RunDir::state`] weighs the other files).

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::RunDirError;
use crate::disk::Disk;
use crate::refusal::Refusal;

/// The pointer file's name.
pub const POINTER: &str = "LATEST";
/// The manifest's name, in each checkpoint directory.
pub const MANIFEST: &str = "manifest.json";
/// The prefix of a checkpoint directory's name (`ckpt-000012`).
const PREFIX: &str = "ckpt-";
/// The directory of the layout before numbered checkpoints.
const LEGACY: &str = "latest";
/// Where that layout's save left the last checkpoint when it crashed between its two renames.
const LEGACY_OLD: &str = ".old";
const MANIFEST_FORMAT: u32 = 1;

/// A checkpoint directory that can be loaded.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Committed {
    /// The directory.
    pub dir: PathBuf,
    /// Its sequence number (0 for a legacy checkpoint).
    pub number: u64,
    /// A legacy checkpoint: no manifest to verify.
    pub legacy: bool,
}

/// `manifest.json`: every file of a checkpoint with its size and CRC-32.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct Manifest {
    format: u32,
    files: Vec<FileEntry>,
}

#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
struct FileEntry {
    /// Relative to the checkpoint directory, `/`-separated.
    path: String,
    bytes: u64,
    crc32: u32,
}

fn refuse(checkpoints: &Path, refusal: Refusal) -> RunDirError {
    RunDirError::Refused { path: checkpoints.parent().unwrap_or(checkpoints).to_path_buf(), refusal }
}

fn bad_pointer(checkpoints: &Path, detail: String) -> RunDirError {
    refuse(checkpoints, Refusal::Pointer { detail })
}

fn damaged(checkpoint: &Committed, detail: String) -> RunDirError {
    let checkpoints = checkpoint.dir.parent().unwrap_or(&checkpoint.dir);
    let previous = fallback(checkpoints, checkpoint.number).map(|c| c.number);
    refuse(checkpoints, Refusal::Damaged { checkpoint: checkpoint.number, detail, previous })
}

/// The committed checkpoint under `checkpoints` (the run's `checkpoints/` directory), if there is one.
///
/// # Errors
/// [`RunDirError::Refused`] ([`Refusal::Pointer`]) when `LATEST` cannot be read, names no checkpoint directory, or
/// names one that is missing; the directory is left as it is.
pub fn committed(checkpoints: &Path) -> Result<Option<Committed>, RunDirError> {
    let pointer = checkpoints.join(POINTER);
    match fs::read_to_string(&pointer) {
        Ok(text) => {
            let name = text.trim();
            let number = parse_name(name).ok_or_else(|| {
                bad_pointer(
                    checkpoints,
                    format!("{} names `{name}`, which is not a checkpoint directory", pointer.display()),
                )
            })?;
            let dir = checkpoints.join(name);
            if !dir.is_dir() {
                return Err(bad_pointer(
                    checkpoints,
                    format!("{} names {}, which does not exist", pointer.display(), dir.display()),
                ));
            }
            Ok(Some(Committed { dir, number, legacy: false }))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(legacy(checkpoints)),
        Err(e) => Err(bad_pointer(checkpoints, format!("{}: {e}", pointer.display()))),
    }
}

/// The numbers of the sealed checkpoint directories under `checkpoints` (those holding a manifest: written whole,
/// committed or not), in order.
#[must_use]
pub fn sealed(checkpoints: &Path) -> Vec<u64> {
    let Ok(entries) = fs::read_dir(checkpoints) else { return Vec::new() };
    let mut numbers: Vec<u64> = entries
        .flatten()
        .filter_map(|e| parse_name(&e.file_name().to_string_lossy()).filter(|_| e.path().join(MANIFEST).is_file()))
        .collect();
    numbers.sort_unstable();
    numbers
}

/// The newest sealed checkpoint numbered below `below` whose files all match its manifest: where a run whose
/// latest checkpoint is damaged or lost can resume from. `u64::MAX` looks at every one.
#[must_use]
pub fn fallback(checkpoints: &Path, below: u64) -> Option<Committed> {
    sealed(checkpoints).into_iter().rev().filter(|&n| n < below).find_map(|number| {
        let candidate = Committed { dir: checkpoints.join(dir_name(number)), number, legacy: false };
        check(&candidate, &[]).is_ok().then_some(candidate)
    })
}

/// The checkpoint numbered `number` under `checkpoints` (one a [`Refusal::Damaged`] names as `previous`).
#[must_use]
pub fn numbered(checkpoints: &Path, number: u64) -> Committed {
    Committed { dir: checkpoints.join(dir_name(number)), number, legacy: false }
}

/// Points `LATEST` at `checkpoint` (a fallback's), in one atomic write.
///
/// # Errors
/// [`RunDirError::File`].
pub fn point_to(disk: &Disk, checkpoint: &Committed) -> Result<(), RunDirError> {
    let checkpoints = checkpoint.dir.parent().unwrap_or(&checkpoint.dir);
    disk.write_atomic(&checkpoints.join(POINTER), format!("{}\n", dir_name(checkpoint.number)).as_bytes())
}

/// A checkpoint of the layout before numbered ones: `latest/`, or `.old/` where that layout's save crashed
/// between renaming `latest` away and `.partial` into its place.
fn legacy(checkpoints: &Path) -> Option<Committed> {
    [LEGACY, LEGACY_OLD]
        .iter()
        .map(|name| checkpoints.join(name))
        .find(|dir| dir.join("state.json").is_file())
        .map(|dir| Committed { dir, number: 0, legacy: true })
}

/// `ckpt-000012` -> 12.
fn parse_name(name: &str) -> Option<u64> {
    name.strip_prefix(PREFIX).filter(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))?.parse().ok()
}

fn dir_name(number: u64) -> String {
    format!("{PREFIX}{number:06}")
}

/// Checks every file the manifest of `checkpoint` lists (except those named in `skip`) against its size and
/// CRC-32.
///
/// # Errors
/// [`RunDirError::Refused`] ([`Refusal::Damaged`], naming the file and the verified checkpoint before it, if any):
/// a missing or malformed manifest, a missing file, another size, another checksum.
pub fn verify(checkpoint: &Committed, skip: &[&str]) -> Result<(), RunDirError> {
    check(checkpoint, skip).map_err(|detail| damaged(checkpoint, detail))
}

/// What is wrong with a checkpoint's files, if anything.
fn check(checkpoint: &Committed, skip: &[&str]) -> Result<(), String> {
    if checkpoint.legacy {
        return Ok(());
    }
    let dir = &checkpoint.dir;
    let path = dir.join(MANIFEST);
    let text = fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let manifest: Manifest =
        serde_json::from_str(&text).map_err(|e| format!("{} is malformed: {e}", path.display()))?;
    if manifest.format != MANIFEST_FORMAT {
        return Err(format!("{}: format {} is not {MANIFEST_FORMAT}", path.display(), manifest.format));
    }
    for entry in manifest.files.iter().filter(|e| !skip.contains(&e.path.as_str())) {
        let file = dir.join(&entry.path);
        let (bytes, crc32) = checksum(&file).map_err(|e| format!("{}: {e}", file.display()))?;
        if bytes != entry.bytes || crc32 != entry.crc32 {
            return Err(format!(
                "{} is damaged: {bytes} bytes with CRC-32 {crc32:08x}, the manifest says {} bytes with {:08x}",
                file.display(),
                entry.bytes,
                entry.crc32
            ));
        }
    }
    Ok(())
}

/// The size and CRC-32 of a file.
fn checksum(path: &Path) -> std::io::Result<(u64, u32)> {
    let mut file = fs::File::open(path)?;
    let mut hasher = crc32fast::Hasher::new();
    let mut buffer = vec![0u8; 1 << 20];
    let mut bytes = 0u64;
    loop {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            return Ok((bytes, hasher.finalize()));
        }
        bytes += n as u64;
        hasher.update(&buffer[..n]);
    }
}

/// Every file under `dir`, relative and `/`-separated, sorted.
fn files_under(dir: &Path, prefix: &str, out: &mut Vec<String>) -> std::io::Result<()> {
    let mut entries: Vec<_> = fs::read_dir(dir)?.collect::<Result<_, _>>()?;
    entries.sort_by_key(fs::DirEntry::file_name);
    for entry in entries {
        let name = format!("{prefix}{}", entry.file_name().to_string_lossy());
        if entry.file_type()?.is_dir() {
            files_under(&entry.path(), &format!("{name}/"), out)?;
        } else {
            out.push(name);
        }
    }
    Ok(())
}

/// A checkpoint being written: `begin` makes its directory, the caller fills it, `commit` seals and switches.
#[derive(Debug)]
pub struct Pending {
    /// The checkpoint's directory, to fill.
    pub dir: PathBuf,
    checkpoints: PathBuf,
    number: u64,
    /// The committed checkpoint when the save began, kept as the one before the new one.
    previous: Option<u64>,
}

/// The names in `checkpoints`, sorted.
fn entries(checkpoints: &Path) -> Result<Vec<String>, RunDirError> {
    let entries = fs::read_dir(checkpoints).map_err(|e| RunDirError::file(checkpoints, e))?;
    let mut names: Vec<String> = entries
        .map(|e| e.map(|e| e.file_name().to_string_lossy().into_owned()))
        .collect::<Result<_, _>>()
        .map_err(|e| RunDirError::file(checkpoints, e))?;
    names.sort();
    Ok(names)
}

/// Starts the next checkpoint under `checkpoints`: removes what was never committed (directories numbered above the
/// one `LATEST` names, from crashed saves or a damaged latest a fallback passed over), keeps every older one until
/// the new one is committed, then creates `ckpt-(highest + 1)`.
///
/// # Errors
/// I/O errors; a `LATEST` that cannot be read (nothing is removed then).
pub fn begin(disk: &Disk, checkpoints: &Path) -> Result<Pending, RunDirError> {
    if !checkpoints.is_dir() {
        disk.create_dir(checkpoints)?;
    }
    let current = committed(checkpoints)?;
    let current_number = current.as_ref().filter(|c| !c.legacy).map(|c| c.number);
    let mut highest = current_number.unwrap_or(0);
    for name in entries(checkpoints)? {
        let path = checkpoints.join(&name);
        if let Some(number) = parse_name(&name) {
            highest = highest.max(number);
            if current_number.is_none_or(|c| number > c) && path.is_dir() {
                disk.remove_dir(&path)?;
            }
        } else if name == format!("{POINTER}.tmp") {
            disk.remove_file(&path)?;
        }
    }
    let number = highest + 1;
    let dir = checkpoints.join(dir_name(number));
    disk.create_dir(&dir)?;
    Ok(Pending { dir, checkpoints: checkpoints.to_path_buf(), number, previous: current_number })
}

impl Pending {
    /// Seals the checkpoint (every file fsynced, the manifest of checksums read back from them written and
    /// fsynced, the directory fsynced), then switches `LATEST` to it in one rename; then removes the checkpoints
    /// older than the one before it, and a legacy checkpoint it replaces.
    ///
    /// # Errors
    /// I/O errors; `LATEST` still names the checkpoint before then.
    pub fn commit(self, disk: &Disk) -> Result<u64, RunDirError> {
        let mut names = Vec::new();
        files_under(&self.dir, "", &mut names).map_err(|e| RunDirError::file(&self.dir, e))?;
        let mut files = Vec::with_capacity(names.len());
        for name in names.into_iter().filter(|n| n != MANIFEST) {
            let path = self.dir.join(&name);
            let (bytes, crc32) = checksum(&path).map_err(|e| RunDirError::file(&path, e))?;
            files.push(FileEntry { path: name, bytes, crc32 });
        }
        let manifest = Manifest { format: MANIFEST_FORMAT, files };
        let text = serde_json::to_string_pretty(&manifest).map_err(|e| RunDirError::file(&self.dir, e))?;
        disk.write_new(&self.dir.join(MANIFEST), text.as_bytes())?;
        disk.sync_dir(&self.dir)?;
        let committed = Committed { dir: self.dir.clone(), number: self.number, legacy: false };
        point_to(disk, &committed)?;
        let keep = self.previous.unwrap_or(self.number);
        for name in entries(&self.checkpoints)? {
            let path = self.checkpoints.join(&name);
            if parse_name(&name).is_some_and(|n| n < keep) && path.is_dir() {
                disk.remove_dir(&path)?;
            }
        }
        for name in [LEGACY, LEGACY_OLD, ".partial"] {
            let path = self.checkpoints.join(name);
            if path.is_dir() {
                disk.remove_dir(&path)?;
            }
        }
        Ok(self.number)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn save(disk: &Disk, checkpoints: &Path, contents: &str) -> u64 {
        let pending = begin(disk, checkpoints).unwrap();
        fs::create_dir_all(pending.dir.join("learner")).unwrap();
        fs::write(pending.dir.join("state.json"), contents).unwrap();
        fs::write(pending.dir.join("learner/meta.json"), "{}").unwrap();
        pending.commit(disk).unwrap()
    }

    #[test]
    fn each_save_switches_the_pointer_and_keeps_the_one_before() {
        let root = tempfile::tempdir().unwrap();
        let checkpoints = root.path().join("checkpoints");
        let disk = Disk::new();
        assert_eq!(committed(&checkpoints).unwrap(), None);
        assert_eq!(save(&disk, &checkpoints, "one"), 1);
        assert_eq!(save(&disk, &checkpoints, "two"), 2);
        assert_eq!(save(&disk, &checkpoints, "three"), 3);
        let latest = committed(&checkpoints).unwrap().unwrap();
        assert_eq!((latest.number, latest.dir.file_name().unwrap().to_str()), (3, Some("ckpt-000003")));
        assert_eq!(fs::read_to_string(latest.dir.join("state.json")).unwrap(), "three");
        verify(&latest, &[]).unwrap();
        // The one before stays for a reader and as a fallback; older ones are gone.
        assert!(checkpoints.join("ckpt-000002").is_dir() && !checkpoints.join("ckpt-000001").exists());
        // While the next is written, both stay: none is removed before a newer one is committed.
        let pending = begin(&disk, &checkpoints).unwrap();
        assert!(checkpoints.join("ckpt-000002").is_dir() && checkpoints.join("ckpt-000003").is_dir());
        drop(pending);
    }

    #[test]
    fn a_damaged_latest_names_the_verified_one_before_it_and_the_fallback_finds_it() {
        let root = tempfile::tempdir().unwrap();
        let checkpoints = root.path().join("checkpoints");
        let disk = Disk::new();
        save(&disk, &checkpoints, "one");
        save(&disk, &checkpoints, "two");
        let latest = committed(&checkpoints).unwrap().unwrap();
        fs::write(latest.dir.join("state.json"), "TWO").unwrap();
        let err = verify(&latest, &[]).unwrap_err();
        assert!(
            matches!(
                &err,
                RunDirError::Refused { refusal: Refusal::Damaged { checkpoint: 2, previous: Some(1), .. }, .. }
            ),
            "{err:?}"
        );
        assert!(err.to_string().contains("--fallback"), "{err}");
        let previous = fallback(&checkpoints, latest.number).unwrap();
        assert_eq!(previous.number, 1);
        point_to(&disk, &previous).unwrap();
        // The next save replaces the damaged one and keeps the good one before it.
        assert_eq!(save(&disk, &checkpoints, "three"), 3);
        assert!(!checkpoints.join("ckpt-000002").exists() && checkpoints.join("ckpt-000001").is_dir());
        assert_eq!(sealed(&checkpoints), [1, 3]);
    }

    #[test]
    fn a_damaged_or_missing_file_is_named_and_a_bad_pointer_refused() {
        let root = tempfile::tempdir().unwrap();
        let checkpoints = root.path().join("checkpoints");
        let disk = Disk::new();
        save(&disk, &checkpoints, "state");
        let latest = committed(&checkpoints).unwrap().unwrap();
        // Same size, other bytes: only the checksum can tell.
        fs::write(latest.dir.join("state.json"), "STATE").unwrap();
        let err = verify(&latest, &[]).unwrap_err().to_string();
        assert!(err.contains("state.json is damaged") && err.contains("nothing was changed"), "{err}");
        verify(&latest, &["state.json"]).unwrap();
        fs::remove_file(latest.dir.join("learner/meta.json")).unwrap();
        let err = verify(&latest, &["state.json"]).unwrap_err().to_string();
        assert!(err.contains("meta.json"), "{err}");
        fs::write(checkpoints.join(POINTER), "ckpt-000009\n").unwrap();
        let err = committed(&checkpoints).unwrap_err().to_string();
        assert!(err.contains("does not exist") && err.contains("nothing was changed"), "{err}");
        fs::write(checkpoints.join(POINTER), "../elsewhere\n").unwrap();
        assert!(committed(&checkpoints).unwrap_err().to_string().contains("not a checkpoint directory"));
        // A save refuses too, and removes nothing.
        assert!(begin(&disk, &checkpoints).is_err());
        assert!(latest.dir.is_dir());
    }

    #[test]
    fn an_uncommitted_directory_is_no_checkpoint_and_the_next_save_removes_it() {
        let root = tempfile::tempdir().unwrap();
        let checkpoints = root.path().join("checkpoints");
        let disk = Disk::new();
        save(&disk, &checkpoints, "one");
        let crashed = begin(&disk, &checkpoints).unwrap();
        fs::write(crashed.dir.join("state.json"), "half").unwrap();
        drop(crashed);
        assert_eq!(committed(&checkpoints).unwrap().unwrap().number, 1);
        assert_eq!(save(&disk, &checkpoints, "three"), 3);
        assert!(!checkpoints.join("ckpt-000002").exists());
    }

    #[test]
    fn the_legacy_layout_loads_and_the_next_save_replaces_it() {
        let root = tempfile::tempdir().unwrap();
        let checkpoints = root.path().join("checkpoints");
        // The old save's crash window: `latest` renamed to `.old`, `.partial` not yet renamed into place.
        fs::create_dir_all(checkpoints.join(".old")).unwrap();
        fs::write(checkpoints.join(".old/state.json"), "old").unwrap();
        fs::create_dir_all(checkpoints.join(".partial")).unwrap();
        let found = committed(&checkpoints).unwrap().unwrap();
        assert!(found.legacy && found.dir.ends_with(".old"), "{found:?}");
        fs::create_dir_all(checkpoints.join("latest")).unwrap();
        fs::write(checkpoints.join("latest/state.json"), "latest").unwrap();
        assert!(committed(&checkpoints).unwrap().unwrap().dir.ends_with("latest"));
        let disk = Disk::new();
        save(&disk, &checkpoints, "new");
        for gone in ["latest", ".old", ".partial"] {
            assert!(!checkpoints.join(gone).exists(), "{gone}");
        }
    }
}
