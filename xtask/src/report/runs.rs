//! Reading run directories (the contract of `docs/run-directory.md`), tolerant of missing and partial files.
//!
//! Nothing here fails on a single bad run: a run whose files are missing, half written or inconsistent is kept with
//! notes saying what is wrong, and the report shows them. Only an unreadable runs directory is an error.

use std::cmp::Ordering;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde::Deserialize;

/// The four parts of a run directory's name, `task__algo__variant__seed`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RunId {
    /// The task, e.g. `door-key-15`.
    pub task: String,
    /// The algorithm, e.g. `dqn`.
    pub algo: String,
    /// The variant, e.g. `ad`.
    pub variant: String,
    /// The seed.
    pub seed: u64,
}

impl RunId {
    /// Parses `task__algo__variant__seed`; `None` when the name does not have that shape.
    pub fn parse(name: &str) -> Option<Self> {
        let parts: Vec<&str> = name.split("__").collect();
        let [task, algo, variant, seed] = parts.as_slice() else {
            return None;
        };
        if [task, algo, variant].iter().any(|part| part.is_empty()) {
            return None;
        }
        Some(Self {
            task: (*task).to_string(),
            algo: (*algo).to_string(),
            variant: (*variant).to_string(),
            seed: seed.parse().ok()?,
        })
    }

    /// The directory name this id stands for.
    pub fn name(&self) -> String {
        format!("{}__{}__{}__{}", self.task, self.algo, self.variant, self.seed)
    }
}

/// The fields of `summary.json` the report uses (the others are ignored). Every field is optional here so that a
/// summary from a run still being set up is still read; missing fields are reported as notes where they matter.
#[derive(Debug, Clone, Default, Deserialize)]
pub struct Summary {
    /// The run's name, the directory name.
    pub name: Option<String>,
    /// The task.
    pub task: Option<String>,
    /// The algorithm.
    pub algo: Option<String>,
    /// The variant.
    pub variant: Option<String>,
    /// The seed.
    pub seed: Option<u64>,
    /// The profile, e.g. `quick`.
    pub profile: Option<String>,
    /// Epochs the run is configured for.
    pub epochs_planned: Option<u32>,
    /// Epochs done so far.
    pub epochs_done: Option<u32>,
    /// True only when every planned epoch ran.
    #[serde(default)]
    pub finished: bool,
    /// Names of the subgoals, the last being the final goal.
    #[serde(default)]
    pub subgoals: Vec<String>,
}

/// One row of `metrics.csv`: the columns the report uses.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Epoch number, from 1.
    pub epoch: u32,
    /// Training episodes so far.
    pub episodes: f64,
    /// Training env steps so far.
    pub env_steps: f64,
    /// Training time so far, in seconds.
    pub wall_seconds: f64,
    /// Final-goal test success in [0, 1].
    pub final_success: f64,
    /// `chained_success_k` for every subgoal `k` (`None` where empty).
    pub chained: Vec<Option<f64>>,
    /// `direct_success_k` for every subgoal `k` (`None` where empty).
    pub direct: Vec<Option<f64>>,
}

/// The parsed `metrics.csv` of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics {
    /// Number of subgoals K (from the `chained_success_k` columns).
    pub subgoals: usize,
    /// One row per epoch, epochs strictly increasing.
    pub rows: Vec<Row>,
}

/// The columns of `metrics.csv` the report cannot do without.
const REQUIRED_COLUMNS: [&str; 5] = ["epoch", "episodes", "env_steps", "wall_seconds", "final_success"];

/// Parses the text of a `metrics.csv`. Malformed rows are skipped with a note (a last line cut short is what a file
/// being written looks like); a row whose epoch does not increase replaces the rows from that epoch on (what a run
/// resumed from an earlier checkpoint writes). Errors only when the header lacks a required column.
pub fn parse_metrics(text: &str) -> Result<(Metrics, Vec<String>)> {
    let mut notes = Vec::new();
    let mut lines = text.lines().enumerate().filter(|(_, line)| !line.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Ok((Metrics::default(), vec!["metrics.csv is empty (no header yet)".to_string()]));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| columns.iter().position(|column| *column == name);
    let mut required = [0usize; REQUIRED_COLUMNS.len()];
    for (slot, name) in required.iter_mut().zip(REQUIRED_COLUMNS) {
        *slot = find(name).with_context(|| format!("metrics.csv header has no `{name}` column"))?;
    }
    let [epoch_at, episodes_at, steps_at, wall_at, success_at] = required;
    let mut chained_at = Vec::new();
    let mut direct_at = Vec::new();
    while let Some(at) = find(&format!("chained_success_{}", chained_at.len())) {
        direct_at.push(find(&format!("direct_success_{}", chained_at.len())));
        chained_at.push(at);
    }
    if chained_at.is_empty() {
        notes.push("metrics.csv has no `chained_success_k` columns: no per-subgoal curves".to_string());
    }

    let ends_with_newline = text.ends_with('\n');
    let last_line = text.lines().enumerate().filter(|(_, line)| !line.trim().is_empty()).map(|(i, _)| i).last();
    let mut rows: Vec<Row> = Vec::new();
    for (index, line) in lines {
        let number = index + 1;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let is_last = Some(index) == last_line;
        if fields.len() != columns.len() {
            if is_last && (!ends_with_newline || fields.len() < columns.len()) {
                notes.push(format!(
                    "metrics.csv line {number} is incomplete ({} of {} fields; being written?), ignored",
                    fields.len(),
                    columns.len()
                ));
            } else {
                notes.push(format!(
                    "metrics.csv line {number} has {} fields, the header {}; ignored",
                    fields.len(),
                    columns.len()
                ));
            }
            continue;
        }
        match parse_row(&fields, [epoch_at, episodes_at, steps_at, wall_at, success_at], &chained_at, &direct_at) {
            Ok(row) => {
                if let Some(at) = rows.iter().position(|earlier| earlier.epoch >= row.epoch) {
                    notes.push(format!(
                        "metrics.csv line {number} repeats epoch {} (resumed?): the rows from it on replace the \
                         earlier ones",
                        row.epoch
                    ));
                    rows.truncate(at);
                }
                rows.push(row);
            }
            Err(error) => notes.push(format!("metrics.csv line {number}: {error}; ignored")),
        }
    }
    Ok((Metrics { subgoals: chained_at.len(), rows }, notes))
}

fn parse_row(fields: &[&str], at: [usize; 5], chained_at: &[usize], direct_at: &[Option<usize>]) -> Result<Row> {
    let number = |slot: usize| -> Result<f64> {
        let name = REQUIRED_COLUMNS[slot];
        let text = fields[at[slot]];
        if text.is_empty() {
            bail!("`{name}` is empty");
        }
        let value: f64 = text.parse().with_context(|| format!("`{name}` is not a number: `{text}`"))?;
        if !value.is_finite() {
            bail!("`{name}` is not finite: `{text}`");
        }
        Ok(value)
    };
    let success = |index: usize| -> Result<Option<f64>> {
        let text = fields[index];
        if text.is_empty() {
            return Ok(None);
        }
        let value: f64 = text.parse().with_context(|| format!("success rate is not a number: `{text}`"))?;
        if !(0.0..=1.0).contains(&value) {
            bail!("success rate {value} is outside [0, 1]");
        }
        Ok(Some(value))
    };
    let epoch = number(0)?;
    if epoch < 1.0 || epoch.fract() != 0.0 || epoch > f64::from(u32::MAX) {
        bail!("epoch `{}` is not a whole number from 1", fields[at[0]]);
    }
    let final_success = success(at[4])?.context("`final_success` is empty")?;
    Ok(Row {
        // Checked just above to be a whole number in range.
        epoch: epoch as u32,
        episodes: number(1)?,
        env_steps: number(2)?,
        wall_seconds: number(3)?,
        final_success,
        chained: chained_at.iter().map(|&i| success(i)).collect::<Result<_>>()?,
        direct: direct_at.iter().map(|i| i.map_or(Ok(None), success)).collect::<Result<_>>()?,
    })
}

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
    pub id: RunId,
    /// `metrics.csv`, if it could be read (possibly with no rows).
    pub metrics: Option<Metrics>,
    /// `summary.json`, if it could be read.
    pub summary: Option<Summary>,
    /// The `event` of the last readable line of `events.jsonl` (`epoch`, `finished`, `error`, ...), if any.
    pub last_event: Option<String>,
    /// What is missing or wrong, in words.
    pub notes: Vec<String>,
}

impl Run {
    /// Reads the run directory `dir` named `id`. Never fails: problems become notes.
    pub fn read(dir: &Path, id: RunId) -> Self {
        let name = id.name();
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
        let mut run = Self { name, id, metrics, summary, last_event, notes };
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
            ("seed", summary.seed.map(|seed| seed.to_string()), self.id.seed.to_string()),
        ];
        for (field, found, expected) in fields {
            if let Some(found) = found
                && found != expected
            {
                notes.push(format!("summary.json says {field} `{found}`, the directory name `{expected}`"));
            }
        }
        let rows = self.rows().len();
        if summary.finished {
            if rows == 0 {
                notes.push("summary.json says finished but metrics.csv has no rows".to_string());
            } else if let Some(done) = summary.epochs_done
                && usize::try_from(done).is_ok_and(|done| done != rows)
            {
                notes.push(format!("summary.json says {done} epochs done, metrics.csv has {rows} rows"));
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
        self.summary.as_ref().and_then(|summary| summary.epochs_planned)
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
pub fn discover(root: &Path) -> Result<Discovery> {
    if !root.is_dir() {
        bail!("runs directory `{}` does not exist or is not a directory", root.display());
    }
    let mut found = Discovery::default();
    walk(root, 0, &mut found)?;
    found.runs.sort_by(|a, b| compare_ids(&a.id, &b.id));
    Ok(found)
}

fn walk(dir: &Path, depth: usize, found: &mut Discovery) -> Result<()> {
    let mut entries: Vec<PathBuf> = fs::read_dir(dir)
        .with_context(|| format!("cannot read `{}`", dir.display()))?
        .filter_map(|entry| entry.ok().map(|entry| entry.path()))
        .filter(|path| path.is_dir())
        .collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|name| name.to_str()).unwrap_or_default().to_string();
        if let Some(id) = RunId::parse(&name) {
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
pub const VARIANT_ORDER: [&str; 4] = ["vanilla", "ae", "ad", "adae"];

/// Orders run ids by task, algorithm, variant (each in the paper's order) and seed.
pub fn compare_ids(a: &RunId, b: &RunId) -> Ordering {
    compare_names(&TASK_ORDER, &a.task, &b.task)
        .then_with(|| compare_names(&ALGO_ORDER, &a.algo, &b.algo))
        .then_with(|| compare_names(&VARIANT_ORDER, &a.variant, &b.variant))
        .then_with(|| a.seed.cmp(&b.seed))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return,critic_loss,\
                          actor_loss,q_mean,temperature,chained_success_0,direct_success_0,chained_success_1,\
                          direct_success_1,epsilon_0,sigma_0,std_scale_0,epsilon_1,sigma_1,std_scale_1";

    #[test]
    fn run_names_parse_and_round_trip() {
        let id = RunId::parse("door-key-15__dqn__ad__11").unwrap();
        assert_eq!(
            (id.task.as_str(), id.algo.as_str(), id.variant.as_str(), id.seed),
            ("door-key-15", "dqn", "ad", 11)
        );
        assert_eq!(id.name(), "door-key-15__dqn__ad__11");
        for bad in ["door-key-15__dqn__ad", "a__b__c__d", "a____c__1", "a__b__c__1__2", "plots"] {
            assert!(RunId::parse(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn metrics_parse_with_empty_fields_and_a_cut_last_line() {
        let text = format!(
            "{HEADER}\n1,800,40000,32000,10.5,0.1,-45,0.3,,1.2,,0.5,0.6,0.1,0.2,1,,,1,,\n\
             2,1600,80000,64000,21,0.2,-40,0.3,,1.2,,0.7,0.8,0.2,,1,,,1,,\n3,2400,12"
        );
        let (metrics, notes) = parse_metrics(&text).unwrap();
        assert_eq!(metrics.subgoals, 2);
        assert_eq!(metrics.rows.len(), 2);
        assert_eq!(metrics.rows[1].chained, vec![Some(0.7), Some(0.2)]);
        assert_eq!(metrics.rows[1].direct, vec![Some(0.8), None]);
        assert_eq!(metrics.rows[1].episodes, 1600.0);
        assert!(notes.iter().any(|note| note.contains("line 4 is incomplete")), "{notes:?}");
    }

    #[test]
    fn a_repeated_epoch_replaces_the_later_rows() {
        let row = |epoch: u32, success: f64| {
            format!("{epoch},{},0,0,0,{success},0,,,,,{success},{success},0,0,,,,,,", epoch * 10)
        };
        let text = format!("{HEADER}\n{}\n{}\n{}\n{}\n", row(1, 0.1), row(2, 0.2), row(2, 0.3), row(3, 0.4));
        let (metrics, notes) = parse_metrics(&text).unwrap();
        let epochs: Vec<(u32, f64)> = metrics.rows.iter().map(|row| (row.epoch, row.final_success)).collect();
        assert_eq!(epochs, vec![(1, 0.1), (2, 0.3), (3, 0.4)]);
        assert_eq!(notes.len(), 1, "{notes:?}");
    }

    #[test]
    fn bad_values_are_skipped_with_a_note_and_a_bad_header_is_an_error() {
        let text = format!("{HEADER}\n1,800,0,0,0,1.5,0,,,,,0,0,0,0,,,,,,\nx,800,0,0,0,0.5,0,,,,,0,0,0,0,,,,,,\n");
        let (metrics, notes) = parse_metrics(&text).unwrap();
        assert!(metrics.rows.is_empty());
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(parse_metrics("epoch,episodes\n1,2\n").is_err());
        assert!(parse_metrics("").unwrap().0.rows.is_empty());
    }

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
