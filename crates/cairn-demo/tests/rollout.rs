//! A rollout makes the calls of one demonstrated episode in their order, and refuses misuse with clear errors.

use cairn_demo::{Decomposition, Demonstrator, DemonstratorConfig, Plan, Recording, Rollout, Task, record_episode};
use cairn_env::envs::PointReach;
use cairn_env::{GoalEnv, GoalObservation};

const THROUGH_THE_CENTRE: &str = r#"
[[subgoal]]
name = "centre"
goal = { position = { constant = [0.0, 0.0] } }
[[subgoal]]
name = "goal"
goal = { position = "final" }
"#;

fn demonstrator() -> Demonstrator {
    let task =
        Task::new("point", || Box::new(PointReach::new()), Decomposition::from_toml_str(THROUGH_THE_CENTRE).unwrap());
    Demonstrator::new(DemonstratorConfig::default(), task.bind().unwrap()).unwrap()
}

fn towards_goal(o: &GoalObservation) -> Vec<f32> {
    (0..2).map(|i| (o.desired_goal[i] - o.achieved_goal[i]) * 10.0).collect()
}

#[test]
fn the_env_is_shown_the_current_subgoal_after_every_step_including_the_last() {
    let demo = demonstrator();
    let mut env = PointReach::new();
    let mut rollout = Rollout::start(&mut env, &demo, Plan::Demonstrated, 3, Recording::On).unwrap();
    assert_eq!(env.observe().unwrap().desired_goal, [0.0, 0.0]);
    while !rollout.is_done() {
        let action = towards_goal(rollout.observation());
        let step = rollout.step(&mut env, &demo, &action).unwrap();
        assert_eq!(env.observe().unwrap().desired_goal, rollout.observation().desired_goal);
        if step.switched {
            assert_eq!(step.subtask, 0);
            assert_eq!(rollout.subtask(), 1);
        }
    }
    assert_eq!(env.observe().unwrap().desired_goal, rollout.final_goal());
    assert_eq!(rollout.episode().unwrap().len(), env.spec().max_episode_steps);
}

#[test]
fn record_episode_equals_stepping_by_hand_and_keeps_the_recorded_action() {
    let demo = demonstrator();
    let (rollout, stored) = record_episode(&mut PointReach::new(), &demo, Plan::Demonstrated, 9, towards_goal).unwrap();
    let mut env = PointReach::new();
    let mut by_hand = Rollout::start(&mut env, &demo, Plan::Demonstrated, 9, Recording::On).unwrap();
    while !by_hand.is_done() {
        let action = towards_goal(by_hand.observation());
        by_hand.step(&mut env, &demo, &action).unwrap();
    }
    assert_eq!(by_hand, rollout);
    assert_eq!(by_hand.finish(&demo).unwrap(), stored);
    // A learner acting in its own units: the env gets one action, the episode records another.
    let mut env = PointReach::new();
    let mut scaled = Rollout::start(&mut env, &demo, Plan::FinalGoal, 9, Recording::On).unwrap();
    scaled.step_recording(&mut env, &demo, &[0.1, 0.1], &[1.0, 1.0]).unwrap();
    assert_eq!(scaled.episode().unwrap().actions, [1.0, 1.0]);
}

#[test]
fn misuse_is_an_error_not_a_panic() {
    let demo = demonstrator();
    let mut env = PointReach::new();
    let mut test = Rollout::start(&mut env, &demo, Plan::Direct { subtask: 1 }, 1, Recording::Off).unwrap();
    let bad = test.step(&mut env, &demo, &[f32::NAN, 0.0]).unwrap_err().to_string();
    assert!(bad.contains("not a finite number"), "{bad}");
    while !test.is_done() {
        test.step(&mut env, &demo, &[0.0, 0.0]).unwrap();
    }
    let after = test.step(&mut env, &demo, &[0.0, 0.0]).unwrap_err().to_string();
    assert!(after.contains("the episode has ended"), "{after}");
    let nothing = test.finish(&demo).unwrap_err().to_string();
    assert!(nothing.contains("records nothing"), "{nothing}");
    let plan = Rollout::start(&mut env, &demo, Plan::Direct { subtask: 5 }, 1, Recording::Off).unwrap_err();
    assert!(plan.to_string().contains("subgoal index 5"), "{plan}");
}

#[test]
fn a_file_that_fails_validation_is_named() {
    let dir = std::env::temp_dir().join(format!("cairn-demo-rollout-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("empty.toml");
    std::fs::write(&path, "task = \"nothing\"\n").unwrap();
    let err = Decomposition::from_file(&path).unwrap_err().to_string();
    assert!(err.starts_with(&format!("`{}`: the decomposition has no subgoal", path.display())), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The env actions of a demonstrated episode from `seed`, and the step at which its first subgoal was achieved.
fn scripted(demo: &Demonstrator, seed: u64) -> (Vec<Vec<f32>>, usize) {
    let mut env = PointReach::new();
    let mut rollout = Rollout::start(&mut env, demo, Plan::Demonstrated, seed, Recording::On).unwrap();
    let mut actions = Vec::new();
    while !rollout.is_done() {
        let action = towards_goal(rollout.observation());
        rollout.step(&mut env, demo, &action).unwrap();
        actions.push(action);
    }
    (actions, rollout.tracker().switches()[0])
}

#[test]
fn a_start_after_a_demonstration_goes_on_from_the_state_where_its_subgoals_were_achieved() {
    let demo = demonstrator();
    let (actions, switch) = scripted(&demo, 4);
    // The same episode stepped by hand: the state right after the first subgoal was achieved.
    let mut env = PointReach::new();
    env.reset(4);
    let mut expected = None;
    for action in &actions[..switch] {
        expected = Some(env.step(action).unwrap().observation);
    }
    let expected = expected.unwrap();

    let mut env = PointReach::new();
    let (mut rollout, reached) =
        Rollout::start_after(&mut env, &demo, Plan::Demonstrated, 4, &actions, 1, Recording::On).unwrap();
    assert_eq!(reached, 1);
    assert_eq!(rollout.tracker().plan(), Plan::DemonstratedFrom { subtask: 1 });
    assert!(rollout.tracker().is_demonstrated());
    assert_eq!(rollout.subtask(), 1);
    assert_eq!(rollout.observation().achieved_goal, expected.achieved_goal);
    assert_eq!(rollout.observation().desired_goal, rollout.final_goal(), "the final goal is handed over");
    assert_eq!(env.observe().unwrap().desired_goal, rollout.final_goal());
    while !rollout.is_done() {
        let action = towards_goal(rollout.observation());
        rollout.step(&mut env, &demo, &action).unwrap();
    }
    // The prefix is not recorded, and the env's time limit counted its steps.
    assert_eq!(rollout.episode().unwrap().len(), env.spec().max_episode_steps - switch);
    assert_eq!(rollout.episode().unwrap().observations[..2], expected.observation[..2]);
    let stored = rollout.finish(&demo).unwrap();
    assert_eq!(stored.len(), 1, "one subgoal was left: the episode labelled with it");
    assert_eq!(stored[0].desired_goal(0), rollout.final_goal());

    // Subgoal 0 asked for, or no actions: a plain demonstrated start, as `Rollout::start` makes it.
    for (actions, until) in [(&actions[..], 0), (&[][..], 1)] {
        let mut env = PointReach::new();
        let (rollout, reached) =
            Rollout::start_after(&mut env, &demo, Plan::Demonstrated, 4, actions, until, Recording::On).unwrap();
        assert_eq!(reached, 0);
        assert_eq!(
            rollout,
            Rollout::start(&mut PointReach::new(), &demo, Plan::Demonstrated, 4, Recording::On).unwrap()
        );
    }
    // A plan that is not demonstrated keeps its subgoal; a subgoal the decomposition lacks is an error.
    let (final_goal, _) =
        Rollout::start_after(&mut PointReach::new(), &demo, Plan::FinalGoal, 4, &actions, 1, Recording::Off).unwrap();
    assert_eq!(final_goal.tracker().plan(), Plan::FinalGoal);
    let err = Rollout::start_after(&mut PointReach::new(), &demo, Plan::Demonstrated, 4, &actions, 2, Recording::Off)
        .unwrap_err();
    assert!(err.to_string().contains("subgoal index 2"), "{err}");
    let err = Rollout::start(&mut PointReach::new(), &demo, Plan::DemonstratedFrom { subtask: 2 }, 4, Recording::Off)
        .unwrap_err();
    assert!(err.to_string().contains("subgoal index 2"), "{err}");
}

#[test]
fn a_prefix_that_ends_the_episode_is_dropped_for_a_fresh_start() {
    let demo = demonstrator();
    // Standing still for the whole time limit never reaches the centre (seed 4 does not start there).
    let still = vec![vec![0.0, 0.0]; PointReach::new().spec().max_episode_steps + 5];
    let mut env = PointReach::new();
    let (rollout, reached) =
        Rollout::start_after(&mut env, &demo, Plan::Demonstrated, 4, &still, 1, Recording::On).unwrap();
    assert_eq!(reached, 0);
    assert!(!rollout.is_done());
    assert_eq!(rollout, Rollout::start(&mut PointReach::new(), &demo, Plan::Demonstrated, 4, Recording::On).unwrap());
}
