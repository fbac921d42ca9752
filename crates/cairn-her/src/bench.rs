//! Sampling throughput on a full buffer of synthetic episodes, for `benches/sample.rs` and the `cairn bench` command.
//!
//! The CLI calls [`bench_sampling`] with [`BenchOptions::default`] (ChestPush shapes, a full 1e6-row buffer) and a
//! batch size, and prints [`SamplingTiming::per_batch`]:
//!
//! ```
//! use cairn_her::bench::{BenchOptions, bench_sampling};
//! // A small buffer so the example runs quickly; the CLI uses `BenchOptions::default()`.
//! let options = BenchOptions { capacity: 10_000, iterations: 20, ..BenchOptions::default() };
//! let timing = bench_sampling(&options, 256).unwrap();
//! println!("{} us per batch of {}", timing.per_batch.as_secs_f64() * 1e6, timing.batch_size);
//! assert_eq!(timing.iterations, 20);
//! ```

use std::hint::black_box;
use std::time::{Duration, Instant};

use cairn_env::{Episode, SparseReward};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{Batch, HerConfig, HerError, ReplayBuffer, Shapes};

/// The ChestPush shapes: observation 44, goal 7, action 3.
pub const CHEST_PUSH: Shapes = Shapes::new(44, 7, 3);

/// What to measure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchOptions {
    /// Vector widths. Default [`CHEST_PUSH`].
    pub shapes: Shapes,
    /// State rows of the buffer, filled completely before timing. Default 1 000 000, the reference's replay size.
    pub capacity: usize,
    /// Transitions per synthetic episode. Default 50, the manipulation tasks' episode length.
    pub episode_len: usize,
    /// Batches sampled while timing (after 10 % as many for warm-up). Default 1000.
    pub iterations: u32,
    /// Seed of the synthetic data and of sampling. Default 0.
    pub seed: u64,
    /// Rewards summed a row ([`HerConfig::n_step`]). Default 1, the paper's one-step rows.
    pub n_step: u32,
}

impl Default for BenchOptions {
    fn default() -> Self {
        Self { shapes: CHEST_PUSH, capacity: 1_000_000, episode_len: 50, iterations: 1000, seed: 0, n_step: 1 }
    }
}

/// The outcome of [`bench_sampling`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplingTiming {
    /// Rows per batch.
    pub batch_size: usize,
    /// Batches timed.
    pub iterations: u32,
    /// Mean wall time of one `sample_into`.
    pub per_batch: Duration,
    /// Wall time of filling the buffer.
    pub fill: Duration,
    /// Bytes the buffer holds.
    pub memory_bytes: usize,
}

/// A full buffer of synthetic episodes, a reusable batch, a seeded RNG and the ChestPush reward.
#[derive(Debug)]
pub struct SamplingBench {
    /// The filled buffer.
    pub buffer: ReplayBuffer,
    /// The batch sampled into.
    pub batch: Batch,
    /// The sampling RNG.
    pub rng: ChaCha8Rng,
    /// The sparse reward with ChestPush's threshold, 0.05.
    pub reward: SparseReward,
}

impl SamplingBench {
    /// Builds and fills a buffer as `options` say (default HER configuration apart from the capacity and `n_step`).
    ///
    /// # Errors
    /// Out-of-range options (as [`HerError::InvalidConfig`] or [`HerError::InvalidShape`]) or an allocation failure.
    pub fn new(options: &BenchOptions) -> Result<Self, HerError> {
        let config = HerConfig { capacity: options.capacity, n_step: options.n_step, ..HerConfig::default() };
        let mut buffer = ReplayBuffer::new(options.shapes, config)?;
        if options.episode_len == 0 || options.episode_len >= options.capacity {
            return Err(HerError::InvalidConfig {
                key: "episode_len",
                value: options.episode_len.to_string(),
                allowed: "1 ..= capacity - 1 transitions",
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
        let mut episode = synthetic_episode(options.shapes, options.episode_len);
        // Push until the first eviction: the buffer is then as full as episodes of this length can make it.
        loop {
            randomise(&mut episode, &mut rng);
            let before = buffer.len();
            buffer.push(&episode)?;
            if buffer.len() <= before {
                break;
            }
        }
        Ok(Self { buffer, batch: Batch::new(), rng, reward: SparseReward::new(0.05) })
    }

    /// Samples one batch of `batch_size` into the reusable batch.
    ///
    /// # Errors
    /// None in practice: the buffer is full.
    pub fn sample(&mut self, batch_size: usize) -> Result<(), HerError> {
        self.buffer.sample_into(batch_size, &mut self.rng, &self.reward, &mut self.batch)
    }
}

/// Fills a buffer as `options` say and times `options.iterations` batches of `batch_size`.
///
/// # Errors
/// As [`SamplingBench::new`].
pub fn bench_sampling(options: &BenchOptions, batch_size: usize) -> Result<SamplingTiming, HerError> {
    let start = Instant::now();
    let mut bench = SamplingBench::new(options)?;
    let fill = start.elapsed();
    for _ in 0..options.iterations.div_ceil(10) {
        bench.sample(batch_size)?;
    }
    let start = Instant::now();
    for _ in 0..options.iterations {
        bench.sample(batch_size)?;
        black_box(&bench.batch);
    }
    let per_batch = start.elapsed() / options.iterations.max(1);
    Ok(SamplingTiming {
        batch_size,
        iterations: options.iterations,
        per_batch,
        fill,
        memory_bytes: bench.buffer.memory_bytes(),
    })
}

fn synthetic_episode(shapes: Shapes, len: usize) -> Episode {
    let (o, g, a) = (shapes.observation_dim, shapes.goal_dim, shapes.action_dim);
    Episode {
        observation_dim: o,
        goal_dim: g,
        action_dim: a,
        observations: vec![0.0; (len + 1) * o],
        achieved_goals: vec![0.0; (len + 1) * g],
        desired_goals: vec![0.0; (len + 1) * g],
        actions: vec![0.0; len * a],
        subtasks: vec![0; len],
        terminated: false,
    }
}

/// Random observations and actions; achieved goals a random walk (so that near-future goals are sometimes reached);
/// one desired goal for the whole episode.
fn randomise(episode: &mut Episode, rng: &mut impl Rng) {
    for v in episode.observations.iter_mut().chain(&mut episode.actions) {
        *v = rng.random_range(-1.0..1.0);
    }
    let g = episode.goal_dim;
    let desired: Vec<f32> = (0..g).map(|_| rng.random_range(-0.5..0.5)).collect();
    let mut position: Vec<f32> = (0..g).map(|_| rng.random_range(-0.5..0.5)).collect();
    for (achieved, shown) in episode.achieved_goals.chunks_exact_mut(g).zip(episode.desired_goals.chunks_exact_mut(g)) {
        for p in &mut position {
            *p += rng.random_range(-0.02..0.02);
        }
        achieved.copy_from_slice(&position);
        shown.copy_from_slice(&desired);
    }
    let subtasks = episode.subtasks.len();
    for (t, s) in episode.subtasks.iter_mut().enumerate() {
        *s = (3 * t / subtasks.max(1)) as u16;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_bench_fills_and_samples() {
        let options = BenchOptions { capacity: 5_100, iterations: 5, ..BenchOptions::default() };
        let bench = SamplingBench::new(&options).unwrap();
        assert_eq!(bench.buffer.rows_used(), 5_100); // 100 episodes of 51 rows fill it exactly
        assert_eq!(bench.buffer.len(), 5_000);
        let timing = bench_sampling(&options, 128).unwrap();
        assert_eq!((timing.batch_size, timing.iterations), (128, 5));
        assert_eq!(timing.memory_bytes, 5_100 * CHEST_PUSH.row_bytes());
    }

    #[test]
    fn bad_episode_length_is_an_error() {
        let options = BenchOptions { capacity: 100, episode_len: 100, ..BenchOptions::default() };
        assert!(SamplingBench::new(&options).unwrap_err().to_string().contains("episode_len"));
    }
}
