//! `metrics.csv`: one row per epoch, as the trainer writes it and as tools read it back.

use serde::{Deserialize, Serialize};

use crate::RunDirError;

/// One row of `metrics.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// Epoch number, from 1.
    pub epoch: usize,
    /// Training episodes so far.
    pub episodes: u64,
    /// Training env steps so far.
    pub env_steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Training wall time so far, in seconds.
    pub wall_seconds: f64,
    /// Test success on the final goal.
    pub final_success: f32,
    /// Mean return of the final-goal test episodes.
    pub mean_return: f32,
    /// Mean critic (DQN: Q) loss of the epoch's updates.
    pub critic_loss: Option<f32>,
    /// Mean actor loss of the epoch's actor updates.
    pub actor_loss: Option<f32>,
    /// Mean Q of the epoch's batches.
    pub q_mean: Option<f32>,
    /// SAC's temperature at the end of the epoch.
    pub temperature: Option<f32>,
    /// Chained test success per subgoal.
    pub chained: Vec<f32>,
    /// Direct test success per subgoal.
    pub direct: Vec<f32>,
    /// The exploration parameters in force during the epoch: their names (the strategy's: `epsilon`, `sigma`,
    /// `std_scale` for the shipped explorer) and, per subtask, one value per name; `metrics.csv` gets `NAME_k`.
    pub exploration: ExplorationColumns,
    /// Mean wall time of one update in this epoch (batch sampling included), in milliseconds, as training sees it.
    /// Wall-clock, so it differs between reruns: it goes to the `epoch` event of `events.jsonl` and the epoch line,
    /// not to `metrics.csv`.
    pub update_ms: Option<f64>,
    /// The epoch's training episodes and how many reached the final goal. Like `update_ms` it goes to the `epoch`
    /// event and the epoch line, not to `metrics.csv`, whose columns stay those of runs already on disk.
    pub training: TrainingEpisodes,
}

/// The exploration parameters of one epoch, as an exploration strategy names them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ExplorationColumns {
    /// The parameters' names, in order.
    pub names: Vec<String>,
    /// Per subtask, one value per name.
    pub values: Vec<Vec<f32>>,
}

impl ExplorationColumns {
    /// The shipped explorer's names: `epsilon`, `sigma`, `std_scale`.
    #[must_use]
    pub fn shipped_names() -> Vec<String> {
        ["epsilon", "sigma", "std_scale"].map(String::from).into()
    }
}

/// One epoch's training episodes by plan, and how many of each reached the final goal at some step: the behaviour
/// policy's success (the reference logs it per cycle), beside the test's greedy one.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct TrainingEpisodes {
    /// Episodes given the final goal throughout (all of them in a vanilla run; `1 - eta` of them with AD).
    pub direct: u64,
    /// Direct episodes that reached the final goal.
    pub direct_reached: u64,
    /// Demonstrated episodes (subgoals in order up to the final goal).
    pub demonstrated: u64,
    /// Demonstrated episodes that reached the final goal.
    pub demonstrated_reached: u64,
}

impl TrainingEpisodes {
    /// Counts one finished episode.
    pub fn record(&mut self, demonstrated: bool, reached: bool) {
        let (episodes, hits) = if demonstrated {
            (&mut self.demonstrated, &mut self.demonstrated_reached)
        } else {
            (&mut self.direct, &mut self.direct_reached)
        };
        *episodes += 1;
        *hits += u64::from(reached);
    }

    /// The share of direct episodes that reached the final goal (`None` without direct episodes).
    #[must_use]
    pub fn direct_success(&self) -> Option<f32> {
        share(self.direct_reached, self.direct)
    }

    /// The share of demonstrated episodes that reached the final goal (`None` without demonstrated episodes).
    #[must_use]
    pub fn demonstrated_success(&self) -> Option<f32> {
        share(self.demonstrated_reached, self.demonstrated)
    }
}

fn share(hits: u64, of: u64) -> Option<f32> {
    (of > 0).then(|| (hits as f64 / of as f64) as f32)
}

/// The header of `metrics.csv` for `subgoals` subgoals and the shipped explorer's parameters.
#[must_use]
pub fn metrics_header(subgoals: usize) -> String {
    metrics_header_with(subgoals, &ExplorationColumns::shipped_names())
}

/// The header of `metrics.csv` for `subgoals` subgoals and an exploration strategy that logs `exploration`
/// (`NAME_k` for every subtask `k`, subtask by subtask).
#[must_use]
pub fn metrics_header_with(subgoals: usize, exploration: &[String]) -> String {
    let mut columns: Vec<String> = [
        "epoch",
        "episodes",
        "env_steps",
        "updates",
        "wall_seconds",
        "final_success",
        "mean_return",
        "critic_loss",
        "actor_loss",
        "q_mean",
        "temperature",
    ]
    .iter()
    .map(|s| (*s).to_string())
    .collect();
    for prefix in ["chained_success", "direct_success"] {
        columns.extend((0..subgoals).map(|k| format!("{prefix}_{k}")));
    }
    for k in 0..subgoals {
        columns.extend(exploration.iter().map(|name| format!("{name}_{k}")));
    }
    columns.join(",")
}

fn opt(v: Option<f32>) -> String {
    v.map_or_else(String::new, |v| v.to_string())
}

impl EpochMetrics {
    /// The CSV row (no newline).
    #[must_use]
    pub fn to_csv(&self) -> String {
        let mut fields = vec![
            self.epoch.to_string(),
            self.episodes.to_string(),
            self.env_steps.to_string(),
            self.updates.to_string(),
            format!("{:.3}", self.wall_seconds),
            self.final_success.to_string(),
            self.mean_return.to_string(),
            opt(self.critic_loss),
            opt(self.actor_loss),
            opt(self.q_mean),
            opt(self.temperature),
        ];
        fields.extend(self.chained.iter().map(f32::to_string));
        fields.extend(self.direct.iter().map(f32::to_string));
        for values in &self.exploration.values {
            fields.extend(values.iter().map(f32::to_string));
        }
        fields.join(",")
    }

    /// The CSV row (no newline) under another header: each of `columns` gets this row's value of the column of that
    /// name, empty where this row has none (a column another version of Cairn wrote); this row's columns that
    /// `columns` lacks are left out. A run keeps its own header on resume, so no run loses its metrics because the
    /// code gained or dropped a column.
    #[must_use]
    pub fn to_csv_with(&self, columns: &[String]) -> String {
        let own = metrics_header_with(self.chained.len(), &self.exploration.names);
        let row = self.to_csv();
        let values: std::collections::HashMap<&str, &str> = own.split(',').zip(row.split(',')).collect();
        columns.iter().map(|column| values.get(column.as_str()).copied().unwrap_or("")).collect::<Vec<_>>().join(",")
    }
}

/// The columns of `metrics.csv` that measure wall-clock time, and so differ between reruns of one configuration
/// and seed.
pub const WALL_CLOCK_COLUMNS: [&str; 1] = ["wall_seconds"];

/// The lines of a `metrics.csv` text without its [`WALL_CLOCK_COLUMNS`]: what two runs of one configuration and
/// seed must share byte for byte (the header included).
#[must_use]
pub fn without_wall_clock(text: &str) -> Vec<String> {
    let mut lines = text.lines();
    let Some(header) = lines.next() else { return Vec::new() };
    let drop: Vec<usize> =
        header.split(',').enumerate().filter(|(_, c)| WALL_CLOCK_COLUMNS.contains(c)).map(|(i, _)| i).collect();
    let keep = |line: &str| {
        line.split(',').enumerate().filter(|(i, _)| !drop.contains(i)).map(|(_, v)| v).collect::<Vec<_>>().join(",")
    };
    std::iter::once(header).chain(lines).map(keep).collect()
}

/// One row of `metrics.csv` as read back: the columns the tools use.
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
    /// Every field of the row, in the order of [`Metrics::columns`]: NaN where empty or not a number.
    pub values: Vec<f64>,
}

/// The parsed `metrics.csv` of one run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Metrics {
    /// Number of subgoals K (from the `chained_success_k` columns).
    pub subgoals: usize,
    /// The header's column names, in order (what [`Row::values`] follow).
    pub columns: Vec<String>,
    /// One row per epoch, epochs strictly increasing.
    pub rows: Vec<Row>,
}

/// The columns of `metrics.csv` the report cannot do without.
const REQUIRED_COLUMNS: [&str; 5] = ["epoch", "episodes", "env_steps", "wall_seconds", "final_success"];

/// Parses the text of a `metrics.csv`. Malformed rows are skipped with a note (a last line cut short is what a file
/// being written looks like); a row whose epoch does not increase replaces the rows from that epoch on (what a run
/// resumed from an earlier checkpoint writes). Errors only when the header lacks a required column.
///
/// # Errors
/// [`RunDirError::MissingColumn`] naming the first required column the header lacks.
pub fn parse_metrics(text: &str) -> Result<(Metrics, Vec<String>), RunDirError> {
    let mut notes = Vec::new();
    let mut lines = text.lines().enumerate().filter(|(_, line)| !line.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        return Ok((Metrics::default(), vec!["metrics.csv is empty (no header yet)".to_string()]));
    };
    let columns: Vec<&str> = header.split(',').map(str::trim).collect();
    let find = |name: &str| columns.iter().position(|column| *column == name);
    let mut required = [0usize; REQUIRED_COLUMNS.len()];
    for (slot, name) in required.iter_mut().zip(REQUIRED_COLUMNS) {
        *slot = find(name).ok_or(RunDirError::MissingColumn { column: name })?;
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
    let columns = columns.iter().map(|c| (*c).to_string()).collect();
    Ok((Metrics { subgoals: chained_at.len(), columns, rows }, notes))
}

/// One row, or what is wrong with it.
fn parse_row(
    fields: &[&str],
    at: [usize; 5],
    chained_at: &[usize],
    direct_at: &[Option<usize>],
) -> Result<Row, String> {
    let number = |slot: usize| -> Result<f64, String> {
        let name = REQUIRED_COLUMNS[slot];
        let text = fields[at[slot]];
        if text.is_empty() {
            return Err(format!("`{name}` is empty"));
        }
        let value: f64 = text.parse().map_err(|_| format!("`{name}` is not a number: `{text}`"))?;
        if !value.is_finite() {
            return Err(format!("`{name}` is not finite: `{text}`"));
        }
        Ok(value)
    };
    let success = |index: usize| -> Result<Option<f64>, String> {
        let text = fields[index];
        if text.is_empty() {
            return Ok(None);
        }
        let value: f64 = text.parse().map_err(|_| format!("success rate is not a number: `{text}`"))?;
        if !(0.0..=1.0).contains(&value) {
            return Err(format!("success rate {value} is outside [0, 1]"));
        }
        Ok(Some(value))
    };
    let epoch = number(0)?;
    if epoch < 1.0 || epoch.fract() != 0.0 || epoch > f64::from(u32::MAX) {
        return Err(format!("epoch `{}` is not a whole number from 1", fields[at[0]]));
    }
    let final_success = success(at[4])?.ok_or_else(|| "`final_success` is empty".to_string())?;
    Ok(Row {
        // Checked just above to be a whole number in range.
        epoch: epoch as u32,
        episodes: number(1)?,
        env_steps: number(2)?,
        wall_seconds: number(3)?,
        final_success,
        chained: chained_at.iter().map(|&i| success(i)).collect::<Result<_, _>>()?,
        direct: direct_at.iter().map(|i| i.map_or(Ok(None), success)).collect::<Result<_, _>>()?,
        values: fields.iter().map(|text| text.parse().unwrap_or(f64::NAN)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return,critic_loss,\
                          actor_loss,q_mean,temperature,chained_success_0,direct_success_0,chained_success_1,\
                          direct_success_1,epsilon_0,sigma_0,std_scale_0,epsilon_1,sigma_1,std_scale_1";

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
        // Every column, by the header's names; empty fields are NaN.
        assert_eq!(metrics.columns.len(), 21);
        assert_eq!(metrics.columns[3], "updates");
        let row = &metrics.rows[1].values;
        assert_eq!((row.len(), row[3], row[6]), (21, 64000.0, -40.0));
        assert!(row[8].is_nan() && row[20].is_nan());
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
    fn header_and_row_have_the_same_columns() {
        let m = EpochMetrics {
            epoch: 1,
            episodes: 16,
            env_steps: 640,
            updates: 10,
            wall_seconds: 1.5,
            final_success: 0.5,
            mean_return: -20.0,
            critic_loss: Some(0.1),
            actor_loss: None,
            q_mean: Some(-3.0),
            temperature: None,
            chained: vec![1.0, 0.5, 0.5],
            direct: vec![1.0, 0.4, 0.5],
            exploration: ExplorationColumns {
                names: ExplorationColumns::shipped_names(),
                values: vec![vec![0.2, 0.05, 1.0]; 3],
            },
            update_ms: Some(7.5),
            training: TrainingEpisodes::default(),
        };
        let header = metrics_header(3);
        assert_eq!(header.split(',').count(), m.to_csv().split(',').count());
        assert!(header.starts_with("epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return"));
        assert!(header.contains("chained_success_2,direct_success_0") && header.ends_with("std_scale_2"));
        // Under another header: by name, empty where the row has no such column.
        let other: Vec<String> = ["epoch", "kl", "final_success", "chained_success_1"].map(String::from).into();
        assert_eq!(m.to_csv_with(&other), "1,,0.5,0.5");
        let own: Vec<String> = header.split(',').map(String::from).collect();
        assert_eq!(m.to_csv_with(&own), m.to_csv());
    }

    #[test]
    fn training_episodes_are_counted_by_plan() {
        let mut counts = TrainingEpisodes::default();
        assert_eq!((counts.direct_success(), counts.demonstrated_success()), (None, None));
        for (demonstrated, reached) in [(true, true), (true, false), (true, true), (false, false), (true, true)] {
            counts.record(demonstrated, reached);
        }
        assert_eq!(counts, TrainingEpisodes { direct: 1, direct_reached: 0, demonstrated: 4, demonstrated_reached: 3 });
        assert_eq!((counts.direct_success(), counts.demonstrated_success()), (Some(0.0), Some(0.75)));
    }

    #[test]
    fn wall_clock_columns_are_left_out_of_comparisons() {
        let a = "epoch,wall_seconds,final_success\n1,3.5,0.5\n2,7.25,1\n";
        let b = "epoch,wall_seconds,final_success\n1,4.0,0.5\n2,9.0,1\n";
        assert_eq!(without_wall_clock(a), ["epoch,final_success", "1,0.5", "2,1"]);
        assert_eq!(without_wall_clock(a), without_wall_clock(b));
        assert!(without_wall_clock("").is_empty());
    }
}
