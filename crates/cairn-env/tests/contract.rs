//! The contract holds for the crate's own test envs.

use cairn_env::conformance::check_env;
use cairn_env::envs::{BitFlip, PointReach};
use cairn_env::{EnvError, GoalEnv};

#[test]
fn bit_flip_keeps_the_contract() {
    for n in [1, 5, 10, 30] {
        check_env(|| BitFlip::new(n).unwrap(), 0..50, n as u64).unwrap();
    }
}

#[test]
fn point_reach_keeps_the_contract() {
    check_env(PointReach::new, 0..200, 9).unwrap();
}

#[test]
fn bit_flip_solved_by_flipping_the_differing_bits() {
    let mut env = BitFlip::new(12).unwrap();
    for seed in 0..100 {
        let obs = env.reset(seed);
        let wrong: Vec<usize> = (0..12).filter(|&i| obs.achieved_goal[i] != obs.desired_goal[i]).collect();
        let mut last = None;
        for i in wrong {
            last = Some(env.step(&[i as f32]).unwrap());
        }
        let last = last.expect("goal differs from start");
        assert!(last.success && last.reward == 0.0, "seed {seed}");
    }
}

#[test]
fn setting_the_goal_changes_the_reward() {
    let mut env = PointReach::new();
    let obs = env.reset(1);
    env.set_desired_goal(&obs.achieved_goal).unwrap();
    let step = env.step(&[0.0, 0.0]).unwrap();
    assert!(step.success);
    assert!(matches!(env.set_desired_goal(&[0.0]), Err(EnvError::GoalLength { expected: 2, got: 1 })));
    assert!(matches!(env.set_desired_goal(&[0.0, f32::NAN]), Err(EnvError::NonFiniteGoal { index: 1, .. })));
}

#[test]
fn invalid_sizes_are_errors() {
    let err = BitFlip::new(0).unwrap_err().to_string();
    assert!(err.contains("`n`"), "{err}");
}
