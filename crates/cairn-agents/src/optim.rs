//! Adam and polyak averaging in one pass over memory per parameter, on the burn-flex CPU backend.
//!
//! burn 0.22's `Adam` runs about 13 element-wise passes over every parameter per step and allocates four
//! temporaries; its scalar passes (`mul_scalar`, `add_scalar`) are plain loops. On the paper's update (two critics
//! and an actor of 3 x 256, batch 128) that made `scalar_op` the largest piece after the matrix products. Here the
//! same arithmetic, in the same order, runs in one loop that reads the gradient and updates parameter and moments
//! in place ([`FusedAdam`]), and polyak averaging updates the target in place ([`crate::polyak_update`]).
//!
//! The state type is burn's own [`AdamState`], so optimiser checkpoints keep their format. A tensor on another
//! backend (ndarray) falls back to burn's `Adam`, with identical results.

use burn::optim::{Adam, AdamConfig, AdamState, AdaptiveMomentumState, LearningRate, ModuleOptimizer, Optimizer};
use burn::tensor::{Device, Tensor};
use burn_flex::{Flex, FlexTensor};

use crate::passes::AdamStep;

/// Adam (burn's defaults: beta1 0.9, beta2 0.999, epsilon 1e-5, the reference's choice of no weight decay) fused
/// into one pass per parameter.
#[derive(Clone)]
pub struct FusedAdam {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    fallback: Adam,
}

impl Default for FusedAdam {
    fn default() -> Self {
        Self { beta_1: 0.9, beta_2: 0.999, epsilon: 1e-5, fallback: AdamConfig::new().build() }
    }
}

/// A [`ModuleOptimizer`] running [`FusedAdam`]: what every learner of this crate optimises with.
#[must_use]
pub fn adam() -> ModuleOptimizer {
    ModuleOptimizer::from(FusedAdam::default())
}

/// The burn-flex tensor under `tensor` (off the autodiff graph), dense from offset 0, or `None` on another backend.
pub(crate) fn flex<const D: usize>(tensor: Tensor<D>) -> Option<FlexTensor> {
    let primitive = tensor.without_autodiff().try_into_primitive::<Flex>().ok()?;
    let n = primitive.layout().num_elements();
    let dense = primitive.layout().contiguous_offsets() == Some((0, n)) && primitive.bytes().len() == 4 * n;
    Some(if dense { primitive } else { primitive.to_contiguous() })
}

/// Whether `tensor` lives on burn-flex (checked on a shared handle; nothing is copied).
pub(crate) fn is_flex<const D: usize>(tensor: &Tensor<D>) -> bool {
    tensor.clone().try_into_primitive::<Flex>().is_ok()
}

impl Optimizer for FusedAdam {
    type State<const D: usize> = AdamState<D>;

    fn step<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<AdamState<D>>,
    ) -> (Tensor<D>, Option<AdamState<D>>) {
        if !is_flex(&tensor) {
            return self.fallback.step(lr, tensor, grad, state);
        }
        let (time, moment_1, moment_2) = match state {
            Some(s) => (s.momentum.time + 1, s.momentum.moment_1, s.momentum.moment_2),
            None => (1, tensor.zeros_like(), tensor.zeros_like()),
        };
        let (Some(mut p), Some(mut m), Some(mut v), Some(g)) =
            (flex(tensor), flex(moment_1), flex(moment_2), flex(grad))
        else {
            unreachable!("every tensor of one parameter is on the parameter's backend");
        };
        // burn's Adam, term for term: m and v, then p - lr * m * (sqrt(1 - b2^t) / (1 - b1^t)) / (sqrt(v) + eps
        // * sqrt(1 - b2^t)).
        let time_i32 = i32::try_from(time).unwrap_or(i32::MAX);
        let correction_2 = (1.0 - self.beta_2.powi(time_i32)).sqrt();
        let factor = correction_2 / (1.0 - self.beta_1.powi(time_i32));
        let epsilon = self.epsilon * correction_2;
        let step = AdamStep { beta_1: self.beta_1, beta_2: self.beta_2, factor, epsilon, learning_rate: lr as f32 };
        let n = g.layout().num_elements();
        crate::passes::adam(
            step,
            &mut p.storage_mut::<f32>()[..n],
            &mut m.storage_mut::<f32>()[..n],
            &mut v.storage_mut::<f32>()[..n],
            &g.storage::<f32>()[..n],
        );
        let momentum =
            AdaptiveMomentumState::new(time, Tensor::from_primitive::<Flex>(m), Tensor::from_primitive::<Flex>(v));
        (Tensor::from_primitive::<Flex>(p), Some(AdamState::new(momentum)))
    }

    fn to_device<const D: usize>(mut state: AdamState<D>, device: &Device) -> AdamState<D> {
        state.momentum = state.momentum.to_device(device);
        state
    }
}

#[cfg(test)]
mod tests {
    use burn::optim::GradientsParams;
    use burn::tensor::TensorData;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::MlpConfig;
    use crate::test_support::weights;

    /// Trains one network with `optimizer` for `steps` steps of a fixed regression batch.
    fn train(mut optimizer: ModuleOptimizer, steps: usize) -> Vec<f32> {
        let device = Device::flex().autodiff();
        let config = MlpConfig { input: 5, hidden: vec![16, 16], output: 2, output_gain: 1.0 };
        let mut net = config.init(&device, &mut ChaCha8Rng::seed_from_u64(3));
        let x: Vec<f32> = (0..40).map(|i| ((i * 7) % 11) as f32 / 5.0 - 1.0).collect();
        let x = Tensor::<2>::from_data(TensorData::new(x, [8, 5]), &device);
        for _ in 0..steps {
            let loss = net.forward(x.clone()).sub_scalar(0.3).square().mean();
            let grads = GradientsParams::from_grads(loss.backward(), &net);
            net = optimizer.step(1e-2, net, grads);
        }
        weights(&net)
    }

    #[test]
    fn fused_adam_follows_burns_adam() {
        crate::flush_denormals();
        let fused = train(adam(), 60);
        let burn = train(AdamConfig::new().init(), 60);
        assert_eq!(fused.len(), burn.len());
        let worst = fused.iter().zip(&burn).map(|(a, b)| (a - b).abs()).fold(0.0f32, f32::max);
        assert!(worst < 1e-5, "largest difference {worst}");
        // And it did move the weights.
        assert!(fused.iter().zip(&train(adam(), 0)).any(|(a, b)| (a - b).abs() > 1e-3));
    }
}
