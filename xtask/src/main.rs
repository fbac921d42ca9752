//! Developer tasks for the Cairn workspace, run as `cargo xtask <task>`.
//!
//! - `ci`: the checks that `.ci/run` runs, in the same order, so a developer can run CI locally.
//! - `ablate`: the paper's ablation matrix, as `cairn train` processes here or as a Slurm job array.
//! - `report`: the table and figures (the paper's Fig. 3) from run directories.
//! - `wall`: success against wall time for labelled runs (schedule comparisons).

mod ablate;
mod report;
mod wall;

use std::process::Command;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

/// The checks of CI, in order. `.ci/run` runs exactly these command lines (a test keeps the two in step).
pub const CI_STEPS: [&[&str]; 5] = [
    &["cargo", "fmt", "--all", "--check"],
    &["cargo", "clippy", "--workspace", "--all-targets", "--", "-D", "warnings"],
    &[
        "shellcheck",
        ".ci/run",
        "xtask/src/ablate/ablate.sbatch.sh",
        "xtask/tests/start-slurm.sh",
        "crates/cairn-py/tests/python.sh",
    ],
    &["cargo", "test", "--workspace"],
    &["bash", "crates/cairn-py/tests/python.sh"],
];

#[derive(Debug, Parser)]
#[command(name = "xtask", about = "Developer tasks for the Cairn workspace")]
struct Cli {
    #[command(subcommand)]
    job: Job,
}

#[derive(Debug, Subcommand)]
enum Job {
    /// Run the checks of `.ci/run`: formatting, clippy with warnings as errors, the whole test suite, and the
    /// Python package's tests.
    Ci,
    /// Run the ablation matrix (algorithms x tasks x variants x seeds) as `cairn train` processes, or write it as a
    /// Slurm job array (`--emit slurm`); finished cells are skipped, interrupted ones resumed.
    Ablate(Box<ablate::AblateArgs>),
    /// Write `report.md` (tables and computed verdicts) and the figures (Fig. 3, per-run subgoal curves) from run
    /// directories; partial results are reported as such.
    Report(report::ReportArgs),
    /// Draw final-goal success against wall-clock minutes for labelled runs (schedule comparisons of one cell).
    Wall(wall::WallArgs),
}

fn run_step(step: &[&str]) -> Result<()> {
    eprintln!("==> {}", step.join(" "));
    let status =
        Command::new(step[0]).args(&step[1..]).status().with_context(|| format!("could not start `{}`", step[0]))?;
    if !status.success() {
        bail!("`{}` failed with {status}", step.join(" "));
    }
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().job {
        Job::Ci => {
            for step in CI_STEPS {
                run_step(step)?;
            }
            eprintln!("==> all CI checks passed");
        }
        Job::Ablate(args) => ablate::run(*args)?,
        Job::Report(args) => report::run(&args)?,
        Job::Wall(args) => wall::run(&args)?,
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::CI_STEPS;

    /// `.ci/run` and `cargo xtask ci` must run the same checks.
    #[test]
    fn ci_script_runs_the_same_steps() {
        let script = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../.ci/run")).unwrap();
        for step in CI_STEPS {
            let line = step.join(" ");
            assert!(script.contains(&line), "`.ci/run` does not run `{line}`");
        }
    }

    /// The README's test command is the one CI runs.
    #[test]
    fn readme_names_the_ci_test_command() {
        let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md")).unwrap();
        let head: String = readme.lines().take(30).collect::<Vec<_>>().join("\n");
        assert!(head.contains(&CI_STEPS[3].join(" ")), "README.md does not open with the test command");
    }
}
