//! Trains a learner Cairn does not ship: a tabular goal-conditioned Q-learner (`tabular.rs`, its own
//! configuration table `[tabular-q]`) on the lever corridor (the `lever_corridor` example's env), with and
//! without abstract demonstrations, through `Trainer::setup(task, agent)`; then with an exploration strategy
//! Cairn does not ship either (`exploration.rs`, its own table `[last-test-epsilon]`, through
//! `Agent::with_own_exploration`). Run it with
//!
//! ```text
//! cargo run --release --example own_learner -- [OUT] [EPOCHS] [KEY=VALUE ...]
//! ```
//!
//! (default `runs/own-learner`, 10 epochs; `KEY=VALUE` as `cairn train --set`, e.g. `tabular-q.learning_rate=0.2`).
//! `tests/own_learner.rs` checks that the trainer drives it (acts, observes, updates, checkpoints, resumes).

#[path = "../lever_corridor/env.rs"]
mod env;
#[allow(dead_code)] // the lever corridor's own DQN runs are not used here
#[path = "../lever_corridor/experiment.rs"]
mod experiment;
mod exploration;
mod run;
mod tabular;

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use cairn_train::{Quiet, Trainer, Variant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "runs/own-learner".into()));
    let epochs: usize = args.next().map_or(Ok(10), |e| e.parse())?;
    let extra: Vec<String> = args.collect();
    for (variant, own_exploration) in [(Variant::Vanilla, false), (Variant::Ad, false), (Variant::Ad, true)] {
        let mut agent = tabular::agent();
        let mut out = out.clone();
        if own_exploration {
            // Epsilon-greedy driven by the last test (`exploration.rs`), in a folder of its own.
            agent = agent.with_own_exploration(exploration::own());
            out.push("last-test-epsilon");
        }
        let config = run::config(&agent, variant, 11, epochs, &extra)?;
        let mut trainer = Trainer::setup(experiment::task()?, agent).create(config, &out)?;
        let summary = trainer.run(&mut Quiet, &AtomicBool::new(false))?;
        println!(
            "{}{}: final-goal success {:.2} after {} episodes ({:.1} s)",
            summary.name,
            if own_exploration { " (last-test epsilon)" } else { "" },
            summary.final_success,
            summary.episodes,
            summary.wall_seconds
        );
    }
    Ok(())
}
