//! The training loop: lockstep rollouts with abstract demonstrations, updates, per-subgoal tests, checkpoints.
//!
//! The rooms: this file sets a run up and drives its epochs; `rollout` steps the training episodes and updates,
//! `evaluation` tests the policy, `checkpoint` saves and loads.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use cairn_agents::Learner;
use cairn_demo::{Decomposition, Demonstrator, Task};
use cairn_env::{EnvSpec, GoalEnv};
use cairn_explore::Exploration;
use cairn_her::{Batch, ReplayBuffer, Shapes};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use cairn_run_dir::{
    Committed, Disk, EpochMetrics, ExplorationColumns, Fallback, FinalEvaluation, Provenance, Refusal, RunDir, RunLock,
    State, Summary, TrainingEpisodes, checkpoints, metrics_header_with,
};

use crate::agent::Agent;
use crate::{ExplorationInputs, TrainConfig, TrainError};

mod checkpoint;
mod evaluation;
mod rollout;
mod setup;

pub use setup::Setup;
use setup::{Parts, make_learner};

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
    /// Training episodes by plan and how many reached the final goal (absent from checkpoints written before it).
    #[serde(default)]
    training: TrainingEpisodes,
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

/// The provenance of this process taking a run over in `role` after `epoch` epochs: this crate's version and the
/// commit it was built from (`build.rs`).
fn this_process(role: &str, epoch: usize) -> Provenance {
    Provenance::of_this_process(
        role,
        epoch,
        env!("CARGO_PKG_VERSION"),
        option_env!("CAIRN_GIT_COMMIT"),
        option_env!("CAIRN_GIT_DIRTY").map(|dirty| dirty == "true"),
    )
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
    /// A run of `task` learnt by `agent` (a shipped one from [`agent::shipped`](crate::agent::shipped), or a
    /// user's own [`Agent`]): `Trainer::setup(task, agent).create(config, out)`, `.resume(dir)`, `.open(dir)`.
    #[must_use]
    pub fn setup(task: Task, agent: Agent) -> Setup {
        Setup::new(task, agent)
    }

    /// Sets up a new run of `task` in `out/<run name>/`, writing `config.toml` (the directory may exist holding
    /// only logs). `config.run.task` must be the task's name.
    ///
    /// # Errors
    /// An invalid configuration, a task of another name, a decomposition that does not fit the task's env, or a
    /// run directory that already holds a run.
    pub fn create(task: Task, config: TrainConfig, out: &Path) -> Result<Self, TrainError> {
        Self::create_with(task, Parts::default(), config, out)
    }

    pub(super) fn create_with(task: Task, parts: Parts, config: TrainConfig, out: &Path) -> Result<Self, TrainError> {
        let agent = match parts.agent {
            Some(agent) => agent,
            None => crate::agent::find(&config.run.algo)?,
        };
        config.validate_for(&agent)?;
        let dir = out.join(config.run_name());
        check_task(&task, &config, &dir)?;
        let disk = Disk::new();
        if !dir.is_dir() {
            disk.create_dir(&dir)?;
        }
        let lock = RunLock::acquire(&dir)?;
        let paths = RunDir::new(dir);
        clear_unstarted(&disk, &paths)?;
        let mut trainer = Self::build(task, agent, config, paths, true)?;
        trainer.disk = disk;
        trainer.lock = Some(lock);
        trainer.provenance.push(this_process("created", 0));
        trainer.disk.write_atomic(&trainer.paths.config(), trainer.config_text()?.as_bytes())?;
        let header = trainer.metrics_columns.join(",");
        trainer.metrics_columns = trainer.paths.settle_metrics(&trainer.disk, 0, &header)?;
        trainer.paths.settle_events(&trainer.disk)?;
        let name = trainer.config.run_name();
        trainer.paths.event(&trainer.disk, 0.0, "start", serde_json::json!({ "name": name }))?;
        Ok(trainer)
    }

    /// Continues the run of `task` in `dir` from its last checkpoint (or from the start if it has none yet). The
    /// task is the one the run was created with: its name is checked against `config.toml`, its env's spec
    /// against the checkpoint's. [`read_config`](crate::run_dir::read_config) gives the task's name first.
    ///
    /// # Errors
    /// A missing or malformed `config.toml`, a corrupt checkpoint, a lost one (files that show committed epochs
    /// without a checkpoint pointer), a checkpoint of another configuration, or another task; the run directory is
    /// left as it was. [`TrainError::Resume`]'s [`Refusal`] says which, and names the checkpoint
    /// [`Trainer::resume_falling_back`] would use.
    pub fn resume(task: Task, dir: &Path) -> Result<Self, TrainError> {
        Self::resume_with(task, Parts::default(), dir)
    }

    /// Continues the run of `task` in `dir` as [`Trainer::resume`] does, except that a damaged latest checkpoint,
    /// or a lost pointer, falls back to the newest older checkpoint whose files all verify: the pointer is moved
    /// to it and a `fallback` event names what was passed over; the epochs after it are trained again.
    ///
    /// # Errors
    /// As [`Trainer::resume`], where no checkpoint verifies.
    pub fn resume_falling_back(task: Task, dir: &Path) -> Result<Self, TrainError> {
        Self::resume_with(task, Parts { fallback: Fallback::Previous, ..Parts::default() }, dir)
    }

    pub(super) fn resume_with(task: Task, parts: Parts, dir: &Path) -> Result<Self, TrainError> {
        if !dir.join("config.toml").is_file() {
            let detail = "config.toml: no such file (not a run directory)".to_string();
            return Err(TrainError::refused(dir, Refusal::Config { detail }));
        }
        let lock = RunLock::acquire(dir)?;
        let mut trainer = Self::load(task, parts, dir, true)?;
        trainer.lock = Some(lock);
        if let Some((checkpoint, Some(passed_over))) = trainer.loaded.clone() {
            checkpoints::point_to(&trainer.disk, &checkpoint)?;
            let fields = serde_json::json!({ "checkpoint": checkpoint.number, "passed_over": passed_over });
            trainer.paths.event(&trainer.disk, trainer.progress.wall_seconds, "fallback", fields)?;
        }
        trainer.provenance.push(this_process("resumed", trainer.progress.epoch));
        let header = trainer.metrics_columns.join(",");
        trainer.metrics_columns = trainer.paths.settle_metrics(&trainer.disk, trainer.progress.epoch, &header)?;
        trainer.paths.settle_events(&trainer.disk)?;
        let p = &trainer.progress;
        let fields = serde_json::json!({ "epoch": p.epoch, "cycle": p.cycle });
        trainer.paths.event(&trainer.disk, p.wall_seconds, "resume", fields)?;
        Ok(trainer)
    }

    /// Loads the run of `task` in `dir` at its last checkpoint without writing anything, for evaluation and
    /// rendering; it works while another process trains the run. Training a run opened this way is refused: use
    /// [`Trainer::resume`].
    ///
    /// # Errors
    /// As [`Trainer::resume`], except that a run being trained elsewhere is no error.
    pub fn open(task: Task, dir: &Path) -> Result<Self, TrainError> {
        Self::load(task, Parts::default(), dir, true)
    }

    /// Loads the policy of the run of `task` in `dir` at its last checkpoint, for evaluation and rendering: as
    /// [`Trainer::open`], without the replay (neither read nor allocated), and from one checkpoint even while
    /// another process trains the run (the trainer keeps the checkpoint before the last until its next save; a
    /// checkpoint removed while it is read is read again from the new pointer).
    ///
    /// # Errors
    /// As [`Trainer::open`].
    pub fn open_policy(task: Task, dir: &Path) -> Result<Self, TrainError> {
        Self::open_policy_with(task, Parts::default(), dir)
    }

    pub(super) fn open_policy_with(task: Task, parts: Parts, dir: &Path) -> Result<Self, TrainError> {
        const ATTEMPTS: usize = 3;
        let checkpoints = RunDir::new(dir).checkpoints();
        let committed_dir = || checkpoints::committed(&checkpoints).ok().flatten().map(|c| c.dir);
        let mut attempt = 1;
        loop {
            let before = committed_dir();
            match Self::load(task.clone(), parts.clone(), dir, false) {
                Err(_) if attempt < ATTEMPTS && committed_dir() != before => attempt += 1,
                result => return result,
            }
        }
    }

    /// Opens the run in `dir` at the checkpoint [`RunDir::state`] decides on (with or without its replay), or at
    /// its start when it has none, refusing a run whose files show one was committed. Without an `agent`, the
    /// shipped one of `run.algo`.
    pub(super) fn load(task: Task, parts: Parts, dir: &Path, with_replay: bool) -> Result<Self, TrainError> {
        let paths = RunDir::new(dir);
        let config_error = |detail: String| TrainError::refused(dir, Refusal::Config { detail });
        let text = std::fs::read_to_string(paths.config()).map_err(|e| config_error(format!("config.toml: {e}")))?;
        let config = TrainConfig::from_toml(&text).map_err(|e| config_error(e.to_string()))?;
        let agent = match parts.agent {
            Some(agent) => agent,
            None => crate::agent::find(&config.run.algo).map_err(|e| config_error(e.to_string()))?,
        };
        config.validate_for(&agent).map_err(|e| config_error(e.to_string()))?;
        check_task(&task, &config, dir)?;
        let (checkpoint, mut passed_over) = match paths.state(parts.fallback)? {
            State::Fresh => (None, None),
            State::Resume { checkpoint, fallback_from } => (Some(checkpoint), fallback_from),
            State::Finished { checkpoint: Some(checkpoint), .. } => (Some(checkpoint), None),
            State::Finished { checkpoint: None, summary } => {
                let evidence = format!("summary.json says the run finished {} epochs", summary.epochs_done);
                let newest = checkpoints::fallback(&paths.checkpoints(), u64::MAX).map(|c| c.number);
                return Err(TrainError::refused(dir, Refusal::Lost { evidence, newest }));
            }
            State::Refused(refusal) => return Err(TrainError::refused(dir, refusal)),
        };
        let mut trainer = Self::build(task, agent, config, paths, with_replay)?;
        if let Some(mut checkpoint) = checkpoint {
            let mismatch = |other: TrainError, at: &Committed| {
                let detail = format!("checkpoint {}: {other}", at.dir.display());
                TrainError::refused(dir, Refusal::Mismatch { detail })
            };
            match trainer.load_checkpoint(&checkpoint, &text, with_replay) {
                Err(TrainError::Resume { reason: reason @ Refusal::Damaged { previous: Some(_), .. }, .. })
                    if parts.fallback == Fallback::Previous =>
                {
                    checkpoint = checkpoints::fallback(&trainer.paths.checkpoints(), checkpoint.number)
                        .ok_or_else(|| TrainError::refused(dir, reason.clone()))?;
                    passed_over = Some(reason.to_string());
                    trainer.load_checkpoint(&checkpoint, &text, with_replay).map_err(|e| match e {
                        TrainError::Resume { .. } | TrainError::TaskMismatch { .. } => e,
                        other => mismatch(other, &checkpoint),
                    })?;
                }
                Err(e @ (TrainError::Resume { .. } | TrainError::TaskMismatch { .. })) => return Err(e),
                Err(other) => return Err(mismatch(other, &checkpoint)),
                Ok(()) => {}
            }
            trainer.loaded = Some((checkpoint, passed_over));
        }
        // A process that wrote the run after its last checkpoint without checkpointing itself (it changed the
        // budget, then stopped) is in `summary.json`'s list, which extends the checkpoint's.
        if let Ok(summary) = Summary::read(&trainer.paths.dir)
            && summary.provenance.len() > trainer.provenance.len()
            && summary.provenance.starts_with(&trainer.provenance)
        {
            trainer.provenance = summary.provenance;
        }
        Ok(trainer)
    }

    /// The parts of a run at its start. Without `with_replay` the replay is the smallest that holds one episode
    /// (the run is read-only then, for its policy).
    fn build(
        task: Task,
        agent: Agent,
        config: TrainConfig,
        paths: RunDir,
        with_replay: bool,
    ) -> Result<Self, TrainError> {
        let task = match &config.run.decomposition {
            Some(file) => task.with_decomposition(Decomposition::from_file(file)?),
            None => task,
        };
        let bound = task.bind()?;
        let subgoal_names = bound.labels();
        let subgoal_count = subgoal_names.len();
        let demonstrator = Demonstrator::new(config.demonstrator, bound)?;
        let before = crate::memory::resident_bytes();
        let first = task.make_env();
        let env_bytes =
            crate::memory::resident_bytes().zip(before).map_or(0, |(after, before)| after.saturating_sub(before));
        let spec = first.spec().clone();
        crate::memory::check(&config, &agent, &spec, with_replay, env_bytes)?;
        let train_envs: Vec<_> =
            std::iter::once(first).chain((1..config.schedule.lockstep).map(|_| task.make_env())).collect();
        let test_envs: Vec<_> = (0..config.schedule.test_episodes).map(|_| task.make_env()).collect();
        let learner = make_learner(&config, &agent, &spec)?;
        let her = if with_replay {
            config.her
        } else {
            cairn_her::HerConfig { capacity: spec.max_episode_steps + 1, ..config.her }
        };
        let buffer = ReplayBuffer::new(Shapes::of_spec(&spec), her)?;
        let explorer: Box<dyn Exploration> = match agent.own_exploration() {
            Some(own) => {
                let inputs =
                    ExplorationInputs { spec: &spec, subtasks: subgoal_count, adaptive: config.exploration.adaptive };
                own.exploration(&config.table(own.name()), &inputs)?
            }
            None => Box::new(config.exploration.init(subgoal_count)?),
        };
        let header = metrics_header_with(subgoal_count, &explorer.columns());
        let metrics_columns = header.split(',').map(str::to_string).collect();
        let rng = ChaCha8Rng::seed_from_u64(config.run.seed);
        let progress = Progress {
            epoch: 0,
            cycle: 0,
            episodes: 0,
            env_steps: 0,
            updates: 0,
            wall_seconds: 0.0,
            last_success: 0.0,
            best_success: 0.0,
            epochs: config.run.epochs,
            cycles_per_epoch: config.schedule.cycles_per_epoch,
            held: 0,
            accumulator: Accumulator::default(),
        };
        Ok(Self {
            task,
            config,
            paths,
            spec,
            demonstrator,
            train_envs,
            test_envs,
            learner,
            buffer,
            explorer,
            batch: Batch::new(),
            rng,
            progress,
            started: Instant::now(),
            subgoal_names,
            update_clock: UpdateClock::default(),
            lock: None,
            provenance: Vec::new(),
            final_evaluation: None,
            disk: Disk::new(),
            metrics_columns,
            loaded: None,
        })
    }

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

    /// Writes `summary.json` as the run stands (finished once every planned epoch is done).
    fn write_summary(&self) -> Result<Summary, TrainError> {
        let r = &self.config.run;
        let summary = Summary {
            name: self.config.run_name(),
            task: r.task.clone(),
            algo: r.algo.name().into(),
            variant: r.variant.name().into(),
            seed: r.seed,
            profile: r.profile.clone(),
            epochs_planned: r.epochs,
            epochs_done: self.progress.epoch,
            finished: (self.progress.epoch >= r.epochs || self.stopped_early()) && self.evaluated(),
            stopped_early: self.progress.epoch < r.epochs && self.stopped_early(),
            final_success: self.progress.last_success,
            best_success: self.progress.best_success,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            subgoals: self.subgoal_names.clone(),
            final_evaluation: self.final_evaluation.clone().filter(|e| e.epoch == self.progress.epoch),
            provenance: self.provenance.clone(),
        };
        let text = serde_json::to_string_pretty(&summary).map_err(|e| TrainError::io(self.paths.summary(), e))?;
        self.disk.write_atomic(&self.paths.summary(), text.as_bytes())?;
        Ok(summary)
    }

    /// Whether the final evaluation the schedule asks for (if any) was made at the epoch the run stands at.
    fn evaluated(&self) -> bool {
        self.config.schedule.final_test_episodes == 0
            || self.final_evaluation.as_ref().is_some_and(|e| e.epoch == self.progress.epoch)
    }

    fn finish_epoch(&mut self, stop: &AtomicBool) -> Result<EpochMetrics, TrainError> {
        let tests = self.epoch_tests(stop)?;
        let k_count = self.subgoal_names.len();
        // Parameters in force during the epoch, then the adaptive record moves (chained tests feed it).
        let values =
            (0..k_count).map(|k| self.explorer.parameters(k, self.progress.env_steps)).collect::<Result<_, _>>()?;
        let exploration = ExplorationColumns { names: self.explorer.columns(), values };
        self.explorer.update(&tests.chained)?;
        let acc = std::mem::take(&mut self.progress.accumulator);
        let mean = |sum: f64, n: u64| (n > 0).then(|| (sum / n as f64) as f32);
        self.progress.epoch += 1;
        self.progress.cycle = 0;
        let final_success = tests.direct[k_count - 1];
        self.progress.last_success = final_success;
        self.progress.best_success = self.progress.best_success.max(final_success);
        let reached = final_success >= self.config.schedule.early_stop_success;
        self.progress.held = if reached { self.progress.held + 1 } else { 0 };
        let metrics = EpochMetrics {
            epoch: self.progress.epoch,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            final_success,
            mean_return: tests.final_return,
            critic_loss: mean(acc.critic_loss, acc.updates),
            actor_loss: mean(acc.actor_loss, acc.actor_updates),
            q_mean: mean(acc.q_mean, acc.updates),
            temperature: acc.temperature,
            chained: tests.chained,
            direct: tests.direct,
            exploration,
            update_ms: self.update_clock.take_mean_ms(),
            training: acc.training,
        };
        self.disk.append_line(&self.paths.metrics(), &metrics.to_csv_with(&self.metrics_columns))?;
        self.save_checkpoint()?;
        self.write_summary()?;
        self.paths.event(
            &self.disk,
            metrics.wall_seconds,
            "epoch",
            serde_json::json!({
                "epoch": metrics.epoch,
                "final_success": final_success,
                "update_ms": metrics.update_ms,
                "training": metrics.training,
            }),
        )?;
        Ok(metrics)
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

/// Clears what a run killed before its first checkpoint left in its directory (under the run's lock): nothing
/// there can be resumed, and a fresh start trains the same epochs again. Refuses a directory that holds a run with
/// a checkpoint, or one whose files show it had one ([`RunDir::state`]).
fn clear_unstarted(disk: &Disk, paths: &RunDir) -> Result<(), TrainError> {
    let holds_run = |reason: &'static str| TrainError::HoldsRun { path: paths.dir.clone(), reason };
    match paths.state(Fallback::Refuse)? {
        State::Fresh => {}
        State::Resume { .. } | State::Finished { .. } => return Err(holds_run("it has a checkpoint")),
        State::Refused(_) => return Err(holds_run("its files show a committed checkpoint")),
    }
    for file in [paths.config(), paths.metrics(), paths.summary()] {
        disk.remove_file(&file)?;
    }
    Ok(())
}

/// Refuses a task whose name is not the run's.
fn check_task(task: &Task, config: &TrainConfig, dir: &Path) -> Result<(), TrainError> {
    if task.name() == config.run.task {
        return Ok(());
    }
    Err(TrainError::TaskMismatch {
        path: dir.to_path_buf(),
        expected: config.run.task.clone(),
        got: format!("task `{}`", task.name()),
    })
}

/// The run directory a configuration would use under `out`.
#[must_use]
pub fn run_dir(config: &TrainConfig, out: &Path) -> PathBuf {
    out.join(config.run_name())
}
