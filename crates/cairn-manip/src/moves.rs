//! The scripted solvers' moves that several tasks share: push a block, get behind it, grasp, carry, place. Each
//! gives the tip's next target (and the finger action where it sets one); the tasks' own moves (opening a door or
//! a lid) live in their files under `tasks/`.

use crate::geometry::{ACTION_SCALE, BLOCK_HALF, FINGER_HALF, MAX_WIDTH};

/// Height at which the gripper travels with or without a block (a carried block clears a two-block stack).
pub(crate) const SAFE_Z: f32 = 0.26;
/// How far above a block's place on a tower the held block's centre travels to it: a block's height, so its
/// bottom clears the top of the tower by half a block.
pub(crate) const TOWER_CLEARANCE: f32 = 0.03;
/// Horizontal alignment needed before descending onto a block or target, or before pushing a handle.
pub(crate) const ALIGN: f32 = 0.004;

pub(crate) fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn horizontal(a: [f32; 3], b: [f32; 3]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

pub(crate) fn width_action(width: f32) -> f32 {
    (width / MAX_WIDTH * 2.0 - 1.0).clamp(-1.0, 1.0)
}

pub(crate) fn v3(s: &[f32]) -> [f32; 3] {
    [s[0], s[1], s[2]]
}

pub(crate) fn direction(from: [f32; 3], to: [f32; 3]) -> [f32; 2] {
    let d = [to[0] - from[0], to[1] - from[1]];
    let n = d[0].hypot(d[1]).max(1e-6);
    [d[0] / n, d[1] / n]
}

/// Distance from the block's centre to the pusher's centre when they touch, pushing along `u`.
pub(crate) fn contact_offset(u: [f32; 2]) -> f32 {
    BLOCK_HALF + FINGER_HALF[0] + 0.003 + 0.005 * (u[0] * u[1]).abs()
}

/// A point behind the block (on the far side from the push direction `u`), approached around the block.
pub(crate) fn behind(tip: [f32; 3], block: [f32; 3], u: [f32; 2]) -> [f32; 3] {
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
pub(crate) fn push(tip: [f32; 3], block: [f32; 3], goal: [f32; 3]) -> [f32; 3] {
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
pub(crate) fn grasp(tip: [f32; 3], width: f32, block: [f32; 3]) -> ([f32; 3], f32) {
    grasp_from(tip, width, block, SAFE_Z)
}

/// [`grasp`], travelling at `travel_z` (above a tower just built, so the open fingers leave it standing).
pub(crate) fn grasp_from(tip: [f32; 3], width: f32, block: [f32; 3], travel_z: f32) -> ([f32; 3], f32) {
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
pub(crate) fn carry(tip: [f32; 3], target: [f32; 3]) -> [f32; 3] {
    if tip[2] < target[2] - 0.01 && horizontal(tip, target) > 0.01 {
        return [tip[0], tip[1], target[2]];
    }
    target
}

/// Lifts to a height that clears the stack below the target (the safe height, or a block's height above the
/// target on a tower of three or more), carries over the target, lowers onto it.
pub(crate) fn place(tip: [f32; 3], target: [f32; 3]) -> [f32; 3] {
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
