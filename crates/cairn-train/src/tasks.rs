//! The tasks a run can name, with their environments and decompositions.

use cairn_demo::{BoundDecomposition, Decomposition};
use cairn_env::GoalEnv;
use cairn_env::envs::{BitFlip, PointReach};
use cairn_grid::{DoorKey, DoorKeyConfig, PAPER_SIZES};

use crate::TrainError;

/// A task: how to build its env, and its subgoal sequence.
pub struct Task {
    name: String,
    description: &'static str,
    make: Box<dyn Fn() -> Box<dyn GoalEnv> + Send + Sync>,
    decomposition: Decomposition,
}

impl std::fmt::Debug for Task {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Task").field("name", &self.name).finish_non_exhaustive()
    }
}

impl Task {
    /// The task's name.
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One line about the task.
    #[must_use]
    pub fn description(&self) -> &'static str {
        self.description
    }

    /// A fresh env of the task.
    #[must_use]
    pub fn make_env(&self) -> Box<dyn GoalEnv> {
        (self.make)()
    }

    /// The task's own decomposition.
    #[must_use]
    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// The decomposition (the task's own, or `file` instead) bound to the env's layouts.
    ///
    /// # Errors
    /// A file that cannot be read or does not fit the task's layouts.
    pub fn bind(&self, file: Option<&str>) -> Result<BoundDecomposition, TrainError> {
        let env = self.make_env();
        let spec = env.spec();
        let decomposition = match file {
            Some(path) => Decomposition::from_file(path)?,
            None => self.decomposition.clone(),
        };
        Ok(decomposition.bind(&spec.goal_layout, &spec.observation_layout)?)
    }
}

/// A decomposition with one subgoal, the final goal: for tasks without a subgoal sequence.
fn single_step(env: &dyn GoalEnv) -> Decomposition {
    let sources: Vec<String> = env.spec().goal_layout.names().map(|n| format!("{n} = \"final\"")).collect();
    let text = format!("[[subgoal]]\nname = \"goal\"\ngoal = {{ {} }}\n", sources.join(", "));
    Decomposition::from_toml_str(&text).expect("a single final subgoal is a valid decomposition")
}

fn task(
    name: String,
    description: &'static str,
    make: impl Fn() -> Box<dyn GoalEnv> + Send + Sync + 'static,
    decomposition: Option<Decomposition>,
) -> Task {
    let decomposition = decomposition.unwrap_or_else(|| single_step(make().as_ref()));
    Task { name, description, make: Box::new(make), decomposition }
}

/// Every task, in a stable order: the paper's first, then sanity tasks.
#[must_use]
pub fn catalogue() -> Vec<Task> {
    let mut tasks = Vec::new();
    for (size, _) in PAPER_SIZES {
        let make = move || -> Box<dyn GoalEnv> {
            Box::new(DoorKey::new(DoorKeyConfig::paper(size).expect("paper size")).expect("paper config"))
        };
        let decomposition = cairn_demo::builtin::decomposition("door-key").expect("shipped decomposition");
        tasks.push(task(
            format!("door-key-{size}"),
            "DoorKey gridworld: key, locked door, goal (DQN)",
            make,
            Some(decomposition),
        ));
    }
    for name in cairn_manip::TASK_NAMES {
        let manip = cairn_manip::Task::from_name(name).expect("listed task");
        let description = match name {
            "chest-push" => "ChestPush (rapier3d): open the sliding door, push the block into the chest (DDPG, SAC)",
            "chest-pick" => {
                "ChestPick (rapier3d): slide the lid open, pick the block, drop it in the chest (DDPG, SAC)"
            }
            "block-stack" => "BlockStack (rapier3d): stack 2 blocks on a target, random order (DDPG, SAC)",
            "block-stack-3" => "BlockStack with 3 blocks (rapier3d)",
            "reach" => "Reach (rapier3d): move the gripper to a point, a sanity task",
            _ => "Push (rapier3d): push a block to a point, a sanity task",
        };
        let make = move || -> Box<dyn GoalEnv> { Box::new(cairn_manip::ManipEnv::new(manip).expect("built-in task")) };
        let decomposition = manip.decomposition().expect("shipped decomposition");
        tasks.push(task(name.to_string(), description, make, Some(decomposition)));
    }
    tasks.push(task(
        "point-reach".into(),
        "2-D point reach, a sanity task for DDPG and SAC",
        || Box::new(PointReach::new()),
        None,
    ));
    tasks.push(task(
        "bit-flip-10".into(),
        "bit flipping with 10 bits, the classic HER test (DQN)",
        || Box::new(BitFlip::new(10).expect("10 bits")),
        None,
    ));
    tasks
}

/// The task of a name.
///
/// # Errors
/// [`TrainError::UnknownTask`] listing the known names.
pub fn find(name: &str) -> Result<Task, TrainError> {
    let mut all = catalogue();
    match all.iter().position(|t| t.name == name) {
        Some(i) => Ok(all.swap_remove(i)),
        None => Err(TrainError::UnknownTask {
            name: name.to_string(),
            known: all.iter().map(|t| t.name.clone()).collect::<Vec<_>>().join(", "),
        }),
    }
}
