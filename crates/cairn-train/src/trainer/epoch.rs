//! The end of an epoch and of a run: the epoch's tests and metrics row, its checkpoint, and `summary.json`.

use std::sync::atomic::AtomicBool;

use cairn_run_dir::{EpochMetrics, ExplorationColumns, Summary};

use super::Trainer;
use crate::TrainError;

impl Trainer {
    /// Writes `summary.json` as the run stands (finished once every planned epoch is done).
    pub(super) fn write_summary(&self) -> Result<Summary, TrainError> {
        let r = &self.config.run;
        let summary = Summary {
            name: self.config.run_name(),
            task: r.task.clone(),
            algo: r.algo.name().into(),
            variant: r.variant.name().into(),
            seed: r.seed,
            profile: r.profile.clone(),
            epochs_planned: r.epochs,
            epochs_done: self.progress.epoch,
            finished: (self.progress.epoch >= r.epochs || self.stopped_early()) && self.evaluated(),
            stopped_early: self.progress.epoch < r.epochs && self.stopped_early(),
            final_success: self.progress.last_success,
            best_success: self.progress.best_success,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            subgoals: self.subgoal_names.clone(),
            final_evaluation: self.final_evaluation.clone().filter(|e| e.epoch == self.progress.epoch),
            provenance: self.provenance.clone(),
        };
        let text = serde_json::to_string_pretty(&summary).map_err(|e| TrainError::io(self.paths.summary(), e))?;
        self.disk.write_atomic(&self.paths.summary(), text.as_bytes())?;
        Ok(summary)
    }

    /// Whether the final evaluation the schedule asks for (if any) was made at the epoch the run stands at.
    pub(super) fn evaluated(&self) -> bool {
        self.config.schedule.final_test_episodes == 0
            || self.final_evaluation.as_ref().is_some_and(|e| e.epoch == self.progress.epoch)
    }

    pub(super) fn finish_epoch(&mut self, stop: &AtomicBool) -> Result<EpochMetrics, TrainError> {
        let tests = self.epoch_tests(stop)?;
        let k_count = self.subgoal_names.len();
        // Parameters in force during the epoch, then the adaptive record moves (chained tests feed it).
        let values =
            (0..k_count).map(|k| self.explorer.parameters(k, self.progress.env_steps)).collect::<Result<_, _>>()?;
        let exploration = ExplorationColumns { names: self.explorer.columns(), values };
        self.explorer.update(&tests.chained)?;
        self.progress.chained.clone_from(&tests.chained);
        let acc = std::mem::take(&mut self.progress.accumulator);
        let mean = |sum: f64, n: u64| (n > 0).then(|| (sum / n as f64) as f32);
        self.progress.epoch += 1;
        self.progress.cycle = 0;
        let final_success = tests.direct[k_count - 1];
        self.progress.last_success = final_success;
        self.progress.best_success = self.progress.best_success.max(final_success);
        // Compared as the test's own f32, so that 27 of 30 reaches 0.9.
        let reached = final_success >= self.config.schedule.early_stop_success as f32;
        self.progress.held = if reached { self.progress.held + 1 } else { 0 };
        let metrics = EpochMetrics {
            epoch: self.progress.epoch,
            episodes: self.progress.episodes,
            env_steps: self.progress.env_steps,
            updates: self.progress.updates,
            wall_seconds: self.wall_seconds(),
            final_success,
            mean_return: tests.final_return,
            critic_loss: mean(acc.critic_loss, acc.updates),
            actor_loss: mean(acc.actor_loss, acc.actor_updates),
            q_mean: mean(acc.q_mean, acc.updates),
            temperature: acc.temperature,
            chained: tests.chained,
            direct: tests.direct,
            exploration,
            update_ms: self.update_clock.take_mean_ms(),
            training: acc.training,
        };
        self.disk.append_line(&self.paths.metrics(), &metrics.to_csv_with(&self.metrics_columns))?;
        self.save_checkpoint()?;
        self.write_summary()?;
        let mut fields = serde_json::json!({
            "epoch": metrics.epoch,
            "final_success": final_success,
            "update_ms": metrics.update_ms,
            "training": metrics.training,
        });
        if acc.cloning_updates > 0 {
            fields["cloning"] = serde_json::json!({
                "loss": mean(acc.cloning_loss, acc.cloning_updates),
                "accepted": mean(acc.cloning_accepted, acc.cloning_updates),
            });
        }
        if acc.demonstration_starts > 0 {
            fields["demonstration_starts"] = serde_json::json!(acc.demonstration_starts);
            fields["demonstration_starts_at"] = serde_json::json!(acc.demonstration_starts_at);
        }
        self.paths.event(&self.disk, metrics.wall_seconds, "epoch", fields)?;
        Ok(metrics)
    }
}
