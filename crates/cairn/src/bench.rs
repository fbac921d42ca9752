//! `cairn bench`: the benchmarks of the crates, in one place.

use anyhow::Result;
use clap::{Args, ValueEnum};
use serde::Serialize;

/// Which benchmark to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Which {
    /// DDPG and SAC updates at batch 128 and 256, acting at batch 1 and 16 (peers.md's shapes).
    Learner,
    /// Sampling HER batches of 128 and 256 from a full 1e6 ChestPush-shaped buffer.
    Replay,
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
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    /// Updates per round for the learner benchmark.
    #[arg(long, default_value_t = 100)]
    updates: usize,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(Debug, Serialize)]
struct Row {
    name: String,
    min_us: f64,
    median_us: f64,
}

/// Runs the chosen benchmarks and prints them.
pub fn run(args: &BenchArgs) -> Result<()> {
    cairn_agents::single_threaded();
    let mut rows = Vec::new();
    if matches!(args.which, Which::Learner | Which::All) {
        for t in cairn_agents::bench::learner_suite(&burn::tensor::Device::flex(), args.rounds, args.updates)? {
            rows.push(Row { name: t.name, min_us: t.min_us, median_us: t.median_us });
        }
    }
    if matches!(args.which, Which::Replay | Which::All) {
        let options = cairn_her::bench::BenchOptions::default();
        for batch in [128, 256] {
            let timing = cairn_her::bench::bench_sampling(&options, batch)?;
            let us = timing.per_batch.as_secs_f64() * 1e6;
            rows.push(Row { name: format!("HER sample, batch {batch} (1e6 buffer)"), min_us: us, median_us: us });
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
