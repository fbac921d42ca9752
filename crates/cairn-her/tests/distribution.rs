//! The distribution that sampling-time relabelling gives, checked by counting many samples: transitions uniform over
//! all stored ones; per sampled transition `t`, the original goal with probability `1 / (k + 1)`, else a state index
//! uniform over the strategy's range (`t+1 ..= T` for future).

mod common;

use std::collections::HashMap;

use cairn_her::{Batch, GoalStrategy, HerConfig};
use common::{MARKED, Modelled, marked_episode, marked_reward};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const SAMPLES: usize = 200_000;

/// Counts of (episode id, t, goal source) over `SAMPLES` sampled rows.
fn counts(model: &Modelled) -> HashMap<(u64, u32, Option<u32>), usize> {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mut batch = Batch::new();
    let mut counts = HashMap::new();
    for _ in 0..SAMPLES / 1000 {
        model.buffer.sample_into(1000, &mut rng, &marked_reward(), &mut batch).unwrap();
        for i in 0..batch.len() {
            *counts.entry((batch.episode_ids()[i], batch.steps()[i], batch.goal_sources()[i])).or_insert(0) += 1;
        }
    }
    counts
}

/// Asserts `observed` is within 5 standard deviations of a binomial(`trials`, `p`).
fn assert_binomial(what: &str, observed: usize, trials: usize, p: f64) {
    let mean = trials as f64 * p;
    let sd = (trials as f64 * p * (1.0 - p)).sqrt().max(1.0);
    assert!((observed as f64 - mean).abs() < 5.0 * sd, "{what}: observed {observed}, expected {mean:.1} +- {sd:.1}");
}

fn model(strategy: GoalStrategy, k: u32, lengths: &[usize]) -> Modelled {
    let mut model = Modelled::new(MARKED, HerConfig { capacity: 200, strategy, k, ..HerConfig::default() });
    for (n, &len) in lengths.iter().enumerate() {
        model.push(marked_episode(len, n as u64, false, n as u64));
    }
    model
}

/// Checks the joint distribution of (transition, goal source) for `strategy`, where `range(t, T)` is the strategy's
/// set of source states.
fn check_distribution(strategy: GoalStrategy, k: u32, range: impl Fn(u32, u32) -> Vec<u32>) {
    let lengths = [1, 2, 5, 9];
    let model = model(strategy, k, &lengths);
    let counts = counts(&model);
    let transitions: usize = lengths.iter().sum();
    let keep = 1.0 / (f64::from(k) + 1.0);
    let mut seen = 0;
    for (id, &len) in lengths.iter().enumerate() {
        let len = len as u32;
        for t in 0..len {
            let per_transition = 1.0 / transitions as f64;
            let total: usize = counts.iter().filter(|(key, _)| key.0 == id as u64 && key.1 == t).map(|(_, c)| c).sum();
            assert_binomial(&format!("episode {id} t {t}"), total, SAMPLES, per_transition);
            let original = counts.get(&(id as u64, t, None)).copied().unwrap_or(0);
            assert_binomial(&format!("episode {id} t {t} original"), original, SAMPLES, per_transition * keep);
            let sources = range(t, len);
            for &s in &sources {
                let got = counts.get(&(id as u64, t, Some(s))).copied().unwrap_or(0);
                let p = per_transition * (1.0 - keep) / sources.len() as f64;
                assert_binomial(&format!("episode {id} t {t} source {s}"), got, SAMPLES, p);
                seen += got;
            }
            seen += original;
        }
    }
    assert_eq!(seen, SAMPLES, "every sample has an allowed (transition, source)");
}

#[test]
fn future_is_uniform_over_later_states() {
    check_distribution(GoalStrategy::Future, 4, |t, len| (t + 1..=len).collect());
}

#[test]
fn future_with_another_k() {
    check_distribution(GoalStrategy::Future, 2, |t, len| (t + 1..=len).collect());
}

#[test]
fn final_is_the_last_state() {
    check_distribution(GoalStrategy::Final, 4, |_, len| vec![len]);
}

#[test]
fn episode_is_uniform_over_the_episode() {
    check_distribution(GoalStrategy::Episode, 3, |_, len| (1..=len).collect());
}

#[test]
fn none_keeps_every_goal() {
    let model = model(GoalStrategy::None, 4, &[3, 4]);
    assert!(counts(&model).keys().all(|key| key.2.is_none()));
}
