//! The catalogue of Cairn's tasks: every task the `cairn` command and `cargo xtask ablate` can name.
//!
//! Each entry is a [`Task`]: a name, a factory of its goal env, and the decomposition its abstract demonstrations
//! follow, which ships with the env's crate (`cairn-grid` for DoorKey, `cairn-manip` for the rapier3d tasks). The
//! trainer (`cairn-train`) takes any [`Task`], so this crate is only the list of the shipped ones; a user's own
//! env needs no entry here (see `cairn-train`'s crate docs).
//!
//! | name | env | subgoals |
//! |---|---|---|
//! | `door-key-15`, `-25`, `-35` | DoorKey gridworld (DQN) | key, door, goal |
//! | `chest-push` | rapier3d, sliding door and block (DDPG, SAC) | open-door, reach-block, push-in |
//! | `chest-pick` | rapier3d, lid and block | open-lid, grasp, carry, release |
//! | `block-stack`, `block-stack-3` to `-6` | rapier3d, 2 to 6 blocks (every `cairn_manip::ManipTask`) | grasp and place each block |
//! | `reach`, `push` | rapier3d sanity tasks | the final goal |
//! | `point-reach`, `bit-flip-10` | `cairn-env`'s small envs (sanity tasks) | the final goal |
//!
//! Adding a task takes its env, its decomposition file, and one entry in [`catalogue`]; the entry may carry the
//! task's epochs per profile ([`Task::with_epochs`], as the sanity tasks `reach`, `push`, `point-reach` and
//! `bit-flip-10` do), used wherever a profile's `[epochs]` table does not list it, a scripted solver
//! ([`Task::with_scripted`]) and views ([`Task::with_view`]) for `cairn render`.
//!
//! ```
//! let task = cairn_tasks::find("chest-pick").unwrap();
//! assert_eq!(task.bind().unwrap().labels(), ["open-lid", "grasp", "carry", "release"]);
//! let err = cairn_tasks::find("nope").unwrap_err().to_string();
//! assert!(err.starts_with("unknown task `nope`") && err.contains("door-key-15"));
//! ```

#![warn(missing_docs)]

use cairn_demo::Task;
use cairn_env::GoalEnv;
use cairn_env::envs::{BitFlip, PointReach};
use cairn_grid::{DoorKey, DoorKeyConfig, PAPER_SIZES};
use cairn_manip::render::Camera;

/// The error of [`find`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TasksError {
    /// No task has this name.
    #[error("unknown task `{name}` (known: {known})")]
    Unknown {
        /// The name asked for.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
}

fn door_key(size: usize) -> Task {
    let make = move || -> Box<dyn GoalEnv> {
        Box::new(DoorKey::new(DoorKeyConfig::paper(size).expect("a paper size")).expect("a paper configuration"))
    };
    let decomposition = cairn_grid::decomposition().expect("the shipped file parses (tested)");
    Task::new(format!("door-key-{size}"), make, decomposition)
        .with_description("DoorKey gridworld: key, locked door, goal (DQN)")
        .with_action_names(cairn_grid::GridAction::ALL.map(cairn_grid::GridAction::name))
        .with_scripted(move |seed| {
            let mut env =
                DoorKey::new(DoorKeyConfig::paper(size).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
            env.reset(seed);
            let world = env.world().ok_or("the env was reset")?;
            let plan = cairn_grid::scripted::plan(world).ok_or("no path to the goal")?;
            Ok(plan.iter().map(|action| vec![action.index() as f32]).collect())
        })
}

fn manipulation(name: &str) -> Task {
    let task = cairn_manip::ManipTask::from_name(name).expect("a listed task");
    let description = task.description();
    let make = move || -> Box<dyn GoalEnv> { Box::new(cairn_manip::ManipEnv::new(task).expect("a built-in task")) };
    let view = move |camera: fn(u32, u32) -> Camera| {
        move || -> Box<dyn GoalEnv> {
            let env = cairn_manip::ManipEnv::new(task).expect("a built-in task");
            Box::new(env.with_camera(camera(cairn_manip::RENDER_WIDTH, cairn_manip::RENDER_HEIGHT)))
        }
    };
    Task::new(name, make, task.decomposition().expect("the shipped file parses (tested)"))
        .with_description(description)
        .with_scripted(move |seed| cairn_manip::scripted::episode_actions(task, seed).map_err(|e| e.to_string()))
        .with_expert(move || Box::new(cairn_manip::scripted::ExpertManipEnv::new(task).expect("a built-in task")))
        .with_view("front", view(Camera::front))
        .with_view("side", view(Camera::side))
}

/// The tasks of the paper's ablation (its Fig. 3): the default matrix of `cargo xtask ablate`, which reads it from
/// `cairn tasks --json` (`paper: true`).
pub const PAPER_TASKS: [&str; 6] =
    ["door-key-15", "door-key-25", "door-key-35", "chest-push", "chest-pick", "block-stack"];

/// Every shipped task, in a stable order: the paper's first, then the sanity tasks.
#[must_use]
pub fn catalogue() -> Vec<Task> {
    let mut tasks: Vec<Task> = PAPER_SIZES.iter().map(|&(size, _)| door_key(size)).collect();
    for task in cairn_manip::ManipTask::all() {
        let mut entry = manipulation(&task.name());
        if task.is_sanity() {
            entry = sanity_budgets(entry);
        }
        for (profile, epochs) in task.budgets() {
            entry = entry.with_epochs(profile, epochs);
        }
        tasks.push(entry);
    }
    tasks.push(sanity_budgets(
        Task::single_goal("point-reach", || Box::new(PointReach::new()))
            .with_description("2-D point reach, a sanity task for DDPG and SAC"),
    ));
    tasks.push(sanity_budgets(
        Task::single_goal("bit-flip-10", || Box::new(BitFlip::new(10).expect("10 bits")))
            .with_description("bit flipping with 10 bits, the classic HER test (DQN)"),
    ));
    tasks
}

/// The budgets of the sanity tasks under each built-in profile, kept in their entries rather than in
/// the profiles' `[epochs]` tables (a profile line, where one is added, wins).
fn sanity_budgets(task: Task) -> Task {
    task.with_epochs("smoke", 2).with_epochs("quick", 3).with_epochs("paper", 10).with_epochs("fast", 5)
}

/// The names of [`catalogue`], in its order.
#[must_use]
pub fn names() -> Vec<String> {
    catalogue().iter().map(|t| t.name().to_string()).collect()
}

/// The shipped task of a name.
///
/// # Errors
/// [`TasksError::Unknown`] listing the known names.
pub fn find(name: &str) -> Result<Task, TasksError> {
    let mut all = catalogue();
    match all.iter().position(|t| t.name() == name) {
        Some(i) => Ok(all.swap_remove(i)),
        None => Err(TasksError::Unknown {
            name: name.to_string(),
            known: all.iter().map(Task::name).collect::<Vec<_>>().join(", "),
        }),
    }
}
