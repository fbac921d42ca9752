//! Polyak averaging of target networks: `target <- (1 - tau) target + tau online`.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;
use burn_flex::Flex;

use crate::optim::flex;

/// Moves every parameter of `target` towards the matching parameter of `online` by `tau` (0 keeps `target`, 1
/// copies `online`). The two must be built from the same configuration. `target` stays off the autodiff graph.
///
/// On burn-flex each parameter is updated in one pass, in place when `target` holds the only handle to it (pass
/// the target by value, not a clone of a module that stays alive); other backends use tensor operations.
#[must_use]
pub fn polyak_update<M: Module>(target: M, online: &M, tau: f32) -> M {
    let mut collect = Collect { values: Vec::new() };
    online.visit(&mut collect);
    let mut mix = Mix { values: collect.values.into_iter(), tau };
    target.map(&mut mix)
}

struct Collect {
    values: Vec<Tensor<1>>,
}

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let value = param.val().without_autodiff();
        let n = value.shape().num_elements();
        self.values.push(value.reshape([n]));
    }
}

struct Mix {
    values: std::vec::IntoIter<Tensor<1>>,
    tau: f32,
}

impl ModuleMapper for Mix {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let online = self.values.next().expect("online and target modules have the same parameters");
        let tau = self.tau;
        param.map(|target| {
            let shape = target.shape();
            let target = target.without_autodiff();
            if tau == 0.0 {
                return target;
            }
            if tau == 1.0 {
                return online.reshape(shape);
            }
            // On burn-flex: one pass, in place (`flex` is `None` on other backends).
            if let (Some(mut t), Some(o)) = (flex(target.clone()), flex(online.clone())) {
                drop(target);
                let keep = 1.0 - tau;
                let n = o.layout().num_elements();
                crate::passes::polyak(&mut t.storage_mut::<f32>()[..n], &o.storage::<f32>()[..n], keep, tau);
                return Tensor::from_primitive::<Flex>(t);
            }
            target.mul_scalar(1.0 - tau).add(online.reshape(shape).mul_scalar(tau))
        })
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::Device;
    use proptest::prelude::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use crate::test_support::weights;
    use crate::{Mlp, MlpConfig};

    fn net(seed: u64) -> Mlp {
        let config = MlpConfig { input: 3, hidden: vec![8], output: 2, output_gain: 1.0 };
        config.init(&Device::flex(), &mut ChaCha8Rng::seed_from_u64(seed))
    }

    proptest! {
        #[test]
        fn each_parameter_moves_by_tau_of_the_gap(tau in 0.0f32..=1.0) {
            let (target, online) = (net(1), net(2));
            let (before, towards) = (weights(&target), weights(&online));
            let moved = weights(&super::polyak_update(target, &online, tau));
            for ((m, b), o) in moved.iter().zip(&before).zip(&towards) {
                let expected = b * (1.0 - tau) + o * tau;
                prop_assert!((m - expected).abs() <= 1e-6 * (1.0 + expected.abs()), "{m} vs {expected}");
            }
        }
    }

    #[test]
    fn a_shared_target_is_copied_not_changed() {
        let (target, online) = (net(1), net(2));
        let kept = target.clone();
        let before = weights(&kept);
        let _moved = super::polyak_update(target, &online, 0.5);
        assert_eq!(weights(&kept), before);
    }
}
