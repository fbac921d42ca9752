//! Polyak averaging of target networks: `target <- (1 - tau) target + tau online`.

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::tensor::Tensor;

/// Moves every parameter of `target` towards the matching parameter of `online` by `tau` (0 keeps `target`, 1
/// copies `online`). The two must be built from the same configuration. `target` stays off the autodiff graph.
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
                target
            } else if tau == 1.0 {
                online.reshape(shape)
            } else {
                target.mul_scalar(1.0 - tau).add(online.reshape(shape).mul_scalar(tau))
            }
        })
    }
}
