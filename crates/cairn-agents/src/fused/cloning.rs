//! The behaviour-cloning term of the fused actor steps on a batch's demonstration rows: `cloning.rs`'s term, with
//! its Q-filter, and its gradient.

use super::Workspace;
use crate::cloning::CloningUpdate;
use crate::dense::Net;
use crate::{ActorValue, CloningConfig};

/// The demonstration rows of a batch (its last `rows`) and the term's settings.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cloning {
    pub rows: usize,
    pub config: CloningConfig,
}

impl Workspace {
    /// `weight x mean over demonstration rows of mask x |policy - a|^2`, the mask 1 where the Q-filter keeps the
    /// row (the critics' value of the demonstrated action above `own_q`, the value of the policy's); returns what it
    /// measured and leaves the term's gradient with respect to `policy` (`rows x action`, the whole batch's, zero
    /// off the demonstration rows) in `self.cloning_grad`.
    pub(super) fn cloning_term(
        &mut self,
        critics: &[Net],
        value: ActorValue,
        (cloning, policy, own_q): (Cloning, &[f32], &[f32]),
        (state_dim, action_dim): (usize, usize),
    ) -> CloningUpdate {
        let batch = own_q.len();
        let (from, rows) = (batch - cloning.rows, cloning.rows);
        let width = state_dim + action_dim;
        let demonstrated = &self.state_action[from * width..];
        let mask: Vec<f32> = if cloning.config.q_filter {
            let used = match value {
                ActorValue::Min => critics.len(),
                ActorValue::First => 1,
            };
            let mut best: Vec<f32> = Vec::new();
            for (c, critic) in critics.iter().take(used).enumerate() {
                critic.forward(demonstrated, rows, &mut self.filter_trace);
                let q = self.filter_trace.output();
                if c == 0 {
                    best.extend_from_slice(q);
                } else {
                    best.iter_mut().zip(q).for_each(|(b, &x)| *b = if x < *b { x } else { *b });
                }
            }
            best.iter().zip(&own_q[from..]).map(|(d, o)| if d > o { 1.0 } else { 0.0 }).collect()
        } else {
            vec![1.0; rows]
        };
        self.cloning_grad.clear();
        self.cloning_grad.resize(batch * action_dim, 0.0);
        let mut loss = 0.0;
        for (r, &keep) in mask.iter().enumerate() {
            let row = from + r;
            let demo = &demonstrated[r * width + state_dim..(r + 1) * width];
            let own = &policy[row * action_dim..(row + 1) * action_dim];
            let squared: f32 = own.iter().zip(demo).map(|(p, a)| (p - a) * (p - a)).sum();
            loss += squared * keep;
            let grad = &mut self.cloning_grad[row * action_dim..(row + 1) * action_dim];
            for ((g, p), a) in grad.iter_mut().zip(own).zip(demo) {
                *g = cloning.config.weight * keep * 2.0 * (p - a) / rows as f32;
            }
        }
        CloningUpdate { loss: loss / rows as f32, accepted: mask.iter().sum::<f32>() / rows as f32 }
    }
}
