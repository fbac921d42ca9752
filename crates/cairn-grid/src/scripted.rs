//! A scripted walker: shortest paths (turns counted) to the key, the door and the goal, in that order.
//!
//! It plans on its own model of the geometry (free floor, the locked door until the key is held), not on the env's
//! transition function, so that running its plan in the env checks the env.

use std::collections::VecDeque;

use crate::{Cell, Direction, GridAction, Tile, World};

/// Plans the actions that take the agent of `world` to the key, through the door and onto the goal, each leg a
/// shortest path counting turns. `None` when a leg has no path (cannot happen for sampled layouts).
#[must_use]
pub fn plan(world: &World) -> Option<Vec<GridAction>> {
    let mut actions = Vec::new();
    let mut pose = (world.agent, world.direction);
    let legs = [(world.key, false), (world.door, true), (world.goal, true)];
    for (target, door_passable) in legs {
        if pose.0 == target {
            continue;
        }
        let (leg, end) = shortest_leg(world, pose, target, door_passable)?;
        actions.extend(leg);
        pose = end;
    }
    Some(actions)
}

/// Breadth-first search over (cell, heading) for the fewest actions that step onto `target`.
fn shortest_leg(
    world: &World,
    start: (Cell, Direction),
    target: Cell,
    door_passable: bool,
) -> Option<(Vec<GridAction>, (Cell, Direction))> {
    let n = world.size;
    let id = |c: Cell, d: Direction| (c.y * n + c.x) * 4 + d.index();
    let mut parent: Vec<Option<(usize, GridAction)>> = vec![None; n * n * 4];
    let mut seen = vec![false; n * n * 4];
    let mut queue = VecDeque::from([start]);
    seen[id(start.0, start.1)] = true;
    let walkable = |c: Cell| match world.tile(c) {
        Tile::Wall => false,
        Tile::Door => door_passable,
        Tile::Floor => true,
    };
    while let Some((cell, dir)) = queue.pop_front() {
        if cell == target {
            let mut actions = Vec::new();
            let mut at = id(cell, dir);
            while let Some((prev, a)) = parent[at] {
                actions.push(a);
                at = prev;
            }
            actions.reverse();
            return Some((actions, (cell, dir)));
        }
        let moves = [
            (GridAction::TurnLeft, Some((cell, dir.left()))),
            (GridAction::TurnRight, Some((cell, dir.right()))),
            (GridAction::Forward, dir.ahead(cell).filter(|&c| walkable(c)).map(|c| (c, dir))),
        ];
        for (action, next) in moves {
            let Some((c, d)) = next else { continue };
            let k = id(c, d);
            if !seen[k] {
                seen[k] = true;
                parent[k] = Some((id(cell, dir), action));
                queue.push_back((c, d));
            }
        }
    }
    None
}
