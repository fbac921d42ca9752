//! The run configuration: one documented struct per concern, defaults from the paper's code, resolved in layers.
//!
//! Resolution order, later layers winning: the defaults below (the paper's), the algorithm's and variant's
//! defaults, the profile's `[train]` table, a `--config` file, `--set key=value` pairs, and `--epochs`. Unknown keys
//! are errors naming the key; ranges are checked before any work starts.

use std::collections::BTreeMap;

use cairn_demo::DemonstratorConfig;
use cairn_explore::ExplorationConfig;
use cairn_her::HerConfig;
use serde::{Deserialize, Serialize};

use crate::actions::Actions;
use crate::agent::{self, Agent};
use crate::algo::{Algo, SECTIONS};
use crate::exploration::OwnExploration;
use crate::{DemonstrationsConfig, TrainError};

/// Which of the paper's ideas a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Variant {
    /// The final goal only, fixed exploration.
    Vanilla,
    /// Abstract demonstrations (eta 0.75).
    Ad,
    /// Abstract demonstrations and adaptive exploration.
    Adae,
    /// Adaptive exploration alone (not in the paper; a cheap extra ablation).
    Ae,
    /// Motion-level demonstrations alone: recorded successful episodes replayed as a share of every batch, with a
    /// behaviour-cloning term on the actor (Nair et al. 2018; the paper's second future work). `[demonstrations]`.
    Mo,
    /// Abstract demonstrations (as `ad`) and motion-level demonstrations (as `mo`).
    Admo,
}

impl Variant {
    /// Every variant.
    pub const ALL: [Self; 6] = [Self::Vanilla, Self::Ad, Self::Adae, Self::Ae, Self::Mo, Self::Admo];

    /// The name used on the command line and in run names.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Vanilla => "vanilla",
            Self::Ad => "ad",
            Self::Adae => "adae",
            Self::Ae => "ae",
            Self::Mo => "mo",
            Self::Admo => "admo",
        }
    }

    /// Whether episodes are demonstrated (abstract demonstrations: the subgoals in order).
    #[must_use]
    pub fn demonstrates(self) -> bool {
        matches!(self, Self::Ad | Self::Adae | Self::Admo)
    }

    /// Whether recorded episodes are replayed and cloned (motion-level demonstrations, `[demonstrations]`).
    #[must_use]
    pub fn replays_demonstrations(self) -> bool {
        matches!(self, Self::Mo | Self::Admo)
    }

    /// Whether exploration adapts per subtask.
    #[must_use]
    pub fn adapts(self) -> bool {
        matches!(self, Self::Adae | Self::Ae)
    }
}

impl std::str::FromStr for Variant {
    type Err = TrainError;
    fn from_str(s: &str) -> Result<Self, TrainError> {
        Self::ALL.into_iter().find(|v| v.name() == s).ok_or_else(|| TrainError::UnknownVariant { name: s.to_string() })
    }
}

/// What is run: task, algorithm, variant, seed and length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// Task name (`cairn tasks` lists them).
    pub task: String,
    /// Learning algorithm.
    pub algo: Algo,
    /// Paper variant.
    pub variant: Variant,
    /// Seed of every random number in the run (the reference's seeds are 11, 22, 33, ...).
    pub seed: u64,
    /// The profile the schedule came from (`smoke`, `quick`, `paper`, or a file).
    pub profile: String,
    /// Epochs to train.
    pub epochs: usize,
    /// A decomposition file to use instead of the task's own (`None`: the task's).
    #[serde(default)]
    pub decomposition: Option<String>,
}

impl RunConfig {
    /// A run of `task` with `algo`, `variant`, `seed` and the schedule of the profile named `profile`; the epochs
    /// (0: the profile's for the task) and the decomposition (the task's own) are left to [`resolve`](crate::resolve)
    /// and [`RunConfig::with_decomposition`].
    #[must_use]
    pub fn new(task: impl Into<String>, algo: Algo, variant: Variant, seed: u64, profile: impl Into<String>) -> Self {
        Self { task: task.into(), algo, variant, seed, profile: profile.into(), epochs: 0, decomposition: None }
    }

    /// The same run with a decomposition file to use instead of the task's own.
    #[must_use]
    pub fn with_decomposition(mut self, path: impl Into<String>) -> Self {
        self.decomposition = Some(path.into());
        self
    }
}

/// The most test episodes of one test (`schedule.test_episodes`, `schedule.final_test_episodes`): each runs in
/// an env of its own, so the bound keeps a typo from allocating thousands of simulators.
pub const MAX_TEST_EPISODES: usize = 10_000;

/// The most epochs, cycles an epoch or updates an episode a run may ask for.
const MAX_COUNT: usize = 1_000_000;
/// The largest update batch (its transitions are sampled into memory at once).
const MAX_BATCH: usize = 1 << 20;
/// The most episodes a cycle may run side by side (each in an env of its own).
const MAX_LOCKSTEP: usize = 10_000;

/// The schedule of one epoch. Defaults: the reference's (50 cycles of 16 episodes, 40 updates per episode).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScheduleConfig {
    /// Cycles per epoch (reference: 50). A cycle's size is `demonstrator.episodes_per_cycle` (16).
    pub cycles_per_epoch: usize,
    /// Updates per training episode (reference: 40), done after each group of `lockstep` episodes.
    pub updates_per_episode: usize,
    /// Training episodes run side by side, with one batched forward pass per step; the updates of a group follow
    /// it. 16 (the default, a whole cycle) acts in batches of 16; 1 is the reference's order, where every episode
    /// is followed by its own 40 updates, so each episode sees a policy updated after the one before. Must divide
    /// `demonstrator.episodes_per_cycle`.
    pub lockstep: usize,
    /// Transitions per update batch (reference: 128).
    pub batch_size: usize,
    /// Transitions stored before updates start (reference: 128).
    pub warmup_transitions: usize,
    /// Test episodes per subgoal and mode after every epoch (reference: 30).
    pub test_episodes: usize,
    /// Test episodes of the final evaluation: the last policy on the final goal, direct and chained, once the
    /// run's last epoch is done, from a random stream of its own (`summary.json`'s `final_evaluation`). Not in the
    /// paper, whose curves end at an epoch's 30 episodes; 100 gives a 95 % interval of about +-0.06 at 0.9
    /// instead of +-0.11. 0: none.
    pub final_test_episodes: usize,
    /// A test episode succeeds when its goal holds on at least this many steps (reference: 3); in an env that
    /// terminates on its goal, reaching it once suffices.
    pub success_hold_steps: usize,
    /// Stop the run once this many epoch tests running have reached `early_stop_success` on the final goal, then
    /// make its final evaluation: the run is finished with fewer epochs than planned, and `summary.json` says
    /// `stopped_early`. 0 (the default, the paper's: every planned epoch runs) never stops early. Issues 40 to 42
    /// use 5, to spend the compute where the curve still moves.
    pub early_stop_tests: usize,
    /// The final-goal test success that counts towards `early_stop_tests` (default 0.9, the threshold of the
    /// results' "time to 0.9"; compared as the test's f32 rate, so 27 of 30 reaches 0.9). 0 to 1.
    pub early_stop_success: f64,
}

impl Default for ScheduleConfig {
    fn default() -> Self {
        Self {
            cycles_per_epoch: 50,
            updates_per_episode: 40,
            lockstep: 16,
            batch_size: 128,
            warmup_transitions: 128,
            test_episodes: 30,
            final_test_episodes: 100,
            success_hold_steps: 3,
            early_stop_tests: 0,
            early_stop_success: 0.9,
        }
    }
}

/// Where the learner's tensors live.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearnerSection {
    /// The burn backend: `flex` (the default: burn-flex, the pure-Rust CPU backend with AVX-512 kernels), or
    /// `ndarray` (when `cairn-agents` is built with its `ndarray` feature). Not the paper's choice: it ran PyTorch.
    pub backend: String,
}

impl Default for LearnerSection {
    fn default() -> Self {
        Self { backend: "flex".into() }
    }
}

/// Everything a run needs, fully resolved; written to the run directory as `config.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// What is run.
    pub run: RunConfig,
    /// The epoch schedule.
    #[serde(default)]
    pub schedule: ScheduleConfig,
    /// Hindsight replay (reference: future, k = 4, a window of the last 200 000 transitions).
    #[serde(default)]
    pub her: HerConfig,
    /// Abstract demonstrations (reference: eta 0.75 of 16 episodes); eta is 0 for variants without demonstrations.
    #[serde(default)]
    pub demonstrator: DemonstratorConfig,
    /// Motion-level demonstrations (variants `mo` and `admo`; left out of `config.toml` at its defaults).
    #[serde(default, skip_serializing_if = "DemonstrationsConfig::is_default")]
    pub demonstrations: DemonstrationsConfig,
    /// Exploration (the strategy follows the algorithm; adaptive follows the variant).
    #[serde(default)]
    pub exploration: ExplorationConfig,
    /// The learner's backend.
    #[serde(default)]
    pub learner: LearnerSection,
    /// The agents' own tables by name (`[ddpg]`, `[sac]`, `[dqn]`, a user's `[my-learner]`, and a user's own
    /// exploration's, `[my-exploration]`): the run's algorithm reads its own, with every key at its agent's
    /// default unless set. Configurations written before agents were values hold the three shipped tables; the
    /// ones that are not the run's are kept and unused.
    #[serde(flatten)]
    pub agents: BTreeMap<String, toml::Value>,
}

impl TrainConfig {
    /// The paper's configuration of a run of a shipped algorithm, before any profile or override: as
    /// [`TrainConfig::defaults_for`] with the shipped agent of `run.algo`. A run of another algorithm gets no
    /// agent table and the default continuous exploration here; use [`TrainConfig::defaults_for`] with its agent.
    #[must_use]
    pub fn defaults(run: RunConfig) -> Self {
        match agent::find(&run.algo) {
            Ok(agent) => Self::defaults_for(run, &agent),
            Err(_) => Self::bare(run, ExplorationConfig::default().strategy),
        }
    }

    /// The paper's configuration of a run of `agent`, before any profile or override: its exploration strategy,
    /// its table's defaults, the demonstrator and adaptive exploration as the variant says.
    #[must_use]
    pub fn defaults_for(run: RunConfig, agent: &Agent) -> Self {
        let mut config = Self::bare(run, agent.exploration());
        config.agents.insert(agent.algo().to_string(), toml::Value::Table(agent.defaults().clone()));
        if let Some(own) = agent.own_exploration() {
            config.agents.insert(own.name().to_string(), toml::Value::Table(own.defaults().clone()));
        }
        config
    }

    fn bare(run: RunConfig, strategy: cairn_explore::Strategy) -> Self {
        let demonstrator = DemonstratorConfig {
            eta: if run.variant.demonstrates() { DemonstratorConfig::default().eta } else { 0.0 },
            ..DemonstratorConfig::default()
        };
        let exploration =
            ExplorationConfig { strategy, adaptive: run.variant.adapts(), ..ExplorationConfig::default() };
        Self {
            run,
            schedule: ScheduleConfig::default(),
            her: HerConfig::default(),
            demonstrator,
            demonstrations: DemonstrationsConfig::default(),
            exploration,
            learner: LearnerSection::default(),
            agents: BTreeMap::new(),
        }
    }

    /// The run's agent's table (empty when the configuration has none: every key at its default).
    #[must_use]
    pub fn agent_table(&self) -> toml::Table {
        self.table(self.run.algo.name())
    }

    /// The table `[name]` of an agent or of an agent's own exploration (empty when the configuration has none).
    #[must_use]
    pub fn table(&self, name: &str) -> toml::Table {
        match self.agents.get(name) {
            Some(toml::Value::Table(table)) => table.clone(),
            _ => toml::Table::new(),
        }
    }

    /// The run's name: `task__algo__variant__seed`.
    #[must_use]
    pub fn run_name(&self) -> String {
        cairn_run_dir::RunName::new(&self.run.task, self.run.algo.name(), self.run.variant.name(), self.run.seed)
            .to_string()
    }

    /// Applies a TOML table of overrides (profile `[train]`, a `--config` file): keys present replace the current
    /// values, tables merge.
    ///
    /// # Errors
    /// [`TrainError::UnknownKey`] or [`TrainError::Malformed`] (a value of the wrong type), naming the key.
    pub fn merge(self, overrides: &toml::Table, source: &str) -> Result<Self, TrainError> {
        let mut base = toml::Table::try_from(&self).map_err(|e| TrainError::malformed(source, e))?;
        merge_tables(&mut base, overrides, "", source)?;
        toml::Value::Table(base).try_into().map_err(|e| TrainError::malformed(source, e))
    }

    /// Applies one `key=value` override; `key` is dotted (`schedule.batch_size`), `value` is TOML (`256`, `true`,
    /// `"text"`, `[64, 64]`) or a bare string.
    ///
    /// # Errors
    /// [`TrainError::Malformed`] for a malformed pair, [`TrainError::UnknownKey`] for an unknown key.
    pub fn set(self, assignment: &str) -> Result<Self, TrainError> {
        let (key, value) = assignment
            .split_once('=')
            .ok_or_else(|| TrainError::malformed(format!("--set {assignment}"), "not of the form key=value"))?;
        let key = key.trim();
        let value = value.trim();
        let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut table = toml::Table::new();
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts
            .pop()
            .filter(|k| !k.is_empty())
            .ok_or_else(|| TrainError::malformed(format!("--set {assignment}"), "an empty key"))?;
        let mut leaf = toml::Table::new();
        leaf.insert(last.to_string(), parsed);
        let nested = parts.into_iter().rev().fold(leaf, |inner, part| {
            let mut outer = toml::Table::new();
            outer.insert(part.to_string(), toml::Value::Table(inner));
            outer
        });
        table.extend(nested);
        self.merge(&table, &format!("--set {key}"))
    }

    /// Checks every range and combination before any work starts, for the shipped agent of `run.algo`.
    ///
    /// # Errors
    /// [`TrainError::UnknownAlgorithm`] for another algorithm (use [`TrainConfig::validate_for`]), and as
    /// [`TrainConfig::validate_for`].
    pub fn validate(&self) -> Result<(), TrainError> {
        self.validate_for(&agent::find(&self.run.algo)?)
    }

    /// Checks every range and combination before any work starts, for a run of `agent`.
    ///
    /// # Errors
    /// [`TrainError::OutOfRange`] (and the other configuration variants) naming the key and the allowed range.
    pub fn validate_for(&self, agent: &Agent) -> Result<(), TrainError> {
        let bad = |key: &str, value: String, allowed: &str| Err(TrainError::out_of_range(key, value, allowed));
        let s = &self.schedule;
        let counts = [
            ("run.epochs", self.run.epochs, 1, MAX_COUNT),
            ("schedule.cycles_per_epoch", s.cycles_per_epoch, 1, MAX_COUNT),
            ("schedule.updates_per_episode", s.updates_per_episode, 0, MAX_COUNT),
            ("schedule.batch_size", s.batch_size, 1, MAX_BATCH),
            ("demonstrator.episodes_per_cycle", self.demonstrator.episodes_per_cycle, 1, MAX_LOCKSTEP),
        ];
        for (key, value, low, high) in counts {
            if !(low..=high).contains(&value) {
                return bad(key, value.to_string(), &format!("{low} to {high}"));
            }
        }
        let per_cycle = self.demonstrator.episodes_per_cycle;
        if s.lockstep == 0 || !per_cycle.is_multiple_of(s.lockstep) {
            return bad(
                "schedule.lockstep",
                s.lockstep.to_string(),
                &format!("a divisor of demonstrator.episodes_per_cycle ({per_cycle})"),
            );
        }
        if s.test_episodes == 0 || s.test_episodes > MAX_TEST_EPISODES {
            return bad("schedule.test_episodes", s.test_episodes.to_string(), &format!("1 to {MAX_TEST_EPISODES}"));
        }
        if s.final_test_episodes > MAX_TEST_EPISODES {
            return bad(
                "schedule.final_test_episodes",
                s.final_test_episodes.to_string(),
                &format!("0 (none) to {MAX_TEST_EPISODES}"),
            );
        }
        if s.success_hold_steps == 0 {
            return bad("schedule.success_hold_steps", "0".into(), ">= 1");
        }
        if s.early_stop_tests > MAX_COUNT {
            return bad(
                "schedule.early_stop_tests",
                s.early_stop_tests.to_string(),
                &format!("0 (never) to {MAX_COUNT}"),
            );
        }
        if !(0.0..=1.0).contains(&s.early_stop_success) {
            return bad("schedule.early_stop_success", s.early_stop_success.to_string(), "0 to 1");
        }
        if s.warmup_transitions < s.batch_size {
            return bad(
                "schedule.warmup_transitions",
                s.warmup_transitions.to_string(),
                "at least schedule.batch_size",
            );
        }
        self.her.validate()?;
        self.demonstrator.validate()?;
        self.demonstrations.validate()?;
        self.exploration.validate()?;
        if !self.run.variant.demonstrates() && self.demonstrator.eta != 0.0 {
            return bad(
                "demonstrator.eta",
                self.demonstrator.eta.to_string(),
                &format!("0 for variant `{}`, which demonstrates nothing", self.run.variant.name()),
            );
        }
        if self.exploration.adaptive != self.run.variant.adapts() {
            return bad(
                "exploration.adaptive",
                self.exploration.adaptive.to_string(),
                &format!("{} for variant `{}`", self.run.variant.adapts(), self.run.variant.name()),
            );
        }
        if agent.algo() != &self.run.algo {
            return Err(TrainError::AgentMismatch {
                configured: self.run.algo.to_string(),
                agent: agent.algo().to_string(),
            });
        }
        let discrete = agent.actions() == Actions::Discrete;
        self.check_demonstrations(discrete)?;
        if self.exploration.strategy.is_discrete() != discrete {
            return bad(
                "exploration.strategy",
                format!("`{}`", self.exploration.strategy.name()),
                &format!("a {} strategy for `{}`", agent.actions(), self.run.algo),
            );
        }
        if let Some(own) = agent.own_exploration()
            && own.name() == agent.algo().name()
        {
            return Err(TrainError::InvalidTableName {
                name: own.name().to_string(),
                why: "it is the table of the agent that explores with it".into(),
            });
        }
        self.check_agent_tables(agent)?;
        agent.validate(&self.agent_table())?;
        if let Some(own) = agent.own_exploration() {
            own.validate(&self.table(own.name()))?;
        }
        if let Err(cairn_agents::AgentError::Config { allowed, .. }) = cairn_agents::device(&self.learner.backend) {
            return bad("learner.backend", format!("\"{}\"", self.learner.backend), &allowed);
        }
        Ok(())
    }

    /// Motion-level demonstrations only for the variants that replay them, and for a continuous learner (the
    /// cloning term pulls a continuous actor towards the demonstrated actions).
    fn check_demonstrations(&self, discrete: bool) -> Result<(), TrainError> {
        let variant = self.run.variant;
        if !variant.replays_demonstrations() && !self.demonstrations.is_default() {
            return Err(TrainError::out_of_range(
                "demonstrations",
                "a table set apart from its defaults",
                format!("only for variants `mo` and `admo` (the run's is `{}`)", variant.name()),
            ));
        }
        if variant.replays_demonstrations() && discrete {
            return Err(TrainError::out_of_range(
                "run.variant",
                format!("`{}`", variant.name()),
                format!(
                    "a variant without motion-level demonstrations for `{}`, which learns discrete actions (they need ddpg or sac)",
                    self.run.algo
                ),
            ));
        }
        if variant.replays_demonstrations() && self.schedule.batch_size < 2 {
            return Err(TrainError::out_of_range(
                "schedule.batch_size",
                self.schedule.batch_size,
                "at least 2 with motion-level demonstrations (a row of the agent's and one of theirs)",
            ));
        }
        Ok(())
    }

    /// Every agent table is a table, and the run's algorithm's, its own exploration's, or a shipped agent's
    /// (which configurations written before agents were values hold).
    fn check_agent_tables(&self, agent: &Agent) -> Result<(), TrainError> {
        let shipped = agent::shipped();
        let own = agent.own_exploration().map(OwnExploration::name);
        for (name, value) in &self.agents {
            let known = name == self.run.algo.name()
                || own == Some(name.as_str())
                || shipped.iter().any(|a| a.algo().name() == name);
            if !known {
                let own = own.map_or_else(String::new, |own| format!(", and its exploration's, `[{own}]`"));
                return Err(TrainError::UnknownKey {
                    origin: "configuration".into(),
                    key: name.clone(),
                    hint: format!(
                        " (the sections are {}, the table of the run's algorithm, `[{}]`{own})",
                        SECTIONS.join(", "),
                        self.run.algo
                    ),
                });
            }
            if !value.is_table() {
                return Err(TrainError::out_of_range(name, value, format!("a table, the settings of `{name}`")));
            }
        }
        Ok(())
    }

    /// The configuration as TOML text.
    ///
    /// # Errors
    /// Never for a valid configuration; serialisation errors otherwise.
    pub fn to_toml(&self) -> Result<String, TrainError> {
        toml::to_string(self).map_err(|e| TrainError::malformed("configuration", e))
    }

    /// Parses a resolved configuration (a run directory's `config.toml`).
    ///
    /// # Errors
    /// [`TrainError::Malformed`] for malformed text or unknown keys.
    pub fn from_toml(text: &str) -> Result<Self, TrainError> {
        toml::from_str(text).map_err(|e| TrainError::malformed("config.toml", e))
    }
}

fn merge_tables(base: &mut toml::Table, overrides: &toml::Table, prefix: &str, source: &str) -> Result<(), TrainError> {
    for (key, value) in overrides {
        let path = if prefix.is_empty() { key.clone() } else { format!("{prefix}.{key}") };
        match (base.get_mut(key), value) {
            (Some(toml::Value::Table(inner)), toml::Value::Table(over)) => merge_tables(inner, over, &path, source)?,
            (Some(slot), _) => *slot = value.clone(),
            // Optional keys absent from the serialised defaults, and an agent's keys, which its own table type
            // checks once the configuration is validated (`Agent::validate`), naming them.
            (None, _) if is_optional_key(&path) || is_agent_key(&path) => {
                base.insert(key.clone(), value.clone());
            }
            (None, _) => {
                return Err(TrainError::UnknownKey { origin: source.to_string(), key: path, hint: String::new() });
            }
        }
    }
    Ok(())
}

fn is_optional_key(path: &str) -> bool {
    // `[demonstrations]` is left out of `config.toml` at its defaults, and `from` whenever it is unset.
    matches!(path, "run.decomposition" | "demonstrations" | "demonstrations.from")
}

/// A key inside an agent's table (the first part of the path is no fixed section).
fn is_agent_key(path: &str) -> bool {
    path.split_once('.').is_some_and(|(section, _)| !SECTIONS.contains(&section))
}

/// The resolved configuration of the run in `dir` (its `config.toml`): how a caller learns which task to hand
/// [`Trainer::resume`](crate::Trainer::resume) or [`Trainer::open`](crate::Trainer::open).
///
/// # Errors
/// [`TrainError::Resume`] ([`Refusal::Config`](cairn_run_dir::Refusal::Config)) when `dir` has no readable or valid
/// `config.toml`.
pub fn read_config(dir: &std::path::Path) -> Result<TrainConfig, TrainError> {
    let refuse = |detail: String| TrainError::refused(dir, cairn_run_dir::Refusal::Config { detail });
    let text =
        std::fs::read_to_string(dir.join(cairn_run_dir::CONFIG)).map_err(|e| refuse(format!("config.toml: {e}")))?;
    TrainConfig::from_toml(&text).map_err(|e| refuse(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run() -> RunConfig {
        RunConfig {
            task: "door-key-15".into(),
            algo: Algo::DQN,
            variant: Variant::Ad,
            seed: 11,
            profile: "paper".into(),
            epochs: 3,
            decomposition: None,
        }
    }

    #[test]
    fn defaults_are_the_papers_and_valid() {
        let c = TrainConfig::defaults(run());
        c.validate().unwrap();
        assert_eq!(c.schedule.cycles_per_epoch, 50);
        assert_eq!(c.demonstrator.eta, 0.75);
        assert_eq!(c.exploration.strategy, cairn_explore::Strategy::EpsilonGreedy);
        assert_eq!(c.run_name(), "door-key-15__dqn__ad__11");
        let vanilla = TrainConfig::defaults(RunConfig { variant: Variant::Vanilla, ..run() });
        assert_eq!(vanilla.demonstrator.eta, 0.0);
    }

    #[test]
    fn set_overrides_and_names_unknown_keys() {
        let c = TrainConfig::defaults(run()).set("schedule.batch_size=256").unwrap();
        assert_eq!(c.schedule.batch_size, 256);
        let c = c.set("dqn.learner.hidden = [32, 32]").unwrap();
        assert_eq!(c.agent_table()["learner"]["hidden"], toml::Value::try_from(vec![32, 32]).unwrap());
        let err =
            TrainConfig::defaults(run()).set("dqn.learner.hiden = [32]").unwrap().validate().unwrap_err().to_string();
        assert!(err.contains("[dqn]") && err.contains("hiden"), "{err}");
        let err = TrainConfig::defaults(run()).set("schedule.batchsize=3").unwrap_err().to_string();
        assert!(err.contains("schedule.batchsize"), "{err}");
        assert!(TrainConfig::defaults(run()).set("no equals sign").is_err());
        let err = TrainConfig::defaults(run()).set("schedule.batch_size=\"many\"").unwrap_err().to_string();
        assert!(err.contains("batch_size") || err.contains("integer"), "{err}");
    }

    #[test]
    fn out_of_range_values_name_the_key() {
        for (assignment, key) in [
            ("demonstrator.eta=1.5", "eta"),
            ("schedule.batch_size=0", "schedule.batch_size"),
            ("dqn.learner.learning_rate=-0.1", "dqn.learner.learning_rate"),
            ("run.epochs=0", "run.epochs"),
        ] {
            let err = TrainConfig::defaults(run()).set(assignment).unwrap().validate().unwrap_err().to_string();
            assert!(err.contains(key), "{assignment}: {err}");
        }
        let vanilla = TrainConfig::defaults(RunConfig { variant: Variant::Vanilla, ..run() });
        let err = vanilla.set("demonstrator.eta=0.5").unwrap().validate().unwrap_err().to_string();
        assert!(err.contains("demonstrator.eta"), "{err}");
    }

    #[test]
    fn the_backend_is_flex_by_default_and_an_unknown_one_is_named() {
        assert_eq!(TrainConfig::defaults(run()).learner.backend, "flex");
        let err = TrainConfig::defaults(run()).set("learner.backend=cuda").unwrap().validate().unwrap_err().to_string();
        assert!(err.contains("learner.backend") && err.contains("cuda"), "{err}");
    }

    #[test]
    fn errors_are_typed_and_an_io_error_keeps_its_source() {
        let err = TrainConfig::defaults(run()).set("schedule.bogus=1").unwrap_err();
        assert!(matches!(&err, TrainError::UnknownKey { key, .. } if key == "schedule.bogus"), "{err}");
        let err = TrainConfig::defaults(run()).set("schedule.batch_size=0").unwrap().validate().unwrap_err();
        assert!(matches!(&err, TrainError::OutOfRange { key, .. } if key == "schedule.batch_size"), "{err}");
        let err = TrainConfig::defaults(run()).set("no pair").unwrap_err();
        assert!(matches!(err, TrainError::Malformed { .. }), "{err}");
        assert!(matches!("Vanilla".parse::<Variant>(), Err(TrainError::UnknownVariant { .. })));
        assert!(matches!("DDPG".parse::<Algo>(), Err(TrainError::InvalidAlgorithmName { .. })));
        let missing = std::path::Path::new("/nonexistent/profile.toml");
        let err = crate::Profile::load(missing.to_str().unwrap()).unwrap_err();
        let TrainError::Io { path, source } = &err else { panic!("{err}") };
        assert_eq!((path.as_path(), source.kind()), (missing, std::io::ErrorKind::NotFound));
        assert!(std::error::Error::source(&err).is_some());
    }

    #[test]
    fn toml_round_trip() {
        let c = TrainConfig::defaults(run()).set("run.decomposition=\"my.toml\"").unwrap();
        assert_eq!(TrainConfig::from_toml(&c.to_toml().unwrap()).unwrap(), c);
        assert!(TrainConfig::from_toml("[run]\ntask = 1").is_err());
    }
}
