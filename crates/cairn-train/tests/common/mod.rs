//! Set-ups shared by the trainer's integration tests.

use cairn_train::{Algo, Profile, RunConfig, TrainConfig, Variant, resolve};

/// The smoke profile's configuration of a run of `task` with `algo` and `variant`, seed 11, with `sets` applied.
pub fn smoke_config(task: &str, algo: Algo, variant: Variant, sets: &[&str]) -> TrainConfig {
    cairn_agents::single_threaded();
    let run = RunConfig::new(task, algo, variant, 11, "");
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_string()).collect();
    let smoke = Profile::builtin("smoke").unwrap().with_budget_of(&cairn_tasks::find(task).unwrap());
    resolve(run, &smoke, None, &sets, None).unwrap()
}

/// The shipped task of a configuration (the trainer takes any task; these tests use the catalogue's).
pub fn shipped_task(config: &TrainConfig) -> cairn_train::Task {
    cairn_tasks::find(&config.run.task).unwrap()
}

/// The rows of `metrics.csv` (header left out) without the wall-clock column.
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn metrics_without_wall_time(dir: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap();
    cairn_run_dir::without_wall_clock(&text).into_iter().skip(1).collect()
}

/// Raises the stop flag after the first cycle, as a Ctrl-C then would.
#[allow(dead_code)]
pub struct StopAfterFirstCycle<'a>(pub &'a std::sync::atomic::AtomicBool);

impl cairn_train::Observer for StopAfterFirstCycle<'_> {
    fn cycle(&mut self, _progress: &cairn_train::Progress) {
        self.0.store(true, std::sync::atomic::Ordering::SeqCst);
    }
}
