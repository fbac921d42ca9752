//! The behaviour-cloning term of the actor's loss on a batch's demonstration rows, with the Q-filter (Nair et al.
//! 2018): the actor is pulled towards a demonstrated action only where the critics value it above its own.

use burn::tensor::{Device, Tensor, TensorData};

use crate::CloningConfig;
use crate::critic::Critics;
use crate::inputs::{scalar, to_vec};

/// The demonstration rows of an update's batch: its last `rows` rows, with their actions.
pub(crate) struct Demonstrations {
    /// How many of the batch's rows, at its end, are demonstrations.
    pub rows: usize,
    /// `[rows, action]`: the demonstrated actions.
    pub actions: Tensor<2>,
    /// The term's weight and filter.
    pub config: CloningConfig,
}

/// What the cloning term measured in one actor update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CloningUpdate {
    /// The mean over demonstration rows of the filtered `|pi(s) - a|^2`, before the weight.
    pub loss: f32,
    /// The share of demonstration rows the Q-filter kept (1 without the filter).
    pub accepted: f32,
}

impl Demonstrations {
    /// `weight x mean over demonstration rows of mask x |pi(s) - a|^2`, the mask 1 where the Q-filter keeps the row
    /// (`Q(s, a) > Q(s, pi(s))`, both by the value the actor climbs, off the graph): the term to add to the actor's
    /// loss.
    ///
    /// # Shapes
    /// - state: `[batch, state]`; policy_action: `[batch, action]`, on the graph (the cloning gradient goes
    ///   through it); policy_q: `[batch, 1]`, the critics' value of `policy_action`
    /// - output: a one-element loss, and what it measured
    pub fn term(
        &self,
        state: &Tensor<2>,
        policy_action: &Tensor<2>,
        policy_q: &Tensor<2>,
        (critics, value): (&Critics, crate::ActorValue),
        device: &Device,
    ) -> (Tensor<1>, CloningUpdate) {
        let batch = state.dims()[0];
        let (from, rows) = (batch - self.rows, self.rows);
        let state = state.clone().narrow(0, from, rows);
        let action = policy_action.clone().narrow(0, from, rows);
        let squared = (action - self.actions.clone()).square().sum_dim(1);
        let mask: Vec<f32> = if self.config.q_filter {
            let input = Tensor::cat(vec![state, self.actions.clone()], 1);
            let demonstrated = to_vec(critics.for_actor(&input, value).without_autodiff());
            let own = to_vec(policy_q.clone().narrow(0, from, rows).without_autodiff());
            demonstrated.iter().zip(&own).map(|(d, o)| if d > o { 1.0 } else { 0.0 }).collect()
        } else {
            vec![1.0; rows]
        };
        let accepted = mask.iter().sum::<f32>() / rows as f32;
        let mask = Tensor::<2>::from_data(TensorData::new(mask, [rows, 1]), device);
        let loss = (squared * mask).sum().div_scalar(rows as f32);
        let value = scalar(loss.clone().without_autodiff());
        (loss.mul_scalar(self.config.weight), CloningUpdate { loss: value, accepted })
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;

    fn tensor(values: Vec<f32>, rows: usize, device: &Device) -> Tensor<2> {
        let cols = values.len() / rows;
        Tensor::from_data(TensorData::new(values, [rows, cols]), device)
    }

    #[test]
    fn the_filter_keeps_the_rows_whose_demonstrated_action_the_critics_value_higher_on_the_batchs_last_rows() {
        crate::single_threaded();
        let device = crate::device_from_env().unwrap();
        let critics = Critics::new(2, 3 + 1, &[8], &device, &mut ChaCha8Rng::seed_from_u64(4));
        let state = tensor((0..18).map(|i| (i as f32 * 0.37).sin()).collect(), 6, &device);
        let policy_action = tensor(vec![0.1, -0.2, 0.3, -0.4, 0.5, -0.6], 6, &device);
        let policy_q = critics.min(&Tensor::cat(vec![state.clone(), policy_action.clone()], 1));
        // The last three rows are demonstrations; the first two demonstrate what the policy does already.
        let demonstrated = vec![-0.4, 0.5, 0.9];
        let demonstrations = Demonstrations {
            rows: 3,
            actions: tensor(demonstrated.clone(), 3, &device),
            config: CloningConfig { weight: 2.0, q_filter: true },
        };
        let (term, measured) =
            demonstrations.term(&state, &policy_action, &policy_q, (&critics, crate::ActorValue::Min), &device);
        let q = |a: f32| {
            let input = Tensor::cat(vec![state.clone().narrow(0, 5, 1), tensor(vec![a], 1, &device)], 1);
            to_vec(critics.min(&input))[0]
        };
        let third_kept = q(0.9) > q(-0.6);
        assert_eq!(measured.accepted, if third_kept { 1.0 / 3.0 } else { 0.0 }, "equal actions are never kept");
        let expected = if third_kept { (0.9f32 - -0.6).powi(2) / 3.0 } else { 0.0 };
        assert!((measured.loss - expected).abs() < 1e-5, "{} against {expected}", measured.loss);
        assert!((scalar(term) - 2.0 * expected).abs() < 1e-4);

        let unfiltered = Demonstrations { config: CloningConfig { weight: 1.0, q_filter: false }, ..demonstrations };
        let (_, measured) =
            unfiltered.term(&state, &policy_action, &policy_q, (&critics, crate::ActorValue::Min), &device);
        assert_eq!(measured.accepted, 1.0);
        assert!((measured.loss - (0.9f32 - -0.6).powi(2) / 3.0).abs() < 1e-5);
    }
}
