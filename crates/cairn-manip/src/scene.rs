//! The rapier scene: table, blocks, chest with a sliding door or lid, and the Cartesian two-finger gripper.
//!
//! The palm is a dynamic body with locked rotations and no gravity whose velocity is servoed, every physics step,
//! towards the tip target (dead-beat, capped at [`PhysicsConfig::palm_max_speed`] and by the force limit
//! [`PhysicsConfig::palm_max_force`]): it moves like a Cartesian robot, but the table, the chest and the blocks still
//! stop it, so it can never drive a block through the table. The palm has mass but no collider; the two fingers
//! are dynamic bodies on prismatic joints to the palm with force-limited position motors: a block is held by the
//! fingers' squeeze and friction alone. The door (or lid) is a dynamic body on a prismatic joint with limits, held
//! by a weak velocity motor (friction) until pushed; it is kept exactly within its limits, and once within 1 cm of
//! the open limit it latches there (it becomes a fixed body at the limit), as the reference holds it open.

use rapier3d::prelude::*;

use crate::PhysicsConfig;
use crate::geometry::{
    Aabb, BLOCK_HALF, CHEST_FRONT, CHEST_WALLS, DOOR_HANDLE, DOOR_TRAVEL, FINGER_HALF, FINGER_MAX, FINGER_Z_OFFSET,
    LATCH_DISTANCE, LID, LID_HANDLE, LID_TRAVEL, PALM_HALF, PALM_Z_OFFSET, TABLE, WORKSPACE,
};

/// Which chest the scene has.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ChestKind {
    /// No chest (BlockStack, Reach, Push).
    None,
    /// ChestPush: an open-topped chest whose front wall is a door sliding sideways (+y).
    Door,
    /// ChestPick: a closed chest whose lid slides back (-x).
    Lid,
}

/// What a drawn box is, so a renderer can colour it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The table.
    Table,
    /// A fixed chest wall.
    Wall,
    /// The door or lid, with its handle.
    Door,
    /// Block number `i` (physical index, not role).
    Block(usize),
    /// The palm.
    Palm,
    /// A finger.
    Finger,
}

/// A box to draw: centre, half extents, orientation (quaternion x, y, z, w) and what it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneBox {
    /// Centre in world coordinates.
    pub centre: [f32; 3],
    /// Half extents along the box's own axes.
    pub half: [f32; 3],
    /// Orientation as a unit quaternion (x, y, z, w).
    pub rotation: [f32; 4],
    /// What it is.
    pub part: Part,
}

#[derive(Debug, Clone)]
struct Chest {
    kind: ChestKind,
    door: RigidBodyHandle,
    closed: Vector,
    axis: Vector,
    travel: f32,
    latched: bool,
}

/// The simulated scene, rebuilt from scratch by every reset so that episodes are deterministic per seed.
pub struct Scene {
    world: PhysicsWorld,
    config: PhysicsConfig,
    palm: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    finger_joints: [ImpulseJointHandle; 2],
    blocks: Vec<RigidBodyHandle>,
    chest: Option<Chest>,
    tip_target: Vector,
    finger_target: f32,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("tip", &self.tip())
            .field("width", &self.finger_width())
            .field("blocks", &self.blocks.len())
            .field("door", &self.door_coordinate())
            .finish_non_exhaustive()
    }
}

fn v3(a: [f32; 3]) -> Vector {
    Vector::new(a[0], a[1], a[2])
}

fn a3(v: Vector) -> [f32; 3] {
    [v.x, v.y, v.z]
}

fn fixed_box(world: &mut PhysicsWorld, body: RigidBodyHandle, b: &Aabb, friction: f32) {
    world.insert_collider(
        ColliderBuilder::cuboid(b.half[0], b.half[1], b.half[2]).translation(v3(b.centre)).friction(friction),
        Some(body),
    );
}

/// Clips a tip position to the workspace.
#[must_use]
pub fn clip_to_workspace(p: [f32; 3]) -> [f32; 3] {
    [0, 1, 2].map(|i| p[i].clamp(WORKSPACE[i][0], WORKSPACE[i][1]))
}

impl Scene {
    /// Builds a scene with the gripper tip at `tip` (fingers at `width`), blocks resting at `blocks` (xyz of their
    /// centres) and the given chest, closed.
    #[must_use]
    pub fn new(config: PhysicsConfig, chest: ChestKind, tip: [f32; 3], width: f32, blocks: &[[f32; 3]]) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.integration_parameters.dt = config.dt;
        world.integration_parameters.num_solver_iterations = config.solver_iterations;
        world.integration_parameters.normalized_prediction_distance = config.prediction_distance;
        // Recycled contacts (rapier's default keeps a pair's contact points until it moves 5 cm) leave the fingers
        // stuck on ghosts of a handle that moved away; the scene is small, so recompute them every step.
        world.integration_parameters.contact_recycling = false;
        world.integration_parameters.contact_softness.natural_frequency = config.contact_frequency;
        let friction = config.friction;

        let ground = world.insert_body(RigidBodyBuilder::fixed());
        fixed_box(&mut world, ground, &TABLE, friction);

        let chest = match chest {
            ChestKind::None => None,
            kind => {
                for wall in &CHEST_WALLS {
                    fixed_box(&mut world, ground, wall, friction);
                }
                let (panel, handle, axis, travel) = match kind {
                    ChestKind::Door => (CHEST_FRONT, DOOR_HANDLE, Vector::Y, DOOR_TRAVEL),
                    _ => {
                        fixed_box(&mut world, ground, &CHEST_FRONT, friction);
                        (LID, LID_HANDLE, -Vector::X, LID_TRAVEL)
                    }
                };
                let closed = v3(panel.centre);
                let door = world.insert_body(
                    RigidBodyBuilder::dynamic()
                        .translation(closed)
                        .gravity_scale(0.0)
                        .lock_rotations()
                        .can_sleep(false),
                );
                let half_mass = config.door_mass / 2.0;
                for part in [panel, handle] {
                    let offset = v3(part.centre) - closed;
                    world.insert_collider(
                        ColliderBuilder::cuboid(part.half[0], part.half[1], part.half[2])
                            .translation(offset)
                            .mass(half_mass)
                            .friction(friction),
                        Some(door),
                    );
                }
                let joint = PrismaticJointBuilder::new(axis)
                    .local_anchor1(closed)
                    .local_anchor2(Vector::ZERO)
                    .limits([0.0, travel])
                    .motor_model(MotorModel::ForceBased)
                    .motor_velocity(0.0, 1000.0)
                    .motor_max_force(config.door_holding_force)
                    .contacts_enabled(false);
                world.impulse_joints.insert(ground, door, joint, true);
                Some(Chest { kind, door, closed, axis, travel, latched: false })
            }
        };

        let block_handles = blocks
            .iter()
            .map(|&p| {
                let body = world.insert_body(RigidBodyBuilder::dynamic().translation(v3(p)));
                world.insert_collider(
                    ColliderBuilder::cuboid(BLOCK_HALF, BLOCK_HALF, BLOCK_HALF)
                        .mass(config.block_mass)
                        .friction(friction),
                    Some(body),
                );
                body
            })
            .collect();

        let tip_v = v3(clip_to_workspace(tip));
        // The palm has mass but no collider: only the fingers touch the world (a palm wide enough to carry the
        // fingers would catch on the chest's walls when the fingers reach into the opening).
        let palm = world.insert_body(
            RigidBodyBuilder::dynamic()
                .translation(tip_v)
                .gravity_scale(0.0)
                .lock_rotations()
                .additional_mass(config.palm_mass)
                .can_sleep(false),
        );
        let half_open = (width / 2.0).clamp(0.0, FINGER_MAX);
        let mut fingers = [palm; 2];
        let mut finger_joints = [ImpulseJointHandle::invalid(); 2];
        for (i, side) in [1.0f32, -1.0].into_iter().enumerate() {
            let centre = tip_v + Vector::new(0.0, side * (half_open + FINGER_HALF[1]), 0.0);
            let finger = world.insert_body(
                RigidBodyBuilder::dynamic().translation(centre).gravity_scale(0.0).lock_rotations().can_sleep(false),
            );
            world.insert_collider(
                ColliderBuilder::cuboid(FINGER_HALF[0], FINGER_HALF[1], FINGER_HALF[2])
                    .translation(Vector::new(0.0, 0.0, FINGER_Z_OFFSET))
                    .mass(config.finger_mass)
                    .friction(friction)
                    // The fingers never touch each other: closed, they meet at their joint limits instead.
                    .collision_groups(InteractionGroups::new(
                        Group::GROUP_2,
                        Group::ALL.difference(Group::GROUP_2),
                        InteractionTestMode::And,
                    )),
                Some(finger),
            );
            let joint = PrismaticJointBuilder::new(Vector::new(0.0, side, 0.0))
                .local_anchor1(Vector::ZERO)
                .local_anchor2(Vector::new(0.0, -side * FINGER_HALF[1], 0.0))
                .limits([0.0, FINGER_MAX])
                .motor_model(MotorModel::ForceBased)
                .motor_position(half_open, config.finger_stiffness, config.finger_damping)
                .motor_max_force(config.finger_max_force)
                .contacts_enabled(false);
            finger_joints[i] = world.impulse_joints.insert(palm, finger, joint, true);
            fingers[i] = finger;
        }
        Self {
            world,
            config,
            palm,
            fingers,
            finger_joints,
            blocks: block_handles,
            chest,
            tip_target: tip_v,
            finger_target: half_open,
        }
    }

    /// The physics parameters.
    #[must_use]
    pub fn config(&self) -> &PhysicsConfig {
        &self.config
    }

    /// Sets the tip target (clipped to the workspace) and the finger width target (clipped to 0..=0.07 m), then
    /// runs one env step of physics. Under 1 ms on one core (see the README's benchmark).
    pub fn advance(&mut self, tip_target: [f32; 3], width_target: f32) {
        self.tip_target = v3(clip_to_workspace(tip_target));
        let per_finger = (width_target / 2.0).clamp(0.0, FINGER_MAX);
        if per_finger != self.finger_target {
            self.finger_target = per_finger;
            let (k, c) = (self.config.finger_stiffness, self.config.finger_damping);
            for handle in self.finger_joints {
                if let Some(joint) = self.world.impulse_joints.get_mut(handle, true) {
                    joint.data.set_motor_position(JointAxis::LinX, per_finger, k, c);
                }
            }
        }
        for _ in 0..self.config.steps_per_action {
            self.servo_palm();
            self.world.step();
            self.latch_door();
        }
    }

    fn servo_palm(&mut self) {
        let dt = self.config.dt;
        let max_speed = self.config.palm_max_speed;
        // The whole gripper's mass: the servo's force accelerates the fingers too.
        let mass = self.config.palm_mass + 2.0 * self.config.finger_mass;
        let max_change = self.config.palm_max_force / mass * dt;
        let palm = &mut self.world.bodies[self.palm];
        let error = self.tip_target - palm.translation();
        let mut velocity = error / dt;
        let speed = velocity.length();
        if speed > max_speed {
            velocity *= max_speed / speed;
        }
        let mut change = velocity - palm.linvel();
        let size = change.length();
        if size > max_change {
            change *= max_change / size;
        }
        palm.set_linvel(palm.linvel() + change, true);
    }

    fn latch_door(&mut self) {
        let Some(chest) = &mut self.chest else { return };
        if chest.latched {
            return;
        }
        let body = &mut self.world.bodies[chest.door];
        let coordinate = (body.translation() - chest.closed).dot(chest.axis);
        // The joint's limits are soft under the palm's push (a few mm); hold the door exactly within them.
        if coordinate < 0.0 {
            body.set_translation(chest.closed, true);
            body.set_linvel(body.linvel() - chest.axis * body.linvel().dot(chest.axis).min(0.0), true);
        }
        if coordinate >= chest.travel - LATCH_DISTANCE {
            body.set_body_type(RigidBodyType::Fixed, true);
            body.set_translation(chest.closed + chest.axis * chest.travel, true);
            body.set_linvel(Vector::ZERO, true);
            chest.latched = true;
        }
    }

    /// The gripper tip (between the fingers' lower parts).
    #[must_use]
    pub fn tip(&self) -> [f32; 3] {
        a3(self.world.bodies[self.palm].translation())
    }

    /// The tip's velocity in m/s.
    #[must_use]
    pub fn tip_velocity(&self) -> [f32; 3] {
        a3(self.world.bodies[self.palm].linvel())
    }

    /// The tip target of the last action.
    #[must_use]
    pub fn tip_target(&self) -> [f32; 3] {
        a3(self.tip_target)
    }

    /// Distance between the fingers' inner faces (0 to 0.07 m).
    #[must_use]
    pub fn finger_width(&self) -> f32 {
        let [a, b] = self.fingers.map(|f| self.world.bodies[f].translation().y);
        (a - b - 2.0 * FINGER_HALF[1]).max(0.0)
    }

    /// Rate of change of the finger width, m/s.
    #[must_use]
    pub fn finger_velocity(&self) -> f32 {
        let [a, b] = self.fingers.map(|f| self.world.bodies[f].linvel().y);
        a - b
    }

    /// The number of blocks.
    #[must_use]
    pub fn num_blocks(&self) -> usize {
        self.blocks.len()
    }

    /// Centre of block `i`.
    #[must_use]
    pub fn block(&self, i: usize) -> [f32; 3] {
        a3(self.world.bodies[self.blocks[i]].translation())
    }

    /// Orientation of block `i` as a quaternion (x, y, z, w).
    #[must_use]
    pub fn block_rotation(&self, i: usize) -> [f32; 4] {
        let q = self.world.bodies[self.blocks[i]].rotation();
        [q.x, q.y, q.z, q.w]
    }

    /// Linear and angular velocity of block `i`.
    #[must_use]
    pub fn block_velocity(&self, i: usize) -> ([f32; 3], [f32; 3]) {
        let b = &self.world.bodies[self.blocks[i]];
        (a3(b.linvel()), a3(b.angvel()))
    }

    /// Which chest the scene has.
    #[must_use]
    pub fn chest_kind(&self) -> ChestKind {
        self.chest.as_ref().map_or(ChestKind::None, |c| c.kind)
    }

    /// The door (or lid) coordinate: its displacement from closed in metres, 0 closed to the travel (0.12 for the
    /// door, 0.10 for the lid) open; exactly the travel once latched open. 0 without a chest.
    #[must_use]
    pub fn door_coordinate(&self) -> f32 {
        self.chest.as_ref().map_or(0.0, |c| {
            if c.latched {
                c.travel
            } else {
                (self.world.bodies[c.door].translation() - c.closed).dot(c.axis).clamp(0.0, c.travel)
            }
        })
    }

    /// The door's displacement from closed as simulated, unclamped (for checking the joint limits), and its travel.
    #[must_use]
    pub fn door_raw_coordinate(&self) -> Option<(f32, f32)> {
        self.chest.as_ref().map(|c| ((self.world.bodies[c.door].translation() - c.closed).dot(c.axis), c.travel))
    }

    /// Whether the door or lid has latched open.
    #[must_use]
    pub fn door_latched(&self) -> bool {
        self.chest.as_ref().is_some_and(|c| c.latched)
    }

    /// The door's velocity along its axis.
    #[must_use]
    pub fn door_velocity(&self) -> f32 {
        self.chest.as_ref().map_or(0.0, |c| self.world.bodies[c.door].linvel().dot(c.axis))
    }

    /// The door's displacement vector from closed (world).
    fn door_shift(&self) -> Vector {
        self.chest.as_ref().map_or(Vector::ZERO, |c| c.axis * self.door_coordinate())
    }

    /// Three keypoints of the door or lid (handle centre, two far corners of the panel) and the door's velocity.
    #[must_use]
    pub fn door_keypoints(&self) -> ([[f32; 3]; 3], [f32; 3]) {
        let Some(c) = &self.chest else { return ([[0.0; 3]; 3], [0.0; 3]) };
        let shift = self.door_shift();
        let (panel, handle) = match c.kind {
            ChestKind::Lid => (LID, LID_HANDLE),
            _ => (CHEST_FRONT, DOOR_HANDLE),
        };
        let p = v3(panel.centre) + shift;
        let h = v3(panel.half);
        let points = [v3(handle.centre) + shift, p + Vector::new(h.x, h.y, h.z), p + Vector::new(-h.x, -h.y, h.z)];
        (points.map(a3), a3(self.world.bodies[c.door].linvel()))
    }

    /// The door's handle box as it is now (world, axis-aligned).
    #[must_use]
    pub fn door_handle(&self) -> Option<Aabb> {
        let c = self.chest.as_ref()?;
        let shift = a3(self.door_shift());
        let handle = if c.kind == ChestKind::Lid { LID_HANDLE } else { DOOR_HANDLE };
        Some(Aabb::new([0, 1, 2].map(|i| handle.centre[i] + shift[i]), handle.half))
    }

    /// The fixed boxes a block must never pass through: the chest walls (and ChestPick's front wall).
    #[must_use]
    pub fn static_walls(&self) -> Vec<Aabb> {
        match self.chest_kind() {
            ChestKind::None => Vec::new(),
            ChestKind::Door => CHEST_WALLS.to_vec(),
            ChestKind::Lid => {
                let mut w = CHEST_WALLS.to_vec();
                w.push(CHEST_FRONT);
                w
            }
        }
    }

    /// The moving panels as they are now (door or lid with its handle), axis-aligned.
    #[must_use]
    pub fn door_boxes(&self) -> Vec<Aabb> {
        let Some(c) = &self.chest else { return Vec::new() };
        let shift = a3(self.door_shift());
        let parts = if c.kind == ChestKind::Lid { [LID, LID_HANDLE] } else { [CHEST_FRONT, DOOR_HANDLE] };
        parts.iter().map(|b| Aabb::new([0, 1, 2].map(|i| b.centre[i] + shift[i]), b.half)).collect()
    }

    /// The finger pads as they are now (axis-aligned: the gripper never rotates).
    #[must_use]
    pub fn finger_boxes(&self) -> [Aabb; 2] {
        self.fingers.map(|f| {
            let c = self.world.bodies[f].translation() + Vector::new(0.0, 0.0, FINGER_Z_OFFSET);
            Aabb::new(a3(c), FINGER_HALF)
        })
    }

    /// Every box of the scene, for drawing.
    #[must_use]
    pub fn boxes(&self) -> Vec<SceneBox> {
        let identity = [0.0, 0.0, 0.0, 1.0];
        let aabb = |b: &Aabb, part| SceneBox { centre: b.centre, half: b.half, rotation: identity, part };
        let mut out = vec![aabb(&TABLE, Part::Table)];
        out.extend(self.static_walls().iter().map(|b| aabb(b, Part::Wall)));
        out.extend(self.door_boxes().iter().map(|b| aabb(b, Part::Door)));
        for i in 0..self.blocks.len() {
            out.push(SceneBox {
                centre: self.block(i),
                half: [BLOCK_HALF; 3],
                rotation: self.block_rotation(i),
                part: Part::Block(i),
            });
        }
        let tip = self.tip();
        out.push(aabb(&Aabb::new([tip[0], tip[1], tip[2] + PALM_Z_OFFSET], PALM_HALF), Part::Palm));
        out.extend(self.finger_boxes().iter().map(|b| aabb(b, Part::Finger)));
        out
    }
}
