//! A stop request is honoured wherever a run is: between cycles, during an epoch's tests, during the final
//! evaluation. Each leaves the run resumable to the uninterrupted run's metrics and final evaluation.
//!
//! The stop is raised by the env itself, on its N-th reset (counted over every env of the process, N taken from
//! an uninterrupted run through the observer), so where it lands is exact. The counters are this file's alone.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use cairn_env::{EnvError, EnvSpec, GoalEnv, GoalObservation, Step};
use cairn_train::{Algo, EpochMetrics, Observer, Progress, Task, TrainError, Trainer, Variant};

mod common;

static RESETS: AtomicUsize = AtomicUsize::new(0);
/// The reset that raises [`STOP`] (0: none).
static TRIGGER: AtomicUsize = AtomicUsize::new(0);
static STOP: AtomicBool = AtomicBool::new(false);

/// A shipped env that counts its resets, raising the stop on the [`TRIGGER`]-th.
struct Counting(Box<dyn GoalEnv>);

impl GoalEnv for Counting {
    fn spec(&self) -> &EnvSpec {
        self.0.spec()
    }
    fn reset(&mut self, seed: u64) -> GoalObservation {
        let n = RESETS.fetch_add(1, Ordering::SeqCst) + 1;
        if n == TRIGGER.load(Ordering::SeqCst) {
            STOP.store(true, Ordering::SeqCst);
        }
        self.0.reset(seed)
    }
    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        self.0.step(action)
    }
    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        self.0.set_desired_goal(goal)
    }
    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.0.observe()
    }
}

fn task() -> Task {
    let shipped = common::shipped_task(&config());
    let decomposition = shipped.decomposition().clone();
    Task::new("door-key-15", move || Box::new(Counting(shipped.make_env())), decomposition)
}

/// The reset counts at the end of each cycle and after each epoch's tests of an uninterrupted run.
#[derive(Default)]
struct Counts {
    after_cycles: Vec<(Progress, usize)>,
    after_epochs: Vec<usize>,
}

impl Observer for Counts {
    fn cycle(&mut self, progress: &Progress) {
        self.after_cycles.push((progress.clone(), RESETS.load(Ordering::SeqCst)));
    }
    fn epoch(&mut self, _metrics: &EpochMetrics) {
        self.after_epochs.push(RESETS.load(Ordering::SeqCst));
    }
}

fn config() -> cairn_train::TrainConfig {
    let sets =
        ["run.epochs=2", "schedule.cycles_per_epoch=2", "schedule.test_episodes=3", "schedule.final_test_episodes=4"];
    common::smoke_config("door-key-15", Algo::DQN, Variant::Ad, &sets)
}

/// What a finished run leaves, the wall clock aside: its metrics rows and final evaluation.
type Outcome = (Vec<String>, Option<cairn_run_dir::FinalEvaluation>);

/// Where a stopped run stood: its epochs, cycles and metrics rows.
type Position = (usize, usize, usize);

fn outcome(dir: &Path) -> Outcome {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let summary = cairn_run_dir::Summary::read(dir).unwrap();
    assert!(summary.finished);
    (cairn_run_dir::without_wall_clock(&text), summary.final_evaluation)
}

/// Trains a run stopped at reset `trigger`; returns where it stopped (from its checkpoint) and its outcome once
/// resumed to the end.
fn stopped_at(trigger: usize) -> (Position, Outcome) {
    let out = tempfile::tempdir().unwrap();
    RESETS.store(0, Ordering::SeqCst);
    TRIGGER.store(trigger, Ordering::SeqCst);
    STOP.store(false, Ordering::SeqCst);
    let mut trainer = Trainer::create(task(), config(), out.path()).unwrap();
    let err = trainer.run(&mut cairn_train::Quiet, &STOP).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { .. }), "{err}");
    let dir = trainer.dir().to_path_buf();
    drop(trainer);
    let rows = std::fs::read_to_string(dir.join("metrics.csv")).unwrap().lines().count() - 1;
    TRIGGER.store(0, Ordering::SeqCst);
    STOP.store(false, Ordering::SeqCst);
    let mut resumed = Trainer::resume(task(), &dir).unwrap();
    let at = (resumed.progress().epoch, resumed.progress().cycle, rows);
    resumed.run(&mut cairn_train::Quiet, &STOP).unwrap();
    (at, outcome(&dir))
}

#[test]
fn a_stop_is_honoured_between_cycles_in_the_tests_and_in_the_final_evaluation() {
    cairn_agents::single_threaded();
    let out = tempfile::tempdir().unwrap();
    RESETS.store(0, Ordering::SeqCst);
    let mut counts = Counts::default();
    let mut trainer = Trainer::create(task(), config(), out.path()).unwrap();
    trainer.run(&mut counts, &AtomicBool::new(false)).unwrap();
    let reference = outcome(trainer.dir());
    drop(trainer);
    // Epoch 1's cycles end at the second cycle; its tests begin with the next reset.
    let (progress, before_tests) = counts.after_cycles[1].clone();
    assert_eq!((progress.epoch, progress.cycle), (0, 2));
    // A stop in the middle of the first cycle: seen after it, as before.
    let (at, resumed) = stopped_at(counts.after_cycles[0].1 - 1);
    assert_eq!(at, (0, 1, 0));
    assert_eq!(resumed, reference);
    // A stop at the first test episode: the tests are abandoned (no metrics row), the checkpoint is the one before
    // them, and the resumed run tests the same episodes.
    let (at, resumed) = stopped_at(before_tests + 1);
    assert_eq!(at, (0, 2, 0), "stopped in epoch 1's tests, not after them");
    assert_eq!(resumed, reference);
    // A stop at the final evaluation's first episode: the run is not finished; resumed, it makes the evaluation.
    let (at, resumed) = stopped_at(counts.after_epochs[1] + 1);
    assert_eq!(at, (2, 0, 2));
    assert_eq!(resumed, reference);
}
