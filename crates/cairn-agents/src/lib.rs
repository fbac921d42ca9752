//! Goal-conditioned learners on burn: DDPG (with a critic ensemble), SAC (learned temperature) and double DQN.
//!
//! Every learner takes flat `f32` rows of (observation, goal), normalises them with running statistics, and acts on
//! a whole batch in one forward pass ([`Learner::act`]); it learns from [`TransitionBatch`]es sampled by a replay
//! buffer ([`Learner::update`]) and saves itself in burn's own burnpack format plus a JSON header
//! ([`Learner::save`], [`Learner::load`]).
//!
//! DDPG and SAC are one type, [`ActorCritic`], over two policies: the critic ensemble, its targets, the
//! normalisers, the bootstrapped target (clipped to `[-1 / (1 - gamma), 0]`) and the update plumbing are shared;
//! only the actor, its loss and SAC's temperature differ. Targets and acting run off the autodiff graph.
//!
//! burn 0.22 has no backend type parameter: the backend is a run-time [`burn::tensor::Device`]. The default is
//! burn-flex, the pure-Rust CPU backend, compiled with its AVX-512 kernels; with the `ndarray` feature,
//! `Device::ndarray()` works too.
//!
//! ```
//! use burn::tensor::Device;
//! use cairn_agents::{ActMode, AgentShapes, Ddpg, DdpgConfig, Learner, TransitionBatch};
//!
//! let shapes = AgentShapes { observation_dim: 2, goal_dim: 2, action_dim: 2 };
//! let mut config = DdpgConfig::default();
//! config.learner.hidden = vec![16, 16];
//! let mut ddpg = Ddpg::new(shapes, config, 7, &Device::flex()).unwrap();
//! let actions = ddpg.act(&[0.1, 0.2, 0.3, 0.4], &[1.0, 1.0, 0.0, 0.0], ActMode::Deterministic).unwrap();
//! assert_eq!(actions.len(), 4);
//! let batch = TransitionBatch {
//!     len: 1,
//!     observations: &[0.1, 0.2],
//!     goals: &[1.0, 1.0],
//!     actions: &[0.5, -0.5],
//!     rewards: &[-1.0],
//!     next_observations: &[0.15, 0.15],
//!     next_goals: &[1.0, 1.0],
//!     dones: &[false],
//!     demonstrations: 0,
//!     return_steps: &[], // one-step targets
//! };
//! let stats = ddpg.update(&batch).unwrap();
//! assert!(stats.critic_loss.is_finite());
//! assert!(ddpg.act(&[f32::NAN, 0.0], &[0.0, 0.0], ActMode::Deterministic).is_err());
//! ```

#![warn(missing_docs)]

mod actor_critic;
pub mod bench;
mod checkpoint;
mod cloning;
mod config;
mod critic;
mod denormals;
mod dense;
mod dqn;
mod error;
mod fused;
mod inputs;
mod learner;
mod mlp;
mod normalizer;
pub mod optim;
mod passes;
mod policy;
mod polyak;

pub use actor_critic::{ActorCritic, Ddpg, Sac};
pub use config::{ActorValue, CloningConfig, DdpgConfig, DqnConfig, LearnerConfig, SacConfig};
pub use critic::Critics;
pub use denormals::{FloatMode, FlushGuard, flush_denormals, flush_denormals_scoped};
pub use dqn::Dqn;
pub use error::AgentError;
pub use inputs::{AgentShapes, TransitionBatch};
pub use learner::{ActMode, Learner, UpdateStats};
pub use mlp::{Mlp, MlpConfig, orthogonal};
pub use normalizer::Normalizer;
pub use policy::{DeterministicPolicy, GaussianPolicy, Temperature, squashed_gaussian};
pub use polyak::polyak_update;

/// The CPU device of a backend name: `flex` (the default), or `ndarray` (with the `ndarray` feature).
///
/// # Errors
/// [`AgentError::Config`] for another name, or `ndarray` without the feature.
pub fn device(backend: &str) -> Result<burn::tensor::Device, AgentError> {
    match backend {
        "flex" => Ok(burn::tensor::Device::flex()),
        #[cfg(feature = "ndarray")]
        "ndarray" => Ok(burn::tensor::Device::ndarray()),
        other => Err(AgentError::Config {
            key: "backend".into(),
            value: other.into(),
            allowed: if cfg!(feature = "ndarray") {
                "flex or ndarray"
            } else {
                "flex (ndarray needs the `ndarray` feature)"
            }
            .into(),
        }),
    }
}

/// The device the tests and benchmarks use: `$CAIRN_BACKEND` (`flex` when unset), see [`device`].
///
/// # Errors
/// As [`device`].
pub fn device_from_env() -> Result<burn::tensor::Device, AgentError> {
    device(&std::env::var("CAIRN_BACKEND").unwrap_or_else(|_| "flex".into()))
}

/// Limits burn-flex (and everything else using rayon's global pool) to one thread, once per process, and flushes
/// subnormal floats to zero on the calling thread and that pool's thread ([`flush_denormals`]).
///
/// On a 2-core machine, burn-flex's hand-off of every large matrix product to rayon costs more than it gains
/// (`docs/performance.md`: 14 % of samples in the scheduler); runs are single-threaded and a second run uses the
/// other core. Call before the first tensor operation; later calls, or a pool already set up, change only the
/// calling thread's float mode.
pub fn single_threaded() {
    set_threads(std::num::NonZeroUsize::MIN);
}

/// Gives burn-flex (and everything else using rayon's global pool) `threads` threads, once per process, and flushes
/// subnormal floats to zero on the calling thread and every pool thread ([`flush_denormals`]).
///
/// [`single_threaded`] is `set_threads(1)`, the default of every run. More threads pay only for one process alone
/// on a machine with cores to spare (`docs/performance.md`). Call before the first tensor operation; later calls,
/// or a pool already set up, change only the calling thread's float mode.
pub fn set_threads(threads: std::num::NonZeroUsize) {
    flush_denormals();
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.get())
        .spawn_handler(|thread| {
            std::thread::Builder::new().name("cairn-rayon".into()).spawn(move || {
                flush_denormals();
                thread.run();
            })?;
            Ok(())
        })
        .build_global();
}

/// Helpers shared by the unit tests of this crate.
#[cfg(test)]
pub(crate) mod test_support {
    use burn::module::{Module, ModuleVisitor, Param};
    use burn::tensor::Tensor;

    /// Every float parameter of `module`, flattened in visiting order.
    pub fn weights<M: Module>(module: &M) -> Vec<f32> {
        struct All(Vec<f32>);
        impl ModuleVisitor for All {
            fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
                self.0.extend(p.val().into_data().try_to_vec::<f32>().unwrap());
            }
        }
        let mut all = All(Vec::new());
        module.visit(&mut all);
        all.0
    }
}
