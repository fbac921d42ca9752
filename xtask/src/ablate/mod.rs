//! `cargo xtask ablate`: the paper's ablation matrix (algorithms x tasks x variants x seeds), each cell a separate
//! `cairn train` process, run here by a scheduler keeping `--jobs` processes busy ([`local`]) or written out as a
//! Slurm job array ([`slurm`]).
//!
//! Each cell's run directory follows docs/run-directory.md: a cell whose `summary.json` says `"finished": true` is
//! skipped, one with `checkpoints/` is resumed with `cairn train --resume RUN_DIR`, any other starts afresh. So the
//! same command, run again after a Ctrl-C, a crash or a failed cell, picks up where it stopped.
//!
//! The default matrix comes from the profile file's optional `[ablate]` table ([`profile`]), then the built-in
//! defaults (all six tasks, their algorithms, variants vanilla / ad / adae, 3 seeds); `--algos`, `--tasks`,
//! `--variants` and `--seeds` override it.

pub mod local;
pub mod matrix;
pub mod profile;
pub mod registry;
pub mod rundir;
pub mod slurm;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use anyhow::{Context, Result, anyhow, bail};
use cairn_run_dir::{ProcessLock, RunDirError};
use clap::{Args, ValueEnum};

use self::matrix::{Algo, Cell, Selection, TaskName, Variant};
use self::rundir::CellState;

/// The command line of `cargo xtask ablate`.
#[derive(Debug, Args)]
pub struct AblateArgs {
    /// Algorithms, comma separated (dqn, ddpg, sac: what `cairn tasks` lists). Default: the profile's `[ablate]
    /// algos`, else every algorithm of the paper's tasks.
    #[arg(long, value_delimiter = ',')]
    pub algos: Option<Vec<Algo>>,
    /// Tasks, comma separated (any of `cairn tasks`). Default: the profile's `[ablate] tasks`, else the paper's
    /// six (door-key-15, door-key-25, door-key-35, chest-push, chest-pick, block-stack).
    #[arg(long, value_delimiter = ',')]
    pub tasks: Option<Vec<TaskName>>,
    /// Variants, comma separated (vanilla, ad, ae, adae). Default: the profile's `[ablate] variants`, else vanilla,
    /// ad and adae.
    #[arg(long, value_enum, value_delimiter = ',')]
    pub variants: Option<Vec<Variant>>,
    /// Number of seeds: N runs seeds 11, 22, ..., 11 * N. Default: the profile's `[ablate] seeds`, else 3.
    #[arg(long, value_name = "N")]
    pub seeds: Option<u32>,
    /// The profile, `profiles/<NAME>.toml`, passed to every `cairn train` (smoke, quick or paper).
    #[arg(long, value_name = "NAME", default_value = "quick")]
    pub profile: String,
    /// Where the run directories go. Default: `runs/<profile>`.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Cells running at once. Default: the number of cores.
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// Override the profile's epochs for every cell (`cairn train --epochs N`). Finished cells with fewer are
    /// trained further from their checkpoints (`cairn train --resume RUN_DIR --epochs N`).
    #[arg(long, value_name = "N")]
    pub epochs: Option<u32>,
    /// Use this `cairn` binary instead of building it.
    #[arg(long, value_name = "PATH")]
    pub cairn: Option<PathBuf>,
    /// The cargo profile `cairn` is built with when `--cairn` is not given (release, or dev for tests).
    #[arg(long, value_name = "PROFILE", default_value = "release")]
    pub build_profile: String,
    /// Where the profile files are. Default: the workspace's `profiles/`.
    #[arg(long, value_name = "DIR")]
    pub profiles_dir: Option<PathBuf>,
    /// Print the cells, what would be done with each (start, resume, skip) and their commands; run nothing (but
    /// build `cairn` when `--cairn` is not given: the tasks and algorithms come from its `cairn tasks --json`).
    #[arg(long)]
    pub dry_run: bool,
    /// Instead of running the cells, write them out for a scheduler: `slurm` writes `OUT/slurm/ablate.sbatch` (a
    /// job array, one task per cell), `OUT/slurm/cells.tsv` and `OUT/slurm/manifest.json`.
    #[arg(long, value_enum, value_name = "KIND")]
    pub emit: Option<Emit>,
    /// Slurm: the partition (`#SBATCH --partition`). Default: the cluster's default.
    #[arg(long, requires = "emit")]
    pub partition: Option<String>,
    /// Slurm: the time limit of each cell (`#SBATCH --time`, e.g. 2:00:00). Default: the partition's.
    #[arg(long, requires = "emit")]
    pub time: Option<String>,
    /// Slurm: cores per cell (`#SBATCH --cpus-per-task`; also the trainer's RAYON_NUM_THREADS).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub cpus_per_task: u32,
    /// Slurm: memory per cell (`#SBATCH --mem`, e.g. 4G). Default: the partition's.
    #[arg(long, requires = "emit")]
    pub mem: Option<String>,
    /// Slurm: how many times an array task requeues itself when its time limit interrupts the cell (the trainer
    /// checkpoints on the limit's signal and exits 130; the requeued task resumes it). 0: never.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub max_requeues: u32,
}

/// What `--emit` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// A Slurm job array.
    Slurm,
}

/// One cell, where it runs and what its run directory says.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The cell.
    pub cell: Cell,
    /// Its run directory, `OUT/task__algo__variant__seed`.
    pub run_dir: PathBuf,
    /// What its run directory says.
    pub state: CellState,
}

/// What every `cairn train` of one ablation shares.
#[derive(Debug, Clone)]
pub struct Invocation {
    /// The `cairn` binary (absolute).
    pub cairn: PathBuf,
    /// The working directory of every `cairn train` (the workspace root, where `profiles/` is).
    pub workdir: PathBuf,
    /// The `--out` directory (absolute).
    pub out: PathBuf,
    /// The profile's name.
    pub profile: String,
    /// `--epochs`, when overridden.
    pub epochs: Option<u32>,
}

impl Invocation {
    /// The arguments of `cairn` that start `cell` afresh.
    #[must_use]
    pub fn fresh_args(&self, cell: &Cell) -> Vec<String> {
        let mut args: Vec<String> = [
            "train",
            "--task",
            &cell.task.to_string(),
            "--algo",
            &cell.algo.to_string(),
            "--variant",
            &cell.variant.to_string(),
            "--seed",
            &cell.seed.to_string(),
            "--profile",
            &self.profile,
            "--out",
        ]
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
        args.push(self.out.display().to_string());
        args.extend(self.epochs_args());
        args
    }

    /// The arguments of `cairn` that resume the run in `run_dir` (to `--epochs`, when overridden).
    #[must_use]
    pub fn resume_args(&self, run_dir: &Path) -> Vec<String> {
        let mut args = vec!["train".to_owned(), "--resume".to_owned(), run_dir.display().to_string()];
        args.extend(self.epochs_args());
        args
    }

    /// `--epochs N` when overridden, else nothing.
    fn epochs_args(&self) -> Vec<String> {
        self.epochs.map(|e| vec!["--epochs".to_owned(), e.to_string()]).unwrap_or_default()
    }

    /// The arguments for a plan: resume when its run directory has a checkpoint, else start afresh.
    #[must_use]
    pub fn args(&self, plan: &Plan) -> Vec<String> {
        match plan.state {
            CellState::Resume => self.resume_args(&plan.run_dir),
            _ => self.fresh_args(&plan.cell),
        }
    }
}

/// The workspace root (the directory above `xtask/`).
#[must_use]
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("xtask sits inside the workspace").to_path_buf()
}

/// Builds `cairn` with cargo profile `profile` and returns the binary's path.
fn build_cairn(profile: &str) -> Result<PathBuf> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    eprintln!("==> cargo build -p cairn --profile {profile}");
    let output = Command::new(&cargo)
        .args(["build", "-p", "cairn", "--bin", "cairn", "--profile", profile])
        .arg("--message-format=json-render-diagnostics")
        .current_dir(workspace_root())
        .stderr(Stdio::inherit())
        .output()
        .context("could not start cargo to build cairn")?;
    if !output.status.success() {
        bail!("building cairn failed ({})", output.status);
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    for line in stdout.lines().rev() {
        let Ok(msg) = serde_json::from_str::<serde_json::Value>(line) else { continue };
        let is_cairn = msg["reason"] == "compiler-artifact" && msg["target"]["name"] == "cairn";
        if let Some(exe) = msg["executable"].as_str().filter(|_| is_cairn) {
            return Ok(PathBuf::from(exe));
        }
    }
    bail!("cargo built cairn but did not say where the binary is")
}

/// Runs `cargo xtask ablate`.
///
/// # Errors
///
/// On a bad matrix or profile, a run directory of another profile, a build failure, or (running locally) any cell
/// that failed or was interrupted.
pub fn run(args: AblateArgs) -> Result<()> {
    let root = workspace_root();
    let profiles_dir = match &args.profiles_dir {
        Some(d) => std::path::absolute(d)?,
        None => root.join("profiles"),
    };
    let from_profile = profile::read(&profiles_dir, &args.profile)?;
    let cli = Selection {
        algos: args.algos.clone(),
        tasks: args.tasks.clone(),
        variants: args.variants.clone(),
        seeds: args.seeds,
    };
    // The catalogue of the binary that will train the cells says which tasks and algorithms exist.
    let cairn = match &args.cairn {
        Some(path) => {
            let path = std::path::absolute(path)?;
            if !path.is_file() {
                bail!("--cairn {}: no such file", path.display());
            }
            path
        }
        None => build_cairn(&args.build_profile)?,
    };
    let registry = registry::Registry::load(&cairn)?;
    let (cells, notes) = matrix::expand(&cli.or(&from_profile), &registry)?;
    for note in notes {
        eprintln!("note: {note}");
    }
    let out = std::path::absolute(args.out.clone().unwrap_or_else(|| Path::new("runs").join(&args.profile)))?;
    let plans: Vec<Plan> = cells
        .into_iter()
        .map(|cell| {
            let run_dir = out.join(cell.name());
            rundir::check_profile(&run_dir, &args.profile)?;
            Ok(Plan { state: rundir::state(&run_dir, args.epochs)?, cell, run_dir })
        })
        .collect::<Result<_>>()?;

    if args.dry_run {
        let inv = Invocation { cairn, workdir: root, out, profile: args.profile.clone(), epochs: args.epochs };
        for plan in &plans {
            let what = match plan.state {
                CellState::Finished(_) => {
                    println!("{:<34} skip (finished)", plan.cell.name());
                    continue;
                }
                CellState::Resume => "resume",
                CellState::Fresh => "start",
            };
            println!("{:<34} {what:<16} {} {}", plan.cell.name(), inv.cairn.display(), inv.args(plan).join(" "));
        }
        println!("{} cells, profile {}, runs in {}", plans.len(), args.profile, inv.out.display());
        return Ok(());
    }

    std::fs::create_dir_all(&out).with_context(|| format!("could not create {}", out.display()))?;
    let inv = Invocation { cairn, workdir: root, out, profile: args.profile.clone(), epochs: args.epochs };

    match args.emit {
        Some(Emit::Slurm) => {
            let opts = slurm::SlurmOptions {
                partition: args.partition.clone(),
                time: args.time.clone(),
                cpus_per_task: args.cpus_per_task,
                mem: args.mem.clone(),
                max_requeues: args.max_requeues,
            };
            let cells: Vec<Cell> = plans.iter().map(|p| p.cell.clone()).collect();
            let written = slurm::emit(&cells, &inv, &opts)?;
            let finished = plans.iter().filter(|p| matches!(p.state, CellState::Finished(_))).count();
            println!(
                "wrote {} ({} array tasks, {finished} already finished and will be skipped), {} and {}",
                written.sbatch.display(),
                cells.len(),
                written.cells_tsv.display(),
                written.manifest.display()
            );
            println!("submit:   sbatch {}", written.sbatch.display());
            println!("then:     cargo xtask report --runs {}", inv.out.display());
            Ok(())
        }
        None => {
            let jobs = match args.jobs {
                Some(0) => bail!("--jobs must be at least 1"),
                Some(n) => n,
                None => std::thread::available_parallelism().map_or(1, usize::from),
            };
            let _lock = lock_out(&inv.out)?;
            local::run(plans, &inv, jobs)
        }
    }
}

/// Takes `OUT/.ablate.lock` for the local scheduler's lifetime, so that a second `cargo xtask ablate` on the same
/// output directory refuses to start instead of running (or clearing) cells the first is running. The OS drops the
/// lock with the process, so a killed scheduler leaves no stale lock.
///
/// # Errors
///
/// When another process holds the lock (the message names it), or the file cannot be opened.
fn lock_out(out: &Path) -> Result<ProcessLock> {
    ProcessLock::acquire(out, ".ablate.lock").map_err(|e| match e {
        RunDirError::Busy { holder, .. } => anyhow!(
            "another `cargo xtask ablate` (pid {holder}) is running the cells of {}; wait for it or stop it first",
            out.display()
        ),
        other => other.into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_scheduler_on_one_output_directory_is_refused_until_the_first_is_gone() {
        let out = tempfile::tempdir().unwrap();
        let first = lock_out(out.path()).unwrap();
        let refusal = lock_out(out.path()).unwrap_err().to_string();
        assert!(refusal.contains(&format!("pid {}", std::process::id())), "{refusal}");
        drop(first);
        lock_out(out.path()).unwrap();
    }
}
