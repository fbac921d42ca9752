//! The tasks the command knows, by name.

use anyhow::{Result, bail};
use cairn_env::GoalEnv;
use cairn_env::envs::{BitFlip, PointReach};
use cairn_grid::{DoorKey, DoorKeyConfig, PAPER_SIZES};

/// Every task name `cairn` accepts, with a one-line description.
pub fn catalogue() -> Vec<(String, &'static str)> {
    let mut names: Vec<(String, &'static str)> = PAPER_SIZES
        .iter()
        .map(|(size, _)| (format!("door-key-{size}"), "DoorKey gridworld: key, locked door, goal (DQN)"))
        .collect();
    names.push(("point-reach".into(), "2-D point reach, a sanity task for continuous learners"));
    names.push(("bit-flip-10".into(), "bit flipping with 10 bits, the classic HER test (any n: bit-flip-N)"));
    names
}

/// Builds the env of a task name.
pub fn make(name: &str) -> Result<Box<dyn GoalEnv>> {
    if let Some(size) = name.strip_prefix("door-key-") {
        let size: usize = size.parse().map_err(|_| anyhow::anyhow!("`{name}`: size must be a number"))?;
        return Ok(Box::new(DoorKey::new(DoorKeyConfig::paper(size)?)?));
    }
    if let Some(n) = name.strip_prefix("bit-flip-") {
        let n: usize = n.parse().map_err(|_| anyhow::anyhow!("`{name}`: bit count must be a number"))?;
        return Ok(Box::new(BitFlip::new(n)?));
    }
    if name == "point-reach" {
        return Ok(Box::new(PointReach::new()));
    }
    let known: Vec<String> = catalogue().into_iter().map(|(n, _)| n).collect();
    bail!("unknown task `{name}` (known: {})", known.join(", "))
}
