//! Reading run directories (the contract of `docs/run-directory.md`), tolerant of missing and partial files.
//!
//! Nothing here fails on a single bad run: a run whose files are missing, half written or inconsistent is kept with
//! notes saying what is wrong, and the report shows them. Only an unreadable runs directory is an error.

use std::cmp::Ordering;
use std::fs;
use std::path::{Path, PathBuf};

use crate::ReportError;
use crate::counts::{Successes, episodes_behind};

/// The run name, `summary.json` and `metrics.csv` are `cairn-run-dir`'s, the format the trainer writes.
pub use cairn_run_dir::{Metrics, Row, RunName, Summary, parse_metrics};

/// The `event` field of the last line of an `events.jsonl` that parses (a line being written is skipped).
pub fn last_event(text: &str) -> Option<String> {
    text.lines().rev().find_map(|line| {
        let value: serde_json::Value = serde_json::from_str(line).ok()?;
        value.get("event")?.as_str().map(str::to_string)
    })
}

/// Where a run stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `summary.json` says finished and `metrics.csv` has rows.
    Finished,
    /// Has metrics rows but is not (known to be) finished: running, interrupted or crashed.
    Unfinished,
    /// No usable metrics row (not started, or its files are unreadable).
    NoData,
}

/// One run directory as read.
#[derive(Debug, Clone)]
pub struct Run {
    /// The directory name.
    pub name: String,
    /// The parsed name.
    pub id: RunName,
    /// `metrics.csv`, if it could be read (possibly with no rows).
    pub metrics: Option<Metrics>,
    /// `summary.json`, if it could be read.
    pub summary: Option<Summary>,
    /// The `event` of the last readable line of `events.jsonl` (`epoch`, `finished`, `error`, ...), if any.
    pub last_event: Option<String>,
    /// Each epoch's final-goal test as a count of successes out of its test episodes (`schedule.test_episodes` of
    /// `config.toml`, checked against the stored rates), or `None` when the rates are no whole count of any number
    /// of episodes (then no threshold is decided on this run; a note says so).
    pub tests: Option<Vec<Successes>>,
    /// What is missing or wrong, in words.
    pub notes: Vec<String>,
}

impl Run {
    /// Reads the run directory `dir` named `id`. Never fails: problems become notes.
    pub fn read(dir: &Path, id: RunName) -> Self {
        let name = id.to_string();
        let mut notes = Vec::new();
        let metrics = match fs::read_to_string(dir.join("metrics.csv")) {
            Ok(text) => match parse_metrics(&text) {
                Ok((metrics, more)) => {
                    notes.extend(more);
                    Some(metrics)
                }
                Err(error) => {
                    notes.push(format!("metrics.csv unusable: {error:#}"));
                    None
                }
            },
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => {
                notes.push("no metrics.csv yet".to_string());
                None
            }
            Err(error) => {
                notes.push(format!("metrics.csv unreadable: {error}"));
                None
            }
        };
        let summary = match fs::read_to_string(dir.join("summary.json")) {
            Ok(text) => match serde_json::from_str::<Summary>(&text) {
                Ok(summary) => Some(summary),
                Err(error) => {
                    notes.push(format!("summary.json unreadable ({error}); taken as unfinished"));
                    None
                }
            },
            Err(error) if error.kind() == std::io::ErrorKind::NotFound => {
                notes.push("no summary.json yet".to_string());
                None
            }
            Err(error) => {
                notes.push(format!("summary.json unreadable: {error}"));
                None
            }
        };
        let last_event = fs::read_to_string(dir.join("events.jsonl")).ok().and_then(|text| last_event(&text));
        let tests = metrics.as_ref().and_then(|metrics| {
            let rates: Vec<f64> = metrics.rows.iter().map(|row| row.final_success).collect();
            let hint = test_episodes(dir);
            let tests = episodes_behind(&rates, hint)
                .map(|n| rates.iter().filter_map(|&rate| Successes::from_rate(rate, n)).collect::<Vec<_>>());
            if tests.is_none() {
                notes.push("metrics.csv's final_success is no count of test episodes; no threshold decided".into());
            } else if hint.is_some() && tests.as_ref().and_then(|t| t.first()).map(|t| t.episodes) != hint {
                notes.push("metrics.csv's final_success does not count config.toml's test_episodes".into());
            }
            tests
        });
        let mut run = Self { name, id, metrics, summary, last_event, tests, notes };
        run.check_consistency();
        run
    }

    fn check_consistency(&mut self) {
        let Some(summary) = &self.summary else { return };
        let mut notes = Vec::new();
        let fields = [
            ("name", summary.name.clone(), self.name.clone()),
            ("task", summary.task.clone(), self.id.task.clone()),
            ("algo", summary.algo.clone(), self.id.algo.clone()),
            ("variant", summary.variant.clone(), self.id.variant.clone()),
            ("seed", summary.seed.to_string(), self.id.seed.to_string()),
        ];
        for (field, found, expected) in fields {
            if found != expected {
                notes.push(format!("summary.json says {field} `{found}`, the directory name `{expected}`"));
            }
        }
        let rows = self.rows().len();
        if summary.finished {
            if rows == 0 {
                notes.push("summary.json says finished but metrics.csv has no rows".to_string());
            } else if summary.epochs_done != rows {
                notes.push(format!(
                    "summary.json says {} epochs done, metrics.csv has {rows} rows",
                    summary.epochs_done
                ));
            }
        }
        if let Some(metrics) = &self.metrics
            && !summary.subgoals.is_empty()
            && metrics.subgoals != 0
            && summary.subgoals.len() != metrics.subgoals
        {
            notes.push(format!(
                "summary.json names {} subgoals, metrics.csv has {}",
                summary.subgoals.len(),
                metrics.subgoals
            ));
        }
        self.notes.extend(notes);
    }

    /// The final evaluation as a count, when it was made at the run's last epoch.
    pub fn final_evaluation(&self) -> Option<Successes> {
        let last = self.rows().last()?;
        let evaluation = self.summary.as_ref()?.final_evaluation.as_ref()?;
        if evaluation.epoch != last.epoch as usize {
            return None;
        }
        Successes::from_rate(f64::from(evaluation.final_success), evaluation.episodes as u64)
    }

    /// The processor that created the run and its kernel path (`AMD EPYC (avx2)`), `None` for a run written before
    /// provenance was recorded.
    pub fn processor(&self) -> Option<String> {
        let created = self.summary.as_ref()?.provenance.first().filter(|p| p.role == "created")?;
        Some(format!("{} ({})", created.processor, created.kernels))
    }

    /// The metrics rows (empty when there are none).
    pub fn rows(&self) -> &[Row] {
        self.metrics.as_ref().map_or(&[], |metrics| &metrics.rows)
    }

    /// Where the run stands.
    pub fn status(&self) -> Status {
        if self.rows().is_empty() {
            Status::NoData
        } else if self.summary.as_ref().is_some_and(|summary| summary.finished) {
            Status::Finished
        } else {
            Status::Unfinished
        }
    }

    /// Epochs planned, from `summary.json`, when known.
    pub fn epochs_planned(&self) -> Option<u32> {
        self.summary.as_ref().and_then(|summary| u32::try_from(summary.epochs_planned).ok())
    }

    /// The subgoal names: from `summary.json` when it names as many as `metrics.csv` has, else `subgoal k`.
    pub fn subgoal_names(&self) -> Vec<String> {
        let count = self.metrics.as_ref().map_or(0, |metrics| metrics.subgoals);
        match &self.summary {
            Some(summary) if summary.subgoals.len() == count => summary.subgoals.clone(),
            _ => (0..count).map(|k| format!("subgoal {k}")).collect(),
        }
    }
}

/// All the runs found under a directory, and the directories passed over.
#[derive(Debug, Default)]
pub struct Discovery {
    /// The runs, sorted by task, algorithm, variant, seed.
    pub runs: Vec<Run>,
    /// Directories that hold files but are not run directories, with why.
    pub ignored: Vec<(PathBuf, String)>,
}

/// How deep under the runs directory run directories are looked for (an ablation may group them in folders).
const MAX_DEPTH: usize = 3;

/// Finds and reads every run directory under `root` (run directories nested in plain folders, up to three levels,
/// are found too). Errors only when `root` is not a readable directory.
///
/// # Errors
/// [`ReportError::NoRunsDirectory`] or an unreadable directory.
pub fn discover(root: &Path) -> Result<Discovery, ReportError> {
    if !root.is_dir() {
        return Err(ReportError::NoRunsDirectory(root.display().to_string()));
    }
    let mut found = Discovery::default();
    walk(root, 0, &mut found)?;
    found.runs.sort_by(|a, b| compare_ids(&a.id, &b.id));
    Ok(found)
}

/// `schedule.test_episodes` of a run's `config.toml`, when it says.
fn test_episodes(dir: &Path) -> Option<u64> {
    let text = fs::read_to_string(dir.join(cairn_run_dir::CONFIG)).ok()?;
    let table: toml::Table = toml::from_str(&text).ok()?;
    table.get("schedule")?.get("test_episodes")?.as_integer().and_then(|n| u64::try_from(n).ok())
}

fn walk(dir: &Path, depth: usize, found: &mut Discovery) -> Result<(), ReportError> {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .map_err(|e| ReportError::io("cannot read", dir, &e))?
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| path.is_dir())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|name| name.to_str()).unwrap_or_default().to_string();
        if let Ok(id) = name.parse::<RunName>() {
            found.runs.push(Run::read(&path, id));
            continue;
        }
        let looks_like_run = path.join("metrics.csv").exists() || path.join("summary.json").exists();
        if looks_like_run {
            found.ignored.push((path, "has run files but its name is not `task__algo__variant__seed`".to_string()));
        } else if depth + 1 < MAX_DEPTH && !matches!(name.as_str(), "checkpoints" | "subgoals") {
            walk(&path, depth + 1, found)?;
        }
    }
    Ok(())
}

/// Sort key for names: known names in the paper's order first, then natural order (`door-key-5` before
/// `door-key-15`).
pub fn compare_names(known: &[&str], a: &str, b: &str) -> Ordering {
    let rank = |name: &str| {
        let plain: String = name.chars().filter(char::is_ascii_alphanumeric).collect::<String>().to_lowercase();
        known.iter().position(|k| *k == plain).unwrap_or(known.len())
    };
    rank(a).cmp(&rank(b)).then_with(|| natural(a).cmp(&natural(b))).then_with(|| a.cmp(b))
}

/// Splits a name into text and number pieces so that numbers compare by value.
fn natural(name: &str) -> Vec<(String, u64)> {
    let mut pieces = Vec::new();
    let mut text = String::new();
    let mut digits = String::new();
    for c in name.chars() {
        if c.is_ascii_digit() {
            digits.push(c);
        } else {
            if !digits.is_empty() {
                pieces.push((std::mem::take(&mut text), digits.parse().unwrap_or(u64::MAX)));
                digits.clear();
            }
            text.push(c);
        }
    }
    pieces.push((text, digits.parse().unwrap_or(0)));
    pieces
}

/// The paper's task order (Fig. 3, left to right), then DoorKey.
pub const TASK_ORDER: [&str; 3] = ["chestpush", "chestpick", "blockstack"];
/// The paper's algorithm order (Fig. 3, top to bottom), then DQN.
pub const ALGO_ORDER: [&str; 3] = ["ddpg", "sac", "dqn"];
/// Variants from the plainest to the most aided.
pub const VARIANT_ORDER: [&str; 6] = ["vanilla", "ae", "mo", "ad", "adae", "admo"];

/// Orders run ids by task, algorithm, variant (each in the paper's order) and seed.
pub fn compare_ids(a: &RunName, b: &RunName) -> Ordering {
    compare_names(&TASK_ORDER, &a.task, &b.task)
        .then_with(|| compare_names(&ALGO_ORDER, &a.algo, &b.algo))
        .then_with(|| compare_names(&VARIANT_ORDER, &a.variant, &b.variant))
        .then_with(|| a.seed.cmp(&b.seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_event_skips_a_line_being_written() {
        let text =
            "{\"time\": 0, \"event\": \"start\"}\n{\"time\": 5, \"event\": \"error\", \"message\": \"x\"}\n{\"ti";
        assert_eq!(last_event(text).as_deref(), Some("error"));
        assert_eq!(last_event(""), None);
    }

    #[test]
    fn names_sort_in_the_papers_order_then_naturally() {
        let mut tasks = vec!["door-key-35", "block-stack", "door-key-5", "chest-push", "chest-pick", "door-key-15"];
        tasks.sort_by(|a, b| compare_names(&TASK_ORDER, a, b));
        assert_eq!(tasks, ["chest-push", "chest-pick", "block-stack", "door-key-5", "door-key-15", "door-key-35"]);
        let mut variants = vec!["adae", "zeta", "ad", "vanilla"];
        variants.sort_by(|a, b| compare_names(&VARIANT_ORDER, a, b));
        assert_eq!(variants, ["vanilla", "ad", "adae", "zeta"]);
    }
}
