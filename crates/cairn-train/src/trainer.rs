//! The training loop: lockstep rollouts with abstract demonstrations, updates, per-subgoal tests, checkpoints.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use burn::tensor::Device;
use cairn_agents::{ActMode, AgentShapes, Ddpg, Dqn, Learner, Sac};
use cairn_demo::{Demonstrator, EpisodeTracker, Plan};
use cairn_env::{ActionSpace, EnvSpec, Episode, GoalEnv, GoalObservation, RewardFunction};
use cairn_explore::{AdaptiveRecord, Explorer};
use cairn_her::{Batch, ReplayBuffer, Shapes};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::run_dir::{EpochMetrics, RunLock, RunPaths, Summary, metrics_header, write_atomic};
use crate::{Algo, TrainConfig, TrainError, tasks};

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
    accumulator: Accumulator,
}

/// The JSON part of a trainer checkpoint.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct TrainerState {
    format: u32,
    config: String,
    progress: Progress,
    rng: (String, [u8; 32], u64),
    record: Option<AdaptiveRecord>,
}

/// A run: everything needed to train one configuration and seed.
pub struct Trainer {
    config: TrainConfig,
    paths: RunPaths,
    spec: EnvSpec,
    demonstrator: Demonstrator,
    train_envs: Vec<Box<dyn GoalEnv>>,
    test_envs: Vec<Box<dyn GoalEnv>>,
    learner: Box<dyn Learner>,
    buffer: ReplayBuffer,
    explorer: Explorer,
    batch: Batch,
    rng: ChaCha8Rng,
    progress: Progress,
    started: Instant,
    subgoal_names: Vec<String>,
    update_clock: UpdateClock,
    /// Held by runs that write their directory ([`Trainer::create`], [`Trainer::resume`]).
    lock: Option<RunLock>,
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

/// The learner's action space: `[-1, 1]` boxes for continuous learners, the env's choices for DQN.
fn learner_space(spec: &EnvSpec) -> ActionSpace {
    match &spec.action_space {
        ActionSpace::Discrete { n } => ActionSpace::Discrete { n: *n },
        ActionSpace::Box { low, .. } => ActionSpace::uniform_box(low.len(), -1.0, 1.0),
    }
}

/// Maps a learner action in `[-1, 1]` to the env's box.
fn to_env_action(space: &ActionSpace, action: &[f32], out: &mut Vec<f32>) {
    out.clear();
    match space {
        ActionSpace::Discrete { .. } => out.extend_from_slice(action),
        ActionSpace::Box { low, high } => {
            out.extend(
                action
                    .iter()
                    .zip(low.iter().zip(high))
                    .map(|(a, (l, h))| l + (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * (h - l)),
            );
        }
    }
}

fn make_learner(config: &TrainConfig, spec: &EnvSpec) -> Result<Box<dyn Learner>, TrainError> {
    let device = Device::flex();
    let seed = config.run.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED;
    let action_dim = match spec.action_space {
        ActionSpace::Discrete { n } => n,
        ActionSpace::Box { .. } => spec.action_dim(),
    };
    let shapes = AgentShapes { observation_dim: spec.observation_dim(), goal_dim: spec.goal_dim(), action_dim };
    let discrete = spec.action_space.is_discrete();
    if discrete != (config.run.algo == Algo::Dqn) {
        return Err(TrainError::Config(format!(
            "`run.algo` = `{}` does not fit task `{}`, whose actions are {} (use {})",
            config.run.algo.name(),
            config.run.task,
            spec.action_space,
            if discrete { "dqn" } else { "ddpg or sac" }
        )));
    }
    Ok(match config.run.algo {
        Algo::Dqn => Box::new(Dqn::new(shapes, config.dqn.clone(), seed, &device)?),
        Algo::Ddpg => Box::new(Ddpg::new(shapes, config.ddpg.clone(), seed, &device)?),
        Algo::Sac => Box::new(Sac::new(shapes, config.sac.clone(), seed, &device)?),
    })
}

/// One env of a lockstep vector, in an episode.
struct Slot {
    observation: GoalObservation,
    final_goal: Vec<f32>,
    tracker: EpisodeTracker,
    episode: Episode,
    done: bool,
    hits: usize,
    return_sum: f32,
}

const STATE_FORMAT: u32 = 1;

impl Trainer {
    /// Sets up a new run in `out/<run name>/`, writing `config.toml` (the directory may exist holding only logs).
    ///
    /// # Errors
    /// An invalid configuration, an unknown task, or a run directory that already holds a run.
    pub fn create(config: TrainConfig, out: &Path) -> Result<Self, TrainError> {
        config.validate()?;
        let dir = out.join(config.run_name());
        std::fs::create_dir_all(&dir).map_err(|e| TrainError::io(&dir, e))?;
        let lock = RunLock::acquire(&dir)?;
        if dir.join("config.toml").exists() || dir.join("checkpoints").exists() {
            return Err(TrainError::Config(format!(
                "{} already holds a run; continue it with `cairn train --resume {}` or remove it",
                dir.display(),
                dir.display()
            )));
        }
        let mut trainer = Self::build(config, RunPaths { dir })?;
        trainer.lock = Some(lock);
        write_atomic(&trainer.paths.config(), trainer.config.to_toml()?.as_bytes())?;
        trainer.paths.truncate_metrics(0, &metrics_header(trainer.subgoal_names.len()))?;
        trainer.paths.event(0.0, "start", serde_json::json!({ "name": trainer.config.run_name() }))?;
        Ok(trainer)
    }

    /// Continues the run in `dir` from its last checkpoint (or from the start if it has none yet).
    ///
    /// # Errors
    /// A missing or malformed `config.toml`, a corrupt checkpoint, or a checkpoint of another configuration; the
    /// run directory is left as it was.
    pub fn resume(dir: &Path) -> Result<Self, TrainError> {
        if !dir.join("config.toml").is_file() {
            return Err(TrainError::Resume {
                path: dir.to_path_buf(),
                reason: "config.toml: no such file (not a run directory)".into(),
            });
        }
        let lock = RunLock::acquire(dir)?;
        let mut trainer = Self::open(dir)?;
        trainer.lock = Some(lock);
        trainer.paths.truncate_metrics(trainer.progress.epoch, &metrics_header(trainer.subgoal_names.len()))?;
        let p = &trainer.progress;
        trainer.paths.event(p.wall_seconds, "resume", serde_json::json!({ "epoch": p.epoch, "cycle": p.cycle }))?;
        Ok(trainer)
    }

    /// Loads the run in `dir` at its last checkpoint without writing anything, for evaluation and rendering; it
    /// works while another process trains the run. Training a run opened this way is refused: use
    /// [`Trainer::resume`].
    ///
    /// # Errors
    /// As [`Trainer::resume`], except that a run being trained elsewhere is no error.
    pub fn open(dir: &Path) -> Result<Self, TrainError> {
        let paths = RunPaths { dir: dir.to_path_buf() };
        let refuse = |reason: String| TrainError::Resume { path: dir.to_path_buf(), reason };
        let text = std::fs::read_to_string(paths.config()).map_err(|e| refuse(format!("config.toml: {e}")))?;
        let config = TrainConfig::from_toml(&text).map_err(|e| refuse(e.to_string()))?;
        config.validate().map_err(|e| refuse(e.to_string()))?;
        let mut trainer = Self::build(config, paths)?;
        let latest = trainer.paths.latest();
        if latest.exists() {
            trainer.load_checkpoint(&latest, &text).map_err(|e| match e {
                TrainError::Resume { .. } => e,
                other => refuse(other.to_string()),
            })?;
        }
        Ok(trainer)
    }

    fn build(config: TrainConfig, paths: RunPaths) -> Result<Self, TrainError> {
        let task = tasks::find(&config.run.task)?;
        let bound = task.bind(config.run.decomposition.as_deref())?;
        let subgoal_names = bound.labels();
        let demonstrator = Demonstrator::new(config.demonstrator, bound)?;
        let train_envs: Vec<_> = (0..config.schedule.lockstep).map(|_| task.make_env()).collect();
        let test_envs: Vec<_> = (0..config.schedule.test_episodes).map(|_| task.make_env()).collect();
        let spec = train_envs[0].spec().clone();
        let learner = make_learner(&config, &spec)?;
        let buffer = ReplayBuffer::new(Shapes::of_spec(&spec), config.her)?;
        let explorer = config.exploration.init(subgoal_names.len())?;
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
            accumulator: Accumulator::default(),
        };
        Ok(Self {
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
        })
    }

    /// The run directory.
    #[must_use]
    pub fn dir(&self) -> &Path {
        &self.paths.dir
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

    fn wall_seconds(&self) -> f64 {
        self.progress.wall_seconds + self.started.elapsed().as_secs_f64()
    }

    /// Trains until every planned epoch is done, or `stop` is raised (checked after every cycle: a checkpoint is
    /// written and [`TrainError::Interrupted`] returned).
    ///
    /// # Errors
    /// Any failure of the parts; I/O errors writing the run directory.
    pub fn run(&mut self, observer: &mut dyn Observer, stop: &AtomicBool) -> Result<Summary, TrainError> {
        if self.lock.is_none() {
            return Err(TrainError::Config(format!(
                "{} was opened read-only (Trainer::open); train it through Trainer::resume",
                self.paths.dir.display()
            )));
        }
        // Subnormal floats in Adam's moments slow updates 1.5x; see `cairn_agents::flush_denormals`.
        cairn_agents::flush_denormals();
        while self.progress.epoch < self.config.run.epochs {
            while self.progress.cycle < self.config.schedule.cycles_per_epoch {
                self.train_cycle()?;
                self.progress.cycle += 1;
                observer.cycle(&self.progress);
                if stop.load(Ordering::SeqCst) {
                    self.save_checkpoint()?;
                    self.paths.event(
                        self.wall_seconds(),
                        "interrupted",
                        serde_json::json!({ "epoch": self.progress.epoch, "cycle": self.progress.cycle }),
                    )?;
                    return Err(TrainError::Interrupted {
                        path: self.paths.dir.clone(),
                        epoch: self.progress.epoch,
                        cycle: self.progress.cycle,
                    });
                }
            }
            let metrics = self.finish_epoch()?;
            observer.epoch(&metrics);
        }
        let summary = self.summary(true);
        write_atomic(
            &self.paths.summary(),
            serde_json::to_string_pretty(&summary).map_err(|e| TrainError::io(self.paths.summary(), e))?.as_bytes(),
        )?;
        self.paths.event(
            self.wall_seconds(),
            "finished",
            serde_json::json!({ "final_success": summary.final_success }),
        )?;
        Ok(summary)
    }

    fn summary(&self, finished: bool) -> Summary {
        let r = &self.config.run;
        Summary {
            name: self.config.run_name(),
            task: r.task.clone(),
            algo: r.algo.name().into(),
            variant: r.variant.name().into(),
            seed: r.seed,
            profile: r.profile.clone(),
            epochs_planned: r.epochs,
            epochs_done: self.progress.epoch,
            finished: finished && self.progress.epoch >= r.epochs,
            final_success: self.progress.last_success,
            best_success: self.progress.best_success,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            subgoals: self.subgoal_names.clone(),
        }
    }

    fn finish_epoch(&mut self) -> Result<EpochMetrics, TrainError> {
        let k_count = self.subgoal_names.len();
        let mut chained = Vec::with_capacity(k_count);
        let mut direct = Vec::with_capacity(k_count);
        let mut final_return = 0.0;
        for k in 0..k_count {
            let (c, _) = self.test(Plan::Chained { up_to: k }, k, self.config.schedule.test_episodes)?;
            let (d, ret) = if k == 0 {
                (c, 0.0)
            } else {
                self.test(Plan::Direct { subtask: k }, k, self.config.schedule.test_episodes)?
            };
            chained.push(c);
            direct.push(d);
            final_return = ret;
        }
        if k_count == 1 {
            final_return = self.test(Plan::Direct { subtask: 0 }, 0, self.config.schedule.test_episodes)?.1;
        }
        // Parameters in force during the epoch, then the adaptive record moves (chained tests feed it).
        let mut epsilon = Vec::new();
        let mut sigma = Vec::new();
        let mut std_scale = Vec::new();
        for k in 0..k_count {
            let p = self.explorer.parameters(k, self.progress.env_steps)?;
            epsilon.push(p.epsilon);
            sigma.push(p.sigma);
            std_scale.push(p.std_scale);
        }
        self.explorer.update(&chained)?;
        let acc = std::mem::take(&mut self.progress.accumulator);
        let mean = |sum: f64, n: u64| (n > 0).then(|| (sum / n as f64) as f32);
        self.progress.epoch += 1;
        self.progress.cycle = 0;
        let final_success = direct[k_count - 1];
        self.progress.last_success = final_success;
        self.progress.best_success = self.progress.best_success.max(final_success);
        let metrics = EpochMetrics {
            epoch: self.progress.epoch,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            final_success,
            mean_return: final_return,
            critic_loss: mean(acc.critic_loss, acc.updates),
            actor_loss: mean(acc.actor_loss, acc.actor_updates),
            q_mean: mean(acc.q_mean, acc.updates),
            temperature: acc.temperature,
            chained,
            direct,
            epsilon,
            sigma,
            std_scale,
            update_ms: self.update_clock.take_mean_ms(),
        };
        crate::run_dir::append_line(&self.paths.metrics(), &metrics.to_csv())?;
        self.save_checkpoint()?;
        let summary = self.summary(false);
        write_atomic(
            &self.paths.summary(),
            serde_json::to_string_pretty(&summary).map_err(|e| TrainError::io(self.paths.summary(), e))?.as_bytes(),
        )?;
        self.paths.event(
            metrics.wall_seconds,
            "epoch",
            serde_json::json!({
                "epoch": metrics.epoch,
                "final_success": final_success,
                "update_ms": metrics.update_ms,
            }),
        )?;
        Ok(metrics)
    }

    /// Starts an episode in every slot of `envs` with the plans given, from fresh seeds.
    fn start_slots(
        envs: &mut [Box<dyn GoalEnv>],
        plans: &[Plan],
        demonstrator: &Demonstrator,
        rng: &mut ChaCha8Rng,
    ) -> Result<Vec<Slot>, TrainError> {
        let mut slots = Vec::with_capacity(plans.len());
        for (env, &plan) in envs.iter_mut().zip(plans) {
            let mut observation = env.reset(rng.random());
            let final_goal = observation.desired_goal.clone();
            let tracker =
                demonstrator.start_plan(plan, &final_goal, &observation.achieved_goal, &observation.observation)?;
            env.set_desired_goal(tracker.desired_goal())?;
            observation.desired_goal.copy_from_slice(tracker.desired_goal());
            let episode = Episode::start_for(env.spec(), &observation);
            slots.push(Slot { observation, final_goal, tracker, episode, done: false, hits: 0, return_sum: 0.0 });
        }
        Ok(slots)
    }

    /// Steps every running slot once with the learner's batched actions; `explore` adds the behaviour policy.
    /// `test_subgoal` counts, for tests, the states that achieve that subgoal while it is pursued.
    fn step_slots(
        &mut self,
        slots: &mut [Slot],
        train: bool,
        test_subgoal: Option<usize>,
    ) -> Result<usize, TrainError> {
        let active: Vec<usize> = (0..slots.len()).filter(|&i| !slots[i].done).collect();
        if active.is_empty() {
            return Ok(0);
        }
        let mut observations = Vec::with_capacity(active.len() * self.spec.observation_dim());
        let mut goals = Vec::with_capacity(active.len() * self.spec.goal_dim());
        let mut subtasks = Vec::with_capacity(active.len());
        for &i in &active {
            observations.extend_from_slice(&slots[i].observation.observation);
            goals.extend_from_slice(&slots[i].observation.desired_goal);
            subtasks.push(slots[i].tracker.subtask());
        }
        let space = learner_space(&self.spec);
        let mut actions = if train {
            let scales = subtasks.iter().map(|&k| self.explorer.std_scale(k)).collect::<Result<Vec<_>, _>>()?;
            let mut actions = self.learner.act(&observations, &goals, ActMode::Behaviour { std_scale: &scales })?;
            match space {
                ActionSpace::Discrete { n } => {
                    let mut chosen: Vec<usize> = actions.iter().map(|&a| a as usize).collect();
                    self.explorer.choose_discrete_batch(
                        &mut chosen,
                        n,
                        &subtasks,
                        self.progress.env_steps,
                        &mut self.rng,
                    )?;
                    actions = chosen.into_iter().map(|a| a as f32).collect();
                }
                ActionSpace::Box { .. } => {
                    self.explorer.perturb_batch(&mut actions, &space, &subtasks, &mut self.rng)?
                }
            }
            actions
        } else {
            self.learner.act(&observations, &goals, ActMode::Deterministic)?
        };
        let width = space.dim();
        let mut env_action = Vec::with_capacity(width);
        let mut subgoal = vec![0.0; self.spec.goal_dim()];
        let envs = if train { &mut self.train_envs } else { &mut self.test_envs };
        for (row, &i) in active.iter().enumerate() {
            let slot = &mut slots[i];
            let action = &mut actions[row * width..(row + 1) * width];
            if let ActionSpace::Box { .. } = space {
                action.iter_mut().for_each(|a| *a = a.clamp(-1.0, 1.0));
            }
            to_env_action(&self.spec.action_space, action, &mut env_action);
            let subtask = slot.tracker.subtask_u16();
            let step = envs[i].step(&env_action)?;
            slot.return_sum += step.reward;
            let mut next = step.observation;
            self.demonstrator.step(
                &mut slot.tracker,
                &self.spec.reward,
                &slot.final_goal,
                &next.achieved_goal,
                &next.observation,
            )?;
            envs[i].set_desired_goal(slot.tracker.desired_goal())?;
            next.desired_goal.copy_from_slice(slot.tracker.desired_goal());
            if let Some(k) = test_subgoal.filter(|&k| slot.tracker.subtask() == k) {
                self.demonstrator.decomposition().subgoal_into(
                    k,
                    &next.achieved_goal,
                    &slot.final_goal,
                    &next.observation,
                    &mut subgoal,
                )?;
                slot.hits += usize::from(self.spec.reward.is_success(&next.achieved_goal, &subgoal));
            }
            if train {
                slot.episode.push(action, subtask, &next)?;
                slot.episode.terminated = step.terminated;
            }
            slot.observation = next;
            slot.done = step.terminated || step.truncated;
        }
        Ok(active.len())
    }

    /// One cycle: its episodes in groups of `schedule.lockstep`, each group followed by its updates.
    fn train_cycle(&mut self) -> Result<(), TrainError> {
        let width = self.train_envs.len();
        for group in 0..self.config.demonstrator.episodes_per_cycle / width {
            let plans: Vec<Plan> = (group * width..(group + 1) * width).map(|i| self.demonstrator.plan(i)).collect();
            self.train_group(&plans)?;
        }
        Ok(())
    }

    /// Runs one episode per plan side by side, stores them, and updates.
    fn train_group(&mut self, plans: &[Plan]) -> Result<(), TrainError> {
        let n = plans.len();
        let mut envs = std::mem::take(&mut self.train_envs);
        let started = Self::start_slots(&mut envs, plans, &self.demonstrator, &mut self.rng);
        self.train_envs = envs;
        let mut slots = started?;
        loop {
            let stepped = self.step_slots(&mut slots, true, None)?;
            if stepped == 0 {
                break;
            }
            self.progress.env_steps += stepped as u64;
        }
        for slot in &slots {
            for stored in self.demonstrator.finish(&slot.tracker, &slot.final_goal, &slot.episode)? {
                self.buffer.push(&stored)?;
            }
            self.learner.observe_episode(&slot.episode)?;
        }
        self.progress.episodes += n as u64;
        if self.buffer.len() >= self.config.schedule.warmup_transitions {
            let clock = Instant::now();
            let updates = n * self.config.schedule.updates_per_episode;
            for _ in 0..updates {
                self.buffer.sample_into(
                    self.config.schedule.batch_size,
                    &mut self.rng,
                    &self.spec.reward,
                    &mut self.batch,
                )?;
                let stats = self.learner.update(&(&self.batch).into()).map_err(|e| self.diverged(e))?;
                let acc = &mut self.progress.accumulator;
                acc.critic_loss += f64::from(stats.critic_loss);
                acc.q_mean += f64::from(stats.q_mean);
                acc.updates += 1;
                if let Some(a) = stats.actor_loss {
                    acc.actor_loss += f64::from(a);
                    acc.actor_updates += 1;
                }
                acc.temperature = stats.temperature;
                self.progress.updates += 1;
            }
            self.update_clock.seconds += clock.elapsed().as_secs_f64();
            self.update_clock.updates += updates as u64;
        }
        Ok(())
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

    /// Runs `episodes` test episodes of `plan` with the deterministic policy; returns the success rate on subgoal
    /// `k` and the mean return.
    fn test(&mut self, plan: Plan, k: usize, episodes: usize) -> Result<(f32, f32), TrainError> {
        let plans = vec![plan; episodes.min(self.test_envs.len())];
        let mut envs = std::mem::take(&mut self.test_envs);
        let started = Self::start_slots(&mut envs, &plans, &self.demonstrator, &mut self.rng);
        self.test_envs = envs;
        let mut slots = started?;
        while self.step_slots(&mut slots, false, Some(k))? > 0 {}
        let needed = if self.spec.terminates_on_success { 1 } else { self.config.schedule.success_hold_steps };
        let successes = slots.iter().filter(|s| s.hits >= needed).count();
        let mean_return = slots.iter().map(|s| s.return_sum).sum::<f32>() / slots.len() as f32;
        Ok((successes as f32 / slots.len() as f32, mean_return))
    }

    /// The per-subgoal success of the current policy in both test modes: `(chained, direct)`, `episodes` each.
    ///
    /// # Errors
    /// Env or learner failures.
    pub fn evaluate(&mut self, episodes: usize) -> Result<(Vec<f32>, Vec<f32>), TrainError> {
        if episodes > self.test_envs.len() {
            let task = tasks::find(&self.config.run.task)?;
            self.test_envs.extend((self.test_envs.len()..episodes).map(|_| task.make_env()));
        }
        let mut chained = Vec::new();
        let mut direct = Vec::new();
        for k in 0..self.subgoal_names.len() {
            chained.push(self.test(Plan::Chained { up_to: k }, k, episodes)?.0);
            direct.push(self.test(Plan::Direct { subtask: k }, k, episodes)?.0);
        }
        Ok((chained, direct))
    }

    /// Plays one test episode of the current policy on the final goal from `reset(seed)` and returns the env
    /// actions taken, so that a caller can replay them in its own env (for rendering): envs are deterministic per
    /// seed and actions.
    ///
    /// # Errors
    /// Env or learner failures.
    pub fn play(&mut self, seed: u64) -> Result<Vec<Vec<f32>>, TrainError> {
        let env = &mut self.test_envs[0];
        let mut observation = env.reset(seed);
        let mut actions = Vec::new();
        let mut env_action = Vec::new();
        for _ in 0..self.spec.max_episode_steps {
            let action =
                self.learner.act(&observation.observation, &observation.desired_goal, ActMode::Deterministic)?;
            to_env_action(&self.spec.action_space, &action, &mut env_action);
            let step = env.step(&env_action)?;
            actions.push(env_action.clone());
            observation = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }
        Ok(actions)
    }

    fn save_checkpoint(&mut self) -> Result<(), TrainError> {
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

    fn load_checkpoint(&mut self, dir: &Path, config_text: &str) -> Result<(), TrainError> {
        let refuse = |reason: String| TrainError::Resume { path: self.paths.dir.clone(), reason };
        let text =
            std::fs::read_to_string(dir.join("state.json")).map_err(|e| refuse(format!("checkpoint state: {e}")))?;
        let state: TrainerState =
            serde_json::from_str(&text).map_err(|e| refuse(format!("checkpoint state is malformed: {e}")))?;
        if state.format != STATE_FORMAT {
            return Err(refuse(format!("checkpoint format {} is not {STATE_FORMAT}", state.format)));
        }
        let saved = TrainConfig::from_toml(&state.config).map_err(|e| refuse(e.to_string()))?;
        let current = TrainConfig::from_toml(config_text).map_err(|e| refuse(e.to_string()))?;
        if saved != current {
            return Err(refuse("config.toml differs from the configuration the checkpoint was written with; a resumed run keeps its configuration".into()));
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
        self.started = Instant::now();
        Ok(())
    }
}

/// The run directory a configuration would use under `out`.
#[must_use]
pub fn run_dir(config: &TrainConfig, out: &Path) -> PathBuf {
    out.join(config.run_name())
}
