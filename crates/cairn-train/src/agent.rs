//! Algorithms as values: an [`Agent`] is to a learner what a [`Task`](cairn_demo::Task) is to an env.
//!
//! An agent is a name (what `run.algo` says), the kind of actions its learner acts in, the exploration strategy it
//! pairs with, its configuration table (`[name]` in `config.toml`, a typed [`AgentConfig`] with a default for every
//! key) and a factory that makes its [`Learner`] from that table, the env's sizes, a seed and a device. DDPG, SAC
//! and DQN are three such values ([`shipped`]); a user's own learner trains through
//! [`Trainer::setup`](crate::Trainer::setup) with no edit to Cairn (the `own_learner` example).

use std::fmt;
use std::sync::Arc;

use burn::tensor::Device;
use cairn_agents::{AgentShapes, Ddpg, DdpgConfig, Dqn, DqnConfig, Learner, Sac, SacConfig};
use cairn_env::{ActionSpace, EnvSpec};
use cairn_explore::Strategy;
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::TrainError;
pub use crate::actions::Actions;
use crate::algo::Algo;
use crate::exploration::OwnExploration;

/// The sizes a learner of `spec`'s env is built for: for a discrete env, `action_dim` is the number of actions.
#[must_use]
pub fn shapes_of(spec: &EnvSpec) -> AgentShapes {
    let action_dim = match spec.action_space {
        ActionSpace::Discrete { n } => n,
        ActionSpace::Box { .. } => spec.action_dim(),
    };
    AgentShapes { observation_dim: spec.observation_dim(), goal_dim: spec.goal_dim(), action_dim }
}

/// The networks a learner allocates, for the memory check done before anything is allocated: the key that sizes
/// them (`ddpg.learner.hidden`), the hidden widths, and each network as (inputs, outputs, copies).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Networks {
    /// The configuration key of the hidden widths, named when they do not fit in memory.
    pub key: String,
    /// Hidden layer widths, shared by every network.
    pub hidden: Vec<usize>,
    /// (inputs, outputs, how many such networks), e.g. the actor and an ensemble of two critics.
    pub networks: Vec<(usize, usize, usize)>,
}

/// An agent's configuration table: every key with a default (`#[serde(default, deny_unknown_fields)]`, so a
/// misspelt key is an error naming it), a range check, and the networks it sizes.
pub trait AgentConfig: Serialize + DeserializeOwned + Default + Send + Sync + 'static {
    /// Checks every value's range, naming the key (`ddpg.learner.gamma`).
    ///
    /// # Errors
    /// A value out of range.
    fn validate(&self) -> Result<(), TrainError> {
        Ok(())
    }

    /// The networks a learner of this configuration allocates for env sizes `shapes` (`None`: too small to
    /// matter, as a tabular learner's).
    fn networks(&self, _shapes: AgentShapes) -> Option<Networks> {
        None
    }
}

/// What a learner is made from.
#[derive(Debug, Clone, Copy)]
pub struct LearnerInputs<'a> {
    /// The env's spaces and episode length.
    pub spec: &'a EnvSpec,
    /// Observation, goal and action sizes (for a discrete env, `action_dim` is the number of actions).
    pub shapes: AgentShapes,
    /// The learner's own seed, derived from the run's.
    pub seed: u64,
    /// Where the tensors live (`learner.backend`); a learner without tensors ignores it.
    pub device: &'a Device,
}

type Make = dyn Fn(&toml::Table, &LearnerInputs<'_>) -> Result<Box<dyn Learner>, TrainError> + Send + Sync;
type Check = dyn Fn(&toml::Table) -> Result<(), TrainError> + Send + Sync;
type Sizes = dyn Fn(&toml::Table, AgentShapes) -> Result<Option<Networks>, TrainError> + Send + Sync;

/// A learning algorithm as a value: its name, actions, exploration, configuration table and learner factory.
#[derive(Clone)]
pub struct Agent {
    algo: Algo,
    actions: Actions,
    exploration: Strategy,
    defaults: toml::Table,
    check: Arc<Check>,
    sizes: Arc<Sizes>,
    make: Arc<Make>,
    own_exploration: Option<OwnExploration>,
}

impl fmt::Debug for Agent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Agent")
            .field("algo", &self.algo)
            .field("actions", &self.actions)
            .field("exploration", &self.exploration)
            .field("own_exploration", &self.own_exploration)
            .finish_non_exhaustive()
    }
}

/// The agent's table parsed into its typed configuration, an error naming the table otherwise.
fn parse<C: AgentConfig>(algo: &Algo, table: &toml::Table) -> Result<C, TrainError> {
    toml::Value::Table(table.clone()).try_into().map_err(|e| TrainError::malformed(format!("[{algo}]"), e))
}

impl Agent {
    /// An agent named `algo` whose learner acts in `actions`, explores with `exploration` (its defaults; a run
    /// may set `exploration.strategy` to another of the same kind of actions) and is made by `make` from its
    /// typed configuration `C`, the table `[algo]` of the run's configuration (with `C::default()` for keys the
    /// run does not set).
    pub fn new<C, F>(algo: Algo, actions: Actions, exploration: Strategy, make: F) -> Self
    where
        C: AgentConfig,
        F: Fn(C, &LearnerInputs<'_>) -> Result<Box<dyn Learner>, TrainError> + Send + Sync + 'static,
    {
        let defaults = toml::Table::try_from(C::default()).unwrap_or_default();
        let (checked, sized, made) = (algo.clone(), algo.clone(), algo.clone());
        Self {
            algo,
            actions,
            exploration,
            defaults,
            check: Arc::new(move |table| parse::<C>(&checked, table)?.validate()),
            sizes: Arc::new(move |table, shapes| Ok(parse::<C>(&sized, table)?.networks(shapes))),
            make: Arc::new(move |table, inputs| make(parse::<C>(&made, table)?, inputs)),
            own_exploration: None,
        }
    }

    /// The same agent exploring with a strategy of its own instead of the `[exploration]` section's explorer:
    /// its table `[name]` is in every run's `config.toml`, its [`Exploration::columns`] name the run's
    /// per-subtask `metrics.csv` columns, and its [`Exploration::state`] is saved in every checkpoint and handed
    /// back on resume (resume with the same agent). The `[exploration]` section's `adaptive` still follows the
    /// variant and reaches the strategy ([`ExplorationInputs::adaptive`]); its other keys are unused.
    ///
    /// [`Exploration::columns`]: cairn_explore::Exploration::columns
    /// [`Exploration::state`]: cairn_explore::Exploration::state
    /// [`ExplorationInputs::adaptive`]: crate::ExplorationInputs::adaptive
    #[must_use]
    pub fn with_own_exploration(mut self, exploration: OwnExploration) -> Self {
        self.own_exploration = Some(exploration);
        self
    }

    /// The strategy of its own it explores with, if any ([`Agent::with_own_exploration`]).
    #[must_use]
    pub fn own_exploration(&self) -> Option<&OwnExploration> {
        self.own_exploration.as_ref()
    }

    /// The name runs and configurations use (`run.algo`).
    #[must_use]
    pub fn algo(&self) -> &Algo {
        &self.algo
    }

    /// The actions its learner acts in.
    #[must_use]
    pub fn actions(&self) -> Actions {
        self.actions
    }

    /// The exploration strategy it pairs with (the paper's for the shipped three).
    #[must_use]
    pub fn exploration(&self) -> Strategy {
        self.exploration
    }

    /// Its configuration table with every key at its default.
    #[must_use]
    pub fn defaults(&self) -> &toml::Table {
        &self.defaults
    }

    /// Checks a configuration table of this agent: unknown keys and values out of range, named.
    ///
    /// # Errors
    /// [`TrainError::OutOfRange`] or [`TrainError::Malformed`] naming the key.
    pub fn validate(&self, table: &toml::Table) -> Result<(), TrainError> {
        (self.check)(table)
    }

    /// The networks a learner of `table` allocates for `shapes`.
    ///
    /// # Errors
    /// A table that does not parse.
    pub fn networks(&self, table: &toml::Table, shapes: AgentShapes) -> Result<Option<Networks>, TrainError> {
        (self.sizes)(table, shapes)
    }

    /// A learner of configuration `table`.
    ///
    /// # Errors
    /// A table that does not parse, or what the factory refuses.
    pub fn learner(&self, table: &toml::Table, inputs: &LearnerInputs<'_>) -> Result<Box<dyn Learner>, TrainError> {
        (self.make)(table, inputs)
    }
}

/// An actor of `actor_outputs` outputs and `critics` critics of (state, action), all of widths `hidden`.
fn actor_critic(section: &str, hidden: &[usize], s: AgentShapes, actor_outputs: usize, critics: usize) -> Networks {
    let inputs = s.observation_dim + s.goal_dim;
    Networks {
        key: format!("{section}.learner.hidden"),
        hidden: hidden.to_vec(),
        networks: vec![(inputs, actor_outputs, 1), (inputs + s.action_dim, 1, critics)],
    }
}

impl AgentConfig for DdpgConfig {
    fn validate(&self) -> Result<(), TrainError> {
        Ok(DdpgConfig::validate(self)?)
    }
    fn networks(&self, s: AgentShapes) -> Option<Networks> {
        Some(actor_critic("ddpg", &self.learner.hidden, s, s.action_dim, self.critics))
    }
}

impl AgentConfig for SacConfig {
    fn validate(&self) -> Result<(), TrainError> {
        Ok(SacConfig::validate(self)?)
    }
    fn networks(&self, s: AgentShapes) -> Option<Networks> {
        // The actor outputs a mean and a log-std per action entry.
        Some(actor_critic("sac", &self.learner.hidden, s, 2 * s.action_dim, self.critics))
    }
}

impl AgentConfig for DqnConfig {
    fn validate(&self) -> Result<(), TrainError> {
        Ok(DqnConfig::validate(self)?)
    }
    fn networks(&self, s: AgentShapes) -> Option<Networks> {
        Some(Networks {
            key: "dqn.learner.hidden".into(),
            hidden: self.learner.hidden.clone(),
            networks: vec![(s.observation_dim + s.goal_dim, s.action_dim, 1)],
        })
    }
}

/// DDPG with a critic ensemble, epsilon-Gaussian exploration (the reference's).
#[must_use]
pub fn ddpg() -> Agent {
    Agent::new(Algo::DDPG, Actions::Continuous, Strategy::EpsilonGaussian, |config: DdpgConfig, i| {
        Ok(Box::new(Ddpg::new(i.shapes, config, i.seed, i.device)?))
    })
}

/// Soft actor-critic, exploring through its own policy's std (scaled per subtask by adaptive exploration).
#[must_use]
pub fn sac() -> Agent {
    Agent::new(Algo::SAC, Actions::Continuous, Strategy::PolicyStd, |config: SacConfig, i| {
        Ok(Box::new(Sac::new(i.shapes, config, i.seed, i.device)?))
    })
}

/// Double DQN, epsilon-greedy exploration (the reference's).
#[must_use]
pub fn dqn() -> Agent {
    Agent::new(Algo::DQN, Actions::Discrete, Strategy::EpsilonGreedy, |config: DqnConfig, i| {
        Ok(Box::new(Dqn::new(i.shapes, config, i.seed, i.device)?))
    })
}

/// The agents Cairn ships, in the order `cairn` lists them: DQN, DDPG, SAC.
#[must_use]
pub fn shipped() -> Vec<Agent> {
    vec![dqn(), ddpg(), sac()]
}

/// The shipped agent named `algo`.
///
/// # Errors
/// [`TrainError::UnknownAlgorithm`] naming the shipped ones.
pub fn find(algo: &Algo) -> Result<Agent, TrainError> {
    shipped().into_iter().find(|a| a.algo() == algo).ok_or_else(|| TrainError::UnknownAlgorithm {
        name: algo.to_string(),
        known: shipped().iter().map(|a| a.algo().to_string()).collect::<Vec<_>>().join(", "),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_three_are_found_by_name_and_an_unknown_one_is_named() {
        assert_eq!(find(&Algo::DDPG).unwrap().exploration(), Strategy::EpsilonGaussian);
        assert_eq!(find(&Algo::SAC).unwrap().exploration(), Strategy::PolicyStd);
        assert_eq!(find(&Algo::DQN).unwrap().actions(), Actions::Discrete);
        let err = find(&"td3".parse().unwrap()).unwrap_err().to_string();
        assert!(err.contains("td3") && err.contains("dqn, ddpg, sac"), "{err}");
        let names: Vec<Algo> = shipped().iter().map(|agent| agent.algo().clone()).collect();
        assert_eq!(names, Algo::SHIPPED, "the names whose tables are kept are the shipped agents'");
    }

    #[test]
    fn a_table_is_checked_with_the_keys_named() {
        let agent = ddpg();
        agent.validate(agent.defaults()).unwrap();
        let mut table = agent.defaults().clone();
        table.insert("critic".into(), toml::Value::Integer(3));
        let err = agent.validate(&table).unwrap_err().to_string();
        assert!(err.contains("[ddpg]") && err.contains("critic"), "{err}");
        let mut table = agent.defaults().clone();
        table.insert("critics".into(), toml::Value::Integer(0));
        assert!(agent.validate(&table).unwrap_err().to_string().contains("ddpg.critics"));
    }

    #[test]
    fn the_networks_are_sized_from_the_table() {
        let shapes = AgentShapes { observation_dim: 10, goal_dim: 3, action_dim: 4 };
        let agent = sac();
        let networks = agent.networks(agent.defaults(), shapes).unwrap().unwrap();
        assert_eq!(networks.key, "sac.learner.hidden");
        assert_eq!(networks.networks, vec![(13, 8, 1), (17, 1, 2)]);
    }
}
