//! Property tests of storage and sampling on random episodes: every sampled row agrees with the episode it came from,
//! relabelled goals come from the right states, rewards and dones follow the rules, evicted episodes never return.

mod common;

use cairn_env::{GoalEnv, envs::BitFlip};
use cairn_her::{Batch, GoalStrategy, HerConfig, ReplayBuffer, Shapes};
use common::{MARKED, Modelled, bit_flip_episode, marked_episode, marked_reward};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn strategy() -> impl Strategy<Value = GoalStrategy> {
    prop_oneof![
        3 => Just(GoalStrategy::Future),
        1 => Just(GoalStrategy::Final),
        1 => Just(GoalStrategy::Episode),
        1 => Just(GoalStrategy::None),
    ]
}

fn config() -> impl Strategy<Value = HerConfig> {
    (8usize..80, strategy(), 1u32..8, any::<bool>()).prop_map(|(capacity, strategy, k, terminal_on_success)| {
        HerConfig { capacity, strategy, k, terminal_on_success, n_step: 1 }
    })
}

/// Episodes as (length, terminated, data seed).
fn episodes() -> impl Strategy<Value = Vec<(usize, bool, u64)>> {
    proptest::collection::vec((1usize..=12, any::<bool>(), any::<u64>()), 1..40)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Rows are whole transitions of stored episodes (never two episodes, never an evicted one), goals come from the
    /// allowed states of the same episode, rewards and dones follow the rules; also after wrap-around.
    #[test]
    fn sampled_rows_agree_with_their_episodes(config in config(), episodes in episodes(), seed in any::<u64>()) {
        let mut model = Modelled::new(MARKED, config);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut batch = Batch::new();
        let reward = marked_reward();
        for (n, &(len, terminated, data_seed)) in episodes.iter().enumerate() {
            if len >= config.capacity {
                prop_assert!(model.buffer.push(&marked_episode(len, n as u64, terminated, data_seed)).is_err());
                continue;
            }
            let id = model.push(marked_episode(len, id_marker(&model), terminated, data_seed));
            prop_assert!(model.buffer.rows_used() <= config.capacity);
            prop_assert_eq!(model.buffer.rows_used(), model.buffer.len() + model.buffer.episode_count());
            prop_assert!(model.buffer.episode_ids().contains(&id));
            model.buffer.sample_into(64, &mut rng, &reward, &mut batch).unwrap();
            prop_assert_eq!(batch.len(), 64);
            if let Err(message) = model.check(&batch, &reward) {
                return Err(TestCaseError::fail(message));
            }
        }
    }

    /// The stored episodes are exactly the newest ones that fit, each intact.
    #[test]
    fn eviction_keeps_the_newest_whole_episodes(capacity in 8usize..60, episodes in episodes()) {
        let config = HerConfig { capacity, ..HerConfig::default() };
        let mut model = Modelled::new(MARKED, config);
        for &(len, terminated, data_seed) in episodes.iter().filter(|e| e.0 < capacity) {
            model.push(marked_episode(len, id_marker(&model), terminated, data_seed));
        }
        let ids = model.buffer.episode_ids();
        let newest = model.buffer.next_episode_id();
        // Walking back from the newest, episodes are kept while their rows fit.
        let mut rows = 0;
        let mut oldest_kept = newest;
        for id in (0..newest).rev() {
            rows += model.pushed[&id].len() + 1;
            if rows > capacity { break; }
            oldest_kept = id;
        }
        prop_assert_eq!(ids.clone(), oldest_kept..newest);
        for id in 0..newest {
            let stored = model.buffer.episode(id);
            prop_assert_eq!(stored.as_ref(), ids.contains(&id).then(|| &model.pushed[&id]));
        }
    }

    /// BitFlip episodes of random actions, sampled with the env's own reward.
    #[test]
    fn bit_flip_episodes(bits in 1usize..12, count in 1usize..30, seed in any::<u64>(), k in 1u32..6) {
        let spec = BitFlip::new(bits).unwrap().spec().clone();
        let config = HerConfig { capacity: 4 * (bits + 1) + 3, k, ..HerConfig::default() };
        let mut model = Modelled::new(Shapes::of_spec(&spec), config);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for n in 0..count {
            model.push(bit_flip_episode(bits, seed.wrapping_add(n as u64)));
            let batch = model.buffer.sample(32, &mut rng, &spec.reward).unwrap();
            if let Err(message) = model.check(&batch, &spec.reward) {
                return Err(TestCaseError::fail(message));
            }
        }
    }

    /// The relabelled fraction is within 2 % of k / (k + 1).
    #[test]
    fn relabelled_fraction_is_k_over_k_plus_one(
        k in prop_oneof![Just(4u32), Just(1u32), Just(2u32), 3u32..10],
        seed in any::<u64>(),
    ) {
        let config = HerConfig { capacity: 500, k, ..HerConfig::default() };
        let mut model = Modelled::new(MARKED, config);
        for n in 0..30 {
            model.push(marked_episode(1 + n % 15, n as u64, false, n as u64));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut batch = Batch::new();
        let (mut relabelled, mut total) = (0usize, 0usize);
        for _ in 0..80 {
            model.buffer.sample_into(256, &mut rng, &marked_reward(), &mut batch).unwrap();
            relabelled += batch.goal_sources().iter().filter(|s| s.is_some()).count();
            total += batch.len();
        }
        let fraction = relabelled as f64 / total as f64;
        let expected = 1.0 - 1.0 / (f64::from(k) + 1.0);
        prop_assert!((fraction - expected).abs() < 0.02, "k {}: fraction {} expected {}", k, fraction, expected);
    }
}

/// The marker of the next pushed episode: its id, so a state names its episode.
fn id_marker(model: &Modelled) -> u64 {
    model.buffer.next_episode_id()
}

#[test]
fn the_same_rng_state_gives_the_same_batch() {
    let mut model = Modelled::new(MARKED, HerConfig { capacity: 100, ..HerConfig::default() });
    for n in 0..20 {
        model.push(marked_episode(1 + n % 9, n as u64, n % 3 == 0, n as u64));
    }
    let reward = marked_reward();
    let a = model.buffer.sample(256, &mut ChaCha8Rng::seed_from_u64(5), &reward).unwrap();
    let b = model.buffer.sample(256, &mut ChaCha8Rng::seed_from_u64(5), &reward).unwrap();
    let c = model.buffer.sample(256, &mut ChaCha8Rng::seed_from_u64(6), &reward).unwrap();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn terminal_rules() {
    // One terminated episode of 3 transitions whose desired goals are never reached, and k large so both kinds of
    // rows appear.
    let mut episode = marked_episode(3, 0, true, 0);
    for t in 0..=3 {
        episode.desired_goals[2 * t..2 * t + 2].copy_from_slice(&[0.0, 500.0]);
    }
    for terminal_on_success in [true, false] {
        let config = HerConfig { capacity: 10, k: 1, terminal_on_success, ..HerConfig::default() };
        let mut model = Modelled::new(MARKED, config);
        model.push(episode.clone());
        let batch = model.buffer.sample(2000, &mut ChaCha8Rng::seed_from_u64(1), &marked_reward()).unwrap();
        model.check(&batch, &marked_reward()).unwrap();
        let rows = |f: &dyn Fn(usize) -> bool| (0..batch.len()).filter(|&i| f(i)).collect::<Vec<_>>();
        // Original goal, last transition of a terminated episode: terminal although the reward is -1.
        let last_original = rows(&|i| batch.steps()[i] == 2 && batch.goal_sources()[i].is_none());
        assert!(!last_original.is_empty());
        assert!(last_original.iter().all(|&i| batch.dones()[i] && batch.rewards()[i] == -1.0));
        // Relabelled with the next state's goal: reward 0, terminal only under terminal_on_success.
        let reached = rows(&|i| batch.goal_sources()[i] == Some(batch.steps()[i] + 1));
        assert!(!reached.is_empty());
        assert!(reached.iter().all(|&i| batch.rewards()[i] == 0.0 && batch.dones()[i] == terminal_on_success));
        // Relabelled with a later state's goal and not the last original transition: never terminal.
        let missed = rows(&|i| batch.goal_sources()[i].is_some_and(|s| s > batch.steps()[i] + 1));
        assert!(!missed.is_empty());
        assert!(missed.iter().all(|&i| !batch.dones()[i] && batch.rewards()[i] == -1.0));
    }
    // A time limit (not terminated) is never terminal.
    let mut truncated = episode.clone();
    truncated.terminated = false;
    let mut model =
        Modelled::new(MARKED, HerConfig { capacity: 10, strategy: GoalStrategy::None, ..HerConfig::default() });
    model.push(truncated);
    let batch = model.buffer.sample(200, &mut ChaCha8Rng::seed_from_u64(1), &marked_reward()).unwrap();
    assert!(batch.dones().iter().all(|d| !d));
}

#[test]
fn nested_prefixes_of_an_abstract_demonstration() {
    // An AD episode with switches at steps 4 and 9 stores three nested prefixes, each with its own desired goal.
    let whole = marked_episode(15, 0, false, 3);
    let mut model = Modelled::new(MARKED, HerConfig { capacity: 64, ..HerConfig::default() });
    for len in [4, 9, 15] {
        model.push(whole.prefix(len));
    }
    assert_eq!((model.buffer.len(), model.buffer.rows_used()), (28, 31));
    let batch = model.buffer.sample(512, &mut ChaCha8Rng::seed_from_u64(2), &marked_reward()).unwrap();
    model.check(&batch, &marked_reward()).unwrap();
    for id in 0..3 {
        assert!(batch.episode_ids().contains(&id));
    }
}

#[test]
fn sampling_into_a_grown_batch_does_not_reallocate() {
    let mut model = Modelled::new(MARKED, HerConfig { capacity: 200, ..HerConfig::default() });
    for n in 0..10 {
        model.push(marked_episode(12, n, false, n));
    }
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut batch = Batch::new();
    model.buffer.sample_into(256, &mut rng, &marked_reward(), &mut batch).unwrap();
    let fingerprint = batch.allocation_fingerprint();
    for _ in 0..50 {
        model.buffer.sample_into(256, &mut rng, &marked_reward(), &mut batch).unwrap();
        assert_eq!(batch.allocation_fingerprint(), fingerprint);
    }
}

#[test]
fn a_buffer_of_other_shapes_refuses_the_episode_and_stays_unchanged() {
    let mut buffer =
        ReplayBuffer::new(Shapes::new(3, 2, 1), HerConfig { capacity: 50, ..HerConfig::default() }).unwrap();
    let message = buffer.push(&marked_episode(3, 0, false, 0)).unwrap_err().to_string();
    assert_eq!(
        message,
        "episode has shapes (observation 3, goal 2, action 2), the buffer stores (observation 3, goal 2, action 1)"
    );
    assert!(buffer.is_empty());
    assert_eq!(buffer.next_episode_id(), 0);
}
