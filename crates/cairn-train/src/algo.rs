//! What names an algorithm ([`Algo`]) and the names a configuration keeps for itself: its sections and the shipped
//! algorithms' tables.

use std::borrow::Cow;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::TrainError;

/// The name of a learning algorithm, as `run.algo` and run names spell it: lowercase letters, digits and single
/// dashes (`ddpg`, `my-learner`). The [`Agent`](crate::Agent) of that name is what trains; the shipped ones are
/// [`Algo::DQN`], [`Algo::DDPG`] and [`Algo::SAC`] ([`shipped`](crate::agent::shipped)).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Algo(Cow<'static, str>);

impl Algo {
    /// Double DQN (discrete actions: DoorKey).
    pub const DQN: Self = Self(Cow::Borrowed("dqn"));
    /// DDPG with a critic ensemble (continuous actions).
    pub const DDPG: Self = Self(Cow::Borrowed("ddpg"));
    /// Soft actor-critic (continuous actions).
    pub const SAC: Self = Self(Cow::Borrowed("sac"));
    /// The shipped algorithms, whose tables no other agent or exploration may take.
    pub const SHIPPED: [Self; 3] = [Self::DQN, Self::DDPG, Self::SAC];

    /// The name used on the command line and in run names.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.0
    }
}

impl fmt::Display for Algo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

/// Whether `s` can name a configuration table (an algorithm's, an own exploration's): lowercase letters and digits,
/// words joined by single dashes, at most 64 characters.
pub(crate) fn is_table_name(s: &str) -> bool {
    let word = |w: &str| !w.is_empty() && w.bytes().all(|b| b.is_ascii_lowercase() || b.is_ascii_digit());
    s.len() <= 64 && s.split('-').all(word)
}

impl std::str::FromStr for Algo {
    type Err = TrainError;
    fn from_str(s: &str) -> Result<Self, TrainError> {
        if is_table_name(s) {
            Ok(Self(Cow::Owned(s.to_string())))
        } else {
            Err(TrainError::InvalidAlgorithmName { name: s.to_string() })
        }
    }
}

impl TryFrom<String> for Algo {
    type Error = TrainError;
    fn try_from(s: String) -> Result<Self, TrainError> {
        s.parse()
    }
}

impl From<Algo> for String {
    fn from(algo: Algo) -> Self {
        algo.0.into_owned()
    }
}

/// The sections of a configuration that are not an agent's table.
pub(crate) const SECTIONS: [&str; 7] =
    ["run", "schedule", "her", "demonstrator", "demonstrations", "exploration", "learner"];
