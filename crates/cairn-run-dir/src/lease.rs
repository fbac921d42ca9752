//! The writer's lease on a run directory (`.lease`): which host and process trains the run, and when it last said
//! so. It backs the OS lock where that lock does not reach: `flock` is not shared across the nodes of Lustre and of
//! some NFS setups, so two writers on two nodes would both get it and delete each other's checkpoints.
//!
//! The holder renews the lease as it trains (after every cycle, and at least every [`RENEW`] during long tests);
//! another process refuses to train while the lease is fresh (younger than the timeout, `CAIRN_LEASE_TIMEOUT`
//! seconds, default [`TIMEOUT`]), or held by a live process of its own host. A lease left by a process killed
//! with -9, or by a node that died, goes stale and is taken over. Two processes that start at once both write
//! their lease and read it back; the one that reads another's refuses, and a holder that finds its lease taken
//! at a renewal stops before it writes again.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::RunDirError;

/// The lease file's name.
pub const LEASE: &str = ".lease";
/// A lease not renewed for this long is stale (`CAIRN_LEASE_TIMEOUT`, in seconds, overrides it).
pub const TIMEOUT: Duration = Duration::from_secs(600);
/// The longest a holder waits between renewals while it trains.
pub const RENEW: Duration = Duration::from_secs(30);

/// Who holds a lease.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Holder {
    /// The host (`CAIRN_HOST`, else the kernel's host name).
    pub host: String,
    /// The process id on that host.
    pub pid: u32,
    /// When the lease was taken, in nanoseconds since the Unix epoch: with the host and pid, what tells two
    /// holders apart.
    pub taken: u128,
    /// When it was last renewed, in seconds since the Unix epoch.
    pub heartbeat: u64,
}

impl Holder {
    /// In words, for a refusal: `pid 812 on node-3 (renewed 4 s ago)`.
    #[must_use]
    pub fn describe(&self) -> String {
        let age = now_seconds().saturating_sub(self.heartbeat);
        format!("pid {} on {} (renewed {age} s ago)", self.pid, self.host)
    }

    fn same(&self, other: &Self) -> bool {
        (self.host.as_str(), self.pid, self.taken) == (other.host.as_str(), other.pid, other.taken)
    }
}

/// A lease this process holds; dropped, it is removed (if still its own).
#[derive(Debug)]
pub struct Lease {
    path: PathBuf,
    me: Holder,
    renewed: std::cell::Cell<SystemTime>,
    /// How long a lease lasts unrenewed (`CAIRN_LEASE_TIMEOUT`, read once when taken).
    timeout: Duration,
}

fn now_seconds() -> u64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs())
}

/// This host's name: `CAIRN_HOST`, else the kernel's.
#[must_use]
pub fn host() -> String {
    std::env::var("CAIRN_HOST")
        .ok()
        .filter(|h| !h.trim().is_empty())
        .or_else(|| fs::read_to_string("/proc/sys/kernel/hostname").ok().map(|h| h.trim().to_string()))
        .or_else(|| std::env::var("HOSTNAME").ok())
        .unwrap_or_else(|| "unknown-host".into())
}

fn timeout() -> Duration {
    std::env::var("CAIRN_LEASE_TIMEOUT")
        .ok()
        .and_then(|s| s.trim().parse::<u64>().ok())
        .map_or(TIMEOUT, Duration::from_secs)
}

/// Whether a process of this host with `pid` runs (Linux: `/proc/PID/stat`, a zombie counting as ended; elsewhere
/// it is taken to).
fn alive(pid: u32) -> bool {
    if !cfg!(target_os = "linux") {
        return true;
    }
    match fs::read_to_string(format!("/proc/{pid}/stat")) {
        // The state follows the parenthesised command name: `812 (cairn) S ...`.
        Ok(stat) => stat.rsplit_once(')').is_some_and(|(_, rest)| !rest.trim_start().starts_with(['Z', 'X'])),
        Err(_) => false,
    }
}

fn read(path: &Path) -> Option<Holder> {
    serde_json::from_str(&fs::read_to_string(path).ok()?).ok()
}

impl Lease {
    /// Takes the lease of the run directory `dir`.
    ///
    /// # Errors
    /// [`RunDirError::Busy`] naming the holder when another process holds a live lease; [`RunDirError::File`].
    pub fn acquire(dir: &Path) -> Result<Self, RunDirError> {
        let path = dir.join(LEASE);
        let me = Holder {
            host: host(),
            pid: std::process::id(),
            taken: SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_nanos()),
            heartbeat: now_seconds(),
        };
        let timeout = timeout();
        if let Some(other) = read(&path)
            && Self::live(&other, &me, timeout)
        {
            return Err(RunDirError::Busy { path: dir.to_path_buf(), holder: other.describe() });
        }
        let lease = Self { path, me, renewed: std::cell::Cell::new(SystemTime::now()), timeout };
        lease.write()?;
        // Another process that read the same stale lease may have written its own just after: the last write
        // holds, and each reads it back.
        lease.check()?;
        Ok(lease)
    }

    /// Whether `other`'s lease keeps `me` out: fresh, and not a dead process of this host.
    fn live(other: &Holder, me: &Holder, timeout: Duration) -> bool {
        if other.same(me) {
            return false;
        }
        if other.host == me.host && !alive(other.pid) {
            return false;
        }
        now_seconds().saturating_sub(other.heartbeat) < timeout.as_secs()
    }

    fn write(&self) -> Result<(), RunDirError> {
        let tmp = self.path.with_extension(format!("tmp-{}-{}", self.me.host, self.me.pid));
        let text =
            serde_json::to_string(&self.me).map_err(|e| RunDirError::file(&self.path, std::io::Error::other(e)))?;
        fs::write(&tmp, text).map_err(|e| RunDirError::file(&tmp, e))?;
        fs::rename(&tmp, &self.path).map_err(|e| RunDirError::file(&self.path, e))
    }

    /// Whether the lease is still this process's.
    ///
    /// # Errors
    /// [`RunDirError::Busy`] naming the process that took it over.
    pub fn check(&self) -> Result<(), RunDirError> {
        match read(&self.path) {
            Some(holder) if holder.same(&self.me) => Ok(()),
            Some(holder) => Err(RunDirError::Busy {
                path: self.path.parent().unwrap_or(&self.path).to_path_buf(),
                holder: format!("{}, which took this run's lease over", holder.describe()),
            }),
            None => self.write(),
        }
    }

    /// Renews the lease (its heartbeat), if [`RENEW`] has passed since the last renewal, after checking it is
    /// still this process's.
    ///
    /// # Errors
    /// As [`Lease::check`]; [`RunDirError::File`].
    pub fn renew(&mut self) -> Result<(), RunDirError> {
        if self.renewed.get().elapsed().unwrap_or_default() < RENEW.min(self.timeout / 4) {
            return Ok(());
        }
        self.check()?;
        self.me.heartbeat = now_seconds();
        self.renewed.set(SystemTime::now());
        self.write()
    }

    /// The holder this lease names.
    #[must_use]
    pub fn holder(&self) -> &Holder {
        &self.me
    }
}

impl Drop for Lease {
    fn drop(&mut self) {
        if read(&self.path).is_some_and(|holder| holder.same(&self.me)) {
            let _ = fs::remove_file(&self.path);
        }
    }
}
