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
