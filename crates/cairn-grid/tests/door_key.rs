//! DoorKey keeps the env contract, and its layouts are solvable as the reference's are.

use cairn_env::conformance::check_env;
use cairn_env::{GoalEnv, RewardFunction};
use cairn_grid::{DoorKey, DoorKeyConfig, PAPER_SIZES, Tile, scripted};
use proptest::prelude::*;

#[test]
fn every_size_keeps_the_contract() {
    for (size, _) in PAPER_SIZES {
        check_env(|| DoorKey::new(DoorKeyConfig::paper(size).unwrap()).unwrap(), 0..100, size as u64).unwrap();
    }
}

/// Share of 1,000 random layouts per size whose scripted solution fits the step limit; every one that fits is solved.
#[test]
fn the_scripted_walker_solves_every_layout_that_fits() {
    let mut shares = Vec::new();
    for (size, max_steps) in PAPER_SIZES {
        let mut env = DoorKey::new(DoorKeyConfig::paper(size).unwrap()).unwrap();
        let mut fits = 0;
        for seed in 0..1000 {
            env.reset(seed);
            let plan = scripted::plan(env.world().unwrap()).expect("every sampled layout has a path");
            if plan.len() > max_steps {
                continue;
            }
            fits += 1;
            let mut solved = false;
            for (t, action) in plan.iter().enumerate() {
                let step = env.step(&[action.index() as f32]).unwrap();
                if step.terminated {
                    assert!(step.success && t + 1 == plan.len(), "size {size} seed {seed}: ended early at {t}");
                    solved = true;
                }
            }
            assert!(solved, "size {size} seed {seed}: the plan of {} steps did not reach the goal", plan.len());
        }
        shares.push((size, fits as f64 / 1000.0));
    }
    println!("share of layouts solvable within the step limit: {shares:?}");
    // The reference's sampling puts most small layouts in reach and few large ones; a share far off means the
    // sampling differs from the reference's.
    // Measured with these seeds: 0.980, 0.774, 0.769 (see docs/doorkey.md).
    assert!(shares[0].1 > 0.9, "{shares:?}");
    assert!(shares[1..].iter().all(|&(_, s)| (0.5..0.95).contains(&s)), "{shares:?}");
}

#[test]
fn goals_sit_in_the_right_room_and_keys_in_the_left() {
    for (size, _) in PAPER_SIZES {
        let mut env = DoorKey::new(DoorKeyConfig::paper(size).unwrap()).unwrap();
        for seed in 0..300 {
            env.reset(seed);
            let w = env.world().unwrap();
            let wall = w.wall_column();
            assert!(w.agent.x < wall && w.key.x < wall && w.goal.x > wall && w.door.x == wall);
            assert_ne!(w.agent, w.key);
            for c in [w.agent, w.key, w.goal] {
                assert_eq!(w.tile(c), Tile::Floor);
            }
        }
    }
}

#[test]
fn bad_configs_are_errors_naming_the_key() {
    assert!(DoorKeyConfig::paper(20).unwrap_err().to_string().contains("`size`"));
    let err = DoorKey::new(DoorKeyConfig { size: 15, max_steps: 0 }).unwrap_err().to_string();
    assert!(err.contains("`max_steps`"), "{err}");
    assert!(DoorKey::new(DoorKeyConfig { size: 3, max_steps: 5 }).is_err());
}

proptest! {
    /// The door is never crossed without the key, whatever the actions.
    #[test]
    fn the_right_room_is_closed_without_the_key(seed in 0u64..10_000, actions in proptest::collection::vec(0u8..3, 1..70)) {
        let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
        env.reset(seed);
        for a in actions {
            let Ok(step) = env.step(&[f32::from(a)]) else { break };
            let w = env.world().unwrap();
            if w.agent.x >= w.wall_column() {
                prop_assert!(w.has_key && w.door_open);
            }
            prop_assert_eq!(step.reward, env.spec().reward.reward(&step.observation.achieved_goal, &step.observation.desired_goal));
            if step.terminated || step.truncated { break; }
        }
    }
}

#[test]
fn a_subgoal_is_a_success_but_only_the_goal_cell_terminates() {
    let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
    env.reset(5);
    let w = env.world().unwrap().clone();
    env.set_desired_goal(&env.cell_goal(w.key)).unwrap();
    let plan = scripted::plan(&w).unwrap();
    let mut saw_key_success = false;
    for action in &plan {
        let step = env.step(&[action.index() as f32]).unwrap();
        if !saw_key_success && env.world().unwrap().agent == w.key {
            assert!(step.success && !step.terminated);
            saw_key_success = true;
            env.set_desired_goal(&env.cell_goal(w.goal)).unwrap();
        }
        if step.terminated {
            assert_eq!(env.world().unwrap().agent, w.goal);
        }
    }
    assert!(saw_key_success);
}

#[test]
fn the_next_subgoal_can_be_handed_over_after_the_goal_cell_ends_the_episode() {
    let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
    let err = env.set_desired_goal(&[0.0, 0.0]).unwrap_err();
    assert_eq!(err.to_string(), "set_desired_goal called before the first reset");
    env.reset(5);
    let w = env.world().unwrap().clone();
    let mut last = None;
    for action in scripted::plan(&w).unwrap() {
        last = Some(env.step(&[action.index() as f32]).unwrap());
    }
    assert!(last.unwrap().terminated);
    // As a demonstrator does right after the last step: hand the next goal over, then observe.
    env.set_desired_goal(&env.cell_goal(w.key)).unwrap();
    assert_eq!(env.observe().unwrap().desired_goal, env.cell_goal(w.key));
    assert!(matches!(env.step(&[2.0]), Err(cairn_env::EnvError::EpisodeOver { .. })));
}
