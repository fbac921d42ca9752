//! Physics parameters in one documented struct.

use serde::{Deserialize, Serialize};

use crate::ManipError;

/// Every physical parameter of the scene, with its default and where the default comes from.
///
/// The defaults were chosen by measurement (see the crate's README): the cheapest stepping that keeps the scripted
/// solvers at >= 95 % on 500 seeds per task and passes the 1e6-step robustness run. Mass and friction of the blocks
/// are the reference's (2 kg, 1.0); everything about the gripper is this crate's own (the reference has a Kuka).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Length of one physics step in seconds (default 0.01, measured, see the README: at 0.02 the fingers move
    /// 1.2 cm a step, more than the contact prediction distance can cover without catching on passing corners, and
    /// blocks got pressed up to 9 mm into the table under random actions; rapier's own default is 1/60).
    pub dt: f32,
    /// Physics steps per env step (default 10, so one env step is 0.1 s of simulated time; the reference's Kuka
    /// takes about 0.2 s for its 5 cm, the Cartesian palm gets there in half).
    pub steps_per_action: usize,
    /// Solver sub-steps per physics step (rapier's `num_solver_iterations`; default 4, rapier's default).
    pub solver_iterations: usize,
    /// Distance at which rapier starts predictive (speculative) contacts, in m (default 0.006, the palm's travel in
    /// one physics step: less lets fingers sink into blocks before contact is seen, more (rapier's 0.02, or 0.012)
    /// makes fingers and falling blocks catch on corners they pass 5-10 mm away from; measured).
    pub prediction_distance: f32,
    /// Natural frequency of contacts between moving bodies, in Hz (default 120, four times rapier's 30: at 30 Hz the
    /// light fingers sink 6 mm into a block they press on, measured).
    pub contact_frequency: f32,
    /// Mass of a block in kg (default 2.0, the reference's).
    pub block_mass: f32,
    /// Friction coefficient of blocks, fingers and table (default 1.0, the reference's).
    pub friction: f32,
    /// Mass of a finger in kg (default 0.2, chosen: light enough to close fast, heavy enough for the joint solver).
    pub finger_mass: f32,
    /// Largest force of a finger motor in N (default 60: 2 x 1.0 x 60 N of grip holds a 2 kg block three times over).
    pub finger_max_force: f32,
    /// Finger motor stiffness in N/m (default 3000, force-based; chosen).
    pub finger_stiffness: f32,
    /// Finger motor damping in N s/m (default 60, about critical for the finger mass; chosen).
    pub finger_damping: f32,
    /// Mass of the palm in kg (default 5.0, chosen: the palm is a dynamic body so the table and walls stop it; a
    /// 1 kg palm sags under a held 2 kg block and cut BlockStack's scripted rate to 84 %, measured).
    pub palm_mass: f32,
    /// Largest force the palm's servo applies, in N (default 150: full speed within about two physics steps, and a
    /// bounded push when the fingers press a block into the table or the door against its stop).
    pub palm_max_force: f32,
    /// Largest palm speed in m/s (default 0.6: the 5 cm of one action in under 0.1 s).
    pub palm_max_speed: f32,
    /// Mass of the door or lid in kg (default 0.5, chosen).
    pub door_mass: f32,
    /// Force that holds the door or lid in place until pushed, in N (default 5, a friction-like motor; chosen).
    pub door_holding_force: f32,
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            dt: 0.01,
            steps_per_action: 10,
            solver_iterations: 4,
            prediction_distance: 0.006,
            contact_frequency: 120.0,
            block_mass: 2.0,
            friction: 1.0,
            finger_mass: 0.2,
            finger_max_force: 60.0,
            finger_stiffness: 3000.0,
            finger_damping: 60.0,
            palm_mass: 5.0,
            palm_max_force: 150.0,
            palm_max_speed: 0.6,
            door_mass: 0.5,
            door_holding_force: 5.0,
        }
    }
}

fn check(key: &str, value: f32, ok: bool, allowed: &str) -> Result<(), ManipError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(ManipError::InvalidConfig { key: key.into(), value: value.to_string(), allowed: allowed.into() })
    }
}

impl PhysicsConfig {
    /// Simulated seconds per env step.
    #[must_use]
    pub fn action_duration(&self) -> f32 {
        self.dt * self.steps_per_action as f32
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] naming the key.
    pub fn validate(&self) -> Result<(), ManipError> {
        check("dt", self.dt, self.dt > 0.0 && self.dt <= 0.05, "(0, 0.05] s")?;
        check("steps_per_action", self.steps_per_action as f32, (1..=100).contains(&self.steps_per_action), "1..=100")?;
        check(
            "solver_iterations",
            self.solver_iterations as f32,
            (1..=64).contains(&self.solver_iterations),
            "1..=64",
        )?;
        for (key, value) in [
            ("prediction_distance", self.prediction_distance),
            ("contact_frequency", self.contact_frequency),
            ("block_mass", self.block_mass),
            ("finger_mass", self.finger_mass),
            ("finger_max_force", self.finger_max_force),
            ("finger_stiffness", self.finger_stiffness),
            ("palm_mass", self.palm_mass),
            ("palm_max_speed", self.palm_max_speed),
            ("palm_max_force", self.palm_max_force),
            ("door_mass", self.door_mass),
        ] {
            check(key, value, value > 0.0, "> 0")?;
        }
        for (key, value) in [
            ("friction", self.friction),
            ("finger_damping", self.finger_damping),
            ("door_holding_force", self.door_holding_force),
        ] {
            check(key, value, value >= 0.0, ">= 0")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_the_key() {
        PhysicsConfig::default().validate().unwrap();
        let bad = PhysicsConfig { finger_max_force: -1.0, ..PhysicsConfig::default() };
        let e = bad.validate().unwrap_err().to_string();
        assert!(e.contains("finger_max_force"), "{e}");
        let bad = PhysicsConfig { dt: f32::NAN, ..PhysicsConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("`dt`"));
        let bad = PhysicsConfig { steps_per_action: 0, ..PhysicsConfig::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("steps_per_action"));
    }
}
