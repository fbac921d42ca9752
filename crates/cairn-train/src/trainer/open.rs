//! Making a run and opening one: `create` (a new run directory), `resume` (the writer, from the checkpoint
//! `RunDir::state` decides on, or a fallback), `open` and `open_policy` (read-only), and the parts of a run at its
//! start.

use std::path::Path;
use std::time::Instant;

use cairn_demo::{Decomposition, Demonstrator, Task};
use cairn_explore::Exploration;
use cairn_her::{Batch, ReplayBuffer, Shapes};
use cairn_run_dir::{
    Committed, Disk, Fallback, Provenance, Refusal, RunDir, RunLock, State, Summary, checkpoints, metrics_header_with,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::setup::{Parts, make_learner, n_step_discount};
use super::{Accumulator, Progress, Setup, Trainer, UpdateClock};
use crate::agent::Agent;
use crate::demonstrations::Demonstrations;
use crate::{ExplorationInputs, TrainConfig, TrainError};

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
        let mut fields = serde_json::json!({ "name": trainer.config.run_name() });
        if let Some(d) = &trainer.demonstrations {
            fields["demonstrations"] =
                serde_json::json!({ "episodes": d.episodes, "source": d.source, "rows_per_batch": d.rows });
        }
        trainer.paths.event(&trainer.disk, 0.0, "start", fields)?;
        Ok(trainer)
    }

    /// Continues the run of `task` in `dir` from its last checkpoint (or from the start if it has none yet). The
    /// task is the one the run was created with: its name is checked against `config.toml`, its env's spec
    /// against the checkpoint's. [`read_config`](crate::read_config) gives the task's name first.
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
                Err(TrainError::Resume { reason: reason @ Refusal::Damaged { previous: Some(n), .. }, .. })
                    if parts.fallback == Fallback::Previous =>
                {
                    // The refusal found the verified checkpoint before the damaged one; the load verifies it again.
                    checkpoint = checkpoints::numbered(&trainer.paths.checkpoints(), n);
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
        let discount = n_step_discount(&config, learner.as_ref())?;
        let mut buffer = ReplayBuffer::new(Shapes::of_spec(&spec), her)?;
        if let Some(gamma) = discount {
            buffer.set_discount(gamma)?;
        }
        let demonstrations = if with_replay && config.run.variant.replays_demonstrations() {
            // Replayed as episodes of the final task (the last subtask), which their desired goals are.
            let final_subtask = u16::try_from(subgoal_count - 1).unwrap_or(u16::MAX);
            let (d, s) = (&config.demonstrations, &config.schedule);
            let mut demonstrations = Demonstrations::load(d, &config.her, s.batch_size, &task, &spec, final_subtask)?;
            if let Some(gamma) = discount {
                demonstrations.buffer.set_discount(gamma)?;
            }
            Some(demonstrations)
        } else {
            None
        };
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
            chained: Vec::new(),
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
            demonstrations,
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
