//! A learner Cairn does not ship (the `own_learner` example's tabular Q-learner, with its own `[tabular-q]`
//! table) trains through the public `Trainer::setup`: the trainer acts with it, hands it episodes, updates it,
//! checkpoints it every epoch and resumes it to the numbers of an uninterrupted run; and the same for an
//! exploration strategy Cairn does not ship (the example's `LastTestEpsilon`, with its own `[last-test-epsilon]`
//! table, through `Agent::with_own_exploration`).
//!
//! Budget: the lever corridor, 10 epochs of 80 episodes, 40 updates an episode, seed 11 (about 3 s). Measured
//! (final-goal success by epoch, 16 test episodes): vanilla 0, 0, 0, 0, 0, 0, 0.19, 0.25, 0.31, 0.88. The table's
//! arithmetic has no processor-dependent kernels, so the numbers are the same on every machine.

#[path = "../examples/lever_corridor/env.rs"]
mod env;
#[allow(dead_code)] // the lever corridor's own DQN runs are not used here
#[path = "../examples/lever_corridor/experiment.rs"]
mod experiment;
#[path = "../examples/own_learner/exploration.rs"]
mod exploration;
#[path = "../examples/own_learner/run.rs"]
mod run;
#[path = "../examples/own_learner/tabular.rs"]
mod tabular;

use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use cairn_agents::{ActMode, AgentError, AgentShapes, Learner, Normalizer, TransitionBatch, UpdateStats};
use cairn_explore::Strategy;
use cairn_train::{
    Actions, Agent, EpochMetrics, Observer, Quiet, TrainConfig, TrainError, Trainer, Variant, read_config,
};

use tabular::{TabularConfig, TabularQ};

/// How often the trainer called each of the learner's methods.
#[derive(Debug, Default)]
struct Calls {
    act: AtomicUsize,
    observe: AtomicUsize,
    update: AtomicUsize,
    save: AtomicUsize,
    load: AtomicUsize,
}

impl Calls {
    fn get(counter: &AtomicUsize) -> usize {
        counter.load(Ordering::SeqCst)
    }
}

/// The tabular learner, counting the calls made to it.
struct Counted {
    inner: TabularQ,
    calls: Arc<Calls>,
}

impl Learner for Counted {
    fn shapes(&self) -> AgentShapes {
        self.inner.shapes()
    }
    fn act(&mut self, observations: &[f32], goals: &[f32], mode: ActMode<'_>) -> Result<Vec<f32>, AgentError> {
        self.calls.act.fetch_add(1, Ordering::SeqCst);
        self.inner.act(observations, goals, mode)
    }
    fn observe(&mut self, observations: &[f32], goals: &[f32]) -> Result<(), AgentError> {
        self.calls.observe.fetch_add(1, Ordering::SeqCst);
        self.inner.observe(observations, goals)
    }
    fn normalizers(&self) -> (&Normalizer, &Normalizer) {
        self.inner.normalizers()
    }
    fn update(&mut self, batch: &TransitionBatch<'_>) -> Result<UpdateStats, AgentError> {
        self.calls.update.fetch_add(1, Ordering::SeqCst);
        self.inner.update(batch)
    }
    fn updates(&self) -> u64 {
        self.inner.updates()
    }
    fn save(&self, dir: &Path) -> Result<(), AgentError> {
        self.calls.save.fetch_add(1, Ordering::SeqCst);
        self.inner.save(dir)
    }
    fn load(&mut self, dir: &Path) -> Result<(), AgentError> {
        self.calls.load.fetch_add(1, Ordering::SeqCst);
        self.inner.load(dir)
    }
}

/// The example's agent, its learners counted in `calls`.
fn counted(calls: &Arc<Calls>) -> Agent {
    let calls = Arc::clone(calls);
    let name = tabular::agent().algo().clone();
    Agent::new(name, Actions::Discrete, Strategy::EpsilonGreedy, move |config: TabularConfig, inputs| {
        Ok(Box::new(Counted { inner: TabularQ::new(config, inputs.shapes)?, calls: Arc::clone(&calls) }))
    })
}

fn config(epochs: usize) -> TrainConfig {
    run::config(&tabular::agent(), Variant::Vanilla, 11, epochs, &[]).unwrap()
}

/// Every line of `metrics.csv` (the header included) without its wall time.
fn metrics(dir: &Path) -> Vec<String> {
    cairn_run_dir::without_wall_clock(&std::fs::read_to_string(dir.join(cairn_run_dir::METRICS)).unwrap())
}

#[test]
fn the_trainer_drives_a_users_own_learner_and_it_learns() {
    let out = tempfile::tempdir().unwrap();
    let calls = Arc::new(Calls::default());
    let config = config(10);
    let mut trainer = Trainer::setup(experiment::task().unwrap(), counted(&calls)).create(config, out.path()).unwrap();
    let summary = trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert!(summary.finished);
    assert_eq!(summary.algo, "tabular-q");
    // Acted on every lockstep step of training and of the tests, fed every training episode, updated 40 times an
    // episode, checkpointed after every epoch; never loaded (a fresh run).
    assert!(Calls::get(&calls.act) as u64 >= summary.env_steps / 16, "{calls:?}");
    assert!(Calls::get(&calls.observe) as u64 >= summary.episodes, "{calls:?}");
    assert_eq!(Calls::get(&calls.update) as u64, summary.updates);
    assert_eq!(trainer.learner().updates(), summary.updates);
    assert_eq!(summary.updates, 40 * summary.episodes);
    assert!(Calls::get(&calls.save) >= 10, "{calls:?}");
    assert_eq!(Calls::get(&calls.load), 0);
    // The checkpoint holds the learner's own file; config.toml its own table, with every default.
    let latest = std::fs::read_to_string(trainer.dir().join("checkpoints/LATEST")).unwrap();
    let checkpoint = trainer.dir().join("checkpoints").join(latest.trim());
    assert!(walk(&checkpoint).iter().any(|f| f.ends_with("tabular-q.json")), "{:?}", walk(&checkpoint));
    let written = read_config(trainer.dir()).unwrap();
    assert_eq!(written.agent_table()["learning_rate"].as_float(), Some(0.5));
    assert_eq!(written.agent_table()["cells"].as_integer(), Some(31));
    // It learns: the corridor solved by the last epochs (measured 0.88 at epoch 10).
    let best = cairn_run_dir::Summary::read(trainer.dir()).unwrap().best_success;
    assert!(best >= 0.5, "best final-goal success {best}");
}

fn walk(dir: &Path) -> Vec<String> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        if entry.path().is_dir() {
            files.extend(walk(&entry.path()));
        } else {
            files.push(entry.path().display().to_string());
        }
    }
    files
}

/// Raises `stop` once epoch `.1` is done.
struct StopAfterEpoch<'a>(&'a AtomicBool, usize);
impl Observer for StopAfterEpoch<'_> {
    fn epoch(&mut self, metrics: &EpochMetrics) {
        if metrics.epoch >= self.1 {
            self.0.store(true, Ordering::SeqCst);
        }
    }
}

#[test]
fn an_interrupted_run_of_a_users_learner_resumes_with_it_to_the_same_metrics() {
    let task = || experiment::task().unwrap();
    let straight = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::setup(task(), tabular::agent()).create(config(3), straight.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let reference = metrics(trainer.dir());
    drop(trainer);

    let broken = tempfile::tempdir().unwrap();
    let calls = Arc::new(Calls::default());
    let mut trainer = Trainer::setup(task(), counted(&calls)).create(config(3), broken.path()).unwrap();
    let stop = AtomicBool::new(false);
    let err = trainer.run(&mut StopAfterEpoch(&stop, 1), &stop).unwrap_err();
    assert!(matches!(err, TrainError::Interrupted { epoch: 1, cycle: 1, .. }), "{err}");
    let dir = trainer.dir().to_path_buf();
    drop(trainer);

    // Without its agent, the run names the algorithm it needs and what ships.
    let err = Trainer::resume(task(), &dir).err().expect("tabular-q is not shipped").to_string();
    assert!(err.contains("tabular-q") && err.contains("dqn, ddpg, sac"), "{err}");
    let mut resumed = Trainer::setup(task(), counted(&calls)).resume(&dir).unwrap();
    assert_eq!(Calls::get(&calls.load), 1);
    assert_eq!((resumed.progress().epoch, resumed.progress().cycle), (1, 1));
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(metrics(&dir), reference);
}

#[test]
fn the_learners_own_table_is_checked_naming_the_key() {
    let err = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_string()).collect();
        run::config(&tabular::agent(), Variant::Ad, 11, 1, &sets).unwrap_err().to_string()
    };
    let out_of_range = err(&["tabular-q.learning_rate=2"]);
    assert!(out_of_range.contains("`tabular-q.learning_rate` = 2"), "{out_of_range}");
    let unknown = err(&["tabular-q.alpha=0.1"]);
    assert!(unknown.contains("[tabular-q]") && unknown.contains("alpha"), "{unknown}");
    let section = err(&["tabular.learning_rate=0.1"]);
    // n-step rewards need the learner's discount, which this one does not report.
    let out = tempfile::tempdir().unwrap();
    let n_step = run::config(&tabular::agent(), Variant::Ad, 11, 1, &["her.n_step=3".into()]).unwrap();
    let refused = Trainer::setup(experiment::task().unwrap(), tabular::agent()).create(n_step, out.path());
    let message = refused.err().expect("no discount, no n-step rows").to_string();
    assert!(message.contains("her.n_step") && message.contains("Learner::discount"), "{message}");
    assert!(section.contains("unknown key `tabular`"), "{section}");
    // A set value lands in the learner's configuration.
    let config = run::config(&tabular::agent(), Variant::Ad, 11, 1, &["tabular-q.learning_rate=0.25".into()]).unwrap();
    assert_eq!(config.agent_table()["learning_rate"].as_float(), Some(0.25));
}

fn with_last_test_epsilon() -> Agent {
    tabular::agent().with_own_exploration(exploration::own())
}

fn ad_exploring(epochs: usize, sets: &[&str]) -> Result<TrainConfig, TrainError> {
    let sets: Vec<String> = sets.iter().map(|s| (*s).to_string()).collect();
    run::config(&with_last_test_epsilon(), Variant::Ad, 11, epochs, &sets)
}

#[test]
fn a_users_own_exploration_drives_the_run_logs_its_columns_and_resumes_with_its_state() {
    let task = || experiment::task().unwrap();
    let straight = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::setup(task(), with_last_test_epsilon())
        .create(ad_exploring(4, &[]).unwrap(), straight.path())
        .unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let reference = metrics(trainer.dir());
    // Its table is in the run's configuration, with its default.
    let written = read_config(trainer.dir()).unwrap();
    let floor = written.table("last-test-epsilon")["floor"].as_float().unwrap();
    assert!((floor - 0.05).abs() < 1e-6, "{floor}");
    // Its own columns, one per subtask, and none of the shipped explorer's.
    let text = std::fs::read_to_string(trainer.dir().join(cairn_run_dir::METRICS)).unwrap();
    let header = text.lines().next().unwrap();
    assert!(header.ends_with("direct_success_1,epsilon_0,epsilon_1") && !header.contains("sigma"), "{header}");
    // Epsilon 1 before any test, then 1 - the last chained success (floored): the rows hold what the strategy said.
    let first: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(first[first.len() - 2..], ["1", "1"]);
    let third: Vec<&str> = text.lines().nth(3).unwrap().split(',').collect();
    assert_eq!(third[third.len() - 2..], ["0.05", "1"], "{text}");
    drop(trainer);

    let broken = tempfile::tempdir().unwrap();
    let mut trainer =
        Trainer::setup(task(), with_last_test_epsilon()).create(ad_exploring(4, &[]).unwrap(), broken.path()).unwrap();
    let stop = AtomicBool::new(false);
    // Stopped after epoch 2, when the strategy's state has moved (AD's first subgoal is tested solved by then:
    // epsilon_0 is 0.05 from epoch 3), so a resume that dropped the state would not give the same metrics.
    trainer.run(&mut StopAfterEpoch(&stop, 2), &stop).unwrap_err();
    let dir = trainer.dir().to_path_buf();
    drop(trainer);
    // Resuming without it is refused, naming its table.
    let err = Trainer::setup(task(), tabular::agent()).resume(&dir).err().expect("its table is unknown").to_string();
    assert!(err.contains("unknown key `last-test-epsilon`"), "{err}");
    let mut resumed = Trainer::setup(task(), with_last_test_epsilon()).resume(&dir).unwrap();
    resumed.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    assert_eq!(metrics(&dir), reference);
}

/// The strategy's table takes its settings and names its keys in errors, as an agent's does; a set floor reaches
/// the strategy (its epsilons in `metrics.csv`).
#[test]
fn a_users_own_exploration_has_its_own_table() {
    let err = |sets: &[&str]| ad_exploring(1, sets).unwrap_err().to_string();
    let out_of_range = err(&["last-test-epsilon.floor=2"]);
    assert!(out_of_range.contains("`last-test-epsilon.floor` = 2"), "{out_of_range}");
    let unknown = err(&["last-test-epsilon.ceiling=0.5"]);
    assert!(unknown.contains("[last-test-epsilon]") && unknown.contains("ceiling"), "{unknown}");
    // A strategy may not share its agent's table.
    let clash = cairn_train::OwnExploration::new("tabular-q", |_: exploration::LastTestEpsilonConfig, inputs| {
        Ok(Box::new(exploration::LastTestEpsilon::new(inputs.subtasks, 0.05)) as Box<dyn cairn_train::Exploration>)
    })
    .unwrap();
    let err = run::config(&tabular::agent().with_own_exploration(clash), Variant::Ad, 11, 1, &[]).unwrap_err();
    assert!(err.to_string().contains("`tabular-q` cannot name an exploration strategy's table"), "{err}");
    // Without the strategy, its table is an unknown key.
    let without = run::config(&tabular::agent(), Variant::Ad, 11, 1, &["last-test-epsilon.floor=0.1".into()])
        .unwrap_err()
        .to_string();
    assert!(without.contains("unknown key `last-test-epsilon`"), "{without}");
    let out = tempfile::tempdir().unwrap();
    let config = ad_exploring(3, &["last-test-epsilon.floor=0.25"]).unwrap();
    let mut trainer =
        Trainer::setup(experiment::task().unwrap(), with_last_test_epsilon()).create(config, out.path()).unwrap();
    trainer.run(&mut Quiet, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(trainer.dir().join(cairn_run_dir::METRICS)).unwrap();
    let third: Vec<&str> = text.lines().nth(3).unwrap().split(',').collect();
    assert_eq!(third[third.len() - 2..], ["0.25", "1"], "the first subtask solved: epsilon at the floor\n{text}");
}
