//! Checkpoints: the learner, the replay and the trainer's state, committed in one step (`crate::checkpoints`);
//! loading them back; and changing a resumed run's epoch budget, the one field of its configuration a checkpoint
//! does not fix.

use std::time::Instant;

use cairn_demo::Decomposition;
use cairn_env::EnvSpec;
use cairn_her::{ReplayBuffer, Shapes};
use cairn_run_dir::Provenance;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use cairn_run_dir::{Committed, Refusal, checkpoints};

use super::{Progress, Trainer};
use crate::{TrainConfig, TrainError};

const STATE_FORMAT: u32 = 1;
/// A checkpoint's files: the trainer's state, the replay, the learner's directory.
const STATE: &str = "state.json";
const REPLAY: &str = "replay.bin";
const LEARNER: &str = "learner";

/// The JSON part of a trainer checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TrainerState {
    format: u32,
    config: String,
    progress: Progress,
    rng: (String, [u8; 32], u64),
    /// The exploration's state ([`cairn_explore::Exploration::state`]; the shipped explorer's is its adaptive
    /// record, as checkpoints written before exploration was a value hold it).
    record: Option<serde_json::Value>,
    /// The spec of the task's env, checked when the run is resumed with a task handed in again (absent in
    /// checkpoints written before it was recorded).
    #[serde(default)]
    spec: Option<EnvSpec>,
    /// The processes that trained the run so far (absent in checkpoints written before it was recorded).
    #[serde(default)]
    provenance: Vec<Provenance>,
    /// The decomposition in force, checked on resume (absent in checkpoints written before it was recorded).
    #[serde(default)]
    decomposition: Option<Decomposition>,
    /// The checksum of the motion-level demonstrations replayed (`mo`, `admo`).
    #[serde(default)]
    demonstrations: Option<u64>,
}

impl Trainer {
    /// Writes the next checkpoint and switches `checkpoints/LATEST` to it (the `checkpoints` module): every file
    /// fsynced and listed with its checksum before the one rename that commits it.
    pub(super) fn save_checkpoint(&mut self) -> Result<(), TrainError> {
        // A save removes checkpoints: only while this process still holds the run's lease.
        if let Some(lock) = &self.lock {
            lock.check()?;
        }
        let pending = checkpoints::begin(&self.disk, &self.paths.checkpoints())?;
        let learner_dir = pending.dir.join(LEARNER);
        self.disk.external::<TrainError>("save the learner", &learner_dir, || {
            self.learner.save(&learner_dir).map_err(|error| match error {
                cairn_agents::AgentError::NonFiniteWeights { .. } => TrainError::NonFiniteWeights {
                    path: self.paths.dir.clone(),
                    epoch: self.progress.epoch,
                    cycle: self.progress.cycle,
                    source: error,
                },
                other => other.into(),
            })
        })?;
        let replay = pending.dir.join(REPLAY);
        self.disk.external::<TrainError>("save the replay", &pending.dir, || Ok(self.buffer.save(&replay)?))?;
        let mut progress = self.progress.clone();
        progress.wall_seconds = self.wall_seconds();
        let state = TrainerState {
            format: STATE_FORMAT,
            config: self.config.to_toml()?,
            progress,
            rng: (self.rng.get_word_pos().to_string(), self.rng.get_seed(), self.rng.get_stream()),
            record: self.explorer.state(),
            spec: Some(self.spec.clone()),
            provenance: self.provenance.clone(),
            decomposition: Some(self.task.decomposition().clone()),
            demonstrations: self.demonstrations.as_ref().map(|d| d.digest),
        };
        let text = serde_json::to_string_pretty(&state).map_err(|e| TrainError::io(&pending.dir, e))?;
        self.disk.write_new(&pending.dir.join(STATE), text.as_bytes())?;
        pending.commit(&self.disk)?;
        self.paths.event(
            &self.disk,
            self.wall_seconds(),
            "checkpoint",
            serde_json::json!({ "epoch": self.progress.epoch, "cycle": self.progress.cycle }),
        )?;
        Ok(())
    }

    /// Loads `checkpoint` (its files verified against its manifest first), refusing one of another configuration,
    /// env or decomposition. Without `with_replay` the replay is neither verified nor loaded (evaluation needs only
    /// the policy).
    pub(super) fn load_checkpoint(
        &mut self,
        checkpoint: &Committed,
        config_text: &str,
        with_replay: bool,
    ) -> Result<(), TrainError> {
        let refuse = |detail: String| TrainError::refused(&self.paths.dir, Refusal::Mismatch { detail });
        checkpoints::verify(checkpoint, if with_replay { &[] } else { &[REPLAY] })?;
        let dir = &checkpoint.dir;
        let text = std::fs::read_to_string(dir.join(STATE)).map_err(|e| refuse(format!("checkpoint state: {e}")))?;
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
        if let Some(decomposition) = &state.decomposition
            && decomposition != self.task.decomposition()
        {
            let source =
                self.config.run.decomposition.as_ref().map_or_else(
                    || format!("task `{}`'s own", self.config.run.task),
                    |file| format!("the file {file}"),
                );
            return Err(refuse(format!(
                "the decomposition in force ({source}) differs from the one the run was trained with (kept in {}); \
                 a resumed run keeps its decomposition: restore the file, or train a new run",
                dir.join(STATE).display()
            )));
        }
        if let (Some(saved), Some(now)) = (state.demonstrations, &self.demonstrations)
            && saved != now.digest
        {
            return Err(refuse(format!(
                "the motion-level demonstrations ({}) differ from the ones the run was trained with; a resumed run \
                 replays the same episodes: restore the file, or train a new run",
                now.source
            )));
        }
        if with_replay {
            self.buffer =
                ReplayBuffer::load_expecting(dir.join(REPLAY), Shapes::of_spec(&self.spec), &self.config.her)?;
            if let Some(gamma) = self.learner.discount() {
                self.buffer.set_discount(gamma)?;
            }
        }
        self.learner.load(&dir.join(LEARNER))?;
        if let Some(record) = state.record {
            self.explorer.restore(record)?;
        }
        let (word_pos, seed, stream) = state.rng;
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(word_pos.parse().map_err(|_| refuse("bad RNG position".into()))?);
        self.rng = rng;
        self.progress = state.progress;
        self.progress.epochs = self.config.run.epochs;
        self.provenance = state.provenance;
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
            return Err(TrainError::ReadOnly { path: self.paths.dir.clone(), action: "change its epochs" });
        }
        let begun = self.progress.epoch + usize::from(self.progress.cycle > 0);
        if epochs == 0 || epochs < begun {
            return Err(TrainError::out_of_range(
                "run.epochs",
                epochs,
                format!("the run has {begun} epoch(s) trained or begun, so at least {}", begun.max(1)),
            ));
        }
        let from = self.config.run.epochs;
        if epochs == from {
            return Ok(());
        }
        let mut config = self.config.clone();
        config.run.epochs = epochs;
        let previous = std::mem::replace(&mut self.config, config);
        if let Err(error) = self.disk.write_atomic(&self.paths.config(), self.config_text()?.as_bytes()) {
            self.config = previous;
            return Err(error.into());
        }
        self.progress.epochs = epochs;
        if self.progress.epoch > 0 {
            // `summary.json` exists once an epoch is done; it now says how far the new budget is from done.
            self.write_summary()?;
        }
        let fields = serde_json::json!({ "from": from, "to": epochs });
        Ok(self.paths.event(&self.disk, self.wall_seconds(), "epochs", fields)?)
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
