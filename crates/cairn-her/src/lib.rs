//! Hindsight experience replay (HER) for Cairn: whole episodes in flat preallocated arrays, goal relabelling at
//! sampling time, allocation-free batch sampling, exact save and load.
//!
//! HER (Andrychowicz et al. 2017) is a replay buffer, not an algorithm: it stores goal-conditioned episodes and, when
//! a learner asks for a batch, replaces the goal of most sampled transitions by a goal the same episode achieved
//! later, recomputing the reward with the task's pure reward function ([`cairn_env::RewardFunction`]). A failed
//! episode thus teaches how to reach the places it did reach. The crate knows nothing of any env or of burn: it takes
//! [`cairn_env::Episode`]s and a reward function.
//!
//! # Relabelling at sampling time, not at storage time
//! The reference implementation relabels when it *stores* an episode: it writes each transition once with its own
//! goal and `k = 4` more times with goals achieved later, and samples uniformly among the copies. This crate stores
//! each transition once and relabels when it *samples*. A sampled transition `t` of an episode of `T` transitions
//! (states `s_0 ..= s_T`) gets, independently of every other draw:
//! - with probability `1 / (k + 1)` its original goal;
//! - else (probability `k / (k + 1)`, 0.8 for `k = 4`) the achieved goal of state `s_j`, with `j` uniform in
//!   `t+1 ..= T` for [`GoalStrategy::Future`] (the default), `j = T` for [`GoalStrategy::Final`], `j` uniform in
//!   `1 ..= T` for [`GoalStrategy::Episode`]; [`GoalStrategy::None`] never relabels.
//!
//! Per sampled transition this is the distribution the reference's copies give, but a transition meets a fresh
//! future goal each time it is sampled instead of the same 4, and the buffer needs a fifth of the memory for the same
//! experience. So the reference's 1e6-transition buffer holds 200 000 distinct transitions, and the default
//! [`HerConfig::capacity`] of 204 000 state rows keeps the same window (200 000 transitions of 50-step episodes).
//!
//! # What a sampled row holds
//! For a transition `t` (states `s_t -> s_{t+1}`) with goal `g` and next goal `g'`:
//! - original goal: `g` = desired goal of `s_t`, `g'` = desired goal of `s_{t+1}` (subgoals whose entries follow the
//!   scene change from state to state); relabelled: `g = g'` = the chosen achieved goal;
//! - `reward = f(achieved goal of s_{t+1}, g')`, by the reward function passed to
//!   [`ReplayBuffer::sample_into`], so for an original goal it equals the reward the env returned;
//! - `done` (bootstrapping stops) when [`HerConfig::terminal_on_success`] is set (the default, the reference's
//!   choice) and the reward is 0, or when the row keeps its original goal, is its episode's last transition and the
//!   episode `terminated`. A time limit is never terminal.
//!
//! With [`HerConfig::n_step`] `n > 1` a row sums the next `m <= n` transitions of its episode: `reward = r_t + gamma
//! r_{t+1} + ... + gamma^(m-1) r_{t+m-1}`, each `r` by the rule above for the row's goal (the relabelled goal, or each
//! state's own desired goal), `gamma` the buffer's [`ReplayBuffer::discount`]; it stops early at the episode's last
//! transition or a `done` step, and its next state, next goal and `done` are those of `s_{t+m}`
//! ([`Batch::return_steps`] holds `m`; the learner bootstraps with `gamma^m`). Its first step alone is the one-step row.
//!
//! # Memory layout
//! One ring of [`HerConfig::capacity`] state rows, allocated once in [`ReplayBuffer::new`]. An episode of `T`
//! transitions occupies `T + 1` consecutive rows (wrapping at the end of the ring), one per state; the row of `s_t`
//! holds
//! - its observation, achieved goal and desired goal, and the action of transition `t` (zeros in the last state):
//!   `W = observation + 2 x goal + action` `f32`s, row after row in one array, so a transition and its next state are
//!   adjacent in memory;
//! - 24 bytes of bookkeeping in a second array: episode id `u64`, step `t` `u32`, episode length `T` `u32`, the
//!   subtask of transition `t` `u16`, the episode's terminated flag, 5 bytes of padding.
//!
//! So a buffer holds exactly `capacity x (4 W + 24)` bytes ([`ReplayBuffer::memory_bytes`]), whatever it stores.
//! For ChestPush (observation 44, goal 7, action 3: W = 61, 268 bytes a row) and 1e6 rows: **268 000 000 bytes,
//! 255.6 MiB** (the default 204 000 rows: 52.1 MiB). Capacity bounds transitions: each episode's last state takes a row without a
//! transition, so a full buffer of 50-step episodes holds 50/51 of its capacity as transitions (980 392 of 1e6).
//! When a new episode needs rows, the oldest episodes are dropped whole. Episodes of any length `1 ..= capacity - 1`
//! mix freely (DoorKey ends early; abstract demonstrations store nested prefixes).
//!
//! Transitions are sampled uniformly over all stored ones: a uniform stored row, drawn again when it is an episode's
//! last state.
//!
//! # Random numbers: rand 0.9, re-exported
//! Sampling ([`ReplayBuffer::sample_into`], [`ReplayBuffer::sample`]) takes an RNG implementing the `Rng` trait of
//! **rand 0.9** (rand_core 0.9). An RNG of another rand major version does not implement it: with rand 0.10 the
//! compiler reports an unmet `DerefMut` bound (rand_core 0.9's `RngCore` impl for pointers is the only one it finds).
//! The crate therefore re-exports the versions it uses, [`rand`] (0.9) and [`rand_chacha`] (0.9), so you need not
//! depend on them yourself, nor match their versions:
//!
//! ```
//! use cairn_her::rand::{Rng, SeedableRng};
//! use cairn_her::rand_chacha::ChaCha8Rng;
//!
//! let mut rng = ChaCha8Rng::seed_from_u64(7); // the RNG the rest of Cairn uses; any rand 0.9 RNG works
//! let coin: bool = rng.random();
//! # let _ = coin;
//! ```
//!
//! Keeping rand 0.10 for the rest of your code is fine: only the RNG handed to cairn-her has to come from the
//! re-export (or from a dependency renamed in your manifest, `rand09 = { package = "rand", version = "0.9" }`).
//! The re-exports change version only with a new major version of cairn-her.
//!
//! # Example
//! ```
//! use cairn_env::{Episode, GoalEnv, RewardFunction, envs::BitFlip};
//! use cairn_her::rand::{Rng, SeedableRng};
//! use cairn_her::rand_chacha::ChaCha8Rng;
//! use cairn_her::{Batch, HerConfig, ReplayBuffer, Shapes};
//!
//! let mut env = BitFlip::new(8)?;
//! let spec = env.spec().clone();
//! let config = HerConfig { capacity: 10_000, ..HerConfig::default() };
//! let mut buffer = ReplayBuffer::new(Shapes::of_spec(&spec), config)?;
//! let mut rng = ChaCha8Rng::seed_from_u64(0);
//! for seed in 0..50 {
//!     let first = env.reset(seed);
//!     let mut episode = Episode::start_for(&spec, &first);
//!     loop {
//!         let action = [rng.random_range(0..8) as f32];
//!         let step = env.step(&action)?;
//!         episode.push(&action, 0, &step.observation)?;
//!         if step.terminated || step.truncated {
//!             episode.terminated = step.terminated;
//!             break;
//!         }
//!     }
//!     buffer.push(&episode)?;
//! }
//! assert_eq!(buffer.len(), 50 * 8);
//!
//! let mut batch = Batch::new();
//! buffer.sample_into(256, &mut rng, &spec.reward, &mut batch)?; // reuse `batch`: no allocation from now on
//! for i in 0..batch.len() {
//!     // Rewards are recomputed on the next achieved goal against the (maybe relabelled) goal.
//!     assert_eq!(batch.rewards()[i], spec.reward.reward(batch.next_achieved_goal(i), batch.next_goal(i)));
//! }
//! assert!((batch.relabelled_fraction() - 0.8).abs() < 0.1);
//! // A relabelled goal was achieved in the same episode, so some rewards are 0 where the env gave almost none.
//! assert!(batch.rewards().contains(&0.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Saving and loading
//! [`ReplayBuffer::save`] writes the whole buffer (contents, insertion order, ids, configuration) to a compact binary
//! file with checksums, atomically; [`ReplayBuffer::load`] reads it back so that sampling with the same RNG state
//! gives identical batches. The format is described in [`persist`].

#![warn(missing_docs)]

mod batch;
pub mod bench;
mod buffer;
mod config;
mod error;
mod fnv;
pub mod persist;
mod sample;
mod shapes;

/// The rand (0.9) whose `Rng` the sampling methods take; see [the crate docs](crate#random-numbers-rand-09-re-exported).
pub use rand;
/// The rand_chacha (0.9) of [`bench::SamplingBench::rng`], a seedable rand 0.9 RNG for the sampling methods.
pub use rand_chacha;

pub use batch::Batch;
pub use buffer::ReplayBuffer;
pub use config::{GoalStrategy, HerConfig, MAX_CAPACITY};
pub use error::HerError;
pub use fnv::Fnv1a64;
pub use persist::{FORMAT_VERSION, MAGIC};
pub use shapes::{MAX_DIM, Shapes};
