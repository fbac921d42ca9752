//! Profiles: named schedules kept as documented TOML files in the repository's `profiles/` directory.
//!
//! A profile has a `description`, a `[train]` table merged into every run's configuration, an `[epochs]` table
//! giving the epochs of each task, and an optional `[ablate]` table read by `cargo xtask ablate` (its default
//! matrix). The files of `profiles/` are compiled into the binary, so `--profile quick` works anywhere; a path to a
//! `.toml` file works too. A profile may name another in `extends = "fast"`: it is then that profile with its own
//! `[train]` keys, `[epochs]` lines and `[ablate]` table laid over it, and a task it does not list runs the task's own
//! budget for the profile it extends.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

use cairn_demo::Task;

use crate::{Agent, RunConfig, TrainConfig, TrainError};

/// The profiles shipped in `profiles/`, by name.
pub const BUILTIN: &[(&str, &str)] = &[
    ("smoke", include_str!("../../../profiles/smoke.toml")),
    ("quick", include_str!("../../../profiles/quick.toml")),
    ("paper", include_str!("../../../profiles/paper.toml")),
    ("fast", include_str!("../../../profiles/fast.toml")),
    ("faster", include_str!("../../../profiles/faster.toml")),
];

/// How deep `extends` may chain before it is taken for a cycle.
const MAX_EXTENDS: usize = 8;

/// A parsed profile.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Profile {
    /// What the profile is for.
    pub description: String,
    /// The profile this one is laid over (a built-in name or a `.toml` path), if any. After loading, its tables are
    /// already merged into this one's.
    #[serde(default)]
    pub extends: Option<String>,
    /// Overrides merged into every run's configuration.
    #[serde(default)]
    pub train: toml::Table,
    /// Epochs per task name.
    #[serde(default)]
    pub epochs: BTreeMap<String, usize>,
    /// The default matrix of `cargo xtask ablate` (not read by the trainer).
    #[serde(default)]
    pub ablate: toml::Table,
    #[serde(skip)]
    name: String,
    /// The names of the profiles this one extends, nearest first: where a task's own budget is looked up.
    #[serde(skip)]
    ancestors: Vec<String>,
}

impl Profile {
    /// A profile shipped with Cairn (`smoke`, `quick`, `paper`, `fast`, `faster`).
    ///
    /// # Errors
    /// [`TrainError::UnknownProfile`] for an unknown name.
    pub fn builtin(name: &str) -> Result<Self, TrainError> {
        Self::builtin_at(name, 0)
    }

    fn builtin_at(name: &str, depth: usize) -> Result<Self, TrainError> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).ok_or_else(|| TrainError::UnknownProfile {
            name: name.to_string(),
            known: BUILTIN.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "),
        })?;
        Self::parse(text, name, depth)
    }

    /// The names of the built-in profiles, in the order of `profiles/`'s documentation.
    #[must_use]
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(name, _)| *name).collect()
    }

    /// A profile by name or, if `spec` ends in `.toml`, from that file.
    ///
    /// # Errors
    /// An unknown name, an unreadable file or a malformed profile.
    pub fn load(spec: &str) -> Result<Self, TrainError> {
        Self::load_at(spec, 0)
    }

    fn load_at(spec: &str, depth: usize) -> Result<Self, TrainError> {
        if Path::new(spec).extension().is_some_and(|e| e == "toml") {
            let text = std::fs::read_to_string(spec).map_err(|e| TrainError::io(spec, e))?;
            Self::parse(&text, spec, depth)
        } else {
            Self::builtin_at(spec, depth)
        }
    }

    fn parse(text: &str, name: &str, depth: usize) -> Result<Self, TrainError> {
        let mut profile: Self =
            toml::from_str(text).map_err(|e| TrainError::malformed(format!("profile `{name}`"), e))?;
        profile.name = name.to_string();
        let Some(parent) = profile.extends.clone() else { return Ok(profile) };
        if depth >= MAX_EXTENDS {
            return Err(TrainError::malformed(
                format!("profile `{name}`"),
                format!("`extends` chains more than {MAX_EXTENDS} profiles deep (a cycle?)"),
            ));
        }
        // A relative path is the file's neighbour when this profile is a file itself.
        let parent = match Path::new(name).parent() {
            Some(dir) if name.ends_with(".toml") && parent.ends_with(".toml") && Path::new(&parent).is_relative() => {
                dir.join(&parent).to_string_lossy().into_owned()
            }
            _ => parent,
        };
        let base = Self::load_at(&parent, depth + 1)?;
        Ok(profile.laid_over(base))
    }

    /// This profile's tables laid over `base`'s: `[train]` key by key (nested tables merged), `[epochs]` line by
    /// line, `[ablate]` whole when this one has it.
    fn laid_over(mut self, base: Self) -> Self {
        let mut train = base.train;
        merge_tables(&mut train, std::mem::take(&mut self.train));
        self.train = train;
        let mut epochs = base.epochs;
        epochs.append(&mut self.epochs);
        self.epochs = epochs;
        if self.ablate.is_empty() {
            self.ablate = base.ablate;
        }
        self.ancestors = std::iter::once(base.name).chain(base.ancestors).collect();
        self
    }

    /// The profile's name (or path).
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Epochs of `task` in this profile.
    ///
    /// # Errors
    /// [`TrainError::NoEpochs`] when the profile does not list the task.
    pub fn epochs(&self, task: &str) -> Result<usize, TrainError> {
        self.epochs
            .get(task)
            .copied()
            .ok_or_else(|| TrainError::NoEpochs { profile: self.name.clone(), task: task.to_string() })
    }

    /// Epochs of a run of `task` under this profile: the profile's `[epochs]` line for it, else the task's own
    /// budget for a profile of this name ([`Task::with_epochs`]).
    ///
    /// # Errors
    /// [`TrainError::NoEpochs`] when neither gives one.
    pub fn epochs_for(&self, task: &Task) -> Result<usize, TrainError> {
        self.epochs(task.name())
            .or_else(|e| std::iter::once(&self.name).chain(&self.ancestors).find_map(|name| task.epochs(name)).ok_or(e))
    }

    /// This profile with `task`'s own budget for it ([`Task::with_epochs`]) added to its `[epochs]` table, where
    /// the table does not list the task: what `cairn train` resolves a run with, so that `--set run.epochs=N` and
    /// `--epochs` still override it.
    #[must_use]
    pub fn with_budget_of(mut self, task: &Task) -> Self {
        if let Ok(epochs) = self.epochs_for(task) {
            self.epochs.insert(task.name().to_string(), epochs);
        }
        self
    }
}

/// Lays `over` onto `base`, key by key: a table in both is merged the same way, anything else in `over` replaces.
fn merge_tables(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(below)), toml::Value::Table(above)) => merge_tables(below, above),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// Resolves a run's configuration: the paper's defaults for its algorithm (a shipped one) and variant, then the
/// profile, then a configuration file, then `--set` assignments, then `epochs`; and validates it.
///
/// # Errors
/// An algorithm Cairn does not ship (use [`resolve_for`] with its agent), unknown keys, values out of range, an
/// unreadable configuration file.
pub fn resolve(
    run: RunConfig,
    profile: &Profile,
    config_file: Option<&Path>,
    sets: &[String],
    epochs: Option<usize>,
) -> Result<TrainConfig, TrainError> {
    let agent = crate::agent::find(&run.algo)?;
    resolve_for(&agent, run, profile, config_file, sets, epochs)
}

/// Resolves the configuration of a run of `agent`, as [`resolve`] does for a shipped one: its defaults (its
/// exploration strategy and its table, `[name]`), then the profile, a configuration file, `--set` assignments and
/// `epochs`; and validates it.
///
/// # Errors
/// Unknown keys, values out of range (the agent's table's included), an unreadable configuration file.
pub fn resolve_for(
    agent: &Agent,
    mut run: RunConfig,
    profile: &Profile,
    config_file: Option<&Path>,
    sets: &[String],
    epochs: Option<usize>,
) -> Result<TrainConfig, TrainError> {
    run.profile = profile.name().to_string();
    run.epochs = match epochs {
        Some(e) => e,
        None => profile.epochs(&run.task)?,
    };
    // A profile may set every shipped algorithm's table; the run takes its own (a misspelt key stays, an error).
    let mut train = profile.train.clone();
    let others: Vec<_> = crate::agent::shipped().into_iter().filter(|a| a.algo() != agent.algo()).collect();
    train.retain(|key, _| !others.iter().any(|a| a.algo().name() == key));
    let mut config =
        TrainConfig::defaults_for(run, agent).merge(&train, &format!("profile `{}` [train]", profile.name()))?;
    if let Some(path) = config_file {
        let text = std::fs::read_to_string(path).map_err(|e| TrainError::io(path, e))?;
        let table: toml::Table =
            toml::from_str(&text).map_err(|e| TrainError::malformed(path.display().to_string(), e))?;
        config = config.merge(&table, &path.display().to_string())?;
    }
    for assignment in sets {
        config = config.set(assignment)?;
    }
    if let Some(e) = epochs {
        config.run.epochs = e;
    }
    config.validate_for(agent)?;
    Ok(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_profile_parses_and_covers_the_papers_tasks() {
        for (name, _) in BUILTIN {
            let p = Profile::builtin(name).unwrap();
            for task in ["door-key-15", "door-key-25", "door-key-35"] {
                p.epochs(task).unwrap();
            }
        }
        let paper = Profile::builtin("paper").unwrap();
        assert_eq!(paper.epochs("door-key-15").unwrap(), 31);
        assert_eq!(paper.epochs("door-key-35").unwrap(), 71);
        assert_eq!(Profile::builtin("fast").unwrap().epochs("chest-push").unwrap(), 20);
        assert!(Profile::builtin("fastest").unwrap_err().to_string().contains("smoke, quick, paper, fast, faster"));
    }

    #[test]
    fn a_profile_that_extends_another_is_that_one_with_its_own_keys_laid_over() {
        let fast = Profile::builtin("fast").unwrap();
        let faster = Profile::builtin("faster").unwrap();
        assert_eq!(faster.extends.as_deref(), Some("fast"));
        assert_eq!(faster.epochs, fast.epochs, "the budgets are fast's");
        assert_eq!(faster.ablate, fast.ablate);
        let train = |p: &Profile, section: &str, key: &str| p.train[section][key].clone();
        assert_eq!(train(&faster, "schedule", "updates_per_episode"), train(&fast, "schedule", "updates_per_episode"));
        assert_eq!(train(&faster, "her", "capacity"), train(&fast, "her", "capacity"));
        let width = toml::Value::Array(vec![toml::Value::Integer(128); 3]);
        assert_eq!(faster.train["ddpg"]["learner"]["hidden"], width);
        assert_eq!(faster.train["sac"]["learner"]["hidden"], width);
        // A task's own budget for the extended profile serves the one that extends it.
        let own = Task::single_goal("my-reach", || Box::new(cairn_env::envs::PointReach::new())).with_epochs("fast", 7);
        assert_eq!(faster.epochs_for(&own).unwrap(), 7);
        // And it resolves to a run of the narrower networks under fast's schedule.
        let run = RunConfig::new("chest-push", crate::Algo::DDPG, crate::Variant::Ad, 11, "");
        let config = resolve(run, &faster, None, &[], None).unwrap();
        assert_eq!(config.run.profile, "faster");
        assert_eq!(config.run.epochs, 20);
    }

    #[test]
    fn a_file_profile_overrides_the_one_it_extends_and_a_cycle_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("mine.toml");
        std::fs::write(
            &path,
            "description = \"mine\"\nextends = \"fast\"\n[train]\nschedule.updates_per_episode = 4\n\
             [epochs]\nchest-push = 3\n",
        )
        .unwrap();
        let mine = Profile::load(path.to_str().unwrap()).unwrap();
        assert_eq!(mine.epochs("chest-push").unwrap(), 3);
        assert_eq!(mine.epochs("block-stack").unwrap(), 120, "the others are fast's");
        assert_eq!(mine.train["schedule"]["updates_per_episode"], toml::Value::Integer(4));
        assert_eq!(mine.train["schedule"]["cycles_per_epoch"], toml::Value::Integer(20));
        let cycle = dir.path().join("cycle.toml");
        std::fs::write(&cycle, format!("description = \"c\"\nextends = {:?}\n", cycle.to_str().unwrap())).unwrap();
        let err = Profile::load(cycle.to_str().unwrap()).unwrap_err().to_string();
        assert!(err.contains("cycle"), "{err}");
        // A file extending a file by a relative path: the path is the first file's neighbour.
        std::fs::write(dir.path().join("child.toml"), "description = \"child\"\nextends = \"mine.toml\"\n").unwrap();
        let child = Profile::load(dir.path().join("child.toml").to_str().unwrap()).unwrap();
        assert_eq!(child.epochs("chest-push").unwrap(), 3);
        let unknown = dir.path().join("unknown.toml");
        std::fs::write(&unknown, "description = \"u\"\nextends = \"fastest\"\n").unwrap();
        assert!(
            Profile::load(unknown.to_str().unwrap()).unwrap_err().to_string().contains("unknown profile `fastest`")
        );
    }

    #[test]
    fn a_tasks_own_budget_is_used_where_the_profile_lists_none_and_a_profile_line_wins() {
        let fast = Profile::builtin("fast").unwrap();
        let own = |name: &str| {
            Task::single_goal(name, || Box::new(cairn_env::envs::PointReach::new()))
                .with_epochs("fast", 7)
                .with_epochs("paper", 9)
        };
        assert_eq!(fast.epochs_for(&own("my-reach")).unwrap(), 7);
        assert_eq!(Profile::builtin("paper").unwrap().epochs_for(&own("my-reach")).unwrap(), 9);
        assert_eq!(fast.epochs_for(&own("chest-push")).unwrap(), 20, "the profile's line wins");
        let err = Profile::builtin("quick").unwrap().epochs_for(&own("my-reach")).unwrap_err();
        assert!(
            matches!(err, TrainError::NoEpochs { ref profile, ref task } if profile == "quick" && task == "my-reach")
        );
        // Resolving through the profile with the task's budget: the budget is the base, `--set` and `--epochs`
        // override it.
        let profile = Profile::builtin("fast").unwrap().with_budget_of(&own("my-reach"));
        let run = || RunConfig::new("my-reach", crate::Algo::DDPG, crate::Variant::Ad, 11, "");
        assert_eq!(resolve(run(), &profile, None, &[], None).unwrap().run.epochs, 7);
        assert_eq!(resolve(run(), &profile, None, &["run.epochs=3".into()], None).unwrap().run.epochs, 3);
        assert_eq!(resolve(run(), &profile, None, &["run.epochs=3".into()], Some(4)).unwrap().run.epochs, 4);
        assert!(resolve(run(), &Profile::builtin("fast").unwrap(), None, &[], None).is_err());
    }
}
