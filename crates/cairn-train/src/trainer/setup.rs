//! What a run is made of before its configuration: a task and the agent that learns it ([`Setup`]), and the
//! learner that agent makes for the task's env.

use std::path::Path;

use cairn_agents::Learner;
use cairn_demo::Task;
use cairn_env::EnvSpec;

use super::Trainer;
use crate::agent::{Actions, Agent, LearnerInputs};
use crate::{TrainConfig, TrainError};

/// The learner of a run of `agent`, seeded from the run's seed, checked against the env's actions.
pub(super) fn make_learner(
    config: &TrainConfig,
    agent: &Agent,
    spec: &EnvSpec,
) -> Result<Box<dyn Learner>, TrainError> {
    let device = cairn_agents::device(&config.learner.backend)?;
    let seed = config.run.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0x5EED;
    let actions = Actions::of(&spec.action_space);
    if actions != agent.actions() {
        return Err(TrainError::ActionsMismatch {
            algo: agent.algo().to_string(),
            learns: agent.actions(),
            task: config.run.task.clone(),
            actions: spec.action_space.to_string(),
        });
    }
    let inputs = LearnerInputs { spec, shapes: crate::agent::shapes_of(spec), seed, device: &device };
    agent.learner(&config.agent_table(), &inputs)
}

/// The discount an n-step replay (`her.n_step > 1`) sums its rewards with: the learner's `gamma`, so the summed
/// rewards and the learner's `gamma^m` bootstrap agree; `None` for a learner that reports none, which may only train
/// on one-step rows.
///
/// # Errors
/// [`TrainError::OutOfRange`] for `her.n_step > 1` with a learner that reports no discount.
pub(super) fn n_step_discount(config: &TrainConfig, learner: &dyn Learner) -> Result<Option<f32>, TrainError> {
    let discount = learner.discount();
    if discount.is_none() && config.her.n_step > 1 {
        return Err(TrainError::OutOfRange {
            key: "her.n_step".into(),
            value: config.her.n_step.to_string(),
            allowed: "1 for a learner that reports no discount (`Learner::discount`), which n-step rewards need".into(),
        });
    }
    Ok(discount)
}

/// What a run is made of besides its task (`agent: None`: the shipped agent of `run.algo`), and whether a resume
/// may fall back to an older checkpoint.
#[derive(Clone, Default)]
pub(crate) struct Parts {
    pub(crate) agent: Option<Agent>,
    pub(crate) fallback: cairn_run_dir::Fallback,
}

/// A task and the agent that learns it, before a run is made or opened: [`Trainer::setup`]. The shorthands
/// [`Trainer::create`], [`Trainer::resume`], [`Trainer::open`] and [`Trainer::open_policy`] take the shipped
/// agent that the run's `run.algo` names.
#[derive(Clone)]
pub struct Setup {
    task: Task,
    agent: Agent,
    fallback: cairn_run_dir::Fallback,
}

impl std::fmt::Debug for Setup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Setup").field("task", &self.task.name()).field("agent", &self.agent).finish()
    }
}

impl Setup {
    pub(super) fn new(task: Task, agent: Agent) -> Self {
        Self { task, agent, fallback: cairn_run_dir::Fallback::Refuse }
    }

    /// Whether [`resume`](Self::resume) falls back to an older checkpoint when the latest is damaged or its
    /// pointer lost (as [`Trainer::resume_falling_back`]); refused by default.
    #[must_use]
    pub fn fallback(mut self, fallback: cairn_run_dir::Fallback) -> Self {
        self.fallback = fallback;
        self
    }

    fn parts(&self) -> Parts {
        Parts { agent: Some(self.agent.clone()), fallback: self.fallback }
    }

    /// Sets up a new run in `out/<run name>/`, as [`Trainer::create`], with this setup's agent (the
    /// configuration's `run.algo` must name it: [`resolve_for`](crate::resolve_for) makes such a configuration).
    ///
    /// # Errors
    /// As [`Trainer::create`].
    pub fn create(self, config: TrainConfig, out: &Path) -> Result<Trainer, TrainError> {
        let parts = self.parts();
        Trainer::create_with(self.task, parts, config, out)
    }

    /// Continues the run in `dir`, as [`Trainer::resume`], with this setup's agent.
    ///
    /// # Errors
    /// As [`Trainer::resume`].
    pub fn resume(self, dir: &Path) -> Result<Trainer, TrainError> {
        let parts = self.parts();
        Trainer::resume_with(self.task, parts, dir)
    }

    /// Loads the run in `dir` without writing anything, as [`Trainer::open`], with this setup's agent.
    ///
    /// # Errors
    /// As [`Trainer::open`].
    pub fn open(self, dir: &Path) -> Result<Trainer, TrainError> {
        let parts = self.parts();
        Trainer::load(self.task, parts, dir, true)
    }

    /// Loads the policy of the run in `dir`, as [`Trainer::open_policy`], with this setup's agent.
    ///
    /// # Errors
    /// As [`Trainer::open_policy`].
    pub fn open_policy(self, dir: &Path) -> Result<Trainer, TrainError> {
        let parts = self.parts();
        Trainer::open_policy_with(self.task, parts, dir)
    }
}
