//! What a cell's run directory says about it (docs/run-directory.md): finished, resumable or to start afresh.

use std::path::Path;

use anyhow::{Result, bail};
use cairn_run_dir::{CONFIG, Fallback, RunDir, State, Summary};

/// What to do with a cell, judged from its run directory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CellState {
    /// `summary.json` says `"finished": true` (with at least the epochs asked for): skip it. Holds its final
    /// success, when recorded.
    Finished(Option<f64>),
    /// Unfinished, or finished with fewer epochs than asked for, with `checkpoints/`: `cairn train --resume
    /// RUN_DIR` (with `--epochs N` when asked for).
    Resume,
    /// Neither: start afresh.
    Fresh,
}

/// The state of the cell whose run directory is `run_dir` (which need not exist), when `epochs` (`--epochs`, if
/// given) are asked for: [`RunDir::state`], the one decision the trainer makes too. A finished run with fewer
/// epochs than asked for is extended from its checkpoint (one that stopped early stays finished).
///
/// # Errors
///
/// A run directory the trainer would refuse (files that show committed epochs without a checkpoint), or a finished
/// run with fewer epochs than asked for whose checkpoint is gone: it can be neither extended nor, without losing
/// it, started afresh.
pub fn state(run_dir: &Path, epochs: Option<u32>) -> Result<CellState> {
    Ok(match RunDir::new(run_dir).state(Fallback::Refuse)? {
        State::Fresh => CellState::Fresh,
        State::Resume { .. } => CellState::Resume,
        State::Finished { checkpoint, summary } => {
            let short = epochs.filter(|&e| summary.epochs_done < e as usize && !summary.stopped_early);
            match (short, checkpoint) {
                (None, _) => CellState::Finished(Some(f64::from(summary.final_success))),
                (Some(_), Some(_)) => CellState::Resume,
                (Some(e), None) => bail!(
                    "{} finished {} epochs and holds no checkpoint to train it to {e} from: leave --epochs out, or \
                     remove the directory to start it afresh",
                    run_dir.display(),
                    summary.epochs_done
                ),
            }
        }
        State::Refused(refusal) => bail!("{}: {refusal}", run_dir.display()),
    })
}

/// The profile the run in `run_dir` was made with, from `summary.json` or else `config.toml`'s `[run]` table.
#[must_use]
pub fn recorded_profile(run_dir: &Path) -> Option<String> {
    if let Ok(s) = Summary::read(run_dir) {
        return Some(s.profile);
    }
    let config: toml::Table = std::fs::read_to_string(run_dir.join(CONFIG)).ok()?.parse().ok()?;
    config.get("run")?.get("profile")?.as_str().map(str::to_owned)
}

/// Refuses to mix profiles in one output directory: a finished `smoke` cell must not pass for a `quick` one.
///
/// # Errors
///
/// When the run directory records another profile than `profile`.
pub fn check_profile(run_dir: &Path, profile: &str) -> Result<()> {
    match recorded_profile(run_dir) {
        Some(p) if p != profile => bail!(
            "{} was made with profile `{p}`, not `{profile}`: choose another --out (or remove it)",
            run_dir.display()
        ),
        _ => Ok(()),
    }
}

/// Prepares a cell's run directory for a fresh start: creates it. What a run killed before its first checkpoint
/// left there is cleared by `cairn train` itself, under the run's lock, so a second scheduler cannot wipe a live
/// run (and a run whose files say it had a checkpoint is refused, not restarted).
///
/// # Errors
///
/// When the directory cannot be created.
pub fn prepare_fresh(run_dir: &Path) -> Result<()> {
    std::fs::create_dir_all(run_dir)?;
    Ok(())
}

/// The last `n` lines of a file (empty when it cannot be read).
#[must_use]
pub fn tail(path: &Path, n: usize) -> String {
    let text = std::fs::read(path).map(|b| String::from_utf8_lossy(&b).into_owned()).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use cairn_run_dir::SUMMARY;

    /// A `summary.json` as the trainer writes it.
    fn write_summary(run_dir: &Path, finished: bool, profile: &str, final_success: f32) {
        let summary = Summary {
            name: "door-key-15__dqn__ad__11".into(),
            task: "door-key-15".into(),
            algo: "dqn".into(),
            variant: "ad".into(),
            seed: 11,
            profile: profile.into(),
            epochs_planned: 2,
            epochs_done: if finished { 2 } else { 1 },
            finished,
            stopped_early: false,
            final_success,
            best_success: final_success,
            episodes: 10,
            env_steps: 100,
            updates: 20,
            wall_seconds: 1.0,
            subgoals: vec!["key".into(), "door".into(), "goal".into()],
            final_evaluation: None,
            provenance: Vec::new(),
        };
        std::fs::write(run_dir.join(SUMMARY), summary.to_json()).unwrap();
    }

    /// Commits a checkpoint as the trainer does (its content does not matter here).
    fn commit_checkpoint(run: &Path) {
        let disk = cairn_run_dir::Disk::new();
        let pending = cairn_run_dir::checkpoints::begin(&disk, &run.join("checkpoints")).unwrap();
        std::fs::write(pending.dir.join("state.json"), "{}").unwrap();
        pending.commit(&disk).unwrap();
    }

    #[test]
    fn states_from_directory_contents() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("door-key-15__dqn__ad__11");
        let state = |epochs| state(&run, epochs).unwrap();
        assert_eq!(state(None), CellState::Fresh);
        std::fs::create_dir_all(&run).unwrap();
        std::fs::write(run.join("train.log"), "x").unwrap();
        // An empty checkpoints directory is no checkpoint.
        std::fs::create_dir(run.join("checkpoints")).unwrap();
        assert_eq!(state(None), CellState::Fresh);
        commit_checkpoint(&run);
        assert_eq!(state(None), CellState::Resume);
        write_summary(&run, false, "smoke", 0.0);
        assert_eq!(state(None), CellState::Resume);
        write_summary(&run, true, "smoke", 0.5);
        assert_eq!(state(None), CellState::Finished(Some(0.5)));
        // Finished with its 2 epochs: done when 2 or fewer are asked for, extended when more are.
        assert_eq!(state(Some(2)), CellState::Finished(Some(0.5)));
        assert_eq!(state(Some(1)), CellState::Finished(Some(0.5)));
        assert_eq!(state(Some(3)), CellState::Resume);
        // A half-written summary is not a finished one.
        std::fs::write(run.join("summary.json"), r#"{"finished": tr"#).unwrap();
        assert_eq!(state(None), CellState::Resume);
    }

    #[test]
    fn files_that_show_committed_epochs_without_a_checkpoint_are_refused_not_restarted() {
        let dir = tempfile::tempdir().unwrap();
        write_summary(dir.path(), false, "smoke", 0.0);
        let err = state(dir.path(), None).unwrap_err().to_string();
        assert!(err.contains("summary.json counts 1 epochs") && err.contains("nothing was changed"), "{err}");
    }

    #[test]
    fn a_finished_run_without_its_checkpoint_is_not_restarted_to_extend_it() {
        let dir = tempfile::tempdir().unwrap();
        write_summary(dir.path(), true, "smoke", 0.5);
        let err = state(dir.path(), Some(3)).unwrap_err().to_string();
        assert!(err.contains("finished 2 epochs") && err.contains("no checkpoint"), "{err}");
        assert_eq!(state(dir.path(), None).unwrap(), CellState::Finished(Some(0.5)));
    }

    #[test]
    fn profiles_are_not_mixed() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("config.toml"), "[run]\nprofile = \"smoke\"\n").unwrap();
        assert!(check_profile(dir.path(), "smoke").is_ok());
        let err = check_profile(dir.path(), "quick").unwrap_err().to_string();
        assert!(err.contains("`smoke`") && err.contains("--out"), "{err}");
        write_summary(dir.path(), false, "paper", 0.0);
        assert_eq!(recorded_profile(dir.path()).as_deref(), Some("paper"));
        assert!(check_profile(&dir.path().join("absent"), "quick").is_ok());
    }

    #[test]
    fn a_fresh_start_removes_nothing_itself() {
        let dir = tempfile::tempdir().unwrap();
        let run = dir.path().join("cell");
        std::fs::create_dir_all(&run).unwrap();
        for f in ["config.toml", "metrics.csv", "train.log"] {
            std::fs::write(run.join(f), "x").unwrap();
        }
        prepare_fresh(&run).unwrap();
        prepare_fresh(&dir.path().join("new")).unwrap();
        assert!(["config.toml", "metrics.csv", "train.log"].iter().all(|f| run.join(f).exists()));
        assert!(dir.path().join("new").is_dir());
    }

    #[test]
    fn tail_takes_the_last_lines() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("log");
        std::fs::write(&f, "a\nb\nc\n").unwrap();
        assert_eq!(tail(&f, 2), "b\nc");
        assert_eq!(tail(&f, 10), "a\nb\nc");
        assert_eq!(tail(&dir.path().join("none"), 3), "");
    }
}
