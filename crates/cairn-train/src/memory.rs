//! The memory a run will allocate, estimated from its configuration and its env's sizes before anything is
//! allocated, and checked against what the process may use: the machine's available memory, or less where a
//! cgroup (a Slurm job's, a container's) limits it. A configuration that cannot fit is an error naming the key
//! that takes the most, not an out-of-memory kill minutes later (and a requeue into the same kill).

use std::path::Path;

use cairn_env::EnvSpec;
use cairn_her::{ReplayBuffer, Shapes};

use crate::{Agent, TrainConfig, TrainError};

/// One part of a run's memory: the configuration key that sizes it, its value, and its bytes.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Part {
    pub(crate) key: String,
    pub(crate) value: String,
    pub(crate) bytes: u64,
}

/// Bytes of one float.
const FLOAT: u64 = 4;
/// Copies of each online weight a learner keeps: the weight, its target network's copy, Adam's two moments.
const COPIES: u64 = 4;

/// The parts of the memory a run of `config` on an env of `spec` allocates: the replay (when `with_replay`), the
/// envs (`env_bytes` each: the training envs side by side, and the test envs, as many as the larger of an epoch's
/// tests and the final evaluation) and the learner's networks (as `agent` sizes them) with their targets,
/// optimiser state and one batch's activations.
pub(crate) fn estimate(
    config: &TrainConfig,
    agent: &Agent,
    spec: &EnvSpec,
    with_replay: bool,
    env_bytes: u64,
) -> Result<Vec<Part>, TrainError> {
    let mut parts = Vec::new();
    let s = &config.schedule;
    let (key, tests) = if s.final_test_episodes > s.test_episodes {
        ("schedule.final_test_episodes", s.final_test_episodes)
    } else {
        ("schedule.test_episodes", s.test_episodes)
    };
    let envs = (s.lockstep + tests) as u64;
    parts.push(Part { key: key.into(), value: tests.to_string(), bytes: envs.saturating_mul(env_bytes) });
    if with_replay {
        let bytes = ReplayBuffer::memory_bytes_for(Shapes::of_spec(spec), config.her.capacity);
        parts.push(Part { key: "her.capacity".into(), value: config.her.capacity.to_string(), bytes: bytes as u64 });
    }
    let Some(networks) = agent.networks(&config.agent_table(), crate::agent::shapes_of(spec))? else {
        return Ok(parts);
    };
    let hidden: Vec<u64> = networks.hidden.iter().map(|&w| w as u64).collect();
    let batch = config.schedule.batch_size as u64;
    let mut bytes = 0u64;
    for (inputs, outputs, count) in networks.networks {
        let widths: Vec<u64> =
            std::iter::once(inputs as u64).chain(hidden.iter().copied()).chain([outputs as u64]).collect();
        let weights: u64 = widths.windows(2).map(|w| (w[0] + 1).saturating_mul(w[1])).sum();
        // Forward activations and their gradients for one batch, twice over (the target's forward pass).
        let activations = batch.saturating_mul(widths.iter().sum::<u64>()).saturating_mul(4);
        bytes = bytes.saturating_add(
            (count as u64)
                .saturating_mul(weights.saturating_mul(COPIES).saturating_add(activations).saturating_mul(FLOAT)),
        );
    }
    parts.push(Part { key: networks.key, value: format!("{:?}", networks.hidden), bytes });
    Ok(parts)
}

/// The memory a new run may use (Linux): the machine's `MemAvailable` (`/proc/meminfo`), or less where a cgroup
/// limits this process ([`cgroup_headroom`]); `None` where neither can be read.
fn available_bytes() -> Option<u64> {
    let read = |path: &str| std::fs::read_to_string(path).ok();
    let machine = read("/proc/meminfo").and_then(|text| {
        let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
        let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kib * 1024)
    });
    let cgroup = read("/proc/self/cgroup").and_then(|text| cgroup_headroom(&text, Path::new("/sys/fs/cgroup")));
    match (machine, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// A limit at or above this is "no limit" (cgroup v1 writes 2^63 rounded down to a page).
const UNLIMITED: u64 = 1 << 60;

/// The headroom under the memory limits of the cgroups of a process (`self_cgroup`: its `/proc/self/cgroup`),
/// the filesystem mounted at `root` (`/sys/fs/cgroup`): the least of `limit - usage` over its cgroup and every
/// ancestor that sets a limit. cgroup v2 (the `0::path` line): `memory.max` and `memory.current`; v1 (the line of
/// the `memory` controller): `memory.limit_in_bytes` and `memory.usage_in_bytes` under `root/memory`. A path the
/// mount does not show (a container without its own cgroup namespace) is read from the mount's root. `None`: no
/// limit.
pub(crate) fn cgroup_headroom(self_cgroup: &str, root: &Path) -> Option<u64> {
    let number = |path: &Path| -> Option<u64> { std::fs::read_to_string(path).ok()?.trim().parse().ok() };
    let mut least: Option<u64> = None;
    for line in self_cgroup.lines() {
        let mut fields = line.splitn(3, ':');
        let (Some(id), Some(controllers), Some(path)) = (fields.next(), fields.next(), fields.next()) else {
            continue;
        };
        let (base, limit, usage) = if id == "0" && controllers.is_empty() {
            (root.to_path_buf(), "memory.max", "memory.current")
        } else if controllers.split(',').any(|c| c == "memory") {
            (root.join("memory"), "memory.limit_in_bytes", "memory.usage_in_bytes")
        } else {
            continue;
        };
        let own = base.join(path.trim_start_matches('/'));
        let mut dir = if own.is_dir() { own } else { base.clone() };
        loop {
            if let Some(max) = number(&dir.join(limit)).filter(|&max| max < UNLIMITED) {
                let headroom = max.saturating_sub(number(&dir.join(usage)).unwrap_or(0));
                least = Some(least.map_or(headroom, |l| l.min(headroom)));
            }
            if dir == base || !dir.pop() {
                break;
            }
        }
    }
    least
}

/// This process's resident memory (`VmRSS` in `/proc/self/status`), where it can be read.
pub(crate) fn resident_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = text.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a run whose estimated memory exceeds what the process may use, naming the largest part's key.
/// `env_bytes`: what one of the task's envs took (measured around making the first).
///
/// # Errors
/// [`TrainError::OutOfMemory`] naming the key, its value, its bytes and the run's total against what is available.
pub(crate) fn check(
    config: &TrainConfig,
    agent: &Agent,
    spec: &EnvSpec,
    with_replay: bool,
    env_bytes: u64,
) -> Result<(), TrainError> {
    let Some(available) = available_bytes() else { return Ok(()) };
    check_against(&estimate(config, agent, spec, with_replay, env_bytes)?, available)
}

fn check_against(parts: &[Part], available: u64) -> Result<(), TrainError> {
    let total = parts.iter().fold(0u64, |sum, p| sum.saturating_add(p.bytes));
    if total <= available {
        return Ok(());
    }
    let Some(largest) = parts.iter().max_by_key(|p| p.bytes) else { return Ok(()) };
    Err(TrainError::OutOfMemory {
        key: largest.key.clone(),
        value: largest.value.clone(),
        bytes: largest.bytes,
        total,
        available,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_largest_part_is_named_and_a_fitting_run_passes() {
        let parts = vec![
            Part { key: "her.capacity".into(), value: "4000000000".into(), bytes: 900 << 30 },
            Part { key: "ddpg.learner.hidden".into(), value: "[256, 256]".into(), bytes: 10 << 20 },
        ];
        let err = check_against(&parts, 20 << 30).unwrap_err().to_string();
        assert!(err.contains("`her.capacity` = 4000000000") && err.contains("900.0 GiB"), "{err}");
        assert!(err.contains("20.0 GiB is available"), "{err}");
        check_against(&parts[1..], 20 << 30).unwrap();
    }

    fn write(root: &Path, file: &str, text: &str) {
        std::fs::create_dir_all(root.join(file).parent().unwrap()).unwrap();
        std::fs::write(root.join(file), text).unwrap();
    }

    #[test]
    fn a_cgroup_v2_limit_on_the_job_or_an_ancestor_is_the_headroom() {
        let root = tempfile::tempdir().unwrap();
        let root = root.path();
        write(root, "memory.max", "max\n");
        write(root, "slurm/job_7/memory.max", "4294967296\n");
        write(root, "slurm/job_7/memory.current", "1073741824\n");
        write(root, "slurm/job_7/step_0/memory.max", "max\n");
        write(root, "slurm/job_7/step_0/memory.current", "1000\n");
        let own = "0::/slurm/job_7/step_0\n";
        assert_eq!(cgroup_headroom(own, root), Some(3 << 30), "the job's 4 GiB less the 1 GiB it uses");
        write(root, "slurm/memory.max", "2147483648\n");
        write(root, "slurm/memory.current", "0\n");
        assert_eq!(cgroup_headroom(own, root), Some(2 << 30), "an ancestor's lower limit wins");
        assert_eq!(cgroup_headroom("0::/\n", &root.join("slurm/job_7/step_0")), None, "no limit set");
    }

    #[test]
    fn a_cgroup_v1_memory_limit_counts_and_no_limit_is_none() {
        let root = tempfile::tempdir().unwrap();
        let root = root.path();
        write(root, "memory/memory.limit_in_bytes", "9223372036854771712\n");
        write(root, "memory/job/memory.limit_in_bytes", "1073741824\n");
        write(root, "memory/job/memory.usage_in_bytes", "536870912\n");
        let own = "12:cpu,cpuacct:/job\n4:memory:/job\n1:name=systemd:/\n";
        assert_eq!(cgroup_headroom(own, root), Some(512 << 20));
        // A path the mount does not show is read from its root, where no limit is set here.
        assert_eq!(cgroup_headroom("4:memory:/elsewhere/job\n", root), None);
        assert_eq!(cgroup_headroom("", root), None);
    }

    #[test]
    fn the_envs_are_a_part_named_by_the_larger_test_count() {
        let parts = vec![Part { key: "schedule.final_test_episodes".into(), value: "10000".into(), bytes: 30 << 30 }];
        let err = check_against(&parts, 8 << 30).unwrap_err().to_string();
        assert!(err.contains("`schedule.final_test_episodes` = 10000"), "{err}");
    }
}
