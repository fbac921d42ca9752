//! DoorKey's shipped decomposition binds to the env's real layouts, at every size, and computes the paper's
//! subgoals: the key cell, the door cell, the goal cell.

use cairn_demo::BoundDecomposition;
use cairn_env::GoalEnv;
use cairn_grid::{DoorKey, DoorKeyConfig, PAPER_SIZES};
use proptest::prelude::*;

fn bind(size: usize) -> BoundDecomposition {
    let env = DoorKey::new(DoorKeyConfig::paper(size).unwrap()).unwrap();
    let spec = env.spec();
    cairn_grid::decomposition().unwrap().bind(&spec.goal_layout, &spec.observation_layout).unwrap()
}

#[test]
fn binds_at_every_paper_size_with_three_named_subgoals() {
    for (size, _) in PAPER_SIZES {
        assert_eq!(bind(size).labels(), ["key", "door", "goal"], "size {size}");
    }
}

#[test]
fn reads_the_key_then_the_door_from_the_observation() {
    let d = bind(15);
    // agent 2, direction 1, has_key 1, door_open 1, door 2, key 2
    let observation = [0.1, 0.2, 0.0, 0.0, 0.0, 0.5, 0.3, 0.2, 0.7];
    let achieved = [0.1, 0.2];
    let final_goal = [0.9, 0.8];
    assert_eq!(d.subgoal(0, &achieved, &final_goal, &observation).unwrap(), [0.2, 0.7]);
    assert_eq!(d.subgoal(1, &achieved, &final_goal, &observation).unwrap(), [0.5, 0.3]);
    assert_eq!(d.subgoal(2, &achieved, &final_goal, &observation).unwrap(), final_goal);
}

#[test]
fn the_subgoals_are_the_cells_of_a_real_episode() {
    let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
    let first = env.reset(4);
    let world = env.world().unwrap();
    let d = bind(15);
    let cell = |c: cairn_grid::Cell| vec![c.x as f32 / 15.0, c.y as f32 / 15.0];
    let key = d.subgoal(0, &first.achieved_goal, &first.desired_goal, &first.observation).unwrap();
    let door = d.subgoal(1, &first.achieved_goal, &first.desired_goal, &first.observation).unwrap();
    assert_eq!(key, cell(world.key));
    assert_eq!(door, cell(world.door));
}

proptest! {
    #[test]
    fn the_last_subgoal_is_the_final_goal(values in proptest::collection::vec(-2.0f32..2.0, 13)) {
        let d = bind(25);
        let last = d.subgoal(d.last_index(), &values[..2], &values[2..4], &values[4..]).unwrap();
        prop_assert_eq!(last, values[2..4].to_vec());
    }
}
