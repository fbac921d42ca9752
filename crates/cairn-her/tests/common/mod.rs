//! Episode builders and a model check of sampled batches, shared by the integration tests.

// Each test file uses a different part of this module.
#![allow(dead_code)]

use std::collections::HashMap;

use cairn_env::{Episode, GoalEnv, GoalObservation, RewardFunction, SparseReward, envs::BitFlip};
use cairn_her::{Batch, GoalStrategy, HerConfig, ReplayBuffer, Shapes};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Shapes of the hand-built episodes: observation (marker, t, noise), goal (marker, t), action 2.
pub const MARKED: Shapes = Shapes::new(3, 2, 2);

/// The reward for marked episodes: success exactly when the goals are equal (entries differ by whole numbers).
pub fn marked_reward() -> SparseReward {
    SparseReward::new(0.5)
}

/// A hand-built episode of `len` transitions whose states carry `marker` and their index, so a state identifies
/// itself. About a third of the desired goals equal the achieved goal of their state (so original goals succeed
/// sometimes); the others are `(marker, 1000 + noise)`.
pub fn marked_episode(len: usize, marker: u64, terminated: bool, seed: u64) -> Episode {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let m = marker as f32;
    let mut state = |t: usize| {
        let achieved = vec![m, t as f32];
        let desired =
            if rng.random_bool(0.3) { achieved.clone() } else { vec![m, 1000.0 + rng.random_range(0.0..9.0)] };
        GoalObservation {
            observation: vec![m, t as f32, rng.random_range(-1.0..1.0)],
            achieved_goal: achieved,
            desired_goal: desired,
        }
    };
    let first = state(0);
    let states: Vec<GoalObservation> = (1..=len).map(&mut state).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let mut episode = Episode::start(3, 2, 2, &first);
    for (t, next) in states.iter().enumerate() {
        let action = [t as f32, rng.random_range(-1.0..1.0)];
        episode.push(&action, rng.random_range(0..4), next).unwrap();
    }
    episode.terminated = terminated;
    episode
}

/// A random-action BitFlip episode of `n` bits (`n` transitions, never terminated), subtask = bit flipped.
pub fn bit_flip_episode(n: usize, seed: u64) -> Episode {
    let mut env = BitFlip::new(n).unwrap();
    let spec = env.spec().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut episode = Episode::start_for(&spec, &env.reset(seed));
    loop {
        let bit = rng.random_range(0..n);
        let step = env.step(&[bit as f32]).unwrap();
        episode.push(&[bit as f32], bit as u16, &step.observation).unwrap();
        if step.terminated || step.truncated {
            episode.terminated = step.terminated;
            return episode;
        }
    }
}

/// A buffer plus every episode ever pushed, by id: the model that batches are checked against.
pub struct Modelled {
    pub buffer: ReplayBuffer,
    pub pushed: HashMap<u64, Episode>,
}

impl Modelled {
    pub fn new(shapes: Shapes, config: HerConfig) -> Self {
        Self { buffer: ReplayBuffer::new(shapes, config).unwrap(), pushed: HashMap::new() }
    }

    pub fn push(&mut self, episode: Episode) -> u64 {
        let id = self.buffer.push(&episode).unwrap();
        self.pushed.insert(id, episode);
        id
    }

    /// Checks every row of `batch` against the pushed episodes and the sampling rules; returns a description of the
    /// first violation.
    pub fn check(&self, batch: &Batch, reward: &impl RewardFunction) -> Result<(), String> {
        let config = self.buffer.config();
        let live = self.buffer.episode_ids();
        for i in 0..batch.len() {
            let id = batch.episode_ids()[i];
            if !live.contains(&id) {
                return Err(format!("row {i}: episode {id} is not stored (live {live:?})"));
            }
            let episode = &self.pushed[&id];
            let t = batch.steps()[i] as usize;
            let len = episode.len();
            if t >= len {
                return Err(format!("row {i}: step {t} is not a transition of episode {id} of {len}"));
            }
            let expect = |what: &str, got: &[f32], want: &[f32]| {
                if got == want {
                    Ok(())
                } else {
                    Err(format!("row {i} (episode {id}, t {t}): {what} {got:?}, expected {want:?}"))
                }
            };
            expect("observation", batch.observation(i), episode.observation(t))?;
            expect("next observation", batch.next_observation(i), episode.observation(t + 1))?;
            expect("next achieved goal", batch.next_achieved_goal(i), episode.achieved_goal(t + 1))?;
            expect("action", batch.action(i), episode.action(t))?;
            if batch.subtasks()[i] != episode.subtasks[t] {
                return Err(format!("row {i}: subtask {} expected {}", batch.subtasks()[i], episode.subtasks[t]));
            }
            let source = batch.goal_sources()[i].map(|s| s as usize);
            match source {
                None => {
                    expect("goal", batch.goal(i), episode.desired_goal(t))?;
                    expect("next goal", batch.next_goal(i), episode.desired_goal(t + 1))?;
                }
                Some(s) => {
                    let allowed = match config.strategy {
                        GoalStrategy::Future => t + 1..=len,
                        GoalStrategy::Final => len..=len,
                        GoalStrategy::Episode => 1..=len,
                        GoalStrategy::None => return Err(format!("row {i}: strategy none relabelled")),
                    };
                    if !allowed.contains(&s) {
                        return Err(format!("row {i}: goal source {s} outside {allowed:?} for t {t}"));
                    }
                    expect("relabelled goal", batch.goal(i), episode.achieved_goal(s))?;
                    expect("relabelled next goal", batch.next_goal(i), episode.achieved_goal(s))?;
                }
            }
            let want_reward = reward.reward(episode.achieved_goal(t + 1), batch.next_goal(i));
            if batch.rewards()[i] != want_reward {
                return Err(format!("row {i}: reward {} expected {want_reward}", batch.rewards()[i]));
            }
            let want_done = (config.terminal_on_success && want_reward == 0.0)
                || (source.is_none() && episode.terminated && t + 1 == len);
            if batch.dones()[i] != want_done {
                return Err(format!(
                    "row {i}: done {} expected {want_done} (source {source:?}, t {t})",
                    batch.dones()[i]
                ));
            }
        }
        Ok(())
    }
}
