//! The kind of actions a learner acts in, and an env offers.

use std::fmt;

use cairn_env::ActionSpace;

/// The actions a learner acts in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Actions {
    /// One of `n` actions (DoorKey); the learner returns the index.
    Discrete,
    /// A box of continuous actions in `[-1, 1]` (the manipulation tasks).
    Continuous,
}

impl Actions {
    /// The kind of an env's action space.
    #[must_use]
    pub fn of(space: &ActionSpace) -> Self {
        if space.is_discrete() { Self::Discrete } else { Self::Continuous }
    }
}

impl fmt::Display for Actions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Discrete => "discrete",
            Self::Continuous => "continuous",
        })
    }
}
