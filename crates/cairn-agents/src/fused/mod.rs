//! The continuous learners' update off burn's autodiff graph (`ddpg.fused`, `sac.fused`: issue 42's cheaper
//! update): the losses, gradients and steps of the graph's update (`actor_critic.rs`, `critic.rs`, `policy/`),
//! term for term, on flat buffers through [`crate::dense`]. The networks, their optimisers and their checkpoints
//! are the graph's; only the passes between them differ, so the two agree to float rounding (`tests/fused.rs` runs
//! both side by side). SAC draws its noise from the learner's generator in the graph's order, so the two draw the
//! same numbers.

mod cloning;
mod ddpg;
mod sac;

use burn::optim::{GradientsParams, ModuleOptimizer};
use rand_chacha::ChaCha8Rng;

pub(crate) use cloning::Cloning;
pub(crate) use ddpg::DdpgActor;
pub(crate) use sac::SacActor;

use crate::cloning::CloningUpdate;
use crate::critic::{CriticCore, CriticUpdate, Critics};
use crate::dense::{Gradients, Net, Scratch, Trace};
use crate::inputs::{InputStage, discounts};
use crate::{ActorValue, AgentError, LearnerConfig, Mlp, TransitionBatch};

/// What a policy lends the fused update.
pub(crate) enum FusedPolicy<'a> {
    /// DDPG's actor and its target.
    Deterministic(DdpgActor<'a>),
    /// SAC's actor and temperature.
    Gaussian(SacActor<'a>),
}

impl FusedPolicy<'_> {
    /// The actor, read in place.
    fn actor(&self) -> Option<Net> {
        match self {
            Self::Deterministic(p) => Net::of(p.actor),
            Self::Gaussian(p) => Net::of(p.actor),
        }
    }

    /// Whether the actor is stepped at this update.
    fn due(&self) -> bool {
        match self {
            Self::Deterministic(p) => p.due,
            Self::Gaussian(p) => p.due,
        }
    }
}

/// What one fused update measured.
pub(crate) struct FusedUpdate {
    pub critic: CriticUpdate,
    /// The actor's loss, when it was stepped.
    pub actor_loss: Option<f32>,
    /// SAC's temperature loss, when the temperature was stepped.
    pub temperature_loss: Option<f32>,
    /// What the cloning term measured, when the actor was stepped on demonstration rows.
    pub cloning: Option<CloningUpdate>,
}

/// The buffers of the fused update, kept from update to update.
#[derive(Debug, Default)]
pub(crate) struct Workspace {
    state: Vec<f32>,
    state_action: Vec<f32>,
    next_state: Vec<f32>,
    policy_input: Vec<f32>,
    action: Vec<f32>,
    /// SAC: `alpha log pi` of the next state's action, subtracted from the bootstrapped value.
    penalty: Vec<f32>,
    target: Vec<f32>,
    values: Vec<f32>,
    output_grad: Vec<f32>,
    input_grad: Vec<f32>,
    action_grad: Vec<f32>,
    choice: Vec<usize>,
    cloning_grad: Vec<f32>,
    actor_trace: Trace,
    filter_trace: Trace,
    traces: Vec<Trace>,
    grads: Gradients,
    scratch: Scratch,
    /// Updates this workspace ran to the end.
    pub updates: u64,
}

/// A network to step, its optimiser and its learning rate.
type StepOf<'a> = (&'a mut Mlp, &'a mut ModuleOptimizer, f64);

/// Every critic of `critics` read in place, or `None` off burn-flex.
fn nets(critics: &Critics) -> Option<Vec<Net>> {
    critics.nets().iter().map(Net::of).collect()
}

/// `rows x (state + action)`: each row of `state` followed by the row of `action`.
fn join(out: &mut Vec<f32>, state: &[f32], action: &[f32], (state_dim, action_dim): (usize, usize)) {
    out.clear();
    for (s, a) in state.chunks_exact(state_dim).zip(action.chunks_exact(action_dim)) {
        out.extend_from_slice(s);
        out.extend_from_slice(a);
    }
}

impl Workspace {
    /// One update: the critics towards the bootstrapped target, then (when due) the actor through the updated
    /// critics, with the cloning term on the batch's demonstration rows when `cloning` is given, and SAC's
    /// temperature. Returns `None` (nothing changed, nothing drawn) when a network is not on
    /// burn-flex, for the graph's update to run instead.
    ///
    /// # Errors
    /// [`AgentError::Diverged`] when a loss is not finite; that network is then not stepped.
    pub fn update(
        &mut self,
        (stage, learner): (&mut InputStage, &LearnerConfig),
        core: &mut CriticCore,
        policy: FusedPolicy<'_>,
        (batch, cloning): (&TransitionBatch<'_>, Option<Cloning>),
        rng: &mut ChaCha8Rng,
    ) -> Result<Option<FusedUpdate>, AgentError> {
        let (Some(targets), Some(critics), Some(actor)) = (nets(&core.targets), nets(&core.critics), policy.actor())
        else {
            return Ok(None);
        };
        let target_actor = match &policy {
            FusedPolicy::Deterministic(p) => match Net::of(p.target) {
                Some(target) => Some(target),
                None => return Ok(None),
            },
            FusedPolicy::Gaussian(_) => None,
        };
        let dims = (stage.shapes.state_dim(), stage.shapes.action_dim);
        stage.fill(batch.next_observations, batch.next_goals, None, Some(&mut self.next_state));
        stage.fill(batch.observations, batch.goals, Some((batch.actions, dims.1)), Some(&mut self.state_action));
        match (&policy, &target_actor) {
            (FusedPolicy::Gaussian(p), _) => self.gaussian_next_action(&actor, p, batch.len, rng),
            (_, Some(target)) => self.deterministic_next_action(target, batch.len),
            // DDPG without its target actor returned above.
            (FusedPolicy::Deterministic(_), None) => return Ok(None),
        }
        self.bootstrap_target(&targets, batch, learner, dims);
        drop((targets, target_actor));
        let critic = self.critic_step(critics, core, batch.len)?;
        let (mut actor_loss, mut temperature_loss, mut cloned) = (None, None, None);
        if policy.due() {
            let critics = nets(&core.critics).expect("the optimiser's step keeps the critics on burn-flex");
            self.state.clear();
            for row in self.state_action.chunks_exact(dims.0 + dims.1) {
                self.state.extend_from_slice(&row[..dims.0]);
            }
            match policy {
                FusedPolicy::Deterministic(p) => {
                    let (loss, measured) = self.ddpg_actor_step(&critics, (actor, p), cloning, dims)?;
                    (actor_loss, cloned) = (Some(loss), measured);
                }
                FusedPolicy::Gaussian(p) => {
                    let (loss, temperature, measured) =
                        self.sac_actor_step(&critics, (actor, p), cloning, dims, rng)?;
                    (actor_loss, temperature_loss, cloned) = (Some(loss), temperature, measured);
                }
            }
        }
        self.updates += 1;
        Ok(Some(FusedUpdate { critic, actor_loss, temperature_loss, cloning: cloned }))
    }

    /// `target = clamp(r + gamma^m (1 - done) (min_c Q'_c(s', a') - penalty))` for the next action in
    /// `self.action` (and SAC's penalty in `self.penalty`), as the graph's `bootstrap_target`.
    fn bootstrap_target(
        &mut self,
        targets: &[Net],
        batch: &TransitionBatch<'_>,
        learner: &LearnerConfig,
        dims: (usize, usize),
    ) {
        let rows = batch.len;
        join(&mut self.policy_input, &self.next_state, &self.action, dims);
        self.traces.resize_with(targets.len().max(1), Trace::default);
        self.values.clear();
        for (c, net) in targets.iter().enumerate() {
            net.forward(&self.policy_input, rows, &mut self.traces[0]);
            let q = self.traces[0].output();
            if c == 0 {
                self.values.extend_from_slice(q);
            } else {
                // `min_pair`: the later critic where it is strictly lower.
                self.values.iter_mut().zip(q).for_each(|(v, &x)| *v = if x < *v { x } else { *v });
            }
        }
        if !self.penalty.is_empty() {
            self.values.iter_mut().zip(&self.penalty).for_each(|(v, p)| *v -= p);
        }
        let range = learner.target_range();
        self.target.clear();
        self.target.extend(batch.rewards.iter().zip(discounts(batch, learner.gamma)).zip(&self.values).map(
            |((r, d), q)| {
                let y = r + d * q;
                range.map_or(y, |(low, high)| y.clamp(low, high))
            },
        ));
    }

    /// One step of every critic on `sum_c mean (Q_c(s, a) - target)^2`.
    fn critic_step(
        &mut self,
        critics: Vec<Net>,
        core: &mut CriticCore,
        rows: usize,
    ) -> Result<CriticUpdate, AgentError> {
        let mut grads = GradientsParams::new();
        let (mut loss, mut q_mean) = (0.0f32, 0.0f32);
        self.traces.resize_with(critics.len(), Trace::default);
        for (c, net) in critics.iter().enumerate() {
            let trace = &mut self.traces[c];
            net.forward(&self.state_action, rows, trace);
            let q = trace.output();
            if c == 0 {
                q_mean = q.iter().sum::<f32>() / rows as f32;
            }
            loss += q.iter().zip(&self.target).map(|(q, y)| (q - y) * (q - y)).sum::<f32>() / rows as f32;
            self.output_grad.clear();
            self.output_grad.extend(q.iter().zip(&self.target).map(|(q, y)| 2.0 * (q - y) / rows as f32));
            net.backward(
                (&self.state_action, trace),
                &self.output_grad,
                Some(&mut self.grads),
                None,
                &mut self.scratch,
            );
            net.gradients_into(&mut self.grads, &mut grads);
        }
        if !loss.is_finite() {
            return Err(AgentError::Diverged { what: "critic", value: loss });
        }
        // The handles go before the step, so that it updates the weights in place.
        drop(critics);
        let stepped = std::mem::replace(&mut core.critics, Critics::empty());
        core.critics = core.optimizer.step(core.learning_rate, stepped, grads);
        Ok(CriticUpdate { loss, q_mean })
    }

    /// The actor's backward pass on `self.state` from `output_grad` (the loss's gradient with respect to its
    /// output) and its optimiser's step, the handles dropped first so that the step updates the weights in place.
    fn step_actor(&mut self, net: Net, output_grad: &[f32], (actor, optimizer, learning_rate): StepOf<'_>) {
        net.backward((&self.state, &self.actor_trace), output_grad, Some(&mut self.grads), None, &mut self.scratch);
        let mut grads = GradientsParams::new();
        net.gradients_into(&mut self.grads, &mut grads);
        drop(net);
        let stepped = std::mem::replace(actor, Mlp::empty());
        *actor = optimizer.step(learning_rate, stepped, grads);
    }

    /// The critics' value of `(self.state, self.action)` the actor climbs, per row into `self.values` (the
    /// minimum over critics, or the first critic's), and the gradient of `-mean` of it with respect to the action
    /// added to `self.action_grad`.
    fn climb(&mut self, critics: &[Net], value: ActorValue, (state_dim, action_dim): (usize, usize)) {
        let rows = self.state.len() / state_dim.max(1);
        join(&mut self.policy_input, &self.state, &self.action, (state_dim, action_dim));
        let used = match value {
            ActorValue::Min => critics.len(),
            ActorValue::First => 1,
        };
        self.traces.resize_with(used, Trace::default);
        self.values.clear();
        self.choice.clear();
        self.choice.resize(rows, 0);
        for (c, critic) in critics.iter().take(used).enumerate() {
            critic.forward(&self.policy_input, rows, &mut self.traces[c]);
            let q = self.traces[c].output();
            if c == 0 {
                self.values.extend_from_slice(q);
                continue;
            }
            for ((v, choice), &x) in self.values.iter_mut().zip(&mut self.choice).zip(q) {
                if x < *v {
                    (*v, *choice) = (x, c);
                }
            }
        }
        // Each row's gradient flows through the critic it took its value from.
        let width = state_dim + action_dim;
        for (c, critic) in critics.iter().take(used).enumerate() {
            if !self.choice.contains(&c) {
                continue;
            }
            self.output_grad.clear();
            self.output_grad.extend(self.choice.iter().map(|&k| if k == c { -1.0 / rows as f32 } else { 0.0 }));
            critic.backward(
                (&self.policy_input, &self.traces[c]),
                &self.output_grad,
                None,
                Some(&mut self.input_grad),
                &mut self.scratch,
            );
            for (g, row) in self.action_grad.chunks_exact_mut(action_dim).zip(self.input_grad.chunks_exact(width)) {
                g.iter_mut().zip(&row[state_dim..]).for_each(|(g, d)| *g += d);
            }
        }
    }
}
