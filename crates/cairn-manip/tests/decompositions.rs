//! The shipped decompositions bind to their tasks' real layouts and compute the subgoals the paper describes.

use cairn_demo::BoundDecomposition;
use cairn_manip::ManipTask;
use proptest::prelude::*;

fn bind_task(task: ManipTask) -> BoundDecomposition {
    let (goal, observation) = (task.goal_layout().unwrap(), task.observation_layout().unwrap());
    task.decomposition().unwrap().bind(&goal, &observation).unwrap()
}

fn bind(name: &str) -> BoundDecomposition {
    bind_task(ManipTask::from_name(name).unwrap())
}

#[test]
fn every_task_binds_with_its_subgoals() {
    let labels: Vec<(String, Vec<String>)> = ManipTask::names()
        .into_iter()
        .map(|n| {
            let l = bind(&n).labels();
            (n, l)
        })
        .collect();
    let count = |name: &str| labels.iter().find(|(n, _)| n == name).unwrap().1.len();
    assert_eq!(
        ["chest-push", "chest-pick", "block-stack", "block-stack-3", "reach", "push"].map(count),
        [3, 4, 4, 6, 1, 1]
    );
    assert_eq!(bind("chest-pick").labels(), ["open-lid", "grasp", "carry", "release"]);
    assert_eq!(bind("chest-push").labels(), ["open-door", "reach-block", "push-in"]);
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
fn the_two_block_file_on_the_three_block_layout_is_told_what_is_missing() {
    let three = ManipTask::block_stack(3);
    let two = ManipTask::block_stack(2).decomposition().unwrap();
    let e = two.bind(&three.goal_layout().unwrap(), &three.observation_layout().unwrap()).unwrap_err().to_string();
    assert!(e.contains("subgoal 0 (`grasp-first`)") && e.contains("`third_block`"), "{e}");
}

#[test]
fn a_decomposition_read_from_a_file_names_the_file_in_binding_errors() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two-blocks.toml");
    std::fs::write(&path, ManipTask::block_stack(2).decomposition_source().as_bytes()).unwrap();
    let read = cairn_demo::Decomposition::from_file(&path).unwrap();
    assert_eq!(read, ManipTask::block_stack(2).decomposition().unwrap());
    let three = ManipTask::block_stack(3);
    let e = read.bind(&three.goal_layout().unwrap(), &three.observation_layout().unwrap()).unwrap_err().to_string();
    assert!(e.starts_with(&format!("`{}`: subgoal 0", path.display())), "{e}");
}

fn vector(len: usize) -> impl Strategy<Value = Vec<f32>> {
    proptest::collection::vec(-2.0f32..2.0, len)
}

proptest! {
    #[test]
    fn the_last_subgoal_of_every_task_is_the_final_goal(
        name in proptest::sample::select(ManipTask::names()),
        seed in vector(120),
    ) {
        let d = bind(&name);
        let (g, o) = (d.goal_dim(), d.observation_dim());
        let achieved = &seed[..g];
        let final_goal = &seed[g..2 * g];
        let observation: Vec<f32> = seed.iter().cycle().skip(3).take(o).copied().collect();
        let last = d.subgoal(d.last_index(), achieved, final_goal, &observation).unwrap();
        prop_assert_eq!(last, final_goal.to_vec());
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
