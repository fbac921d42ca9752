//! Trains a goal env that Cairn does not ship, with and without abstract demonstrations.
//!
//! The env (`env.rs`) and its decomposition (`lever-corridor.toml`) are written only against the public API of
//! `cairn-env` and `cairn-demo`; `experiment.rs` hands them to the trainer as a `Task`. Run it with
//!
//! ```text
//! cargo run --release --example lever_corridor -- [OUT] [EPOCHS] [KEY=VALUE ...]
//! ```
//!
//! (default `runs/lever-corridor`, 7 epochs; `KEY=VALUE` as `cairn train --set`); it prints the final-goal
//! success of vanilla DQN + HER and of AD.

mod env;
mod experiment;

use std::path::PathBuf;

use cairn_train::Variant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    cairn_agents::single_threaded();
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "runs/lever-corridor".into()));
    let epochs: usize = args.next().map_or(Ok(7), |e| e.parse())?;
    let extra: Vec<String> = args.collect();
    for variant in [Variant::Vanilla, Variant::Ad] {
        let summary = experiment::train(variant, 11, epochs, &extra, &out)?;
        println!(
            "{}: final-goal success {:.2} after {} episodes ({:.1} s)",
            summary.name, summary.final_success, summary.episodes, summary.wall_seconds
        );
    }
    Ok(())
}
