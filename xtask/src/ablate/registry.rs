//! The shipped tasks and the algorithms each pairs with, as the `cairn` binary's catalogue says (`cairn tasks
//! --json`): the one list of them. The ablation keeps none of its own, so a task or an algorithm added to the
//! catalogue or to `cairn_train::agent` is in the matrix with no edit here.

use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde::Deserialize;

use super::matrix::{Algo, TaskName};

/// One task of `cairn tasks --json` (the fields the ablation reads).
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
struct Entry {
    name: String,
    algorithms: Vec<String>,
    #[serde(default)]
    paper: bool,
    /// The action space in words (`discrete(3)`, `box(4)`).
    #[serde(default)]
    action: String,
    /// Whether the task has a scripted solver (the source of motion-level demonstrations).
    #[serde(default)]
    scripted: bool,
}

/// The catalogue: every shipped task with its algorithms.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Registry {
    tasks: Vec<Entry>,
}

impl Registry {
    /// Asks the `cairn` binary at `cairn` (`cairn tasks --json`).
    ///
    /// # Errors
    /// When the binary does not run, fails, or prints something else than the catalogue.
    pub fn load(cairn: &Path) -> Result<Self> {
        let output = Command::new(cairn)
            .args(["tasks", "--json"])
            .output()
            .with_context(|| format!("could not run `{} tasks --json`", cairn.display()))?;
        if !output.status.success() {
            bail!(
                "`{} tasks --json` failed ({}): {}",
                cairn.display(),
                output.status,
                String::from_utf8_lossy(&output.stderr).trim()
            );
        }
        Self::from_json(&String::from_utf8_lossy(&output.stdout))
            .with_context(|| format!("reading the output of `{} tasks --json`", cairn.display()))
    }

    /// Parses the output of `cairn tasks --json`.
    ///
    /// # Errors
    /// Text that is not a JSON list of tasks with `name` and `algorithms`.
    pub fn from_json(text: &str) -> Result<Self> {
        let tasks: Vec<Entry> = serde_json::from_str(text).context("not a JSON list of tasks")?;
        if tasks.is_empty() {
            bail!("the catalogue lists no task");
        }
        Ok(Self { tasks })
    }

    /// The tasks of the paper's ablation, in the catalogue's order: the default matrix.
    #[must_use]
    pub fn paper_tasks(&self) -> Vec<TaskName> {
        self.tasks.iter().filter(|t| t.paper).map(|t| TaskName(t.name.clone())).collect()
    }

    /// Every algorithm a paper task pairs with, in the order first met (DQN, DDPG, SAC): the default algorithms.
    #[must_use]
    pub fn algorithms(&self) -> Vec<Algo> {
        self.algorithms_of(|t| t.paper)
    }

    /// Every algorithm of the tasks `keep` selects, once each, in the order first met.
    fn algorithms_of(&self, keep: impl Fn(&Entry) -> bool) -> Vec<Algo> {
        let mut algos: Vec<Algo> = Vec::new();
        for name in self.tasks.iter().filter(|t| keep(t)).flat_map(|t| &t.algorithms) {
            if !algos.iter().any(|a| &a.0 == name) {
                algos.push(Algo(name.clone()));
            }
        }
        algos
    }

    /// Whether `algo` runs on `task`.
    #[must_use]
    pub fn pairs(&self, task: &TaskName, algo: &Algo) -> bool {
        self.tasks.iter().any(|t| t.name == task.0 && t.algorithms.contains(&algo.0))
    }

    /// Whether `task` can be trained with motion-level demonstrations (`mo`, `admo`): continuous actions and a
    /// scripted solver to record them from.
    #[must_use]
    pub fn demonstrable(&self, task: &TaskName) -> bool {
        self.tasks.iter().any(|t| t.name == task.0 && t.scripted && !t.action.starts_with("discrete"))
    }

    /// The tasks `algo` pairs with, comma separated (for messages).
    #[must_use]
    pub fn tasks_of(&self, algo: &Algo) -> String {
        let names: Vec<&str> =
            self.tasks.iter().filter(|t| t.algorithms.contains(&algo.0)).map(|t| t.name.as_str()).collect();
        names.join(", ")
    }

    /// Refuses a task or an algorithm the catalogue does not know, naming the known ones.
    ///
    /// # Errors
    /// The first unknown name.
    pub fn check(&self, tasks: &[TaskName], algos: &[Algo]) -> Result<()> {
        for task in tasks {
            if !self.tasks.iter().any(|t| t.name == task.0) {
                let known: Vec<&str> = self.tasks.iter().map(|t| t.name.as_str()).collect();
                bail!("unknown task `{task}` (the catalogue's: {})", known.join(", "));
            }
        }
        let known = self.algorithms_of(|_| true);
        for algo in algos {
            if !known.contains(algo) {
                let names: Vec<String> = known.iter().map(ToString::to_string).collect();
                bail!("unknown algorithm `{algo}` (the shipped ones: {})", names.join(", "));
            }
        }
        Ok(())
    }
}

/// A catalogue like the shipped one, for the tests of the matrix: the paper's six tasks and a sanity task.
#[cfg(test)]
pub fn paper_registry() -> Registry {
    Registry::from_json(
        r#"[
        {"name": "door-key-15", "algorithms": ["dqn"], "paper": true, "action": "discrete(3)", "scripted": true},
        {"name": "door-key-25", "algorithms": ["dqn"], "paper": true, "action": "discrete(3)", "scripted": true},
        {"name": "door-key-35", "algorithms": ["dqn"], "paper": true, "action": "discrete(3)", "scripted": true},
        {"name": "chest-push", "algorithms": ["ddpg", "sac"], "paper": true, "action": "box(3)", "scripted": true},
        {"name": "chest-pick", "algorithms": ["ddpg", "sac"], "paper": true, "action": "box(4)", "scripted": true},
        {"name": "block-stack", "algorithms": ["ddpg", "sac"], "paper": true, "action": "box(4)", "scripted": true},
        {"name": "point-reach", "algorithms": ["ddpg", "sac"], "paper": false, "action": "box(2)"}
    ]"#,
    )
    .expect("a valid catalogue")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_catalogue_gives_the_default_matrix_and_the_pairs() {
        let registry = paper_registry();
        assert_eq!(registry.paper_tasks().len(), 6);
        let algos: Vec<String> = registry.algorithms().iter().map(ToString::to_string).collect();
        assert_eq!(algos, ["dqn", "ddpg", "sac"]);
        assert!(registry.pairs(&TaskName("chest-push".into()), &Algo("sac".into())));
        assert!(!registry.pairs(&TaskName("chest-push".into()), &Algo("dqn".into())));
        let err = registry.check(&[TaskName("chest-pusher".into())], &[]).unwrap_err().to_string();
        assert!(err.contains("chest-pusher") && err.contains("door-key-15"), "{err}");
        let err = registry.check(&[], &[Algo("td3".into())]).unwrap_err().to_string();
        assert!(err.contains("td3") && err.contains("dqn, ddpg, sac"), "{err}");
        assert!(Registry::from_json("[]").is_err() && Registry::from_json("{}").is_err());
    }
}
