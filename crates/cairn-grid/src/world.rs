//! The DoorKey world itself: geometry, layout sampling and the transition function.

use rand::Rng;
use serde::{Deserialize, Serialize};

/// A cell of the grid, `x` to the right, `y` down.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Cell {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
}

impl Cell {
    /// The cell at column `x`, row `y`.
    #[must_use]
    pub const fn new(x: usize, y: usize) -> Self {
        Self { x, y }
    }
}

/// Where the agent faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Direction {
    /// Towards larger `x`.
    East,
    /// Towards larger `y`.
    South,
    /// Towards smaller `x`.
    West,
    /// Towards smaller `y`.
    North,
}

impl Direction {
    /// All four, in clockwise order starting east.
    pub const ALL: [Self; 4] = [Self::East, Self::South, Self::West, Self::North];

    /// 0 for east, 1 south, 2 west, 3 north.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::East => 0,
            Self::South => 1,
            Self::West => 2,
            Self::North => 3,
        }
    }

    /// The direction after a quarter turn to the right.
    #[must_use]
    pub fn right(self) -> Self {
        Self::ALL[(self.index() + 1) % 4]
    }

    /// The direction after a quarter turn to the left.
    #[must_use]
    pub fn left(self) -> Self {
        Self::ALL[(self.index() + 3) % 4]
    }

    /// The cell one step ahead of `cell`, if it is not off the grid's top or left edge.
    #[must_use]
    pub fn ahead(self, cell: Cell) -> Option<Cell> {
        match self {
            Self::East => Some(Cell::new(cell.x + 1, cell.y)),
            Self::South => Some(Cell::new(cell.x, cell.y + 1)),
            Self::West => cell.x.checked_sub(1).map(|x| Cell::new(x, cell.y)),
            Self::North => cell.y.checked_sub(1).map(|y| Cell::new(cell.x, y)),
        }
    }
}

/// The three actions of the reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum GridAction {
    /// Turn a quarter to the left (action 0).
    TurnLeft,
    /// Turn a quarter to the right (action 1).
    TurnRight,
    /// Step forward (action 2): into the key picks it up, into the locked door with the key opens it; both step in.
    Forward,
}

impl GridAction {
    /// All actions in index order.
    pub const ALL: [Self; 3] = [Self::TurnLeft, Self::TurnRight, Self::Forward];

    /// The action's name in words (`turn-left`, `turn-right`, `forward`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::TurnLeft => "turn-left",
            Self::TurnRight => "turn-right",
            Self::Forward => "forward",
        }
    }

    /// The action's index as the env receives it.
    #[must_use]
    pub fn index(self) -> usize {
        match self {
            Self::TurnLeft => 0,
            Self::TurnRight => 1,
            Self::Forward => 2,
        }
    }
}

/// The full state of a DoorKey world: fixed geometry plus agent, key and door status.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct World {
    /// Side of the square grid, walls included.
    pub size: usize,
    /// The door, in the middle wall column.
    pub door: Cell,
    /// Where the key lies (it stays recorded there after it is picked up).
    pub key: Cell,
    /// The goal cell, in the right room.
    pub goal: Cell,
    /// The agent's cell.
    pub agent: Cell,
    /// The agent's heading.
    pub direction: Direction,
    /// Whether the agent carries the key.
    pub has_key: bool,
    /// Whether the door has been opened.
    pub door_open: bool,
}

/// What a cell holds, as far as movement is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tile {
    /// The outer border or the middle wall.
    Wall,
    /// The door, open or not.
    Door,
    /// Anything the agent may stand on.
    Floor,
}

impl World {
    /// The column of the middle wall.
    #[must_use]
    pub fn wall_column(&self) -> usize {
        wall_column(self.size)
    }

    /// Samples a layout as the reference does: the door at a random row of the middle wall, the agent (random
    /// heading) and the key on distinct random cells of the left room, the goal on a random cell of the right room.
    pub fn sample(size: usize, rng: &mut impl Rng) -> Self {
        let wall = wall_column(size);
        let door = Cell::new(wall, rng.random_range(1..size - 1));
        let left = |rng: &mut _| Cell::new(Rng::random_range(rng, 1..wall), Rng::random_range(rng, 1..size - 1));
        let agent = left(rng);
        let key = loop {
            let c = left(rng);
            if c != agent {
                break c;
            }
        };
        let goal = Cell::new(rng.random_range(wall + 1..size - 1), rng.random_range(1..size - 1));
        let direction = Direction::ALL[rng.random_range(0..4)];
        Self { size, door, key, goal, agent, direction, has_key: false, door_open: false }
    }

    /// What cell `c` holds.
    #[must_use]
    pub fn tile(&self, c: Cell) -> Tile {
        let border = c.x == 0 || c.y == 0 || c.x >= self.size - 1 || c.y >= self.size - 1;
        if border {
            Tile::Wall
        } else if c == self.door {
            Tile::Door
        } else if c.x == self.wall_column() {
            Tile::Wall
        } else {
            Tile::Floor
        }
    }

    /// Applies one action.
    pub fn apply(&mut self, action: GridAction) {
        match action {
            GridAction::TurnLeft => self.direction = self.direction.left(),
            GridAction::TurnRight => self.direction = self.direction.right(),
            GridAction::Forward => {
                let Some(next) = self.direction.ahead(self.agent) else { return };
                match self.tile(next) {
                    Tile::Wall => {}
                    Tile::Door => {
                        if self.door_open || self.has_key {
                            self.door_open = true;
                            self.agent = next;
                        }
                    }
                    Tile::Floor => {
                        if next == self.key && !self.has_key {
                            self.has_key = true;
                        }
                        self.agent = next;
                    }
                }
            }
        }
    }

    /// Whether the agent stands on the goal.
    #[must_use]
    pub fn at_goal(&self) -> bool {
        self.agent == self.goal
    }
}

/// The middle wall's column for a grid of side `size`.
#[must_use]
pub fn wall_column(size: usize) -> usize {
    size / 2
}

impl std::fmt::Display for World {
    /// `#` wall, `D` locked door, `/` open door, `K` key (until picked up), `G` goal, the agent as `>`, `v`, `<`, `^`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for y in 0..self.size {
            for x in 0..self.size {
                let c = Cell::new(x, y);
                let ch = if c == self.agent {
                    match self.direction {
                        Direction::East => '>',
                        Direction::South => 'v',
                        Direction::West => '<',
                        Direction::North => '^',
                    }
                } else {
                    match self.tile(c) {
                        Tile::Wall => '#',
                        Tile::Door if self.door_open => '/',
                        Tile::Door => 'D',
                        Tile::Floor if c == self.key && !self.has_key => 'K',
                        Tile::Floor if c == self.goal => 'G',
                        Tile::Floor => '.',
                    }
                };
                write!(f, "{ch}")?;
            }
            writeln!(f)?;
        }
        write!(
            f,
            "key: {}, door: {}",
            if self.has_key { "held" } else { "lying" },
            if self.door_open { "open" } else { "locked" }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world() -> World {
        // size 7: wall column 3, door at row 2.
        World {
            size: 7,
            door: Cell::new(3, 2),
            key: Cell::new(1, 1),
            goal: Cell::new(5, 5),
            agent: Cell::new(2, 2),
            direction: Direction::East,
            has_key: false,
            door_open: false,
        }
    }

    #[test]
    fn the_door_is_locked_without_the_key() {
        let mut w = world();
        w.apply(GridAction::Forward);
        assert_eq!(w.agent, Cell::new(2, 2), "walked into a locked door");
        assert!(!w.door_open);
    }

    #[test]
    fn the_key_opens_the_door_and_both_are_one_step() {
        let mut w = world();
        w.agent = Cell::new(1, 2);
        w.direction = Direction::North;
        w.apply(GridAction::Forward);
        assert!(w.has_key && w.agent == w.key, "picking the key up steps onto its cell");
        w.apply(GridAction::TurnRight);
        w.apply(GridAction::Forward);
        w.apply(GridAction::TurnRight);
        w.apply(GridAction::Forward);
        assert_eq!(w.agent, Cell::new(2, 2));
        w.apply(GridAction::TurnLeft);
        w.apply(GridAction::Forward);
        assert!(w.door_open && w.agent == w.door, "opening the door steps into it");
    }

    #[test]
    fn the_key_cannot_be_picked_up_through_a_wall() {
        let mut w = world();
        // Key just left of the border wall... the border is at x = 0: put the agent against the middle wall on the
        // right side, with the key on the other side.
        w.key = Cell::new(2, 4);
        w.agent = Cell::new(4, 4);
        w.direction = Direction::West;
        w.apply(GridAction::Forward);
        assert_eq!(w.agent, Cell::new(4, 4));
        assert!(!w.has_key);
        // And the border stops the agent too.
        w.agent = Cell::new(1, 1);
        w.direction = Direction::North;
        w.apply(GridAction::Forward);
        assert_eq!(w.agent, Cell::new(1, 1));
    }

    #[test]
    fn rendering_shows_everything() {
        let text = world().to_string();
        for ch in ['#', 'D', 'K', 'G', '>'] {
            assert!(text.contains(ch), "{ch} missing in\n{text}");
        }
    }
}
