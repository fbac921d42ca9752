//! The `cairn` command line.

use anyhow::Result;
use clap::{Parser, Subcommand};
use serde::Serialize;

mod tasks;

/// Cairn: goal-conditioned RL with hindsight replay, abstract demonstrations and adaptive exploration.
#[derive(Debug, Parser)]
#[command(name = "cairn", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List every task with its observation, action and goal sizes and its goal layout.
    Tasks {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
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
}

fn task_infos() -> Result<Vec<TaskInfo>> {
    tasks::catalogue()
        .into_iter()
        .map(|(name, description)| {
            let env = tasks::make(&name)?;
            let spec = env.spec();
            Ok(TaskInfo {
                description: description.to_string(),
                observation: spec.observation_dim(),
                action: spec.action_space.to_string(),
                goal: spec.goal_dim(),
                goal_layout: spec.goal_layout.to_string(),
                observation_layout: spec.observation_layout.to_string(),
                max_episode_steps: spec.max_episode_steps,
                threshold: spec.reward.threshold,
                name,
            })
        })
        .collect()
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Tasks { json } => {
            let infos = task_infos()?;
            if json {
                println!("{}", serde_json::to_string_pretty(&infos)?);
            } else {
                println!("{:<14} {:>4} {:>12} {:>5} {:>6} {:>9}  goal layout", "task", "obs", "action", "goal", "steps", "threshold");
                for t in &infos {
                    println!(
                        "{:<14} {:>4} {:>12} {:>5} {:>6} {:>9.4}  {}",
                        t.name, t.observation, t.action, t.goal, t.max_episode_steps, t.threshold, t.goal_layout
                    );
                }
                println!();
                for t in &infos {
                    println!("{}: {}", t.name, t.description);
                }
            }
        }
    }
    Ok(())
}
