//! The fixed geometry of the scene, in metres, world coordinates (z up), from the reference implementation.
//!
//! The robot stands on the +x side; the chest is at the far (-x) end of the table. Every box is given by its centre
//! and its half extents.

/// Height of the table top.
pub const TABLE_TOP: f32 = 0.16;
/// Half side of a block (3 cm cubes).
pub const BLOCK_HALF: f32 = 0.015;
/// Height of a block's centre when it rests on the table.
pub const BLOCK_REST_Z: f32 = TABLE_TOP + BLOCK_HALF;
/// The gripper tip's workspace: `[min, max]` per axis (reference: x [-0.67, -0.37], y [-0.20, 0.20], z [0.175, 0.55]).
pub const WORKSPACE: [[f32; 2]; 3] = [[-0.67, -0.37], [-0.20, 0.20], [0.175, 0.55]];
/// Metres the tip target moves per unit action per step (reference: 0.05).
pub const ACTION_SCALE: f32 = 0.05;
/// Largest travel of one finger from the centre line (reference: 0.035, so the width is 0 to 0.07).
pub const FINGER_MAX: f32 = 0.035;
/// Largest finger width (distance between the fingers' inner faces).
pub const MAX_WIDTH: f32 = 2.0 * FINGER_MAX;
/// Half extents of a finger pad: x (depth), y (thickness, the closing direction), z (height).
pub const FINGER_HALF: [f32; 3] = [0.01, 0.005, 0.03];
/// Height of the finger pad's centre above the tip (the pads reach 8 mm below the tip, so at the lowest tip,
/// z = 0.175, they stay 7 mm above the table).
pub const FINGER_Z_OFFSET: f32 = 0.022;
/// Half extents of the palm, which sits above the fingers.
pub const PALM_HALF: [f32; 3] = [0.015, 0.05, 0.01];
/// Height of the palm's centre above the tip.
pub const PALM_Z_OFFSET: f32 = 0.062;
/// Gripper start for the tasks that lift (reference: (-0.52, 0, 0.25)).
pub const GRIPPER_START: [f32; 3] = [-0.52, 0.0, 0.25];
/// Gripper start for the tasks that only push (reference: on the table, z = 0.175).
pub const GRIPPER_START_LOW: [f32; 3] = [-0.52, 0.0, 0.175];

/// Block spawn area of the chest tasks (reference: x [-0.54, -0.40], y [-0.15, 0.15]).
pub const CHEST_BLOCK_AREA: [[f32; 2]; 2] = [[-0.54, -0.40], [-0.15, 0.15]];
/// Block spawn area of BlockStack (reference: x [-0.64, -0.40], y [-0.15, 0.15]).
pub const STACK_BLOCK_AREA: [[f32; 2]; 2] = [[-0.64, -0.40], [-0.15, 0.15]];
/// Least distance between spawned blocks, and between a block and the gripper (reference: 6 cm).
pub const SPAWN_SEPARATION: f32 = 0.06;
/// Least distance between BlockStack's first target and any block (reference: 8 cm).
pub const TARGET_SEPARATION: f32 = 0.08;

/// The chest's centre (reference: (-0.7, 0, 0.21)).
pub const CHEST_CENTRE: [f32; 3] = [-0.70, 0.0, 0.21];
/// Wall thickness of the chest.
pub const WALL: f32 = 0.01;
/// Inner half extents of the chest: 14 cm deep (x), 10 cm wide (y), 10 cm high (z).
pub const CHEST_INNER_HALF: [f32; 3] = [0.07, 0.05, 0.05];
/// Where the block goes in the chest tasks (reference: the chest centre on the floor, (-0.65, 0, 0.175)).
pub const CHEST_TARGET: [f32; 3] = [-0.65, 0.0, 0.175];
/// Where ChestPick carries the block before dropping it (reference: (-0.65, 0, 0.30)).
pub const ABOVE_CHEST: [f32; 3] = [-0.65, 0.0, 0.30];
/// ChestPush's door travel, sideways along +y (reference: 0 to 0.12 m).
pub const DOOR_TRAVEL: f32 = 0.12;
/// ChestPick's lid travel, backwards along -x (reference: 0 to 0.10 m).
pub const LID_TRAVEL: f32 = 0.10;
/// Within this distance of the open limit the door or lid latches open (reference: 1 cm).
pub const LATCH_DISTANCE: f32 = 0.01;

/// An axis-aligned box: centre and half extents.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Centre.
    pub centre: [f32; 3],
    /// Half extents.
    pub half: [f32; 3],
}

impl Aabb {
    /// A box from its centre and half extents.
    #[must_use]
    pub const fn new(centre: [f32; 3], half: [f32; 3]) -> Self {
        Self { centre, half }
    }

    /// Euclidean distance from `point` to the box (0 inside).
    #[must_use]
    pub fn distance(&self, point: [f32; 3]) -> f32 {
        (0..3).map(|i| ((point[i] - self.centre[i]).abs() - self.half[i]).max(0.0).powi(2)).sum::<f32>().sqrt()
    }

    /// Whether `point` lies inside the box grown by `margin` on every side.
    #[must_use]
    pub fn contains(&self, point: [f32; 3], margin: f32) -> bool {
        (0..3).all(|i| (point[i] - self.centre[i]).abs() < self.half[i] + margin)
    }
}

/// The table: its top at [`TABLE_TOP`], far larger than anything can be pushed.
pub const TABLE: Aabb = Aabb::new([-0.6, 0.0, TABLE_TOP - 0.05], [0.6, 0.6, 0.05]);

const CX: f32 = CHEST_CENTRE[0];
const CZ: f32 = CHEST_CENTRE[2];
const IX: f32 = CHEST_INNER_HALF[0];
const IY: f32 = CHEST_INNER_HALF[1];
const IZ: f32 = CHEST_INNER_HALF[2];
/// x of the inner face of the front (the door's or the front wall's plane starts here).
pub const CHEST_FRONT_INNER_X: f32 = CX + IX;

/// The chest's fixed walls: back, left, right (the front is the door in ChestPush, a wall in ChestPick).
pub const CHEST_WALLS: [Aabb; 3] = [
    Aabb::new([CX - IX - WALL / 2.0, 0.0, CZ], [WALL / 2.0, IY + WALL, IZ]),
    Aabb::new([CX, -IY - WALL / 2.0, CZ], [IX, WALL / 2.0, IZ]),
    Aabb::new([CX, IY + WALL / 2.0, CZ], [IX, WALL / 2.0, IZ]),
];
/// The front panel, closed: ChestPush's door, ChestPick's fixed front wall.
pub const CHEST_FRONT: Aabb = Aabb::new([CX + IX + WALL / 2.0, 0.0, CZ], [WALL / 2.0, IY + WALL, IZ]);
/// ChestPush's door handle, door closed: a post on the door's outer face.
pub const DOOR_HANDLE: Aabb = Aabb::new([CX + IX + WALL + 0.015, 0.0, 0.19], [0.015, 0.01, 0.02]);
/// ChestPick's lid, closed: on top of the walls, overhanging the front panel.
pub const LID: Aabb = Aabb::new([CX, 0.0, CZ + IZ + WALL / 2.0], [IX + WALL, IY + WALL, WALL / 2.0]);
/// ChestPick's lid handle, lid closed: a ledge sticking out in front of the chest at lid height.
pub const LID_HANDLE: Aabb = Aabb::new([CX + IX + WALL + 0.02, 0.0, CZ + IZ + 0.02], [0.02, 0.02, 0.02]);

/// The chest's inside (between the walls, from the table to the top of the walls).
#[must_use]
pub const fn chest_inside() -> Aabb {
    Aabb::new(CHEST_CENTRE, CHEST_INNER_HALF)
}
