//! The memory a run will allocate, estimated from its configuration and its env's sizes before anything is
//! allocated, and checked against what the machine has available: a configuration that cannot fit is an error
//! naming the key that takes the most, not an out-of-memory kill minutes later.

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

/// The parts of the memory a run of `config` on an env of `spec` allocates: the replay (when `with_replay`) and
/// the learner's networks (as `agent` sizes them) with their targets, optimiser state and one batch's activations.
pub(crate) fn estimate(
    config: &TrainConfig,
    agent: &Agent,
    spec: &EnvSpec,
    with_replay: bool,
) -> Result<Vec<Part>, TrainError> {
    let mut parts = Vec::new();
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

/// The memory this machine has available for a new run (Linux: `MemAvailable` in `/proc/meminfo`), or `None`
/// where it cannot tell.
fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses a run whose estimated memory exceeds what the machine has available, naming the largest part's key.
///
/// # Errors
/// [`TrainError::OutOfMemory`] naming the key, its value, its bytes and the run's total against what is available.
pub(crate) fn check(config: &TrainConfig, agent: &Agent, spec: &EnvSpec, with_replay: bool) -> Result<(), TrainError> {
    let Some(available) = available_bytes() else { return Ok(()) };
    check_against(&estimate(config, agent, spec, with_replay)?, available)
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
}
