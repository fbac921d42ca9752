//! `summary.json`: where a run stands.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{Provenance, RunDirError, SUMMARY};

/// `summary.json`, rewritten (atomically) after every epoch and at the end of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// The run's name, `task__algo__variant__seed` (the directory's name).
    pub name: String,
    /// Task name.
    pub task: String,
    /// Algorithm name.
    pub algo: String,
    /// Variant name.
    pub variant: String,
    /// Seed.
    pub seed: u64,
    /// Profile name.
    pub profile: String,
    /// Epochs asked for.
    pub epochs_planned: usize,
    /// Epochs completed.
    pub epochs_done: usize,
    /// Every planned epoch ran and was written, or the run stopped early (`stopped_early`).
    pub finished: bool,
    /// The run ended before its planned epochs because its final-goal success held the schedule's
    /// `early_stop_success` for `early_stop_tests` tests running (absent from runs written before it: false).
    #[serde(default)]
    pub stopped_early: bool,
    /// Final-goal test success of the last epoch.
    pub final_success: f32,
    /// Best final-goal test success of any epoch.
    pub best_success: f32,
    /// Training episodes.
    pub episodes: u64,
    /// Training env steps.
    pub env_steps: u64,
    /// Updates.
    pub updates: u64,
    /// Training wall time, in seconds.
    pub wall_seconds: f64,
    /// Subgoal names, in order (the last is the final goal).
    pub subgoals: Vec<String>,
    /// The test of the last policy at the end of the run, `schedule.final_test_episodes` episodes (absent from
    /// runs written before it existed, from unfinished runs, and where `schedule.final_test_episodes = 0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_evaluation: Option<FinalEvaluation>,
    /// The processes that trained the run, in order: its creation and each resume (empty for runs written before
    /// it was recorded; a run resumed since lists only the resumes).
    #[serde(default)]
    pub provenance: Vec<Provenance>,
}

/// The final evaluation of a finished run: its last policy, tested on the final goal with more episodes than an
/// epoch's tests, from its own random stream (so it changes nothing a later extension of the run would do).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinalEvaluation {
    /// The completed epochs whose policy was tested.
    pub epoch: usize,
    /// Test episodes per mode.
    pub episodes: usize,
    /// Success on the final goal given directly from the reset state (what `final_success` measures each epoch).
    pub final_success: f32,
    /// Success on the final goal with the subgoals handed over in order.
    pub chained_success: f32,
}

impl Summary {
    /// Reads `dir/summary.json`.
    ///
    /// # Errors
    /// [`RunDirError::Io`] when it cannot be read (absent: the run has not finished an epoch), [`RunDirError::Json`]
    /// when it is not a summary.
    pub fn read(dir: &Path) -> Result<Self, RunDirError> {
        let path = dir.join(SUMMARY);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| RunDirError::Io { path: path.display().to_string(), message: e.to_string() })?;
        serde_json::from_str(&text)
            .map_err(|e| RunDirError::Json { path: path.display().to_string(), message: e.to_string() })
    }

    /// The summary as the pretty JSON the trainer writes.
    #[must_use]
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary is plain data")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> Summary {
        Summary {
            name: "bit-flip-10__dqn__ad__11".into(),
            task: "bit-flip-10".into(),
            algo: "dqn".into(),
            variant: "ad".into(),
            seed: 11,
            profile: "smoke".into(),
            epochs_planned: 2,
            epochs_done: 1,
            finished: false,
            stopped_early: false,
            final_success: 0.25,
            best_success: 0.5,
            episodes: 32,
            env_steps: 320,
            updates: 64,
            wall_seconds: 1.5,
            subgoals: vec!["goal".into()],
            final_evaluation: Some(FinalEvaluation {
                epoch: 2,
                episodes: 100,
                final_success: 0.5,
                chained_success: 0.75,
            }),
            provenance: vec![Provenance::of_this_process("created", 0, "0.1.0", None, None)],
        }
    }

    #[test]
    fn round_trips_and_names_a_bad_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(SUMMARY), summary().to_json()).unwrap();
        assert_eq!(Summary::read(dir.path()).unwrap(), summary());
        std::fs::write(dir.path().join(SUMMARY), "{\"finished\": tr").unwrap();
        let e = Summary::read(dir.path()).unwrap_err();
        assert!(matches!(e, RunDirError::Json { .. }) && e.to_string().contains("summary.json"), "{e}");
        assert!(matches!(Summary::read(&dir.path().join("absent")), Err(RunDirError::Io { .. })));
    }

    #[test]
    fn a_summary_written_before_provenance_and_the_final_evaluation_still_reads() {
        let mut json: serde_json::Value = serde_json::from_str(&summary().to_json()).unwrap();
        let object = json.as_object_mut().unwrap();
        object.remove("final_evaluation");
        object.remove("provenance");
        let old: Summary = serde_json::from_value(json).unwrap();
        assert_eq!((old.final_evaluation, old.provenance.len()), (None, 0));
    }
}
