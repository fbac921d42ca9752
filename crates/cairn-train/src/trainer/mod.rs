//! The training loop: lockstep rollouts with abstract demonstrations, updates, per-subgoal tests, checkpoints.
//!
//! The rooms: this file holds a run's state and drives its epochs; `open` makes and opens runs, `rollout` steps the
//! training episodes and updates, `evaluation` tests the policy, `epoch` ends an epoch and writes the summary,
//! `checkpoint` saves and loads.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use cairn_agents::Learner;
use cairn_demo::{Demonstrator, Task};
use cairn_env::{EnvSpec, GoalEnv};
use cairn_explore::Exploration;
use cairn_her::{Batch, ReplayBuffer};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use cairn_run_dir::{
    Committed, Disk, EpochMetrics, FinalEvaluation, Provenance, RunDir, RunLock, Summary, TrainingEpisodes,
};

use crate::demonstrations::Demonstrations;
use crate::{TrainConfig, TrainError};

mod checkpoint;
mod epoch;
mod evaluation;
mod open;
mod rollout;
mod setup;

pub use setup::Setup;

/// What the trainer tells its caller as it goes (progress bars, logs).
pub trait Observer {
    /// After every cycle.
    fn cycle(&mut self, _progress: &Progress) {}
    /// After every epoch's test.
    fn epoch(&mut self, _metrics: &EpochMetrics) {}
}

/// An observer that ignores everything.
#[derive(Debug, Default)]
pub struct Quiet;
impl Observer for Quiet {}

/// Running sums of one epoch's update statistics.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
struct Accumulator {
    critic_loss: f64,
    q_mean: f64,
    updates: u64,
    actor_loss: f64,
    actor_updates: u64,
    temperature: Option<f32>,
    /// Sums of the behaviour-cloning term's loss and Q-filter share over the actor updates that had demonstration
    /// rows, and their count (absent from checkpoints written before motion-level demonstrations).
    #[serde(default)]
    cloning_loss: f64,
    #[serde(default)]
    cloning_accepted: f64,
    #[serde(default)]
    cloning_updates: u64,
    /// Training episodes by plan and how many reached the final goal (absent from checkpoints written before it).
    #[serde(default)]
    training: TrainingEpisodes,
    /// Training episodes started in a state of a scripted demonstration (`demonstrations.starts`; absent from
    /// checkpoints written before it).
    #[serde(default)]
    demonstration_starts: u64,
    /// Of those, how many were drawn to hand over at each subgoal (indexed by subgoal; a replay that runs out of
    /// actions hands over sooner; absent from checkpoints written before it).
    #[serde(default)]
    demonstration_starts_at: Vec<u64>,
}

/// Where a run stands; saved in every checkpoint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Completed epochs.
    pub epoch: usize,
    /// Completed cycles of the running epoch.
    pub cycle: usize,
    /// Training episodes so far.
    pub episodes: u64,
    /// Training env steps so far.
    pub env_steps: u64,
    /// Updates so far.
    pub updates: u64,
    /// Training wall time before this session.
    pub wall_seconds: f64,
    /// Final-goal success of the last test.
    pub last_success: f32,
    /// Best final-goal success so far.
    pub best_success: f32,
    /// Epochs planned.
    pub epochs: usize,
    /// Cycles per epoch.
    pub cycles_per_epoch: usize,
    /// The epoch tests running, up to the last, whose final-goal success reached `schedule.early_stop_success`
    /// (absent from checkpoints written before it: 0).
    #[serde(default)]
    pub held: usize,
    /// The chained test success per subgoal at the end of the last epoch (empty before the first test; absent from
    /// checkpoints written before it: empty until the next test).
    #[serde(default)]
    pub chained: Vec<f32>,
    accumulator: Accumulator,
}

/// A run: everything needed to train one configuration and seed.
pub struct Trainer {
    task: Task,
    config: TrainConfig,
    paths: RunDir,
    spec: EnvSpec,
    demonstrator: Demonstrator,
    train_envs: Vec<Box<dyn GoalEnv>>,
    test_envs: Vec<Box<dyn GoalEnv>>,
    learner: Box<dyn Learner>,
    buffer: ReplayBuffer,
    /// The motion-level demonstrations of a `mo` or `admo` run (with the replay only).
    demonstrations: Option<Demonstrations>,
    explorer: Box<dyn Exploration>,
    batch: Batch,
    rng: ChaCha8Rng,
    progress: Progress,
    started: Instant,
    subgoal_names: Vec<String>,
    update_clock: UpdateClock,
    /// Held by runs that write their directory ([`Trainer::create`], [`Trainer::resume`]).
    lock: Option<RunLock>,
    /// The processes that trained the run, this one last once it writes the run (saved in checkpoints).
    provenance: Vec<Provenance>,
    /// The final evaluation of this process's last finished `run`, for `summary.json`.
    final_evaluation: Option<FinalEvaluation>,
    /// Every write to the run directory goes through it: durable steps in order, counted.
    disk: Disk,
    /// The columns of the run's `metrics.csv`, which it keeps (another version's header included).
    metrics_columns: Vec<String>,
    /// The checkpoint the run was loaded from, and the damaged or lost one a fallback passed over for it.
    loaded: Option<(Committed, Option<String>)>,
}

/// Wall time spent in updates since the epoch began (or the run resumed); not saved, being wall-clock.
#[derive(Debug, Default)]
struct UpdateClock {
    seconds: f64,
    updates: u64,
}

impl UpdateClock {
    /// Mean milliseconds an update, and a fresh clock.
    fn take_mean_ms(&mut self) -> Option<f64> {
        let clock = std::mem::take(self);
        (clock.updates > 0).then(|| clock.seconds * 1e3 / clock.updates as f64)
    }
}

impl Trainer {
    /// The run directory.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.paths.dir
    }

    /// The task being trained (with the decomposition in force: `run.decomposition`'s file, if one was given).
    #[must_use]
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// The resolved configuration.
    #[must_use]
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// Where the run stands.
    #[must_use]
    pub fn progress(&self) -> &Progress {
        &self.progress
    }

    /// The learner being trained (for inspection: its normalisers, its update count).
    #[must_use]
    pub fn learner(&self) -> &dyn Learner {
        self.learner.as_ref()
    }

    /// The subgoal labels, in order.
    #[must_use]
    pub fn subgoal_names(&self) -> &[String] {
        &self.subgoal_names
    }

    /// The processes that trained the run, in order (its creation and each resume; this one last when it writes
    /// the run). Runs written before provenance was recorded list only their later resumes.
    #[must_use]
    pub fn provenance(&self) -> &[Provenance] {
        &self.provenance
    }

    /// `config.toml`'s text: a comment naming the process that writes it, then the configuration.
    fn config_text(&self) -> Result<String, TrainError> {
        let comment = self.provenance.last().map(Provenance::comment).unwrap_or_default();
        Ok(comment + &self.config.to_toml()?)
    }

    fn wall_seconds(&self) -> f64 {
        self.progress.wall_seconds + self.started.elapsed().as_secs_f64()
    }

    /// Whether the run finished at its present budget: every planned epoch done, its final evaluation (if the
    /// schedule asks for one) made and `summary.json` written saying so. [`run`](Self::run) then trains nothing and
    /// writes nothing; [`set_epochs`](Self::set_epochs) to a larger budget trains it further.
    #[must_use]
    pub fn is_finished(&self) -> bool {
        self.finished_summary().is_some()
    }

    /// `summary.json` of a run that finished at its present budget and position, if it did.
    fn finished_summary(&self) -> Option<Summary> {
        let (progress, run) = (&self.progress, &self.config.run);
        if (progress.epoch < run.epochs && !self.stopped_early()) || progress.cycle > 0 {
            return None;
        }
        let summary = Summary::read(&self.paths.dir).ok()?;
        let evaluated = summary.final_evaluation.is_some() || self.config.schedule.final_test_episodes == 0;
        (summary.finished && evaluated && summary.epochs_done == progress.epoch && summary.epochs_planned == run.epochs)
            .then_some(summary)
    }

    /// Whether the run has held `schedule.early_stop_success` for `schedule.early_stop_tests` epoch tests running
    /// (never when that is 0), which ends it before its planned epochs.
    #[must_use]
    pub fn stopped_early(&self) -> bool {
        let schedule = &self.config.schedule;
        schedule.early_stop_tests > 0 && self.progress.held >= schedule.early_stop_tests && self.progress.cycle == 0
    }

    /// Trains until every planned epoch is done (or the final goal's success has held for
    /// `schedule.early_stop_tests` tests running), or `stop` is raised (checked after every cycle: a checkpoint is
    /// written and [`TrainError::Interrupted`] returned). A run that [`is_finished`](Self::is_finished) is left as
    /// it is and its `summary.json` returned: a queue or a requeued job that resumes every run it lists changes
    /// no finished one.
    ///
    /// # Errors
    /// Any failure of the parts; I/O errors writing the run directory.
    pub fn run(&mut self, observer: &mut dyn Observer, stop: &AtomicBool) -> Result<Summary, TrainError> {
        if self.lock.is_none() {
            return Err(TrainError::ReadOnly { path: self.paths.dir.clone(), action: "train it" });
        }
        if let Some(summary) = self.finished_summary() {
            return Ok(summary);
        }
        // Subnormal floats in Adam's moments slow updates 1.5x; see `cairn_agents::flush_denormals`. Scoped: the
        // thread gets its mode back on every way out of `run`, so a host sharing it (Python) computes as before.
        let _float_mode = cairn_agents::flush_denormals_scoped();
        if stop.load(Ordering::SeqCst) {
            // Stopped before a cycle ran (a signal while the run loaded): the checkpoint is where the run stands.
            return Err(self.interrupted());
        }
        while self.progress.epoch < self.config.run.epochs && !self.stopped_early() {
            while self.progress.cycle < self.config.schedule.cycles_per_epoch {
                self.train_cycle()?;
                self.progress.cycle += 1;
                self.renew_lease()?;
                observer.cycle(&self.progress);
                if stop.load(Ordering::SeqCst) {
                    return Err(self.interrupt()?);
                }
            }
            let metrics = match self.finish_epoch(stop) {
                Err(TrainError::Interrupted { .. }) => return Err(self.interrupt()?),
                other => other?,
            };
            observer.epoch(&metrics);
        }
        self.final_evaluation = self.final_evaluation(stop)?;
        let summary = self.write_summary()?;
        self.paths.event(
            &self.disk,
            self.wall_seconds(),
            "finished",
            serde_json::json!({ "final_success": summary.final_success }),
        )?;
        Ok(summary)
    }

    /// Renews the writer's lease on the run directory (throttled), refusing to go on where another process took
    /// it over.
    pub(super) fn renew_lease(&mut self) -> Result<(), TrainError> {
        match &mut self.lock {
            Some(lock) => Ok(lock.renew()?),
            None => Ok(()),
        }
    }

    /// Stops the run where it stands: a checkpoint, an `interrupted` event, and the error to return.
    fn interrupt(&mut self) -> Result<TrainError, TrainError> {
        self.save_checkpoint()?;
        let fields = serde_json::json!({ "epoch": self.progress.epoch, "cycle": self.progress.cycle });
        self.paths.event(&self.disk, self.wall_seconds(), "interrupted", fields)?;
        Ok(self.interrupted())
    }

    /// The interruption error of the run as it stands.
    fn interrupted(&self) -> TrainError {
        TrainError::Interrupted { path: self.paths.dir.clone(), epoch: self.progress.epoch, cycle: self.progress.cycle }
    }

    /// A learner's divergence, placed in the run; other learner errors pass unchanged.
    fn diverged(&self, error: cairn_agents::AgentError) -> TrainError {
        match error {
            cairn_agents::AgentError::Diverged { .. } => TrainError::Diverged {
                path: self.paths.dir.clone(),
                epoch: self.progress.epoch + 1,
                cycle: self.progress.cycle + 1,
                update: self.progress.updates,
                source: error,
            },
            other => other.into(),
        }
    }
}

/// The run directory a configuration would use under `out`.
#[must_use]
pub fn run_dir(config: &TrainConfig, out: &Path) -> PathBuf {
    out.join(config.run_name())
}
