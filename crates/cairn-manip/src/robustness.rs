//! Random-action stress runs: the checks behind the robustness tests.

use cairn_env::{GoalEnv, conformance};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::geometry::{BLOCK_HALF, TABLE_TOP};
use crate::{ManipEnv, ManipError, ManipTask};

/// How deep (m) a block may sink into a box before it counts as passing through: 5 mm, a sixth of the block. A
/// cube's faces are all at least half a side from its centre, so a block whose centre comes within
/// `BLOCK_HALF - PENETRATION_TOLERANCE` of a box (Euclidean distance) overlaps it by at least this much.
pub const PENETRATION_TOLERANCE: f32 = 0.005;

/// What a random run saw.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessReport {
    /// Env steps taken.
    pub steps: u64,
    /// Episodes run.
    pub episodes: u64,
    /// Deepest any block's centre went below its resting height, in m.
    pub deepest_into_table: f32,
    /// Steps at which some block was in the chest (it got in through the opening).
    pub steps_with_block_in_chest: u64,
}

/// Runs `steps` uniformly random actions on `task` (resets every 50 steps), checking after every step: no NaN or
/// infinite value in the observation, blocks above the table, outside the chest walls, the door and the fingers
/// (by at most [`PENETRATION_TOLERANCE`]), the door within its limits; and every 1000 steps that bad actions are
/// errors that leave the state untouched.
///
/// # Errors
/// A message naming the step and the violation.
pub fn random_run(task: ManipTask, steps: u64, seed: u64) -> Result<RobustnessReport, String> {
    random_run_with(crate::PhysicsConfig::default(), task, steps, seed)
}

/// [`random_run`] with other physics.
///
/// # Errors
/// A message naming the step and the violation.
pub fn random_run_with(
    physics: crate::PhysicsConfig,
    task: ManipTask,
    steps: u64,
    seed: u64,
) -> Result<RobustnessReport, String> {
    let config = crate::ManipConfig { physics, ..crate::ManipConfig::new(task) };
    let mut env = ManipEnv::with_config(config).map_err(|e| e.to_string())?;
    let space = env.spec().action_space.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut report = RobustnessReport { steps: 0, episodes: 0, deepest_into_table: 0.0, steps_with_block_in_chest: 0 };
    let mut action = vec![0.0; space.dim()];
    let grow = BLOCK_HALF - PENETRATION_TOLERANCE;
    while report.steps < steps {
        env.reset(seed.wrapping_mul(1_000_003).wrapping_add(report.episodes));
        report.episodes += 1;
        for _ in 0..env.spec().max_episode_steps {
            if report.steps >= steps {
                break;
            }
            let t = report.steps;
            if t.is_multiple_of(1000) {
                let before = env.observe().map_err(|e| e.to_string())?;
                for bad in [vec![0.0; space.dim() + 1], vec![f32::NAN; space.dim()], vec![f32::INFINITY; space.dim()]] {
                    if env.step(&bad).is_ok() {
                        return Err(format!("step {t}: bad action {bad:?} accepted"));
                    }
                }
                if env.observe().map_err(|e| e.to_string())? != before {
                    return Err(format!("step {t}: a bad action changed the state"));
                }
            }
            space.sample_into(&mut rng, &mut action);
            // Now and then hold an extreme action for a while: pressing into the table and walls is the hard case.
            if rng.random_bool(0.2) {
                for a in &mut action {
                    *a = a.signum();
                }
            }
            let step = env.step(&action).map_err(|e| format!("step {t}: {e}"))?;
            report.steps += 1;
            let o = &step.observation;
            if o.observation.iter().chain(&o.achieved_goal).any(|v| !v.is_finite()) {
                return Err(format!("step {t}: non-finite observation"));
            }
            let scene = env.scene().ok_or("no scene")?;
            let walls = scene.static_walls();
            let doors = scene.door_boxes();
            let fingers = scene.finger_boxes();
            let mut in_chest = false;
            for b in 0..scene.num_blocks() {
                let p = scene.block(b);
                if p.iter().any(|v| !v.is_finite()) {
                    return Err(format!("step {t}: block {b} at {p:?}"));
                }
                let depth = TABLE_TOP + BLOCK_HALF - p[2];
                report.deepest_into_table = report.deepest_into_table.max(depth);
                if depth > PENETRATION_TOLERANCE {
                    return Err(format!(
                        "step {t}: block {b} at {p:?} (rotation {:?}) is {depth} m into the table; fingers {fingers:?}",
                        scene.block_rotation(b)
                    ));
                }
                for (what, boxes) in
                    [("a chest wall", &walls[..]), ("the door", &doors[..]), ("a finger", &fingers[..])]
                {
                    if let Some(w) = boxes.iter().find(|w| w.distance(p) < grow) {
                        return Err(format!("step {t}: block {b} at {p:?} passes through {what} {w:?}"));
                    }
                }
                in_chest |= crate::geometry::chest_inside().contains(p, 0.0);
            }
            report.steps_with_block_in_chest += u64::from(in_chest && scene.chest_kind() != crate::ChestKind::None);
            if let Some((d, travel)) = scene.door_raw_coordinate()
                && !(-0.002..=travel + 0.002).contains(&d)
            {
                return Err(format!("step {t}: door at {d}, outside [0, {travel}]"));
            }
        }
    }
    Ok(report)
}

/// Runs the cairn-env conformance check on `task` for `seeds`.
///
/// # Errors
/// The first contract violation.
pub fn conformance(task: ManipTask, seeds: std::ops::Range<u64>) -> Result<(), ManipError> {
    let config = crate::ManipConfig::new(task);
    config.validate()?;
    conformance::check_env(
        || ManipEnv::with_config(config).unwrap_or_else(|_| unreachable!("validated above")),
        seeds,
        7,
    )?;
    Ok(())
}
