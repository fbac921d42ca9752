//! `cairn record` and `cairn decompose`: episodes of a task's scripted solver written to a file, and a
//! decomposition inferred from episodes (`cairn-decompose`), for `cairn train --decomposition FILE`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cairn_decompose::{Episodes, RecordOptions, decompose, record, record_acting};
use clap::Args;

/// Where the episodes come from: a task's scripted solver, a trained run's policy, or a file.
#[derive(Debug, Args)]
pub struct Source {
    /// Task name (see `cairn tasks`): its scripted solver records the episodes, its env checks the result (needed
    /// unless `--run` or `decompose --from` says where the episodes come from).
    #[arg(long, conflicts_with = "run")]
    task: Option<String>,
    /// A trained run directory: its policy (deterministic, at its last checkpoint) records the episodes, closed
    /// loop, on its own task; with --noise, the noise on each action is what the next observation sees.
    #[arg(long)]
    run: Option<PathBuf>,
    /// Successful episodes to record from the solver.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1000))]
    episodes: u64,
    /// Noise on the solver's actions: Gaussian standard deviation on continuous actions, the chance of a random
    /// action on discrete ones. 0 is the solver's own actions.
    #[arg(long, default_value_t = 0.0)]
    noise: f32,
    /// The first reset seed of the recorded episodes.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Record the task's scripted solver in closed loop (deciding every action from the state, so that it
    /// corrects the noise) instead of replaying its plan with noise added: noisy demonstrations that still succeed.
    #[arg(long, conflicts_with = "run")]
    closed_loop: bool,
}

/// Options of `cairn record`.
#[derive(Debug, Args)]
pub struct RecordArgs {
    #[command(flatten)]
    source: Source,
    /// The file to write (JSON lines: a header with the layouts, then one line per step).
    #[arg(long)]
    out: PathBuf,
}

/// Options of `cairn decompose`.
#[derive(Debug, Args)]
pub struct DecomposeArgs {
    #[command(flatten)]
    source: Source,
    /// A file of recorded episodes (`cairn record`'s format) instead of the task's solver.
    #[arg(long, conflicts_with_all = ["noise", "run", "closed_loop"])]
    from: Option<PathBuf>,
    /// Where to write the decomposition [default: print it].
    #[arg(long)]
    out: Option<PathBuf>,
}

fn recorded(source: &Source) -> Result<Episodes> {
    if !(source.noise.is_finite() && (0.0..=1.0).contains(&source.noise)) {
        bail!("--noise {} is outside [0, 1]", source.noise);
    }
    let options = RecordOptions {
        episodes: source.episodes as usize,
        first_seed: source.seed,
        noise: source.noise,
        closed_loop: source.closed_loop,
        ..RecordOptions::default()
    };
    if let Some(dir) = &source.run {
        let task = cairn_tasks::find(&cairn_train::read_config(dir)?.run.task)?;
        let mut trainer = cairn_train::Trainer::open_policy(task.clone(), dir)
            .with_context(|| format!("opening the policy of {}", dir.display()))?;
        let mut policy = |_: u64, _: usize, observation: &cairn_env::GoalObservation| trainer.act(observation).ok();
        return record_acting(&task, &options, &mut policy)
            .with_context(|| format!("recording the policy of {}", dir.display()));
    }
    let name = source
        .task
        .as_deref()
        .context("--task or --run is needed to record episodes (or --from FILE to decompose a file)")?;
    Ok(record(&cairn_tasks::find(name)?, &options)?)
}

/// Runs `cairn record`.
pub fn run_record(args: &RecordArgs) -> Result<()> {
    let episodes = recorded(&args.source)?;
    episodes.write_file(&args.out)?;
    let states: usize = episodes.episodes.iter().map(cairn_decompose::RecordedEpisode::len).sum();
    eprintln!("wrote {} episodes ({states} states) to {}", episodes.episodes.len(), args.out.display());
    Ok(())
}

/// Runs `cairn decompose`.
pub fn run_decompose(args: &DecomposeArgs) -> Result<()> {
    let episodes = match &args.from {
        Some(path) => Episodes::read_file(path)?,
        None => recorded(&args.source)?,
    };
    if let Some(name) = &args.source.task {
        check_layouts(name, &episodes)?;
    }
    let started = std::time::Instant::now();
    let (inferred, text) = decompose(&episodes)?;
    let elapsed = started.elapsed();
    match &args.out {
        Some(path) => write(path, &text)?,
        None => print!("{text}"),
    }
    eprintln!(
        "inferred {} subgoals from {} successful episodes ({} passed over) in {:.1} ms",
        inferred.decomposition.subgoals.len(),
        inferred.used,
        inferred.unsuccessful,
        elapsed.as_secs_f64() * 1000.0
    );
    Ok(())
}

/// Episodes from a file must be of the named task's layouts.
fn check_layouts(name: &str, episodes: &Episodes) -> Result<()> {
    let spec = cairn_tasks::find(name)?.spec();
    if spec.goal_layout != episodes.goal_layout || spec.observation_layout != episodes.observation_layout {
        bail!(
            "the episodes' layouts are not task `{name}`'s (goal {:?}, observation of {} values; the task's goal {:?}, observation of {})",
            episodes.goal_layout.names().collect::<Vec<_>>(),
            episodes.observation_layout.dim(),
            spec.goal_layout.names().collect::<Vec<_>>(),
            spec.observation_layout.dim()
        );
    }
    Ok(())
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write `{}`", path.display()))
}
