//! Exploration strategies of Cairn, and adaptive exploration (AE): exploration that shrinks per subtask as that
//! subtask is learnt.
//!
//! A long-horizon task is split into subtasks `k = 0..K` (the subgoals of an abstract demonstration; a task without
//! a decomposition has one). The agent must keep exploring the subtasks it has not learnt, while exploration noise
//! on the ones it has learnt only spoils the demonstrations of the later ones. AE therefore keeps, per subtask, a
//! success estimate `s_k` and scales the strategy's parameters by `1 - s_k`.
//!
//! # Strategies
//! [`Strategy`] picks one; [`ExplorationConfig`] holds its parameters, with the defaults of the paper's public code.
//! - **Gaussian** (continuous): the policy action plus `N(0, sigma_k)` on each entry, clipped to the action box.
//! - **Epsilon-Gaussian** (continuous, the reference's DDPG): with probability `eps_k` a uniformly random action in
//!   the box, else the Gaussian one above. Defaults `eps = 0.2`, `sigma = 0.05`.
//! - **Epsilon-greedy** (discrete, the reference's DQN): with probability `eps` a uniformly random action, else the
//!   greedy one; `eps = 0.05 + 0.95 exp(-steps / 5e5)` with `steps` the environment steps so far.
//! - **Policy std** (stochastic policies, the reference's SAC): the behaviour policy's std is multiplied by a factor
//!   that this crate returns ([`Explorer::std_scale`]); learning uses the unscaled policy.
//!
//! `sigma` is in the units of the action box ([`cairn_env::ActionSpace::Box`]); the reference's is in units of the
//! normalised `[-1, 1]` action, which is the box of every Cairn task, so the defaults carry over unchanged.
//!
//! # Adaptive exploration
//! With [`ExplorationConfig::adaptive`] set, the [`Explorer`] holds an [`AdaptiveRecord`]: `s_k` starts at 0 and,
//! once per epoch, takes in the test success rate of subtask `k`: `s_k <- (1 - tau) s_k + tau success_k`, `tau = 0.3`.
//! Then `eps_k = eps (1 - s_k)` and `sigma_k = sigma (1 - s_k)` (Gaussian, epsilon-Gaussian),
//! `eps_k = 0.05 + 0.95 (1 - s_k)` in place of the time decay (epsilon-greedy) and the std factor is `1 - s_k`
//! (policy std). Without the record, the unscaled parameters (and the time decay) apply.
//!
//! Every call names the subtask of the current step; an index out of range is an error. Episodes that are not
//! demonstrated pursue the final goal and use the last index, `K - 1`: that choice is the caller's.
//!
//! Randomness comes only from the generator passed in, so a seeded generator gives the same actions every run.
//!
//! # Exploration as a value
//! The trainer drives any [`Exploration`] (behaviour actions, a std factor, its own logged parameters, an update
//! per epoch, its checkpointed state); [`Explorer`] is the shipped one, and a user's own trains through
//! `cairn_train::Agent::with_own_exploration(..)` (with a configuration table of its own).
//!
//! ```
//! use cairn_env::ActionSpace;
//! use cairn_explore::{ExplorationConfig, Strategy};
//! use rand::SeedableRng;
//!
//! // The reference's DDPG exploration (eps 0.2, sigma 0.05) with AE, for a task of 3 subtasks.
//! let mut explorer = ExplorationConfig::new(Strategy::EpsilonGaussian).with_adaptive(true).init(3)?;
//! let space = ActionSpace::uniform_box(4, -1.0, 1.0);
//! let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
//!
//! // During rollouts: perturb the actor's actions of a batch of two envs, pursuing subtasks 0 and 2.
//! let mut actions = [0.1, -0.2, 0.3, 0.0, /* second env */ 1.0, 1.0, -1.0, 0.5];
//! explorer.perturb_batch(&mut actions, &space, &[0, 2], &mut rng)?;
//! assert!(actions.iter().all(|a| (-1.0..=1.0).contains(a)));
//!
//! // After each epoch's test run: per-subtask success rates.
//! explorer.update(&[1.0, 0.5, 0.0])?;
//! let p = explorer.parameters(0, 0)?;
//! assert!((p.epsilon - 0.2 * 0.7).abs() < 1e-6 && (p.sigma - 0.05 * 0.7).abs() < 1e-6);
//!
//! // A subtask that is always solved is hardly explored any more.
//! for _ in 0..100 {
//!     explorer.update(&[1.0, 0.5, 0.0])?;
//! }
//! let p = explorer.parameters(0, 0)?;
//! assert!(p.epsilon < 1e-6 && p.sigma < 1e-6);
//!
//! // Bad input is an error naming the value, never a panic.
//! assert!(explorer.perturb_continuous(&mut [f32::NAN, 0.0, 0.0, 0.0], &space, 0, &mut rng).is_err());
//! assert_eq!(explorer.parameters(3, 0).unwrap_err().to_string(), "subtask index 3 is out of range: there are 3 subtasks (0..3)");
//! # Ok::<(), cairn_explore::ExploreError>(())
//! ```

#![warn(missing_docs)]

mod config;
mod error;
mod exploration;
mod explorer;
mod record;

pub use config::{DEFAULT_EPSILON, DEFAULT_SIGMA, DEFAULT_TAU, ExplorationConfig, Strategy};
pub use error::ExploreError;
pub use exploration::Exploration;
pub use explorer::{ExplorationParameters, Explorer};
pub use record::AdaptiveRecord;
