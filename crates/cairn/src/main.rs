//! The `cairn` command line: train, evaluate, render and benchmark goal-conditioned agents; list tasks.

use std::io::{IsTerminal, Write};
use std::num::NonZeroUsize;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result, bail};
use cairn_run_dir::{RunDir, State};
use cairn_train::{
    Algo, EpochMetrics, Fallback, MAX_TEST_EPISODES, Observer, Profile, Progress, RunConfig, TrainConfig, TrainError,
    Trainer, Variant, read_config, resolve,
};
use clap::{Args, Parser, Subcommand};
use serde::Serialize;

mod bench;
mod decompose;
mod render;

/// mimalloc, not glibc's malloc: a learner update allocates and frees a few hundred tensors of 0.5 to 256 KiB, and
/// the 10-cycle ChestPush DDPG run is 8 % faster with it (`docs/performance.md`, "The allocator").
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Cairn: goal-conditioned RL with hindsight replay, abstract demonstrations and adaptive exploration.
#[derive(Debug, Parser)]
#[command(
    name = "cairn",
    version,
    about,
    long_about = None,
    after_help = "Environment: RAYON_NUM_THREADS sets the threads of a run's matrix products (default 1: one run per \
                  core; `cargo xtask ablate --slurm` sets it from --cpus-per-task)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Train one configuration and seed into a run directory (`task__algo__variant__seed`), or resume one.
    Train(TrainArgs),
    /// Test a trained run's agent: success per subgoal, chained and direct.
    Eval(EvalArgs),
    /// Show an episode of a trained or the scripted policy (DoorKey: as text frames).
    Render(RenderArgs),
    /// List every task with its observation, action and goal sizes, goal layout and subgoals.
    Tasks {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Benchmarks: the learners' update and act times, replay sampling.
    Bench(bench::BenchArgs),
    /// Record successful episodes of a task's scripted solver (optionally with noisy actions) to a file.
    Record(decompose::RecordArgs),
    /// Infer a decomposition from successful episodes (a task's solver or a recorded file), for
    /// `cairn train --decomposition FILE`.
    Decompose(decompose::DecomposeArgs),
}

#[derive(Debug, Args)]
struct TrainArgs {
    /// Task name (see `cairn tasks`).
    #[arg(long, required_unless_present = "resume")]
    task: Option<String>,
    /// Algorithm: dqn (DoorKey), ddpg or sac (continuous tasks).
    #[arg(long, required_unless_present = "resume")]
    algo: Option<String>,
    /// Variant: vanilla (final goal only), ad (abstract demonstrations), adae (AD + adaptive exploration), ae, mo (motion-level demonstrations: the solver's episodes replayed and cloned, `[demonstrations]`), admo (AD + mo).
    #[arg(long, default_value = "adae")]
    variant: String,
    /// Seed of everything random in the run (the paper's seeds: 11, 22, 33, ...).
    #[arg(long, default_value_t = 11)]
    seed: u64,
    /// Schedule profile: smoke (seconds, CI), quick (the README's ablation), paper (the paper's), fast (tuned to wall time), faster (fast with 128-wide networks), or a .toml path.
    #[arg(long, default_value = "paper")]
    profile: String,
    /// A TOML file of configuration overrides, merged after the profile.
    #[arg(long)]
    config: Option<PathBuf>,
    /// One override `key=value` (dotted key, TOML value), applied after --config; repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Epochs to train (default: the profile's for the task). With --resume: the run's new budget, to train a
    /// finished run further (or stop one sooner); every other field stays as the run was created.
    #[arg(long)]
    epochs: Option<usize>,
    /// Directory under which the run directory is created.
    #[arg(long, default_value = "runs")]
    out: PathBuf,
    /// A decomposition file to use instead of the task's own.
    #[arg(long)]
    decomposition: Option<PathBuf>,
    /// Continue the killed, interrupted or finished run in this directory from its last checkpoint (only --epochs,
    /// --fallback and --quiet go with it).
    #[arg(long, conflicts_with_all = ["task", "algo", "variant", "seed", "profile", "config", "sets", "out", "decomposition", "continue_run"])]
    resume: Option<PathBuf>,
    /// Create the run the other options describe, or continue it if its directory holds it (the same
    /// configuration; a finished one is left as it is unless --epochs asks for more): what a queue or a Slurm job
    /// that may run twice calls. The run directory's files decide (fresh, resume, finished or refused).
    #[arg(long = "continue")]
    continue_run: bool,
    /// With --resume or --continue: if the latest checkpoint is damaged, or its pointer lost, train on from the
    /// newest older checkpoint whose files all verify (logged as a `fallback` event) instead of refusing.
    #[arg(long)]
    fallback: bool,
    /// Print only errors (no progress bar, no per-epoch lines).
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// The run directory.
    run: PathBuf,
    /// Test episodes per subgoal and mode (1 to 10000).
    #[arg(long, default_value_t = 30, value_parser = test_episodes)]
    episodes: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Args)]
struct RenderArgs {
    /// The run directory whose agent acts (omit with --scripted).
    run: Option<PathBuf>,
    /// Show the scripted solver instead of a trained agent.
    #[arg(long)]
    scripted: bool,
    /// Task for --scripted.
    #[arg(long)]
    task: Option<String>,
    /// Reset seed of the episode.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Where to write the episode: a `.gif` or the last frame as a `.png` (tasks that draw pictures, as the
    /// manipulation tasks), or a text file (DoorKey; default: standard output).
    #[arg(long)]
    out: Option<PathBuf>,
    /// One of the task's views (`cairn tasks --json`, `views`): for the manipulation tasks the camera, `front`
    /// (the whole workspace, the default) or `side` (heights of stacks and the lid).
    #[arg(long)]
    view: Option<String>,
}

/// `--episodes`: a whole number from 1 to [`MAX_TEST_EPISODES`].
fn test_episodes(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if (1..=MAX_TEST_EPISODES).contains(&n) => Ok(n),
        _ => Err(format!("`{text}` is not a number of test episodes from 1 to {MAX_TEST_EPISODES}")),
    }
}

/// Progress bar and per-epoch lines.
struct Console {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    name: String,
    started: std::time::Instant,
    updates_at_start: u64,
}

impl Console {
    fn new(trainer: &Trainer, quiet: bool) -> Self {
        let p = trainer.progress();
        let total = (p.epochs * p.cycles_per_epoch) as u64;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} cycles  {msg}  eta {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_prefix(trainer.config().run_name());
            bar.set_position((p.epoch * p.cycles_per_epoch + p.cycle) as u64);
            bar
        });
        Self {
            bar,
            quiet,
            name: trainer.config().run_name(),
            started: std::time::Instant::now(),
            updates_at_start: p.updates,
        }
    }
}

impl Observer for Console {
    fn cycle(&mut self, p: &Progress) {
        if let Some(bar) = &self.bar {
            let rate = (p.updates - self.updates_at_start) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
            bar.set_position((p.epoch * p.cycles_per_epoch + p.cycle) as u64);
            bar.set_message(format!(
                "epoch {}/{}  success {:.2}  {rate:.0} updates/s",
                p.epoch + 1,
                p.epochs,
                p.last_success
            ));
        }
    }

    fn epoch(&mut self, m: &EpochMetrics) {
        if self.quiet {
            return;
        }
        let training = [("direct", m.training.direct_success()), ("demonstrated", m.training.demonstrated_success())]
            .iter()
            .filter_map(|(plan, share)| share.map(|s| format!(" {plan} {s:.2}")))
            .collect::<String>();
        let line = format!(
            "{} epoch {:>3}: final success {:.3}  chained {:?}  training reached{}  episodes {}  updates {}{}  {:.0}s",
            self.name,
            m.epoch,
            m.final_success,
            m.chained,
            training,
            m.episodes,
            m.updates,
            m.update_ms.map_or_else(String::new, |ms| format!(" ({ms:.1} ms each)")),
            m.wall_seconds
        );
        match &self.bar {
            Some(bar) => bar.println(line),
            None => eprintln!("{line}"),
        }
    }
}

/// The shipped task a run directory was trained on, by the name in its `config.toml`.
fn task_of(dir: &std::path::Path) -> Result<cairn_train::Task> {
    Ok(cairn_tasks::find(&read_config(dir)?.run.task)?)
}

/// The task and resolved configuration the options of a new run describe.
fn described_run(args: &TrainArgs) -> Result<(cairn_train::Task, TrainConfig)> {
    let task = cairn_tasks::find(args.task.as_deref().context("--task is required")?)?;
    let algo = args.algo.as_deref().context("--algo is required")?.parse::<Algo>()?;
    let mut run = RunConfig::new(task.name(), algo, args.variant.parse::<Variant>()?, args.seed, &args.profile);
    if let Some(path) = &args.decomposition {
        run = run.with_decomposition(path.display().to_string());
    }
    let profile = Profile::load(&args.profile)?.with_budget_of(&task);
    let config = resolve(run, &profile, args.config.as_deref(), &args.sets, args.epochs)?;
    Ok((task, config))
}

/// Refuses to continue a run in `dir` made with another configuration than `config` (the epoch budget aside, which
/// `--epochs` may raise).
fn same_configuration(dir: &std::path::Path, config: &TrainConfig) -> Result<()> {
    let mut existing = read_config(dir)?;
    existing.run.epochs = config.run.epochs;
    if existing != *config {
        bail!(
            "{} holds a run made with another configuration than these options describe (its config.toml); \
             continue it with `cairn train --resume {}`, or give another --out",
            dir.display(),
            dir.display()
        );
    }
    Ok(())
}

fn train(args: TrainArgs) -> Result<()> {
    // Signals are caught from the start: one that comes while a run loads (a large replay takes seconds) stops it
    // before it trains, with its checkpoint as it was, and the exit status 130 that the Slurm script requeues.
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).context("installing the Ctrl-C handler")?;
    let interrupted_early = || {
        eprintln!("interrupted before training began; the run directory is as it was (resume it with --resume)");
        std::process::exit(130);
    };
    set_threads()?;
    if stop.load(Ordering::SeqCst) {
        interrupted_early();
    }
    let fallback = if args.fallback { Fallback::Previous } else { Fallback::Refuse };
    let resume = |dir: &std::path::Path| -> Result<Trainer> {
        let task = task_of(dir)?;
        let mut trainer = match fallback {
            Fallback::Previous => Trainer::resume_falling_back(task, dir)?,
            Fallback::Refuse => Trainer::resume(task, dir)?,
        };
        // --continue leaves a finished run with the epochs asked for as it is; --resume sets the budget it is given.
        let done = |e: usize| trainer.is_finished() && trainer.progress().epoch >= e;
        if let Some(epochs) = args.epochs.filter(|&e| args.resume.is_some() || !done(e)) {
            trainer.set_epochs(epochs)?;
        }
        Ok(trainer)
    };
    let mut trainer = match &args.resume {
        Some(dir) => resume(dir)?,
        None => {
            let (task, config) = described_run(&args)?;
            let dir = cairn_train::run_dir(&config, &args.out);
            let state = if args.continue_run { RunDir::new(&dir).state(fallback)? } else { State::Fresh };
            match state {
                // The directory may exist holding only the runner's log, or what a run killed before its first
                // checkpoint left; anything more is refused by `create`.
                State::Fresh => Trainer::create(task, config, &args.out)?,
                // Finished, its checkpoints removed: nothing to train unless more epochs are asked for (refused).
                State::Finished { checkpoint: None, summary }
                    if args.epochs.is_none_or(|e| summary.epochs_done >= e) =>
                {
                    if !args.quiet {
                        println!(
                            "{}: already finished its {} epochs; nothing to train",
                            summary.name, summary.epochs_done
                        );
                    }
                    return Ok(());
                }
                State::Refused(_) | State::Resume { .. } | State::Finished { .. } => {
                    same_configuration(&dir, &config)?;
                    resume(&dir)?
                }
            }
        }
    };
    if trainer.is_finished() {
        // Left as it is: a queue that resumes every run it lists, or a requeued job, changes no finished run.
        if !args.quiet {
            let (name, schedule) = (trainer.config().run_name(), &trainer.config().schedule);
            if trainer.stopped_early() {
                println!(
                    "{name}: already finished: it stopped early at epoch {}, having held {} for {} tests running; \
                     nothing to train",
                    trainer.progress().epoch,
                    schedule.early_stop_success,
                    schedule.early_stop_tests
                );
            } else {
                println!(
                    "{name}: already finished its {} epochs; nothing to train (give --epochs N to train it further)",
                    trainer.config().run.epochs
                );
            }
        }
        return Ok(());
    }
    let mut console = Console::new(&trainer, args.quiet);
    let result = trainer.run(&mut console, &stop);
    if let Some(bar) = &console.bar {
        bar.finish_and_clear();
    }
    match result {
        Ok(summary) => {
            if !args.quiet {
                let early = if summary.stopped_early {
                    format!(" (stopped early, of {} planned: its goal held)", summary.epochs_planned)
                } else {
                    String::new()
                };
                println!(
                    "{}: finished {} epochs{early}, final success {:.3} (best {:.3}), {:.0}s; run directory {}",
                    summary.name,
                    summary.epochs_done,
                    summary.final_success,
                    summary.best_success,
                    summary.wall_seconds,
                    trainer.dir().display()
                );
            }
            Ok(())
        }
        Err(e @ TrainError::Interrupted { .. }) => {
            eprintln!("{e}");
            std::process::exit(130);
        }
        Err(e) => Err(e.into()),
    }
}

#[derive(Debug, Serialize)]
struct EvalRow {
    subgoal: String,
    chained: f32,
    direct: f32,
}

fn eval(args: EvalArgs) -> Result<()> {
    set_threads()?;
    if !RunDir::new(&args.run).has_checkpoint()? {
        bail!("{} has no checkpoint yet (checkpoints/LATEST); train it first", args.run.display());
    }
    let mut trainer = Trainer::open_policy(task_of(&args.run)?, &args.run)?;
    let (chained, direct) = trainer.evaluate(args.episodes)?;
    let rows: Vec<EvalRow> = trainer
        .subgoal_names()
        .iter()
        .zip(chained.iter().zip(&direct))
        .map(|(name, (&c, &d))| EvalRow { subgoal: name.clone(), chained: c, direct: d })
        .collect();
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        println!(
            "{} after epoch {} ({} episodes per subgoal and mode)",
            trainer.config().run_name(),
            trainer.progress().epoch,
            args.episodes
        );
        println!("{:<4} {:<20} {:>8} {:>8}", "k", "subgoal", "chained", "direct");
        for (k, r) in rows.iter().enumerate() {
            println!("{k:<4} {:<20} {:>8.3} {:>8.3}", r.subgoal, r.chained, r.direct);
        }
    }
    Ok(())
}

/// The episode to show, acted by the scripted solver or a trained run's policy on the final goal, drawn by the
/// task's env.
fn render(args: RenderArgs) -> Result<()> {
    let (task, actions) = match (&args.run, args.scripted) {
        (Some(_), true) => bail!("give either a run directory or --scripted, not both"),
        (Some(dir), false) => {
            set_threads()?;
            if !RunDir::new(dir).has_checkpoint()? {
                bail!("{} has no checkpoint yet (checkpoints/LATEST); train it first", dir.display());
            }
            let task = task_of(dir)?;
            let mut trainer = Trainer::open_policy(task.clone(), dir)?;
            let actions = trainer.play(args.seed)?;
            (task, actions)
        }
        (None, true) => {
            let task = cairn_tasks::find(args.task.as_deref().context("--scripted needs --task")?)?;
            let actions = task.scripted(args.seed)?;
            (task, actions)
        }
        (None, false) => bail!("give a run directory, or --scripted --task T"),
    };
    render::write(&render::Episode { task, view: args.view, seed: args.seed, actions }, args.out)
}

/// What `cairn tasks` reports of one task.
#[derive(Debug, Serialize)]
struct TaskInfo {
    name: String,
    description: String,
    observation: usize,
    action: String,
    goal: usize,
    goal_layout: String,
    observation_layout: String,
    max_episode_steps: usize,
    threshold: f32,
    subgoals: Vec<String>,
    /// The shipped algorithms whose learner acts in the task's actions.
    algorithms: Vec<String>,
    /// The epochs each built-in profile gives the task (absent where it gives none: `--epochs` is needed).
    epochs: std::collections::BTreeMap<String, usize>,
    /// Whether the task is in the paper's ablation (the default matrix of `cargo xtask ablate`).
    paper: bool,
    /// Whether `cairn render --scripted` can show it (the task has a scripted solver).
    scripted: bool,
    /// The views `cairn render --view` can draw it from, besides its env's own.
    views: Vec<String>,
}

fn task_infos() -> Result<Vec<TaskInfo>> {
    cairn_tasks::catalogue()
        .into_iter()
        .map(|task| {
            let env = task.make_env();
            let spec = env.spec();
            let bound = task.bind()?;
            Ok(TaskInfo {
                name: task.name().to_string(),
                description: task.description().to_string(),
                observation: spec.observation_dim(),
                action: spec.action_space.to_string(),
                goal: spec.goal_dim(),
                goal_layout: spec.goal_layout.to_string(),
                observation_layout: spec.observation_layout.to_string(),
                max_episode_steps: spec.max_episode_steps,
                threshold: spec.reward.threshold,
                subgoals: bound.labels(),
                algorithms: cairn_train::agent::shipped()
                    .iter()
                    .filter(|agent| agent.actions() == cairn_train::Actions::of(&spec.action_space))
                    .map(|agent| agent.algo().to_string())
                    .collect(),
                epochs: Profile::builtin_names()
                    .into_iter()
                    .filter_map(|name| {
                        let epochs = Profile::builtin(name).ok()?.epochs_for(&task).ok()?;
                        Some((name.to_string(), epochs))
                    })
                    .collect(),
                paper: cairn_tasks::PAPER_TASKS.contains(&task.name()),
                scripted: task.has_scripted(),
                views: task.views().into_iter().map(String::from).collect(),
            })
        })
        .collect()
}

fn list_tasks(json: bool) -> Result<()> {
    let infos = task_infos()?;
    // Written, not printed: a reader that stops early (`cairn tasks | head`) closes the pipe, an error to end
    // on quietly rather than a panic.
    let mut out = std::io::stdout().lock();
    let written =
        if json { writeln!(out, "{}", serde_json::to_string_pretty(&infos)?) } else { write_tasks(&mut out, &infos) };
    match written {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}

fn write_tasks(out: &mut impl std::io::Write, infos: &[TaskInfo]) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<14} {:>4} {:>12} {:>5} {:>6} {:>9}  {:<40} {:<9} subgoals",
        "task", "obs", "action", "goal", "steps", "threshold", "goal layout", "algos"
    )?;
    for t in infos {
        writeln!(
            out,
            "{:<14} {:>4} {:>12} {:>5} {:>6} {:>9.4}  {:<40} {:<9} {}",
            t.name,
            t.observation,
            t.action,
            t.goal,
            t.max_episode_steps,
            t.threshold,
            t.goal_layout,
            t.algorithms.join(","),
            t.subgoals.join(" -> ")
        )?;
    }
    writeln!(out)?;
    for t in infos {
        writeln!(out, "{}: {}", t.name, t.description)?;
    }
    Ok(())
}

/// Gives the matrix products `$RAYON_NUM_THREADS` threads (what `cargo xtask ablate --emit slurm` exports from
/// `--cpus-per-task`), 1 when unset; anything but a whole number of at least 1 is an error naming the variable.
pub(crate) fn set_threads() -> Result<()> {
    const VAR: &str = "RAYON_NUM_THREADS";
    let threads = match std::env::var(VAR) {
        Err(std::env::VarError::NotPresent) => NonZeroUsize::MIN,
        Ok(text) => text
            .trim()
            .parse::<NonZeroUsize>()
            .ok()
            .with_context(|| format!("{VAR}={text}: expected a whole number of threads, at least 1"))?,
        Err(error) => bail!("{VAR}: {error}"),
    };
    cairn_agents::set_threads(threads);
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Train(args) => train(args),
        Command::Eval(args) => eval(args),
        Command::Render(args) => render(args),
        Command::Tasks { json } => list_tasks(json),
        Command::Bench(args) => bench::run(&args),
        Command::Record(args) => decompose::run_record(&args),
        Command::Decompose(args) => decompose::run_decompose(&args),
    }
}
