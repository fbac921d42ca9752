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
//! let report = scripted::evaluate(ManipTask::ChestPush, 0..2).unwrap();
//! assert_eq!(report.episodes, 2);
//! ```

use cairn_demo::BoundDecomposition;
use cairn_env::{GoalEnv, RewardFunction};

use crate::geometry::{ACTION_SCALE, BLOCK_HALF, FINGER_HALF, MAX_WIDTH};
use crate::{ManipEnv, ManipError, ManipTask, RELEASED_WIDTH};

/// Height at which the gripper travels with or without a block (a carried block clears a two-block stack).
const SAFE_Z: f32 = 0.26;
/// How far above a block's place on a tower the held block's centre travels to it: a block's height, so its
/// bottom clears the top of the tower by half a block.
const TOWER_CLEARANCE: f32 = 0.03;
/// Horizontal alignment needed before descending onto a block or target, or before pushing a handle.
const ALIGN: f32 = 0.004;
/// ChestPush's door: the height at which the tip pushes the handle.
const DOOR_PUSH_Z: f32 = 0.175;
/// ChestPush's door: the gap kept between the finger and the handle's -y side while lining up.
const DOOR_CLEARANCE: f32 = 0.008;
/// ChestPush's door: an x clear of every block, where the tip goes first on its way to the handle's side.
const CLEAR_X: f32 = -0.575;
/// ChestPush's door: a tip at x below this is already at [`CLEAR_X`] (5 mm of slack).
const CLEAR_X_REACHED: f32 = -0.57;
/// ChestPush's door: beyond this in y from the handle's side, the tip is not yet on its way to it.
const SIDE_APPROACH: f32 = 0.02;
/// ChestPush's door: how far past the handle's centre (in +y) the push aims, so the door slides to its latch.
const DOOR_PUSH: f32 = 0.04;
/// ChestPick's lid: the tip may be this far below the handle's height and still push it.
const LID_HEIGHT_SLACK: f32 = 0.006;
/// ChestPick's lid: where the tip waits in front of the handle before pushing it back.
const LID_STANDOFF: f32 = 0.012;
/// ChestPick's lid: the step back (-x) of every push.
const LID_PUSH: f32 = 0.05;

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

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn horizontal(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn width_action(width: f32) -> f32 {
    (width / MAX_WIDTH * 2.0 - 1.0).clamp(-1.0, 1.0)
}

fn v3(s: &[f32]) -> [f32; 3] {
    [s[0], s[1], s[2]]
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
        let layout = &env.spec().goal_layout;
        let goal = &self.scratch;
        let part = |name: &str| layout.slice(goal, name).map(v3);
        let tip = scene.tip();
        let width = scene.finger_width();
        let k = self.subgoal;
        let (target, fingers) = match self.task {
            ManipTask::Reach => (part("gripper")?, 0.0),
            ManipTask::Push => (push(tip, scene.block(0), part("block")?), 0.0),
            ManipTask::ChestPush => {
                let block = scene.block(0);
                match k {
                    // The subgoal's threshold counts the door as open a few centimetres early; keep pushing until
                    // it latches.
                    _ if !scene.door_latched() => (open_door(tip, scene), 0.0),
                    // Back off from the latched door's handle first, or going round the block catches on it.
                    1 if tip[0] < -0.57 && block[0] > -0.57 => ([-0.56, tip[1], tip[2]], 0.0),
                    1 => (behind(tip, block, push_direction(block)), 0.0),
                    _ if block[0] < -0.638 => {
                        // In the chest: no room to manoeuvre; take the final gripper position in front of it.
                        let g = part("gripper")?;
                        ([g[0].max(block[0] + contact_offset([1.0, 0.0])), g[1], g[2]], 0.0)
                    }
                    _ => (push(tip, block, chest_waypoint(block)), 0.0),
                }
            }
            ManipTask::ChestPick => {
                let block = scene.block(0);
                match k {
                    _ if !scene.door_latched() => (open_lid(tip, scene), -1.0),
                    1 => grasp(tip, width, block),
                    2 => (carry(tip, part("block")?), -1.0),
                    _ => {
                        // Open only once the block hangs still over the target, or it is flung off course.
                        let g = part("gripper")?;
                        let v = scene.tip_velocity();
                        let still = horizontal(tip, g) < 0.003 && v[0].hypot(v[1]) < 0.02;
                        (g, if still || width > 0.04 { width_action(RELEASED_WIDTH) } else { -1.0 })
                    }
                }
            }
            ManipTask::BlockStack { .. } => {
                let role = k / 2;
                let block = scene.block(env.block_order()[role]);
                if k.is_multiple_of(2) {
                    // Leaving a tower of three or more: rise clear of its top block before moving across.
                    let travel_z = match role.checked_sub(1) {
                        Some(below) => SAFE_Z.max(scene.block(env.block_order()[below])[2] + TOWER_CLEARANCE),
                        None => SAFE_Z,
                    };
                    grasp_from(tip, width, block, travel_z)
                } else {
                    (place(tip, part(crate::BLOCK_ROLES[role])?), -1.0)
                }
            }
        };
        let d = sub(target, tip);
        let mut action = d.map(|x| (x / ACTION_SCALE).clamp(-1.0, 1.0)).to_vec();
        if self.task.uses_fingers() {
            action.push(fingers);
        }
        Ok(action)
    }
}

/// Steers the tip to the door handle's -y side, then pushes it towards +y until it latches.
fn open_door(tip: [f32; 3], scene: &crate::Scene) -> [f32; 3] {
    let Some(h) = scene.door_handle() else { return tip };
    let z = DOOR_PUSH_Z;
    let side_y = h.centre[1] - h.half[1] - FINGER_HALF[0] - DOOR_CLEARANCE;
    let hx = h.centre[0];
    if tip[1] > side_y + ALIGN && tip[0] > hx + ALIGN {
        // Not yet beside the handle: first to x = CLEAR_X (clear of every block), then over to its side.
        if tip[0] > CLEAR_X_REACHED && tip[1] > side_y + SIDE_APPROACH {
            return [CLEAR_X, tip[1], z];
        }
        return [tip[0].min(CLEAR_X), side_y, z];
    }
    if (tip[0] - hx).abs() > ALIGN {
        return [hx, side_y, z];
    }
    [hx, h.centre[1] + DOOR_PUSH, z]
}

/// Steers the tip in front of the lid handle (closed fingers, at handle height), then pushes it back.
fn open_lid(tip: [f32; 3], scene: &crate::Scene) -> [f32; 3] {
    let Some(h) = scene.door_handle() else { return tip };
    let z = h.centre[2];
    let front = h.centre[0] + h.half[0] + FINGER_HALF[0];
    if tip[2] < z - LID_HEIGHT_SLACK || (tip[0] > front + ALIGN && (tip[1].abs() > ALIGN)) {
        return [front + LID_STANDOFF, 0.0, z];
    }
    [tip[0] - LID_PUSH, 0.0, z]
}

/// The direction ChestPush pushes its block: at the opening first, then into the chest.
fn push_direction(block: [f32; 3]) -> [f32; 2] {
    direction(block, chest_waypoint(block))
}

fn chest_waypoint(block: [f32; 3]) -> [f32; 3] {
    let t = crate::geometry::CHEST_TARGET;
    // The opening is 10 cm wide: line the block up with it (|y| < 2 cm) before it reaches the door plane, always
    // aiming ahead of the block so the push keeps going towards the chest.
    if block[0] > -0.61 && block[1].abs() > 0.02 {
        [(block[0] - block[1].abs()).max(-0.585).min(block[0]), 0.0, t[2]]
    } else {
        t
    }
}

fn direction(from: [f32; 3], to: [f32; 3]) -> [f32; 2] {
    let d = [to[0] - from[0], to[1] - from[1]];
    let n = d[0].hypot(d[1]).max(1e-6);
    [d[0] / n, d[1] / n]
}

/// Distance from the block's centre to the pusher's centre when they touch, pushing along `u`.
fn contact_offset(u: [f32; 2]) -> f32 {
    BLOCK_HALF + FINGER_HALF[0] + 0.003 + 0.005 * (u[0] * u[1]).abs()
}

/// A point behind the block (on the far side from the push direction `u`), approached around the block.
fn behind(tip: [f32; 3], block: [f32; 3], u: [f32; 2]) -> [f32; 3] {
    let z = block[2];
    let rel = [tip[0] - block[0], tip[1] - block[1]];
    let back = -(rel[0] * u[0] + rel[1] * u[1]);
    let n = [-u[1], u[0]];
    let side = rel[0] * n[0] + rel[1] * n[1];
    let off = contact_offset(u) + 0.006;
    if back < off - 0.008 {
        // Not behind yet: go round on the side the tip is on.
        let s = if side >= 0.0 { 1.0 } else { -1.0 };
        if side.abs() < 0.045 && back < 0.0 {
            return [block[0] + s * n[0] * 0.055 + rel[0] * 0.0, block[1] + s * n[1] * 0.055, z];
        }
        return [
            block[0] + s * n[0] * 0.05 - u[0] * (off + 0.015),
            block[1] + s * n[1] * 0.05 - u[1] * (off + 0.015),
            z,
        ];
    }
    [block[0] - u[0] * off, block[1] - u[1] * off, z]
}

/// Pushes `block` towards `goal`: gets behind it, then drives through it, correcting sideways drift.
fn push(tip: [f32; 3], block: [f32; 3], goal: [f32; 3]) -> [f32; 3] {
    if horizontal(block, goal) < 0.01 {
        // There: hold still rather than nudge it past.
        return tip;
    }
    let u = direction(block, goal);
    let rel = [tip[0] - block[0], tip[1] - block[1]];
    let n = [-u[1], u[0]];
    let lateral = rel[0] * n[0] + rel[1] * n[1];
    let back = -(rel[0] * u[0] + rel[1] * u[1]);
    let off = contact_offset(u);
    if lateral.abs() > 0.012 || back < off - 0.006 {
        return behind(tip, block, u);
    }
    let remaining = horizontal(block, goal);
    // Short of the goal: the block slides on for about a centimetre after a full-speed push.
    let step = (remaining * 0.7).min(ACTION_SCALE);
    [block[0] + u[0] * (step - off) - n[0] * lateral, block[1] + u[1] * (step - off) - n[1] * lateral, block[2]]
}

/// Opens above the block, descends onto it, closes (the grasp is done once the fingers rest on the block).
fn grasp(tip: [f32; 3], width: f32, block: [f32; 3]) -> ([f32; 3], f32) {
    grasp_from(tip, width, block, SAFE_Z)
}

/// [`grasp`], travelling at `travel_z` (above a tower just built, so the open fingers leave it standing).
fn grasp_from(tip: [f32; 3], width: f32, block: [f32; 3], travel_z: f32) -> ([f32; 3], f32) {
    let aligned = horizontal(tip, block) < ALIGN;
    let low = tip[2] < block[2] + 0.006;
    if aligned && low {
        return (block, -1.0);
    }
    if width < 0.05 {
        // Still closed (holding the previous block, or just released it): open where we are.
        if tip[2] < SAFE_Z - 0.03 && !aligned {
            return (tip, 1.0);
        }
    }
    if aligned && width > 0.05 {
        return ([block[0], block[1], block[2]], 1.0);
    }
    if horizontal(tip, block) > 0.02 && tip[2] < travel_z - 0.02 {
        return ([tip[0], tip[1], travel_z], 1.0);
    }
    ([block[0], block[1], travel_z.max(block[2])], 1.0)
}

/// Lifts straight up, then carries across at the target's height.
fn carry(tip: [f32; 3], target: [f32; 3]) -> [f32; 3] {
    if tip[2] < target[2] - 0.01 && horizontal(tip, target) > 0.01 {
        return [tip[0], tip[1], target[2]];
    }
    target
}

/// Lifts to a height that clears the stack below the target (the safe height, or a block's height above the
/// target on a tower of three or more), carries over the target, lowers onto it.
fn place(tip: [f32; 3], target: [f32; 3]) -> [f32; 3] {
    let safe = if target[2] + BLOCK_HALF > SAFE_Z { target[2] + TOWER_CLEARANCE } else { SAFE_Z };
    let far = horizontal(tip, target);
    if far > ALIGN {
        if far > 0.015 && tip[2] < safe - 0.01 {
            return [tip[0], tip[1], safe];
        }
        return [target[0], target[1], safe.max(tip[2].min(safe))];
    }
    target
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
