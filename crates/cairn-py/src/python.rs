//! The PyO3 glue: the `cairn_rl._native` module. Every function converts arrays, calls the plain Rust of this
//! crate and turns its errors into Python exceptions; the Gymnasium classes are Python (`python/cairn_rl/`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use cairn_env::{Frame, GoalObservation};
use cairn_train::{EpochMetrics, Observer, Progress, TrainError, Trainer};
use numpy::ndarray::{Array1, Array2, ArrayD, IxDyn};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;

use crate::training::{self, TrainOptions};
use crate::{BindingError, EnvHandle, Observations, VecEnv};

/// mimalloc, as in the `cairn` binary: a learner update allocates and frees a few hundred tensors, and with glibc's
/// malloc ChestPush DDPG trained through Python was 25 % slower an epoch than the command (docs/python.md). Only
/// the Rust inside the extension uses it; numpy's arrays made from Rust vectors are freed by the same allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// A Rust error as the Python exception a caller can catch: the class of `cairn_rl.errors` its kind names
/// ([`BindingError::kind`]), each a `CairnError` and the right builtin (`OSError`, `ValueError`, `MemoryError`,
/// `FloatingPointError`); a refused resume carries its reason. Where the module cannot be imported (the extension
/// used on its own), the builtin.
fn to_py(error: BindingError) -> PyErr {
    let (kind, message) = (error.kind(), error.to_string());
    let reason = match &error {
        BindingError::Train(TrainError::Resume { reason, .. }) => Some(reason.kind()),
        _ => None,
    };
    raise(kind, message, reason)
}

/// The exception of `kind` (a class of `cairn_rl.errors`) with `message` (and a refused resume's `reason`).
fn raise(kind: crate::error::Kind, message: String, reason: Option<&'static str>) -> PyErr {
    Python::attach(|py| {
        let class = py.import("cairn_rl.errors").and_then(|m| m.getattr(kind.class())).ok();
        match class.and_then(|c| c.cast_into::<pyo3::types::PyType>().ok()) {
            Some(class) => PyErr::from_type(class, (message, reason)),
            None if kind.is_os() => PyOSError::new_err(message),
            None => PyValueError::new_err(message),
        }
    })
}

/// The entries of a 1-D float32 array, which must be contiguous (the Python layer makes it so).
fn entries(array: &PyReadonlyArray1<'_, f32>, what: &str) -> PyResult<Vec<f32>> {
    Ok(array.as_slice().map_err(|e| PyValueError::new_err(format!("{what}: {e}")))?.to_vec())
}

type Triple<'py> = (Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>, Bound<'py, PyArray1<f32>>);
type Triple2<'py> = (Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>, Bound<'py, PyArray2<f32>>);

fn triple(py: Python<'_>, o: GoalObservation) -> Triple<'_> {
    (o.observation.into_pyarray(py), o.achieved_goal.into_pyarray(py), o.desired_goal.into_pyarray(py))
}

fn rows(py: Python<'_>, values: Vec<f32>, rows: usize) -> PyResult<Bound<'_, PyArray2<f32>>> {
    let width = values.len() / rows.max(1);
    let array = Array2::from_shape_vec((rows, width), values).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py))
}

fn triple2(py: Python<'_>, o: Observations, n: usize) -> PyResult<Triple2<'_>> {
    Ok((rows(py, o.observation, n)?, rows(py, o.achieved_goal, n)?, rows(py, o.desired_goal, n)?))
}

/// Batched rewards over the leading axes of two arrays of goals (the last axis is the goal).
fn batched_rewards<'py>(
    py: Python<'py>,
    env: &EnvHandle,
    achieved: &PyReadonlyArrayDyn<'py, f32>,
    desired: &PyReadonlyArrayDyn<'py, f32>,
) -> PyResult<Bound<'py, PyAny>> {
    if achieved.shape() != desired.shape() {
        return Err(PyValueError::new_err(format!(
            "achieved_goal has shape {:?}, desired_goal {:?}: they must be equal",
            achieved.shape(),
            desired.shape()
        )));
    }
    let goal_dim = env.spec().goal_dim();
    let shape = achieved.shape().to_vec();
    if shape.last() != Some(&goal_dim) {
        return Err(PyValueError::new_err(format!(
            "goals have shape {shape:?}: the last axis must be the goal's {goal_dim} entries"
        )));
    }
    let a = achieved.as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let d = desired.as_slice().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let rewards = env.compute_rewards(a, d).map_err(to_py)?;
    let leading = &shape[..shape.len() - 1];
    let array = ArrayD::from_shape_vec(IxDyn(leading), rewards).map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok(array.into_pyarray(py).into_any())
}

fn frame(py: Python<'_>, frame: Option<Frame>) -> PyResult<Option<Bound<'_, PyAny>>> {
    match frame {
        None => Ok(None),
        Some(Frame::Text(text)) => Ok(Some(text.into_pyobject(py)?.into_any())),
        Some(Frame::Rgb { width, height, pixels }) => {
            let shape = IxDyn(&[height as usize, width as usize, 3]);
            let array = ArrayD::from_shape_vec(shape, pixels).map_err(|e| PyValueError::new_err(e.to_string()))?;
            Ok(Some(array.into_pyarray(py).into_any()))
        }
    }
}

/// What the Python layer builds its spaces and metadata from.
struct About {
    description: String,
    render_mode: Option<&'static str>,
}

impl About {
    fn of(task: &cairn_demo::Task) -> Self {
        Self { description: task.description().to_string(), render_mode: crate::render_mode(task) }
    }
}

fn spec_json(env: &EnvHandle, about: &About) -> PyResult<String> {
    let value = serde_json::json!({
        "spec": env.spec(),
        "subgoals": env.decomposition().labels(),
        "description": about.description,
        "render_mode": about.render_mode,
    });
    serde_json::to_string(&value).map_err(|e| PyValueError::new_err(e.to_string()))
}

fn find_task(name: &str) -> PyResult<cairn_demo::Task> {
    cairn_tasks::find(name).map_err(|e| to_py(e.into()))
}

/// One env of a shipped task (the Python `CairnGoalEnv` wraps it).
#[pyclass(name = "Env", module = "cairn_rl._native")]
struct PyEnv {
    /// A mutex makes the class `Sync`, as PyO3 asks (an env is `Send`, not `Sync`); `&mut self` methods reach it
    /// without locking.
    inner: Mutex<EnvHandle>,
    about: About,
}

/// The value behind a mutex that a panic cannot have left half-changed (the binding's calls do not panic; a
/// poisoned lock is still reported, not unwrapped).
fn locked<T>(mutex: &Mutex<T>) -> PyResult<MutexGuard<'_, T>> {
    mutex.lock().map_err(|_| PyValueError::new_err("the env was left unusable by an earlier failure"))
}

fn owned<T>(mutex: &mut Mutex<T>) -> PyResult<&mut T> {
    mutex.get_mut().map_err(|_| PyValueError::new_err("the env was left unusable by an earlier failure"))
}

#[pymethods]
impl PyEnv {
    #[new]
    #[pyo3(signature = (task, view = None))]
    fn new(task: &str, view: Option<&str>) -> PyResult<Self> {
        let task = find_task(task)?;
        let inner = Mutex::new(EnvHandle::with_view(&task, view).map_err(to_py)?);
        Ok(Self { inner, about: About::of(&task) })
    }

    /// The env's spec, subgoal labels and description, as JSON.
    fn spec_json(&self) -> PyResult<String> {
        spec_json(&*locked(&self.inner)?, &self.about)
    }

    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Triple<'py>> {
        Ok(triple(py, owned(&mut self.inner)?.reset(seed)))
    }

    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<(Triple<'py>, f32, bool, bool, bool)> {
        let action = entries(&action, "action")?;
        let step = owned(&mut self.inner)?.step(&action).map_err(to_py)?;
        Ok((triple(py, step.observation), step.reward, step.terminated, step.truncated, step.success))
    }

    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Triple<'py>> {
        Ok(triple(py, locked(&self.inner)?.observe().map_err(to_py)?))
    }

    fn set_desired_goal(&mut self, goal: PyReadonlyArray1<'_, f32>) -> PyResult<()> {
        owned(&mut self.inner)?.set_desired_goal(&entries(&goal, "goal")?).map_err(to_py)
    }

    fn final_goal<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray1<f32>>>> {
        Ok(locked(&self.inner)?.final_goal().map(|g| g.to_vec().into_pyarray(py)))
    }

    fn subgoal<'py>(
        &self,
        py: Python<'py>,
        k: usize,
        achieved: PyReadonlyArray1<'py, f32>,
        observation: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let (a, o) = (entries(&achieved, "achieved_goal")?, entries(&observation, "observation")?);
        Ok(locked(&self.inner)?.subgoal(k, &a, &o).map_err(to_py)?.into_pyarray(py))
    }

    fn compute_reward<'py>(
        &self,
        py: Python<'py>,
        achieved: PyReadonlyArrayDyn<'py, f32>,
        desired: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        batched_rewards(py, &*locked(&self.inner)?, &achieved, &desired)
    }

    fn render<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        let picture = locked(&self.inner)?.render();
        frame(py, picture)
    }
}

/// `num_envs` envs of a shipped task stepped in Rust (the Python `CairnVectorEnv` wraps it).
#[pyclass(name = "VecEnv", module = "cairn_rl._native")]
struct PyVecEnv {
    /// As [`PyEnv::inner`].
    inner: Mutex<VecEnv>,
    about: About,
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (task, num_envs, threads = 1))]
    fn new(task: &str, num_envs: usize, threads: usize) -> PyResult<Self> {
        let task = find_task(task)?;
        let vector = VecEnv::new(&task, num_envs).and_then(|v| v.with_threads(threads)).map_err(to_py)?;
        Ok(Self { inner: Mutex::new(vector), about: About::of(&task) })
    }

    #[getter]
    fn num_envs(&self) -> PyResult<usize> {
        Ok(locked(&self.inner)?.num_envs())
    }

    #[getter]
    fn threads(&self) -> PyResult<usize> {
        Ok(locked(&self.inner)?.threads())
    }

    fn spec_json(&self) -> PyResult<String> {
        spec_json(locked(&self.inner)?.env(0).map_err(to_py)?, &self.about)
    }

    /// Resets the envs `indices` with `seeds`; returns every env's observation.
    fn reset<'py>(&mut self, py: Python<'py>, indices: Vec<usize>, seeds: Vec<u64>) -> PyResult<Triple2<'py>> {
        let inner = owned(&mut self.inner)?;
        let n = inner.num_envs();
        let observations = py.detach(|| inner.reset(&indices, &seeds)).map_err(to_py)?;
        triple2(py, observations, n)
    }

    /// Steps every env (or those `active`); the lock of the interpreter is released while the envs step.
    #[allow(clippy::type_complexity)]
    #[pyo3(signature = (actions, active = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, f32>,
        active: Option<Vec<bool>>,
    ) -> PyResult<(
        Triple2<'py>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let shape = actions.shape().to_vec();
        let actions = actions.as_slice().map_err(|e| PyValueError::new_err(format!("actions: {e}")))?.to_vec();
        let inner = owned(&mut self.inner)?;
        let n = inner.num_envs();
        // The shape, not only the count: a (2, 4) array for 4 envs of 2 actions each has the right count.
        let action_dim = inner.action_dim();
        if shape != [n, action_dim] {
            let message = format!("actions have shape {shape:?}, expected [{n}, {action_dim}] (envs x action entries)");
            return Err(raise(crate::error::Kind::Input, message, None));
        }
        let active = active.unwrap_or_else(|| vec![true; n]);
        let step = py.detach(|| inner.step_some(&actions, &active)).map_err(to_py)?;
        Ok((
            triple2(py, step.observations, n)?,
            step.reward.into_pyarray(py),
            Array1::from(step.terminated).into_pyarray(py),
            Array1::from(step.truncated).into_pyarray(py),
            Array1::from(step.success).into_pyarray(py),
        ))
    }

    fn compute_reward<'py>(
        &self,
        py: Python<'py>,
        achieved: PyReadonlyArrayDyn<'py, f32>,
        desired: PyReadonlyArrayDyn<'py, f32>,
    ) -> PyResult<Bound<'py, PyAny>> {
        batched_rewards(py, locked(&self.inner)?.env(0).map_err(to_py)?, &achieved, &desired)
    }

    fn subgoal<'py>(
        &self,
        py: Python<'py>,
        index: usize,
        k: usize,
        achieved: PyReadonlyArray1<'py, f32>,
        observation: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let (a, o) = (entries(&achieved, "achieved_goal")?, entries(&observation, "observation")?);
        let vector = locked(&self.inner)?;
        let env = vector.env(index).map_err(to_py)?;
        Ok(env.subgoal(k, &a, &o).map_err(to_py)?.into_pyarray(py))
    }

    fn render<'py>(&self, py: Python<'py>, index: usize) -> PyResult<Option<Bound<'py, PyAny>>> {
        let picture = locked(&self.inner)?.env(index).map_err(to_py)?.render();
        frame(py, picture)
    }
}

/// Every shipped task: `(name, Gymnasium id, description, steps of an episode)`.
#[pyfunction]
fn tasks() -> Vec<(String, String, String, usize)> {
    cairn_tasks::catalogue()
        .iter()
        .map(|t| {
            let steps = t.spec().max_episode_steps;
            (t.name().to_string(), crate::gym_id(t.name()), t.description().to_string(), steps)
        })
        .collect()
}

/// Per-epoch lines on standard error, and Ctrl-C: a signal Python has seen stops the run at the next cycle
/// boundary, after its checkpoint (the exception is raised once the trainer returns).
struct PythonObserver {
    stop: Arc<AtomicBool>,
    signal: Option<PyErr>,
    quiet: bool,
    name: String,
}

impl Observer for PythonObserver {
    fn cycle(&mut self, _progress: &Progress) {
        if self.signal.is_none()
            && let Err(error) = Python::attach(|py| py.check_signals())
        {
            self.signal = Some(error);
            self.stop.store(true, Ordering::SeqCst);
        }
    }

    fn epoch(&mut self, m: &EpochMetrics) {
        if !self.quiet {
            eprintln!(
                "{} epoch {:>3}: final success {:.3}  episodes {}  updates {}  {:.0}s",
                self.name, m.epoch, m.final_success, m.episodes, m.updates, m.wall_seconds
            );
        }
    }
}

/// Trains until the run's epochs are done or a signal stops it. Returns `(run directory, summary as JSON or None,
/// interrupted)`; a signal's exception other than Ctrl-C's is raised after the checkpoint.
fn drive(py: Python<'_>, mut trainer: Trainer, quiet: bool) -> PyResult<(String, Option<String>, bool)> {
    let stop = Arc::new(AtomicBool::new(false));
    let mut observer =
        PythonObserver { stop: Arc::clone(&stop), signal: None, quiet, name: trainer.config().run_name() };
    let dir = trainer.dir().display().to_string();
    let result = py.detach(|| trainer.run(&mut observer, &stop));
    match result {
        Ok(summary) => {
            let json = serde_json::to_string(&summary).map_err(|e| PyValueError::new_err(e.to_string()))?;
            Ok((dir, Some(json), false))
        }
        Err(TrainError::Interrupted { .. }) => match observer.signal {
            Some(error) if !error.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) => Err(error),
            _ => Ok((dir, None, true)),
        },
        Err(error) => Err(to_py(error.into())),
    }
}

/// A new run, as `cairn train` (see `cairn_rl.train`).
#[pyfunction]
#[pyo3(signature = (task, algo, variant, seed, profile, out, config, sets, epochs, decomposition, quiet))]
#[allow(clippy::too_many_arguments)]
fn train(
    py: Python<'_>,
    task: String,
    algo: String,
    variant: String,
    seed: u64,
    profile: String,
    out: PathBuf,
    config: Option<PathBuf>,
    sets: Vec<String>,
    epochs: Option<usize>,
    decomposition: Option<PathBuf>,
    quiet: bool,
) -> PyResult<(String, Option<String>, bool)> {
    let options = TrainOptions { task, algo, variant, seed, profile, config, sets, epochs, out, decomposition };
    let trainer = py.detach(|| training::create(&options)).map_err(to_py)?;
    drive(py, trainer, quiet)
}

/// A run resumed from its last checkpoint, as `cairn train --resume` (see `cairn_rl.resume`).
#[pyfunction]
#[pyo3(signature = (dir, epochs, quiet, fallback=false))]
fn resume(
    py: Python<'_>,
    dir: PathBuf,
    epochs: Option<usize>,
    quiet: bool,
    fallback: bool,
) -> PyResult<(String, Option<String>, bool)> {
    let trainer = py.detach(|| training::resume(&dir, epochs, fallback)).map_err(to_py)?;
    drive(py, trainer, quiet)
}

/// A run's `metrics.csv`: the column names and an `epochs x columns` float64 array (NaN where empty).
#[pyfunction]
fn read_metrics<'py>(py: Python<'py>, dir: PathBuf) -> PyResult<(Vec<String>, Bound<'py, PyArray2<f64>>)> {
    let metrics = training::read_metrics(&dir).map_err(to_py)?;
    let width = metrics.columns.len();
    let values: Vec<f64> = metrics.rows.iter().flat_map(|r| r.values.iter().copied()).collect();
    let array = Array2::from_shape_vec((metrics.rows.len(), width), values)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((metrics.columns, array.into_pyarray(py)))
}

/// The report's numbers for the runs under `dirs` (`cairn_rl.report`): `scores.json`'s JSON text, which
/// `cairn_rl.report` parses. The same code as `cargo xtask report` (`cairn-report`), so the two agree.
#[pyfunction]
#[pyo3(signature = (dirs, smoothing, baseline=None))]
fn report(py: Python<'_>, dirs: Vec<PathBuf>, smoothing: usize, baseline: Option<PathBuf>) -> PyResult<String> {
    if smoothing == 0 {
        return Err(PyValueError::new_err("smoothing must be at least 1 (epochs)"));
    }
    let with_baseline = baseline.is_some();
    let options = cairn_report::Options { smoothing, baseline, ..cairn_report::Options::default() };
    let analysis = py.detach(|| cairn_report::analyse(&dirs, &options)).map_err(|error| match error {
        cairn_report::ReportError::NoRunsDirectory(_) => PyFileNotFoundError::new_err(error.to_string()),
        cairn_report::ReportError::Io { .. } => PyOSError::new_err(error.to_string()),
        _ => PyValueError::new_err(error.to_string()),
    })?;
    if !with_baseline {
        return Ok(cairn_report::evidence::to_json(&analysis.estimates));
    }
    // Plain data: serialising cannot fail.
    let mut value = serde_json::to_value(&analysis.estimates).unwrap_or_default();
    value["against"] = serde_json::to_value(&analysis.against).unwrap_or_default();
    Ok(value.to_string())
}

/// A decomposition inferred from successful episodes (`cairn_rl.decompose`): recorded from `task`'s scripted
/// solver (in closed loop with `closed_loop`) or from the policy of the trained run `run` (`episodes`, `noise`,
/// `seed`), or read from the file
/// `from_file`; written to `out` when given. Returns the TOML text.
#[pyfunction]
#[pyo3(signature = (task, episodes, noise, seed, from_file, out, run=None, closed_loop=false))]
#[allow(clippy::too_many_arguments)]
fn decompose(
    py: Python<'_>,
    task: Option<String>,
    episodes: usize,
    noise: f32,
    seed: u64,
    from_file: Option<PathBuf>,
    out: Option<PathBuf>,
    run: Option<PathBuf>,
    closed_loop: bool,
) -> PyResult<String> {
    let value = |e: String| raise(crate::error::Kind::Input, e, None);
    py.detach(|| {
        let options =
            cairn_decompose::RecordOptions { episodes, first_seed: seed, noise, closed_loop, ..Default::default() };
        let recorded = match (&from_file, &run, &task) {
            (Some(path), _, _) => cairn_decompose::Episodes::read_file(path).map_err(|e| e.to_string())?,
            (None, Some(dir), _) => {
                let name = cairn_train::read_config(dir).map_err(|e| e.to_string())?.run.task;
                let task = cairn_tasks::find(&name).map_err(|e| e.to_string())?;
                let mut trainer = Trainer::open_policy(task.clone(), dir).map_err(|e| e.to_string())?;
                let mut policy =
                    |_: u64, _: usize, observation: &cairn_env::GoalObservation| trainer.act(observation).ok();
                cairn_decompose::record_acting(&task, &options, &mut policy).map_err(|e| e.to_string())?
            }
            (None, None, Some(name)) => {
                let task = cairn_tasks::find(name).map_err(|e| e.to_string())?;
                cairn_decompose::record(&task, &options).map_err(|e| e.to_string())?
            }
            (None, None, None) => return Err("give a task or a run to record from, or from_file".to_string()),
        };
        let (_, text) = cairn_decompose::decompose(&recorded).map_err(|e| e.to_string())?;
        if let Some(out) = &out {
            std::fs::write(out, &text).map_err(|e| format!("cannot write `{}`: {e}", out.display()))?;
        }
        Ok(text)
    })
    .map_err(value)
}

/// The `cairn_rl._native` extension module.
#[pymodule]
#[pyo3(name = "_native")]
fn native(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add_class::<PyEnv>()?;
    module.add_class::<PyVecEnv>()?;
    module.add_function(wrap_pyfunction!(tasks, module)?)?;
    module.add_function(wrap_pyfunction!(train, module)?)?;
    module.add_function(wrap_pyfunction!(resume, module)?)?;
    module.add_function(wrap_pyfunction!(read_metrics, module)?)?;
    module.add_function(wrap_pyfunction!(report, module)?)?;
    module.add_function(wrap_pyfunction!(decompose, module)?)?;
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
