//! Checkpoints: the learner, the replay and the trainer's state, written atomically; loading them back; and
//! changing a resumed run's epoch budget, the one field of its configuration a checkpoint does not fix.

use std::path::Path;
use std::time::Instant;

use cairn_env::EnvSpec;
use cairn_explore::AdaptiveRecord;
use cairn_her::{ReplayBuffer, Shapes};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{Progress, Trainer};
use crate::run_dir::write_atomic;
use crate::{TrainConfig, TrainError};

const STATE_FORMAT: u32 = 1;

/// The JSON part of a trainer checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TrainerState {
    format: u32,
    config: String,
    progress: Progress,
    rng: (String, [u8; 32], u64),
    record: Option<AdaptiveRecord>,
    /// The spec of the task's env, checked when the run is resumed with a task handed in again (absent in
    /// checkpoints written before it was recorded).
    #[serde(default)]
    spec: Option<EnvSpec>,
}

impl Trainer {
    /// Writes `checkpoints/latest` atomically: a complete `.partial` directory renamed over the old one.
    pub(super) fn save_checkpoint(&mut self) -> Result<(), TrainError> {
        let checkpoints = self.paths.checkpoints();
        std::fs::create_dir_all(&checkpoints).map_err(|e| TrainError::io(&checkpoints, e))?;
        let partial = checkpoints.join(".partial");
        if partial.exists() {
            std::fs::remove_dir_all(&partial).map_err(|e| TrainError::io(&partial, e))?;
        }
        std::fs::create_dir_all(&partial).map_err(|e| TrainError::io(&partial, e))?;
        self.learner.save(&partial.join("learner"))?;
        self.buffer.save(partial.join("replay.bin"))?;
        let mut progress = self.progress.clone();
        progress.wall_seconds = self.wall_seconds();
        let state = TrainerState {
            format: STATE_FORMAT,
            config: self.config.to_toml()?,
            progress,
            rng: (self.rng.get_word_pos().to_string(), self.rng.get_seed(), self.rng.get_stream()),
            record: self.explorer.record().cloned(),
            spec: Some(self.spec.clone()),
        };
        let text = serde_json::to_string_pretty(&state).map_err(|e| TrainError::io(&partial, e))?;
        write_atomic(&partial.join("state.json"), text.as_bytes())?;
        let latest = self.paths.latest();
        let old = checkpoints.join(".old");
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| TrainError::io(&old, e))?;
        }
        if latest.exists() {
            std::fs::rename(&latest, &old).map_err(|e| TrainError::io(&latest, e))?;
        }
        std::fs::rename(&partial, &latest).map_err(|e| TrainError::io(&latest, e))?;
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| TrainError::io(&old, e))?;
        }
        self.paths.event(
            self.wall_seconds(),
            "checkpoint",
            serde_json::json!({ "epoch": self.progress.epoch, "cycle": self.progress.cycle }),
        )
    }

    /// Loads the checkpoint in `dir`, refusing one of another configuration or another env.
    pub(super) fn load_checkpoint(&mut self, dir: &Path, config_text: &str) -> Result<(), TrainError> {
        let refuse = |reason: String| TrainError::Resume { path: self.paths.dir.clone(), reason };
        let text =
            std::fs::read_to_string(dir.join("state.json")).map_err(|e| refuse(format!("checkpoint state: {e}")))?;
        let state: TrainerState =
            serde_json::from_str(&text).map_err(|e| refuse(format!("checkpoint state is malformed: {e}")))?;
        if state.format != STATE_FORMAT {
            return Err(refuse(format!("checkpoint format {} is not {STATE_FORMAT}", state.format)));
        }
        let mut saved = TrainConfig::from_toml(&state.config).map_err(|e| refuse(e.to_string()))?;
        let current = TrainConfig::from_toml(config_text).map_err(|e| refuse(e.to_string()))?;
        // The budget bounds the loop and nothing else (no schedule reads it), so `config.toml`'s may differ: it
        // is how `Trainer::set_epochs` extends a run, and it survives a kill before the next checkpoint.
        saved.run.epochs = current.run.epochs;
        if saved != current {
            return Err(refuse("config.toml differs from the configuration the checkpoint was written with; a resumed run keeps its configuration (only run.epochs may change: `cairn train --resume DIR --epochs N`)".into()));
        }
        if let Some(spec) = &state.spec
            && *spec != self.spec
        {
            return Err(TrainError::TaskMismatch {
                path: self.paths.dir.clone(),
                expected: self.config.run.task.clone(),
                got: format!(
                    "an env whose spec differs from the one the run was trained on ({})",
                    spec_difference(spec, &self.spec)
                ),
            });
        }
        let buffer = ReplayBuffer::load(dir.join("replay.bin"), Shapes::of_spec(&self.spec))?;
        self.learner.load(&dir.join("learner"))?;
        if let Some(record) = state.record {
            self.explorer.restore_record(record)?;
        }
        let (word_pos, seed, stream) = state.rng;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(word_pos.parse().map_err(|_| refuse("bad RNG position".into()))?);
        self.rng = rng;
        self.buffer = buffer;
        self.progress = state.progress;
        self.progress.epochs = self.config.run.epochs;
        self.started = Instant::now();
        Ok(())
    }

    /// Sets the run's epoch budget to `epochs` (`run.epochs`), to train a resumed run further than it was planned
    /// (or stop it sooner). Every other field stays as the run was created, and the epochs already trained are
    /// kept, so a run extended from N to M epochs has the metrics of one planned for M from the start. The new
    /// budget is written to `config.toml` (and `summary.json`) at once and logged as an `epochs` event.
    ///
    /// # Errors
    /// A run opened read-only ([`Trainer::open`]); `epochs` of 0, or fewer than the epochs trained or begun
    /// (`run.epochs` is named); I/O errors writing `config.toml`. Nothing is changed then.
    pub fn set_epochs(&mut self, epochs: usize) -> Result<(), TrainError> {
        if self.lock.is_none() {
            return Err(TrainError::Config(format!(
                "{} was opened read-only (Trainer::open); change its epochs through Trainer::resume",
                self.paths.dir.display()
            )));
        }
        let begun = self.progress.epoch + usize::from(self.progress.cycle > 0);
        if epochs == 0 || epochs < begun {
            return Err(TrainError::Config(format!(
                "run.epochs = {epochs} is out of range: the run has {begun} epoch(s) trained or begun, so at least {}",
                begun.max(1)
            )));
        }
        let from = self.config.run.epochs;
        if epochs == from {
            return Ok(());
        }
        let mut config = self.config.clone();
        config.run.epochs = epochs;
        write_atomic(&self.paths.config(), config.to_toml()?.as_bytes())?;
        self.config = config;
        self.progress.epochs = epochs;
        if self.progress.epoch > 0 {
            // `summary.json` exists once an epoch is done; it now says how far the new budget is from done.
            self.write_summary()?;
        }
        self.paths.event(self.wall_seconds(), "epochs", serde_json::json!({ "from": from, "to": epochs }))
    }
}

/// The first field in which two specs differ, in words.
fn spec_difference(saved: &EnvSpec, given: &EnvSpec) -> String {
    let field = if saved.name != given.name {
        format!("env `{}` against `{}`", saved.name, given.name)
    } else if saved.observation_layout != given.observation_layout {
        format!("observation layout `{}` against `{}`", saved.observation_layout, given.observation_layout)
    } else if saved.goal_layout != given.goal_layout {
        format!("goal layout `{}` against `{}`", saved.goal_layout, given.goal_layout)
    } else if saved.action_space != given.action_space {
        format!("actions {} against {}", saved.action_space, given.action_space)
    } else if saved.max_episode_steps != given.max_episode_steps {
        format!("{} steps an episode against {}", saved.max_episode_steps, given.max_episode_steps)
    } else {
        "its reward or termination".to_string()
    };
    format!("trained on: {field}")
}
