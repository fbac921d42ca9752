//! Scripted solvers: a hand-written controller per task that works through the task's own subgoal sequence.
//!
//! The solver binds the task's decomposition (the same data abstract demonstrations use), computes the current
//! subgoal in every state, switches to the next one when the current one is achieved (by the env's reward
//! function, one switch per step, as the demonstrator does), and steers towards the subgoal with a controller for
//! that subgoal's kind (open the door, get behind the block, push, grasp, carry, release, place). That it solves the
//! tasks shows the physics is learnable by contact and friction alone and the decompositions lead to the goal.
//!
//! ```
//! use cairn_manip::{ManipTask, scripted};
//! let report = scripted::evaluate(ManipTask::CHEST_PUSH, 0..2).unwrap();
//! assert_eq!(report.episodes, 2);
//! ```

use cairn_demo::BoundDecomposition;
use cairn_env::{GoalEnv, RewardFunction};

use crate::geometry::ACTION_SCALE;
use crate::moves::sub;
use crate::{ManipEnv, ManipError, ManipTask};

/// A scripted controller for one env's task.
#[derive(Debug, Clone)]
pub struct ScriptedSolver {
    task: ManipTask,
    bound: BoundDecomposition,
    subgoal: usize,
    scratch: Vec<f32>,
}

/// How one scripted episode went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outcome {
    /// The final goal held after the last step.
    pub success: bool,
    /// The first step (1-based) after which the final goal held.
    pub first_success: Option<usize>,
    /// Index of the subgoal being pursued at the end (the last index once the final subgoal is given).
    pub subgoal: usize,
}

/// Success rate of the scripted solver over a range of seeds.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverReport {
    /// The task's name.
    pub task: String,
    /// Episodes run.
    pub episodes: usize,
    /// Episodes whose final goal held after the last step.
    pub solved: usize,
    /// Seeds of the failures, with the subgoal index each was stuck at.
    pub failures: Vec<(u64, usize)>,
    /// Mean step of the first success over the solved episodes.
    pub mean_steps: f64,
}

impl SolverReport {
    /// Solved share.
    #[must_use]
    pub fn rate(&self) -> f64 {
        self.solved as f64 / self.episodes.max(1) as f64
    }
}

impl ScriptedSolver {
    /// A solver for `env`'s task, bound to its layouts.
    ///
    /// # Errors
    /// The task's decomposition does not bind (a bug; tested).
    pub fn new(env: &ManipEnv) -> Result<Self, ManipError> {
        let spec = env.spec();
        let bound = env.task().decomposition()?.bind(&spec.goal_layout, &spec.observation_layout)?;
        Ok(Self { task: env.task(), bound, subgoal: 0, scratch: vec![0.0; spec.goal_dim()] })
    }

    /// Starts a new episode at subgoal 0.
    pub fn reset(&mut self) {
        self.subgoal = 0;
    }

    /// The subgoal being pursued.
    #[must_use]
    pub fn subgoal_index(&self) -> usize {
        self.subgoal
    }

    /// The decomposition the solver follows.
    #[must_use]
    pub fn decomposition(&self) -> &BoundDecomposition {
        &self.bound
    }

    /// Updates the subgoal from the env's current state and returns the action towards it.
    ///
    /// # Errors
    /// [`ManipError::Env`] before the env's first reset.
    pub fn act(&mut self, env: &ManipEnv) -> Result<Vec<f32>, ManipError> {
        let obs = env.observe()?;
        let reward = &env.spec().reward;
        let last = self.bound.last_index();
        self.bound.subgoal_into(
            self.subgoal,
            &obs.achieved_goal,
            env.final_goal(),
            &obs.observation,
            &mut self.scratch,
        )?;
        if self.subgoal < last && reward.is_success(&obs.achieved_goal, &self.scratch) {
            self.subgoal += 1;
            self.bound.subgoal_into(
                self.subgoal,
                &obs.achieved_goal,
                env.final_goal(),
                &obs.observation,
                &mut self.scratch,
            )?;
        }
        let Some(scene) = env.scene() else {
            return Err(cairn_env::EnvError::NotReset { call: "ScriptedSolver::act" }.into());
        };
        let step = crate::tasks::Move {
            k: self.subgoal,
            goal: &self.scratch,
            goal_layout: &env.spec().goal_layout,
            block_order: env.block_order(),
            scene,
        };
        let (target, fingers) = self.task.definition().act(&step)?;
        let tip = scene.tip();
        let d = sub(target, tip);
        let mut action = d.map(|x| (x / ACTION_SCALE).clamp(-1.0, 1.0)).to_vec();
        if self.task.uses_fingers() {
            action.push(fingers);
        }
        Ok(action)
    }
}

/// Runs one scripted episode from `seed` and reports how it went.
///
/// # Errors
/// An env error (a bug).
pub fn run_episode(env: &mut ManipEnv, solver: &mut ScriptedSolver, seed: u64) -> Result<Outcome, ManipError> {
    env.reset(seed);
    solver.reset();
    let mut first_success = None;
    let mut success = false;
    for t in 0..env.spec().max_episode_steps {
        let action = solver.act(env)?;
        let step = env.step(&action)?;
        success = step.success;
        if success && first_success.is_none() {
            first_success = Some(t + 1);
        }
    }
    Ok(Outcome { success, first_success, subgoal: solver.subgoal_index() })
}

/// The actions the scripted solver takes in an episode of `task` from reset seed `seed`, one per step of the
/// episode (the catalogue's scripted episode, replayed by `cairn render --scripted`).
///
/// # Errors
/// An invalid task (a bad block count) or an env error (a bug).
pub fn episode_actions(task: ManipTask, seed: u64) -> Result<Vec<Vec<f32>>, ManipError> {
    let mut env = ManipEnv::new(task)?;
    let mut solver = ScriptedSolver::new(&env)?;
    env.reset(seed);
    let mut actions = Vec::with_capacity(env.spec().max_episode_steps);
    for _ in 0..env.spec().max_episode_steps {
        let action = solver.act(&env)?;
        env.step(&action)?;
        actions.push(action);
    }
    Ok(actions)
}

/// Runs the scripted solver of `task` on every seed of `seeds`.
///
/// # Errors
/// An env error (a bug).
pub fn evaluate(task: ManipTask, seeds: std::ops::Range<u64>) -> Result<SolverReport, ManipError> {
    let mut env = ManipEnv::new(task)?;
    evaluate_env(&mut env, seeds)
}

/// Runs the scripted solver on `env` (any physics configuration) on every seed of `seeds`.
///
/// # Errors
/// An env error (a bug).
pub fn evaluate_env(env: &mut ManipEnv, seeds: std::ops::Range<u64>) -> Result<SolverReport, ManipError> {
    let mut solver = ScriptedSolver::new(env)?;
    let mut report =
        SolverReport { task: env.task().name(), episodes: 0, solved: 0, failures: Vec::new(), mean_steps: 0.0 };
    let mut steps = 0usize;
    for seed in seeds {
        let outcome = run_episode(env, &mut solver, seed)?;
        report.episodes += 1;
        if outcome.success {
            report.solved += 1;
            steps += outcome.first_success.unwrap_or(0);
        } else {
            report.failures.push((seed, outcome.subgoal));
        }
    }
    report.mean_steps = steps as f64 / report.solved.max(1) as f64;
    Ok(report)
}

/// A task's env with its scripted solver in closed loop ([`cairn_demo::ExpertEnv`]): the solver decides every
/// action from the state the env stands in, so noise on the actions taken (a noisy demonstration) is corrected at
/// the next step instead of derailing a replayed plan. Resetting the env resets the solver.
pub struct ExpertManipEnv {
    env: ManipEnv,
    solver: ScriptedSolver,
}

impl ExpertManipEnv {
    /// The env of `task` (default physics) with its solver.
    ///
    /// # Errors
    /// An invalid task, or a decomposition that does not bind (a bug; tested).
    pub fn new(task: ManipTask) -> Result<Self, ManipError> {
        let env = ManipEnv::new(task)?;
        let solver = ScriptedSolver::new(&env)?;
        Ok(Self { env, solver })
    }

    /// The env.
    #[must_use]
    pub fn env(&self) -> &ManipEnv {
        &self.env
    }
}

impl GoalEnv for ExpertManipEnv {
    fn spec(&self) -> &cairn_env::EnvSpec {
        self.env.spec()
    }

    fn reset(&mut self, seed: u64) -> cairn_env::GoalObservation {
        self.solver.reset();
        self.env.reset(seed)
    }

    fn step(&mut self, action: &[f32]) -> Result<cairn_env::Step, cairn_env::EnvError> {
        self.env.step(action)
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), cairn_env::EnvError> {
        self.env.set_desired_goal(goal)
    }

    fn observe(&self) -> Result<cairn_env::GoalObservation, cairn_env::EnvError> {
        self.env.observe()
    }

    fn render(&self) -> Option<cairn_env::Frame> {
        self.env.render()
    }
}

impl cairn_demo::ExpertEnv for ExpertManipEnv {
    fn expert_action(&mut self) -> Option<Vec<f32>> {
        self.solver.act(&self.env).ok()
    }
}
