//! Every shipped task builds and binds its decomposition to its own layouts (the envs' contracts are tested in
//! their own crates).

#[test]
fn every_task_binds_its_decomposition_and_names_are_unique() {
    let tasks = cairn_tasks::catalogue();
    let mut names: Vec<&str> = tasks.iter().map(|t| t.name()).collect();
    for task in &tasks {
        let bound = task.bind().unwrap_or_else(|e| panic!("{}: {e}", task.name()));
        assert!(bound.num_subgoals() >= 1);
        assert!(!task.description().is_empty(), "{} has a description", task.name());
        assert_eq!(task.spec(), *task.make_env().spec(), "{}: the factory builds equal envs", task.name());
    }
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), tasks.len());
    for name in cairn_manip::ManipTask::names() {
        assert!(names.contains(&name.as_str()), "the manipulation task {name} has a catalogue entry");
    }
}

#[test]
fn the_papers_tasks_come_first_with_their_subgoals() {
    let labels = |name: &str| cairn_tasks::find(name).unwrap().bind().unwrap().labels();
    assert_eq!(
        &cairn_tasks::names()[..6],
        ["door-key-15", "door-key-25", "door-key-35", "chest-push", "chest-pick", "block-stack"]
    );
    assert_eq!(labels("door-key-35"), ["key", "door", "goal"]);
    assert_eq!(labels("chest-push"), ["open-door", "reach-block", "push-in"]);
    assert_eq!(labels("block-stack").len(), 4);
    assert_eq!(labels("point-reach"), ["goal"]);
}

#[test]
fn an_unknown_name_lists_the_known_ones() {
    let err = cairn_tasks::find("door-key-99").unwrap_err().to_string();
    assert!(err.starts_with("unknown task `door-key-99` (known: door-key-15, door-key-25"), "{err}");
}

/// `cairn render --scripted` replays a task's scripted episode in the task's own env, up to the step that ends
/// it: the DoorKey and manipulation tasks have one, and it solves most episodes (not every DoorKey-25 / -35 layout
/// can be solved within the step limit: about 77 % can, `docs/doorkey.md`).
#[test]
fn the_scripted_episodes_replayed_in_the_tasks_env_reach_the_goal() {
    for task in cairn_tasks::catalogue() {
        let sanity = ["point-reach", "bit-flip-10"].contains(&task.name());
        if sanity {
            assert!(task.scripted(1).is_err(), "{}", task.name());
            continue;
        }
        let mut solved = 0;
        for seed in 1..6 {
            let actions = task.scripted(seed).unwrap_or_else(|e| panic!("{e}"));
            let mut env = task.make_env();
            env.reset(seed);
            let mut last = None;
            for action in &actions {
                let step = env.step(action).unwrap_or_else(|e| panic!("{}: {e}", task.name()));
                let ended = step.terminated || step.truncated;
                last = Some(step);
                if ended {
                    break;
                }
            }
            solved += usize::from(last.is_some_and(|step| step.success));
        }
        assert!(solved >= 3, "{}: {solved} of 5 scripted episodes solved", task.name());
    }
}

/// The manipulation tasks draw from two cameras; a DoorKey task draws text and has no other view.
#[test]
fn views_draw_the_same_state_from_their_own_camera() {
    let push = cairn_tasks::find("chest-push").unwrap();
    assert_eq!(push.views(), ["front", "side"]);
    let frame = |mut env: Box<dyn cairn_env::GoalEnv>| {
        env.reset(5);
        env.render().expect("a frame after a reset")
    };
    let (default, front, side) =
        (frame(push.make_env()), frame(push.make_view("front").unwrap()), frame(push.make_view("side").unwrap()));
    assert_eq!(default, front);
    assert_ne!(front, side);
    assert!(matches!(side, cairn_env::Frame::Rgb { width: 480, height: 360, .. }));
    let door_key = cairn_tasks::find("door-key-15").unwrap();
    assert!(door_key.views().is_empty());
    assert!(matches!(frame(door_key.make_env()), cairn_env::Frame::Text(_)));
}
