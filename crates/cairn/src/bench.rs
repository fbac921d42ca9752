//! `cairn bench`: the benchmarks of the crates, in one place.

use anyhow::Result;
use clap::{Args, ValueEnum};
use serde::Serialize;

/// Which benchmark to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Which {
    /// DDPG and SAC updates at batch 128 and 256, acting at batch 1 and 16 (the shapes of the PyTorch peer in `docs/performance.md`).
    Learner,
    /// Sampling HER batches of 128 and 256 from a full 1e6 ChestPush-shaped buffer.
    Replay,
    /// The update as training sees it: a real run of `--cycles` cycles (paper profile, AD) of `--task` with
    /// `--algo`, timing each update with its batch sampling, on batches from the run's own replay.
    Training,
    /// All of the above.
    All,
}

/// Options of `cairn bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// What to measure.
    #[arg(value_enum, default_value = "all")]
    which: Which,
    /// Rounds per measurement (the minimum and the median over rounds are reported).
    #[arg(long, default_value_t = 5, value_parser = at_least_one)]
    rounds: usize,
    /// Updates per round for the learner benchmark.
    #[arg(long, default_value_t = 100, value_parser = at_least_one)]
    updates: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// The task of the training benchmark.
    #[arg(long, default_value = "chest-push")]
    task: String,
    /// The algorithms of the training benchmark (comma-separated).
    #[arg(long, default_value = "ddpg,sac", value_delimiter = ',')]
    algos: Vec<String>,
    /// Cycles of 16 episodes (640 updates each) the training benchmark runs.
    #[arg(long, default_value_t = 10, value_parser = at_least_one)]
    cycles: usize,
}

/// A count of at least 1 (a benchmark of no rounds has no minimum or median to report).
fn at_least_one(text: &str) -> Result<usize, String> {
    match text.parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("`{text}` is not a whole number of at least 1")),
    }
}

#[derive(Debug, Serialize)]
struct Row {
    name: String,
    min_us: f64,
    median_us: f64,
}

/// Runs the chosen benchmarks and prints them.
pub fn run(args: &BenchArgs) -> Result<()> {
    crate::set_threads()?;
    let mut rows = Vec::new();
    if matches!(args.which, Which::Learner | Which::All) {
        for t in cairn_agents::bench::learner_suite(&burn::tensor::Device::flex(), args.rounds, args.updates)? {
            rows.push(Row { name: t.name, min_us: t.min_us, median_us: t.median_us });
        }
    }
    if matches!(args.which, Which::Replay | Which::All) {
        for (batch, n_step) in [(128, 1), (256, 1), (128, 3)] {
            let options = cairn_her::bench::BenchOptions { n_step, ..cairn_her::bench::BenchOptions::default() };
            let timing = cairn_her::bench::bench_sampling(&options, batch)?;
            let us = timing.per_batch.as_secs_f64() * 1e6;
            let steps = if n_step > 1 { format!(", {n_step}-step") } else { String::new() };
            rows.push(Row {
                name: format!("HER sample, batch {batch}{steps} (1e6 buffer)"),
                min_us: us,
                median_us: us,
            });
        }
    }
    if matches!(args.which, Which::Training) {
        for algo in &args.algos {
            let (update_ms, wall) = training(&args.task, algo, args.cycles)?;
            let name = format!("{algo} update in training, {} ({} cycles, run {wall:.1} s)", args.task, args.cycles);
            rows.push(Row { name, min_us: update_ms * 1e3, median_us: update_ms * 1e3 });
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    } else {
        for r in &rows {
            println!("{:<45} min {:>10.1} us   median {:>10.1} us", r.name, r.min_us, r.median_us);
        }
    }
    Ok(())
}

/// Trains `task` with `algo` (paper profile, AD, seed 11) for `cycles` cycles in a temporary directory; returns the
/// mean milliseconds of an update (batch sampling included) and the run's wall seconds.
fn training(task: &str, algo: &str, cycles: usize) -> Result<(f64, f64)> {
    use cairn_train::{Profile, RunConfig, Trainer, Variant, resolve};
    let run = RunConfig::new(task, algo.parse()?, Variant::Ad, 11, "");
    let profile = Profile::builtin("paper")?;
    let config = resolve(run, &profile, None, &[format!("schedule.cycles_per_epoch={cycles}")], Some(1))?;
    let out = tempfile::tempdir()?;
    let mut trainer = Trainer::create(cairn_tasks::find(task)?, config, out.path())?;
    let mut observer = LastEpoch(None);
    let summary = trainer.run(&mut observer, &std::sync::atomic::AtomicBool::new(false))?;
    let update_ms = observer.0.ok_or_else(|| anyhow::anyhow!("the run made no update"))?;
    Ok((update_ms, summary.wall_seconds))
}

/// Keeps the update time of the last epoch.
struct LastEpoch(Option<f64>);

impl cairn_train::Observer for LastEpoch {
    fn epoch(&mut self, metrics: &cairn_train::EpochMetrics) {
        self.0 = metrics.update_ms;
    }
}
