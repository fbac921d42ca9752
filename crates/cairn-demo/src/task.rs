//! A task: a goal env to build, and the decomposition its abstract demonstrations follow.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use cairn_env::{EnvSpec, GoalEnv};

use crate::{BoundDecomposition, Decomposition, DemoError};

/// Builds a fresh env of a task.
type EnvFactory = dyn Fn() -> Box<dyn GoalEnv> + Send + Sync;

/// The actions of a scripted episode from a reset seed ([`Task::with_scripted`]).
type Solver = dyn Fn(u64) -> Result<Vec<Vec<f32>>, String> + Send + Sync;

/// An env that knows an expert's next action in the state it stands in: a scripted solver in closed loop. It
/// decides from where the env is, so noise on the actions taken does not derail it as it does a replayed plan
/// ([`Task::with_expert`]; `cairn record --closed-loop`).
pub trait ExpertEnv: GoalEnv {
    /// The expert's action in the current state (within the action space), or `None` where it has none (before
    /// the first reset, or where it gives up).
    fn expert_action(&mut self) -> Option<Vec<f32>>;
}

/// Builds a fresh env with its expert ([`Task::with_expert`]).
type ExpertFactory = dyn Fn() -> Box<dyn ExpertEnv> + Send + Sync;

/// What a trainer needs to know about a task: a name, how to build its env (one per lockstep slot and per test
/// episode), and the subgoal sequence of its abstract demonstrations.
///
/// Any [`GoalEnv`] becomes a task; the env factory must build envs that behave identically (same spec, same
/// episodes for the same seeds). Cloning a task shares its factory.
///
/// ```
/// use cairn_demo::{Decomposition, Task};
/// use cairn_env::envs::PointReach;
///
/// let through_the_centre = Decomposition::from_toml_str(r#"
///     [[subgoal]]
///     name = "centre"
///     goal = { position = { constant = [0.0, 0.0] } }
///     [[subgoal]]
///     name = "goal"
///     goal = { position = "final" }
/// "#)?;
/// let task = Task::new("point-reach", || Box::new(PointReach::new()), through_the_centre)
///     .with_description("a point to reach, through the centre");
/// assert_eq!(task.bind()?.labels(), ["centre", "goal"]);
///
/// // A task without subgoals: the final goal is the only one.
/// let plain = Task::single_goal("point-reach", || Box::new(PointReach::new()));
/// assert_eq!(plain.decomposition().subgoals.len(), 1);
/// # Ok::<(), cairn_demo::DemoError>(())
/// ```
#[derive(Clone)]
pub struct Task {
    name: String,
    description: String,
    make: Arc<EnvFactory>,
    decomposition: Decomposition,
    epochs: BTreeMap<String, usize>,
    solver: Option<Arc<Solver>>,
    expert: Option<Arc<ExpertFactory>>,
    views: Vec<(String, Arc<EnvFactory>)>,
    action_names: Vec<String>,
}

impl fmt::Debug for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Task")
            .field("name", &self.name)
            .field("description", &self.description)
            .field("decomposition", &self.decomposition)
            .field("epochs", &self.epochs)
            .field("scripted", &self.solver.is_some())
            .field("expert", &self.expert.is_some())
            .field("views", &self.views())
            .finish_non_exhaustive()
    }
}

impl Task {
    /// A task named `name` whose envs come from `make`, demonstrated with `decomposition`.
    pub fn new(
        name: impl Into<String>,
        make: impl Fn() -> Box<dyn GoalEnv> + Send + Sync + 'static,
        decomposition: Decomposition,
    ) -> Self {
        Self {
            name: name.into(),
            description: String::new(),
            make: Arc::new(make),
            decomposition,
            epochs: BTreeMap::new(),
            solver: None,
            expert: None,
            views: Vec::new(),
            action_names: Vec::new(),
        }
    }

    /// A task whose only subgoal is the final goal (every goal component from `final`): abstract demonstrations
    /// then change nothing, and `ad` runs equal `vanilla` ones.
    pub fn single_goal(name: impl Into<String>, make: impl Fn() -> Box<dyn GoalEnv> + Send + Sync + 'static) -> Self {
        let decomposition = Decomposition::final_goal_only(&make().spec().goal_layout);
        Self::new(name, make, decomposition)
    }

    /// The same task with a one-line description (shown by `cairn tasks`).
    #[must_use]
    pub fn with_description(mut self, description: impl Into<String>) -> Self {
        self.description = description.into();
        self
    }

    /// The same task with its own budget under a profile: `epochs` epochs when a run of it uses the profile named
    /// `profile` and that profile's `[epochs]` table does not list the task (a line there wins, and `--epochs`
    /// over both). A new task carries its budgets here, in its catalogue entry, instead of a line in every profile.
    ///
    /// ```
    /// use cairn_demo::Task;
    /// use cairn_env::envs::PointReach;
    /// let task = Task::single_goal("point-reach", || Box::new(PointReach::new())).with_epochs("fast", 8);
    /// assert_eq!(task.epochs("fast"), Some(8));
    /// assert_eq!(task.epochs("paper"), None);
    /// ```
    #[must_use]
    pub fn with_epochs(mut self, profile: impl Into<String>, epochs: usize) -> Self {
        self.epochs.insert(profile.into(), epochs);
        self
    }

    /// The task's own budget under the profile named `profile` ([`Task::with_epochs`]), if it has one.
    #[must_use]
    pub fn epochs(&self, profile: &str) -> Option<usize> {
        self.epochs.get(profile).copied()
    }

    /// The same task with a scripted solver: `solve(seed)` returns the actions of a solved episode of an env reset
    /// with `seed` (`cairn render --scripted` replays them in the task's env and draws each state).
    #[must_use]
    pub fn with_scripted(
        mut self,
        solve: impl Fn(u64) -> Result<Vec<Vec<f32>>, String> + Send + Sync + 'static,
    ) -> Self {
        self.solver = Some(Arc::new(solve));
        self
    }

    /// Whether the task has a scripted solver ([`Task::with_scripted`]).
    #[must_use]
    pub fn has_scripted(&self) -> bool {
        self.solver.is_some()
    }

    /// The actions of the task's scripted episode from reset seed `seed`.
    ///
    /// # Errors
    /// [`DemoError::Scripted`] when the task has no solver or the solver fails.
    pub fn scripted(&self, seed: u64) -> Result<Vec<Vec<f32>>, DemoError> {
        let scripted = |message: String| DemoError::Scripted { task: self.name.clone(), message };
        let solve = self.solver.as_ref().ok_or_else(|| scripted("the task has none".into()))?;
        solve(seed).map_err(scripted)
    }

    /// The same task with a closed-loop expert: `make` builds envs like the task's own that also give the
    /// expert's action in every state ([`ExpertEnv`]), so that noisy demonstrations still succeed.
    #[must_use]
    pub fn with_expert(mut self, make: impl Fn() -> Box<dyn ExpertEnv> + Send + Sync + 'static) -> Self {
        self.expert = Some(Arc::new(make));
        self
    }

    /// Whether the task has a closed-loop expert ([`Task::with_expert`]).
    #[must_use]
    pub fn has_expert(&self) -> bool {
        self.expert.is_some()
    }

    /// A fresh env with the task's closed-loop expert, where it has one.
    #[must_use]
    pub fn make_expert_env(&self) -> Option<Box<dyn ExpertEnv>> {
        self.expert.as_ref().map(|make| make())
    }

    /// The same task with another view: `make` builds envs like the task's own whose [`GoalEnv::render`] draws
    /// differently (another camera). The task's own env is the default view.
    #[must_use]
    pub fn with_view(
        mut self,
        name: impl Into<String>,
        make: impl Fn() -> Box<dyn GoalEnv> + Send + Sync + 'static,
    ) -> Self {
        self.views.push((name.into(), Arc::new(make)));
        self
    }

    /// The names of the task's views ([`Task::with_view`]), in the order they were added.
    #[must_use]
    pub fn views(&self) -> Vec<&str> {
        self.views.iter().map(|(name, _)| name.as_str()).collect()
    }

    /// A fresh env of the task drawn with view `view`.
    ///
    /// # Errors
    /// [`DemoError::UnknownView`] naming the task's views.
    pub fn make_view(&self, view: &str) -> Result<Box<dyn GoalEnv>, DemoError> {
        match self.views.iter().find(|(name, _)| name == view) {
            Some((_, make)) => Ok(make()),
            None => Err(DemoError::UnknownView {
                task: self.name.clone(),
                view: view.to_string(),
                known: if self.views.is_empty() { "none".into() } else { self.views().join(", ") },
            }),
        }
    }

    /// The same task with names for its discrete actions, in index order (`cairn render` labels each step with
    /// the action's name).
    #[must_use]
    pub fn with_action_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = S>) -> Self {
        self.action_names = names.into_iter().map(Into::into).collect();
        self
    }

    /// The name of discrete action `index`, if the task names its actions ([`Task::with_action_names`]).
    #[must_use]
    pub fn action_name(&self, index: usize) -> Option<&str> {
        self.action_names.get(index).map(String::as_str)
    }

    /// The same task with another decomposition (an experiment with other subgoals).
    #[must_use]
    pub fn with_decomposition(mut self, decomposition: Decomposition) -> Self {
        self.decomposition = decomposition;
        self
    }

    /// The task's name: the first part of a run's name, and how a resumed run finds its task again.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One line about the task (empty if none was given).
    #[must_use]
    pub fn description(&self) -> &str {
        &self.description
    }

    /// A fresh env of the task.
    #[must_use]
    pub fn make_env(&self) -> Box<dyn GoalEnv> {
        (self.make)()
    }

    /// The spec of the task's envs (built from a fresh env).
    #[must_use]
    pub fn spec(&self) -> EnvSpec {
        self.make_env().spec().clone()
    }

    /// The task's decomposition.
    #[must_use]
    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// The decomposition bound to the layouts of the task's env.
    ///
    /// # Errors
    /// A decomposition that does not fit the layouts (see [`Decomposition::bind`]).
    pub fn bind(&self) -> Result<BoundDecomposition, DemoError> {
        let spec = self.spec();
        self.decomposition.bind(&spec.goal_layout, &spec.observation_layout)
    }
}

#[cfg(test)]
mod tests {
    use cairn_env::envs::BitFlip;

    use super::*;

    fn bits(n: usize) -> Box<dyn GoalEnv> {
        Box::new(BitFlip::new(n).expect("a valid size"))
    }

    #[test]
    fn a_scripted_solver_and_views_are_named_and_their_absence_is_an_error_naming_the_task() {
        let plain = Task::single_goal("flip", || bits(4));
        assert!(!plain.has_scripted());
        let err = plain.scripted(3).unwrap_err().to_string();
        assert_eq!(err, "the scripted solver of task `flip`: the task has none");
        let err = plain.make_view("side").err().unwrap().to_string();
        assert_eq!(err, "task `flip` has no view `side` (its views: none)");

        let solved = plain
            .with_scripted(|seed| if seed == 0 { Err("no seed 0".into()) } else { Ok(vec![vec![seed as f32]]) })
            .with_view("wide", || bits(4));
        assert!(solved.has_scripted());
        assert_eq!(solved.scripted(2).unwrap(), [[2.0]]);
        assert_eq!(solved.scripted(0).unwrap_err().to_string(), "the scripted solver of task `flip`: no seed 0");
        assert_eq!(solved.views(), ["wide"]);
        let named = solved.clone().with_action_names(["flip-0", "flip-1"]);
        assert_eq!((named.action_name(1), named.action_name(2)), (Some("flip-1"), None));
        assert_eq!(solved.make_view("wide").unwrap().spec().name, "bit-flip-4");
        assert!(solved.make_view("narrow").err().unwrap().to_string().contains("(its views: wide)"));
        assert!(format!("{solved:?}").contains("scripted: true"));
    }
}
