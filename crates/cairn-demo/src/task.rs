//! A task: a goal env to build, and the decomposition its abstract demonstrations follow.

use std::fmt;
use std::sync::Arc;

use cairn_env::{EnvSpec, GoalEnv};

use crate::{BoundDecomposition, Decomposition, DemoError};

/// Builds a fresh env of a task.
type EnvFactory = dyn Fn() -> Box<dyn GoalEnv> + Send + Sync;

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
}

impl fmt::Debug for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Task")
            .field("name", &self.name)
            .field("description", &self.description)
            .field("decomposition", &self.decomposition)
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
        Self { name: name.into(), description: String::new(), make: Arc::new(make), decomposition }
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
