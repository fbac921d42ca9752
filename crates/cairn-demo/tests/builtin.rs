//! The shipped decompositions bind to the layouts of their tasks and compute the subgoals the paper describes.

use cairn_demo::{BoundDecomposition, builtin};
use cairn_env::Layout;
use proptest::prelude::*;

fn door_key_layouts() -> (Layout, Layout) {
    (
        Layout::new([("cell", 2)]).unwrap(),
        Layout::new([("agent", 2), ("direction", 1), ("has_key", 1), ("door_open", 1), ("door", 2), ("key", 2)])
            .unwrap(),
    )
}

/// The manipulation tasks' observations are not read by their decompositions: any layout binds.
fn manip_observation(dim: usize) -> Layout {
    Layout::new([("state", dim)]).unwrap()
}

fn bind(task: &str) -> BoundDecomposition {
    let d = builtin::decomposition(task).unwrap();
    let (goal, observation) = match task {
        "door-key" => door_key_layouts(),
        "chest-push" => (Layout::new([("door", 1), ("block", 3), ("gripper", 3)]).unwrap(), manip_observation(44)),
        "chest-pick" => {
            (Layout::new([("door", 1), ("block", 3), ("gripper", 3), ("finger", 1)]).unwrap(), manip_observation(44))
        }
        "block-stack" => (
            Layout::new([("first_block", 3), ("second_block", 3), ("gripper", 3), ("finger", 1)]).unwrap(),
            manip_observation(40),
        ),
        other => panic!("no layout for {other}"),
    };
    d.bind(&goal, &observation).unwrap()
}

fn all_tasks() -> Vec<&'static str> {
    builtin::names().collect()
}

#[test]
fn every_shipped_decomposition_binds_with_the_papers_subgoal_count() {
    let counts: Vec<(&str, usize)> = all_tasks().into_iter().map(|t| (t, bind(t).num_subgoals())).collect();
    assert_eq!(counts, [("door-key", 3), ("chest-push", 3), ("chest-pick", 4), ("block-stack", 4)]);
    assert_eq!(bind("chest-pick").labels(), ["open-lid", "grasp", "carry", "release"]);
}

#[test]
fn door_key_reads_the_key_then_the_door_from_the_observation() {
    let d = bind("door-key");
    let observation = [0.1, 0.2, 0.0, 0.0, 0.0, 0.5, 0.3, 0.2, 0.7];
    let achieved = [0.1, 0.2];
    let final_goal = [0.9, 0.8];
    assert_eq!(d.subgoal(0, &achieved, &final_goal, &observation).unwrap(), [0.2, 0.7]);
    assert_eq!(d.subgoal(1, &achieved, &final_goal, &observation).unwrap(), [0.5, 0.3]);
    assert_eq!(d.subgoal(2, &achieved, &final_goal, &observation).unwrap(), final_goal);
}

#[test]
fn chest_push_puts_the_gripper_three_centimetres_behind_the_block() {
    let d = bind("chest-push");
    let achieved = [0.0, -0.5, 0.1, 0.18, -0.52, 0.0, 0.175];
    let final_goal = [0.12, -0.65, 0.0, 0.175, -0.62, 0.0, 0.175];
    let obs = [0.0; 44];
    let s0 = d.subgoal(0, &achieved, &final_goal, &obs).unwrap();
    assert_eq!(s0, [0.12, -0.5, 0.1, 0.18, -0.52, 0.0, 0.175]);
    let s1 = d.subgoal(1, &achieved, &final_goal, &obs).unwrap();
    let expected = [0.12, -0.5, 0.1, 0.18, -0.5 + 0.03, 0.1, 0.18];
    for (got, want) in s1.iter().zip(expected) {
        assert!((got - want).abs() < 1e-6, "{s1:?}");
    }
}

#[test]
fn chest_pick_grasps_then_carries_above_the_chest() {
    let d = bind("chest-pick");
    let achieved = [0.05, -0.45, 0.05, 0.175, -0.52, 0.0, 0.25, 0.07];
    let final_goal = [0.1, -0.65, 0.0, 0.175, -0.65, 0.0, 0.30, 0.06];
    let obs = [0.0; 44];
    assert_eq!(d.subgoal(0, &achieved, &final_goal, &obs).unwrap(), [0.1, -0.45, 0.05, 0.175, -0.52, 0.0, 0.25, 0.07]);
    assert_eq!(
        d.subgoal(1, &achieved, &final_goal, &obs).unwrap(),
        [0.1, -0.45, 0.05, 0.175, -0.45, 0.05, 0.175, 0.03]
    );
    assert_eq!(d.subgoal(2, &achieved, &final_goal, &obs).unwrap(), [0.1, -0.65, 0.0, 0.30, -0.65, 0.0, 0.30, 0.03]);
}

#[test]
fn block_stack_follows_the_roles() {
    let d = bind("block-stack");
    let first = [-0.5, 0.1, 0.175];
    let second = [-0.45, -0.1, 0.175];
    let gripper = [-0.52, 0.0, 0.25];
    let achieved: Vec<f32> = [&first[..], &second, &gripper, &[0.07]].concat();
    let target1 = [-0.6, 0.05, 0.175];
    let target2 = [-0.6, 0.05, 0.205];
    let final_goal: Vec<f32> = [&target1[..], &target2, &target2, &[0.06]].concat();
    let obs = [0.0; 40];
    let s = |k| d.subgoal(k, &achieved, &final_goal, &obs).unwrap();
    assert_eq!(s(0), [&first[..], &second, &first, &[0.03]].concat());
    assert_eq!(s(1), [&target1[..], &second, &target1, &[0.03]].concat());
    assert_eq!(s(2), [&target1[..], &second, &second, &[0.03]].concat());
    assert_eq!(s(3), final_goal);
}

#[test]
fn a_three_block_layout_is_told_what_is_missing() {
    let d = builtin::decomposition("block-stack").unwrap();
    let goal =
        Layout::new([("first_block", 3), ("second_block", 3), ("third_block", 3), ("gripper", 3), ("finger", 1)])
            .unwrap();
    let e = d.bind(&goal, &manip_observation(40)).unwrap_err().to_string();
    assert!(e.contains("subgoal 0 (`grasp-first`)") && e.contains("`third_block`"), "{e}");
}

#[test]
fn the_files_on_disk_are_the_constants() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("decompositions");
    for (task, text) in builtin::ALL {
        let path = dir.join(format!("{task}.toml"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), *text);
        assert_eq!(cairn_demo::Decomposition::from_file(&path).unwrap(), builtin::decomposition(task).unwrap());
    }
}

fn vector(len: usize) -> impl Strategy<Value = Vec<f32>> {
    proptest::collection::vec(-2.0f32..2.0, len)
}

proptest! {
    #[test]
    fn the_last_subgoal_of_every_builtin_is_the_final_goal(
        task in proptest::sample::select(all_tasks()),
        seed in vector(64),
    ) {
        let d = bind(task);
        let (g, o) = (d.goal_dim(), d.observation_dim());
        let achieved = &seed[..g];
        let final_goal = &seed[g..2 * g];
        let observation: Vec<f32> = seed.iter().cycle().skip(3).take(o).copied().collect();
        let last = d.subgoal(d.last_index(), achieved, final_goal, &observation).unwrap();
        prop_assert_eq!(last, final_goal.to_vec());
        // Every subgoal has the goal's width and is finite.
        for k in 0..d.num_subgoals() {
            let s = d.subgoal(k, achieved, final_goal, &observation).unwrap();
            prop_assert_eq!(s.len(), g);
            prop_assert!(s.iter().all(|v| v.is_finite()));
        }
    }

    #[test]
    fn an_offset_source_is_now_plus_offset(achieved in vector(7), final_goal in vector(7)) {
        let d = bind("chest-push");
        let s = d.subgoal(1, &achieved, &final_goal, &[0.0; 44]).unwrap();
        prop_assert_eq!(s[0], final_goal[0]);
        prop_assert_eq!(&s[1..4], &achieved[1..4]);
        for (i, offset) in [0.03f32, 0.0, 0.0].iter().enumerate() {
            prop_assert_eq!(s[4 + i], achieved[1 + i] + offset);
        }
    }
}
