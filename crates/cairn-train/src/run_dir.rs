//! The files of a run directory (`docs/run-directory.md`): metrics, events, summary, atomic writes.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::TrainError;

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
    /// Epsilon in force per subtask.
    pub epsilon: Vec<f32>,
    /// Sigma in force per subtask.
    pub sigma: Vec<f32>,
    /// Policy-std scale in force per subtask.
    pub std_scale: Vec<f32>,
    /// Mean wall time of one update in this epoch (batch sampling included), in milliseconds, as training sees it.
    /// Wall-clock, so it differs between reruns: it goes to the `epoch` event of `events.jsonl` and the epoch line,
    /// not to `metrics.csv`.
    pub update_ms: Option<f64>,
}

/// The header of `metrics.csv` for `subgoals` subgoals.
#[must_use]
pub fn metrics_header(subgoals: usize) -> String {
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
        columns.extend([format!("epsilon_{k}"), format!("sigma_{k}"), format!("std_scale_{k}")]);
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
        for k in 0..self.epsilon.len() {
            fields.extend([self.epsilon[k].to_string(), self.sigma[k].to_string(), self.std_scale[k].to_string()]);
        }
        fields.join(",")
    }
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// `task__algo__variant__seed`.
    pub name: String,
    /// Task name.
    pub task: String,
    /// Algorithm name.
    pub algo: String,
    /// Variant name.
    pub variant: String,
    /// Seed.
    pub seed: u64,
    /// Profile name.
    pub profile: String,
    /// Epochs asked for.
    pub epochs_planned: usize,
    /// Epochs completed.
    pub epochs_done: usize,
    /// Every planned epoch ran and was written.
    pub finished: bool,
    /// Final-goal test success of the last epoch.
    pub final_success: f32,
    /// Best final-goal test success of any epoch.
    pub best_success: f32,
    /// Training episodes.
    pub episodes: u64,
    /// Training env steps.
    pub env_steps: u64,
    /// Updates.
    pub updates: u64,
    /// Training wall time, in seconds.
    pub wall_seconds: f64,
    /// Subgoal names, in order (the last is the final goal).
    pub subgoals: Vec<String>,
}

/// Writes `bytes` to `path` through a temporary file and a rename, so a kill never leaves half a file.
///
/// # Errors
/// [`TrainError::Io`].
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrainError> {
    let tmp = path.with_extension("tmp");
    let mut file = fs::File::create(&tmp).map_err(|e| TrainError::io(&tmp, e))?;
    file.write_all(bytes).and_then(|()| file.sync_all()).map_err(|e| TrainError::io(&tmp, e))?;
    fs::rename(&tmp, path).map_err(|e| TrainError::io(path, e))
}

/// Appends lines to a file, flushing each.
/// The resolved configuration of the run in `dir` (its `config.toml`): how a caller learns which task to hand
/// [`Trainer::resume`](crate::Trainer::resume) or [`Trainer::open`](crate::Trainer::open).
///
/// # Errors
/// [`TrainError::Resume`] when `dir` has no readable or valid `config.toml`.
pub fn read_config(dir: &Path) -> Result<crate::TrainConfig, TrainError> {
    let refuse = |reason: String| TrainError::Resume { path: dir.to_path_buf(), reason };
    let text = fs::read_to_string(dir.join("config.toml")).map_err(|e| refuse(format!("config.toml: {e}")))?;
    crate::TrainConfig::from_toml(&text).map_err(|e| refuse(e.to_string()))
}

pub(crate) fn append_line(path: &Path, line: &str) -> Result<(), TrainError> {
    let mut file = fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| TrainError::io(path, e))?;
    writeln!(file, "{line}").and_then(|()| file.flush()).map_err(|e| TrainError::io(path, e))
}

/// An exclusive OS lock on a run directory (`.lock`), held while a process trains it. The kernel drops it with its
/// process, so a kill -9 never leaves a stale lock; the file keeps the holder's process id for the refusal message.
#[derive(Debug)]
pub(crate) struct RunLock {
    _file: fs::File,
}

impl RunLock {
    /// Takes the lock of `dir`, or refuses with [`TrainError::Busy`] naming the process that holds it.
    pub(crate) fn acquire(dir: &Path) -> Result<Self, TrainError> {
        use std::io::{Read, Seek};
        let path = dir.join(".lock");
        let mut file = fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .read(true)
            .write(true)
            .open(&path)
            .map_err(|e| TrainError::io(&path, e))?;
        match file.try_lock() {
            Ok(()) => {
                let pid = std::process::id().to_string();
                file.set_len(0)
                    .and_then(|()| file.seek(std::io::SeekFrom::Start(0)))
                    .and_then(|_| file.write_all(pid.as_bytes()))
                    .and_then(|()| file.flush())
                    .map_err(|e| TrainError::io(&path, e))?;
                Ok(Self { _file: file })
            }
            Err(fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                Err(TrainError::Busy { path: dir.to_path_buf(), holder: holder.trim().to_string() })
            }
            Err(fs::TryLockError::Error(e)) => Err(TrainError::io(&path, e)),
        }
    }
}

/// The paths of a run directory.
#[derive(Debug, Clone)]
pub struct RunPaths {
    /// The directory.
    pub dir: PathBuf,
}

impl RunPaths {
    /// `config.toml`.
    #[must_use]
    pub fn config(&self) -> PathBuf {
        self.dir.join("config.toml")
    }
    /// `metrics.csv`.
    #[must_use]
    pub fn metrics(&self) -> PathBuf {
        self.dir.join("metrics.csv")
    }
    /// `events.jsonl`.
    #[must_use]
    pub fn events(&self) -> PathBuf {
        self.dir.join("events.jsonl")
    }
    /// `summary.json`.
    #[must_use]
    pub fn summary(&self) -> PathBuf {
        self.dir.join("summary.json")
    }
    /// `checkpoints/`.
    #[must_use]
    pub fn checkpoints(&self) -> PathBuf {
        self.dir.join("checkpoints")
    }
    /// `checkpoints/latest`, the checkpoint a resume starts from.
    #[must_use]
    pub fn latest(&self) -> PathBuf {
        self.checkpoints().join("latest")
    }

    /// Appends an event to `events.jsonl`.
    ///
    /// # Errors
    /// [`TrainError::Io`].
    pub fn event(&self, time: f64, event: &str, fields: serde_json::Value) -> Result<(), TrainError> {
        let mut object = serde_json::json!({ "time": (time * 1000.0).round() / 1000.0, "event": event });
        if let (Some(map), serde_json::Value::Object(extra)) = (object.as_object_mut(), fields) {
            map.extend(extra);
        }
        append_line(&self.events(), &object.to_string())
    }

    /// Keeps the header and the first `epochs` rows of `metrics.csv` (rows written after the checkpoint a resume
    /// starts from are written again).
    ///
    /// # Errors
    /// [`TrainError::Io`].
    pub fn truncate_metrics(&self, epochs: usize, header: &str) -> Result<(), TrainError> {
        let path = self.metrics();
        let text = fs::read_to_string(&path).unwrap_or_default();
        let mut lines: Vec<&str> = text.lines().collect();
        if lines.first() != Some(&header) {
            lines = vec![header];
        }
        lines.truncate(epochs + 1);
        let mut out = lines.join("\n");
        out.push('\n');
        write_atomic(&path, out.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
            epsilon: vec![0.2; 3],
            sigma: vec![0.05; 3],
            std_scale: vec![1.0; 3],
            update_ms: Some(7.5),
        };
        let header = metrics_header(3);
        assert_eq!(header.split(',').count(), m.to_csv().split(',').count());
        assert!(header.starts_with("epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return"));
        assert!(header.contains("chained_success_2,direct_success_0") && header.ends_with("std_scale_2"));
    }
}
