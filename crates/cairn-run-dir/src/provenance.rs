//! Provenance: which code, on which processor, wrote a run directory (its creation and each resume).

use serde::{Deserialize, Serialize};

/// One process that trained a run: the one that created it, or one that resumed it. `summary.json` lists them in
/// order ([`Summary::provenance`](crate::Summary::provenance)), and `config.toml` opens with its writer's as a
/// comment ([`Provenance::comment`]).
///
/// Runs are bit-identical on one processor and kernel path; across processors burn-flex's matrix kernels differ
/// (AVX-512 or not), so curves of the same seed differ while their end points agree within test noise
/// (`docs/results.md`, "Reproducibility").
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// `created` (a new run) or `resumed` (a run continued from its checkpoint, or from its start).
    pub role: String,
    /// Completed epochs when this process took the run over (0 for `created`).
    pub epoch: usize,
    /// Seconds since the Unix epoch when it did.
    pub unix_time: u64,
    /// The version of the crate that wrote the run (`cairn-train`'s).
    pub cairn_version: String,
    /// The git commit of the source tree it was built from, where the build could ask git.
    pub commit: Option<String>,
    /// Whether tracked files differed from that commit when it was built (`None` where unknown).
    pub dirty: Option<bool>,
    /// The processor's model name (Linux: `/proc/cpuinfo`), else the architecture.
    pub processor: String,
    /// The matrix and optimiser kernel path the processor allows: `avx512` (burn-flex's `x86-v4` kernels and
    /// Cairn's AVX-512 Adam), `avx2`, or `baseline`.
    pub kernels: String,
}

impl Provenance {
    /// The provenance of the running process taking a run over in `role` after `epoch` completed epochs, built
    /// from `cairn_version` at `commit` (`dirty` if its tracked files had changes).
    #[must_use]
    pub fn of_this_process(
        role: &str,
        epoch: usize,
        cairn_version: &str,
        commit: Option<&str>,
        dirty: Option<bool>,
    ) -> Self {
        let unix_time =
            std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |elapsed| elapsed.as_secs());
        Self {
            role: role.to_string(),
            epoch,
            unix_time,
            cairn_version: cairn_version.to_string(),
            commit: commit.map(str::to_string),
            dirty,
            processor: processor(),
            kernels: kernels().to_string(),
        }
    }

    /// The commit in short form with its state, e.g. `8211ede` or `8211ede+dirty`; `unknown` without a commit.
    #[must_use]
    pub fn short_commit(&self) -> String {
        let Some(commit) = &self.commit else { return "unknown".into() };
        let short: String = commit.chars().take(7).collect();
        match self.dirty {
            Some(true) => format!("{short}+dirty"),
            Some(false) => short,
            None => format!("{short}?"),
        }
    }

    /// One `#` comment line for the head of `config.toml`.
    #[must_use]
    pub fn comment(&self) -> String {
        format!(
            "# Written by cairn {} (commit {}) on {} (kernels: {}), {} at epoch {}.\n",
            self.cairn_version,
            self.short_commit(),
            self.processor,
            self.kernels,
            self.role,
            self.epoch
        )
    }
}

/// The processor's model name, from `/proc/cpuinfo` where there is one, else the architecture's name.
#[must_use]
pub fn processor() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|text| {
            text.lines()
                .find(|line| line.starts_with("model name"))
                .and_then(|line| line.split_once(':'))
                .map(|(_, name)| name.trim().to_string())
        })
        .filter(|name| !name.is_empty())
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// The kernel path the running processor allows: `avx512`, `avx2` or `baseline`.
#[must_use]
pub fn kernels() -> &'static str {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            return "avx512";
        }
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            return "avx2";
        }
    }
    "baseline"
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_this_process_and_writes_a_comment() {
        let p = Provenance::of_this_process("resumed", 4, "0.1.0", Some("0123456789abcdef"), Some(true));
        assert_eq!((p.role.as_str(), p.epoch), ("resumed", 4));
        assert!(p.unix_time > 1_700_000_000, "{}", p.unix_time);
        assert!(!p.processor.is_empty());
        assert!(["avx512", "avx2", "baseline"].contains(&p.kernels.as_str()));
        assert_eq!(p.short_commit(), "0123456+dirty");
        let comment = p.comment();
        assert!(comment.starts_with("# Written by cairn 0.1.0 (commit 0123456+dirty)"), "{comment}");
        assert!(comment.ends_with("resumed at epoch 4.\n") && comment.lines().count() == 1, "{comment}");
        let unknown = Provenance { commit: None, ..p.clone() };
        assert_eq!(unknown.short_commit(), "unknown");
        let json = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<Provenance>(&json).unwrap(), p);
    }
}
