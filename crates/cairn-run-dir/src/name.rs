//! The name of a run directory.

use std::fmt;
use std::str::FromStr;

use crate::RunDirError;

/// A run directory's name, `task__algo__variant__seed` (task `door-key-15`, algorithm `dqn`, variant `ad`, seed
/// `11`): one run of one configuration and seed.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunName {
    /// The task, e.g. `door-key-15`.
    pub task: String,
    /// The algorithm, e.g. `dqn`.
    pub algo: String,
    /// The variant, e.g. `ad`.
    pub variant: String,
    /// The seed.
    pub seed: u64,
}

impl RunName {
    /// The name of a run of `task` with `algo`, `variant` and `seed`.
    pub fn new(task: impl Into<String>, algo: impl Into<String>, variant: impl Into<String>, seed: u64) -> Self {
        Self { task: task.into(), algo: algo.into(), variant: variant.into(), seed }
    }
}

impl fmt::Display for RunName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}__{}__{}__{}", self.task, self.algo, self.variant, self.seed)
    }
}

impl FromStr for RunName {
    type Err = RunDirError;

    /// Parses `task__algo__variant__seed`: four non-empty parts, the last a number.
    fn from_str(name: &str) -> Result<Self, RunDirError> {
        let bad = || RunDirError::Name { name: name.to_string() };
        let parts: Vec<&str> = name.split("__").collect();
        let [task, algo, variant, seed] = parts.as_slice() else {
            return Err(bad());
        };
        if [task, algo, variant].iter().any(|part| part.is_empty()) {
            return Err(bad());
        }
        Ok(Self::new(*task, *algo, *variant, seed.parse().map_err(|_| bad())?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_round_trip() {
        let name: RunName = "door-key-15__dqn__ad__11".parse().unwrap();
        assert_eq!(name, RunName::new("door-key-15", "dqn", "ad", 11));
        assert_eq!(name.to_string(), "door-key-15__dqn__ad__11");
        for bad in ["door-key-15__dqn__ad", "a__b__c__d", "a____c__1", "a__b__c__1__2", "plots", ""] {
            assert!(bad.parse::<RunName>().is_err(), "{bad}");
        }
        let e = "plots".parse::<RunName>().unwrap_err().to_string();
        assert_eq!(e, "`plots` is not a run name (`task__algo__variant__seed`, the seed a number)");
    }
}
