//! A goal env written in this crate (`button_room.rs`), as a user writes one: it keeps the `GoalEnv` contract,
//! binds to its own decomposition file, its demonstrated episodes go into a HER replay, and abstract
//! demonstrations beat vanilla HER on it through `Trainer`. Only the library crates' public APIs.

use cairn_demo::{Decomposition, Demonstrator, DemonstratorConfig, Plan, Task, record_episode};
use cairn_env::conformance::check_env;
use cairn_env::{GoalEnv, RewardFunction};
use cairn_her::rand::SeedableRng;
use cairn_her::rand_chacha::ChaCha8Rng;
use cairn_her::{Batch, HerConfig, ReplayBuffer, Shapes};
use cairn_tests::button_room::{ButtonRoom, scripted};
use cairn_tests::room_runs::{EPOCHS, train};
use cairn_train::Variant;

const DECOMPOSITION: &str = include_str!("button-room.toml");

fn task() -> Task {
    let decomposition = Decomposition::from_toml_str(DECOMPOSITION).unwrap();
    Task::new("button-room", || Box::new(ButtonRoom::new()), decomposition)
        .with_description("a room whose goal counts once a button in a bottom corner is pressed (DQN)")
}

#[test]
fn the_users_env_keeps_the_contract_and_its_decomposition_binds() {
    check_env(ButtonRoom::new, 0..6, 5).unwrap();
    let bound = task().bind().unwrap();
    assert_eq!(bound.labels(), ["press-button", "reach-goal"]);
    let mut env = ButtonRoom::new();
    let start = env.reset(3);
    let button = bound.subgoal(0, &start.achieved_goal, &start.desired_goal, &start.observation).unwrap();
    assert_eq!(button[..2], start.observation[3..5], "subgoal 0 is the button's cell, read from the observation");
}

#[test]
fn a_demonstrated_episode_goes_into_the_her_replay_with_rewards_the_env_agrees_with() {
    let bound = task().bind().unwrap();
    let demonstrator = Demonstrator::new(DemonstratorConfig::default(), bound).unwrap();
    let mut env = ButtonRoom::new();
    let spec = env.spec().clone();
    let config = HerConfig { capacity: 5_000, ..HerConfig::default() };
    let mut replay = ReplayBuffer::new(Shapes::of_spec(&spec), config).unwrap();
    for seed in 0..8 {
        let (rollout, episodes) =
            record_episode(&mut env, &demonstrator, Plan::Demonstrated, seed, |obs| scripted(obs, false)).unwrap();
        assert!(rollout.is_done());
        // The scripted walk reaches the button then the goal: the prefix up to the button, and the whole episode.
        assert_eq!(episodes.len(), 2, "seed {seed}");
        assert!(episodes[1].terminated, "seed {seed}: the goal ends the episode");
        for episode in &episodes {
            replay.push(episode).unwrap();
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut batch = Batch::new();
    replay.sample_into(512, &mut rng, &spec.reward, &mut batch).unwrap();
    let mut successes = 0;
    for i in 0..batch.len() {
        let reward = env.compute_reward(batch.next_achieved_goal(i), batch.next_goal(i));
        assert_eq!(batch.rewards()[i], reward);
        assert_eq!(reward, spec.reward.reward(batch.next_achieved_goal(i), batch.next_goal(i)));
        successes += usize::from(reward == 0.0);
    }
    assert!(successes > 50, "relabelled goals are reached: {successes} of 512");
}

/// Measured (AMD EPYC, 2026-12-17; final-goal success by epoch, 16 test episodes): AD 0 for 5 epochs, then 0.31,
/// 0.38, 0.25, 0.44, 0.56, 0.69, 0.13, 0, 0.25, 0.69, 0.25 (mean 0.25, best 0.69); vanilla 0 but one 0.06 (mean
/// 0.004). Vanilla stays at 0 because its exploration has decayed (after 5,000 steps) before a random walk finds
/// the button, while AD's demonstrations stand it on the button until it presses. With the reference's slower
/// decay vanilla learns the room too, at about AD's pace, and with 24 epochs vanilla reaches 0.63 by epoch 22: the
/// room is small, and AD's lead is in its first 16 epochs.
#[test]
fn abstract_demonstrations_beat_vanilla_on_the_users_env() {
    let out = tempfile::tempdir().unwrap();
    let ad = train(task(), Variant::Ad, out.path());
    let vanilla = train(task(), Variant::Vanilla, out.path());
    eprintln!("final-goal success by epoch: AD {ad:?}, vanilla {vanilla:?}");
    let best = |curve: &[f64]| curve.iter().copied().fold(0.0, f64::max);
    let mean = |curve: &[f64]| curve.iter().sum::<f64>() / curve.len() as f64;
    assert!(best(&ad) >= 0.5, "AD learns the room in {EPOCHS} epochs: {ad:?}");
    assert!(best(&vanilla) <= 0.25, "vanilla does not, in the same budget: {vanilla:?}");
    assert!(mean(&ad) >= mean(&vanilla) + 0.15, "AD leads over the run: AD {ad:?}, vanilla {vanilla:?}");
}
