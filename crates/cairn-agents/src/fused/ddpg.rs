//! DDPG's parts of the fused update: the target actor's next action and the actor's step.

use burn::optim::ModuleOptimizer;

use super::{Cloning, Workspace};
use crate::cloning::CloningUpdate;
use crate::dense::Net;
use crate::{ActorValue, AgentError, Mlp};

/// What DDPG's policy lends the fused update: its actor, the actor's target and optimiser, and its loss's settings.
pub(crate) struct DdpgActor<'a> {
    pub actor: &'a mut Mlp,
    pub target: &'a Mlp,
    pub optimizer: &'a mut ModuleOptimizer,
    pub learning_rate: f64,
    pub action_l2: f32,
    pub value: ActorValue,
    /// Whether the actor is stepped at this update (`ddpg.actor_interval`).
    pub due: bool,
}

impl Workspace {
    /// `tanh(pi'(s'))` into `self.action`; no penalty.
    pub(super) fn deterministic_next_action(&mut self, target: &Net, rows: usize) {
        target.forward(&self.next_state, rows, &mut self.actor_trace);
        self.action.clear();
        self.action.extend(self.actor_trace.output().iter().map(|u| u.tanh()));
        self.penalty.clear();
    }

    /// One step of the actor on `-mean Q(s, tanh(pi(s))) + action_l2 mean tanh(pi(s))^2` (plus the cloning term
    /// on demonstration rows), `Q` the value the actor climbs, on the state in `self.state`.
    pub(super) fn ddpg_actor_step(
        &mut self,
        critics: &[Net],
        (net, actor): (Net, DdpgActor<'_>),
        cloning: Option<Cloning>,
        dims: (usize, usize),
    ) -> Result<(f32, Option<CloningUpdate>), AgentError> {
        let rows = self.state.len() / dims.0.max(1);
        net.forward(&self.state, rows, &mut self.actor_trace);
        self.action.clear();
        self.action.extend(self.actor_trace.output().iter().map(|u| u.tanh()));
        let entries = self.action.len() as f32;
        // d loss / d action: the penalty's, then through each row's critic.
        self.action_grad.clear();
        self.action_grad.extend(self.action.iter().map(|a| 2.0 * actor.action_l2 * a / entries));
        self.climb(critics, actor.value, dims);
        let mut loss = -self.values.iter().sum::<f32>() / rows as f32;
        if actor.action_l2 > 0.0 {
            loss += actor.action_l2 * self.action.iter().map(|a| a * a).sum::<f32>() / entries;
        }
        let measured = cloning.map(|cloning| {
            let (action, values) = (std::mem::take(&mut self.action), std::mem::take(&mut self.values));
            let measured = self.cloning_term(critics, actor.value, (cloning, &action, &values), dims);
            (self.action, self.values) = (action, values);
            loss += cloning.config.weight * measured.loss;
            self.action_grad.iter_mut().zip(&self.cloning_grad).for_each(|(g, c)| *g += c);
            measured
        });
        if !loss.is_finite() {
            return Err(AgentError::Diverged { what: "actor", value: loss });
        }
        // Through the tanh: d tanh(u) / du = 1 - tanh(u)^2.
        self.action_grad.iter_mut().zip(&self.action).for_each(|(g, a)| *g *= 1.0 - a * a);
        let grad = std::mem::take(&mut self.action_grad);
        self.step_actor(net, &grad, (actor.actor, actor.optimizer, actor.learning_rate));
        self.action_grad = grad;
        Ok((loss, measured))
    }
}
