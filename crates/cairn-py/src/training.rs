//! The trainer as `cairn train` drives it, for the Python `cairn_rl.train` / `cairn_rl.resume`.

use std::path::{Path, PathBuf};

use cairn_run_dir::{METRICS, Metrics, parse_metrics};
use cairn_train::{Algo, Profile, RunConfig, Trainer, Variant, read_config, resolve};

use crate::BindingError;

/// The options of a new run: those of `cairn train` (its defaults are the Python `cairn_rl.train`'s).
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOptions {
    /// Task name (`cairn tasks`).
    pub task: String,
    /// `dqn`, `ddpg` or `sac`.
    pub algo: String,
    /// `vanilla`, `ad`, `adae` (the default) or `ae`.
    pub variant: String,
    /// Seed of everything random in the run (default 11).
    pub seed: u64,
    /// Schedule profile: `smoke`, `quick`, `paper` (the default), `fast`, `faster`, or a `.toml` path.
    pub profile: String,
    /// A TOML file of overrides, merged after the profile.
    pub config: Option<PathBuf>,
    /// `key=value` overrides, applied after `config`.
    pub sets: Vec<String>,
    /// Epochs (default: the profile's for the task).
    pub epochs: Option<usize>,
    /// The directory under which the run directory is made (default `runs`).
    pub out: PathBuf,
    /// A decomposition file to use instead of the task's own.
    pub decomposition: Option<PathBuf>,
}

/// A new run of a shipped task, its directory made and locked, as `cairn train` makes it.
///
/// # Errors
/// An unknown task, algorithm or variant, a configuration error naming its key, a run directory that already
/// holds a run.
pub fn create(options: &TrainOptions) -> Result<Trainer, BindingError> {
    let task = cairn_tasks::find(&options.task)?;
    let mut run = RunConfig::new(
        task.name(),
        options.algo.parse::<Algo>()?,
        options.variant.parse::<Variant>()?,
        options.seed,
        &options.profile,
    );
    if let Some(path) = &options.decomposition {
        run = run.with_decomposition(path.display().to_string());
    }
    let profile = Profile::load(&options.profile)?.with_budget_of(&task);
    let config = resolve(run, &profile, options.config.as_deref(), &options.sets, options.epochs)?;
    Ok(Trainer::create(task, config, &options.out)?)
}

/// A run of a shipped task reopened from its last checkpoint, as `cairn train --resume DIR [--epochs N]
/// [--fallback]`.
///
/// # Errors
/// A directory that holds no run, a checkpoint that cannot be used, another process training it.
pub fn resume(dir: &Path, epochs: Option<usize>, fallback: bool) -> Result<Trainer, BindingError> {
    let task = cairn_tasks::find(&read_config(dir)?.run.task)?;
    let mut trainer = if fallback { Trainer::resume_falling_back(task, dir)? } else { Trainer::resume(task, dir)? };
    if let Some(epochs) = epochs {
        trainer.set_epochs(epochs)?;
    }
    Ok(trainer)
}

/// A run directory's `metrics.csv`, every column.
///
/// # Errors
/// [`BindingError::Io`] when it cannot be read, [`BindingError::RunDir`] when its header lacks a required column.
pub fn read_metrics(dir: &Path) -> Result<Metrics, BindingError> {
    let path = dir.join(METRICS);
    let text = std::fs::read_to_string(&path).map_err(|source| BindingError::Io { path, source })?;
    Ok(parse_metrics(&text)?.0)
}
