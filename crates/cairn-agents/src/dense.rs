//! Forward and backward passes of an [`Mlp`] on flat `f32` buffers, off burn's autodiff graph (issue 42's fused
//! update, `ddpg.fused`).
//!
//! The weights stay in the burn module: a [`Net`] holds shared handles to each layer's burn-flex storage, reads
//! them in place, and hands back weight gradients as a [`GradientsParams`] for the module's own optimiser, so
//! checkpoints and Adam's state are those of the graph's update. What it leaves out is the graph: no node per
//! operation, no zeroed output copied into an aligned buffer per matrix product, no concatenation; the activations
//! of a pass live in a [`Trace`] that is reused from update to update.

use burn::module::ParamId;
use burn::optim::GradientsParams;
use burn::tensor::{Device, Tensor, TensorData};
use burn_flex::FlexTensor;

use crate::Mlp;
use crate::optim::flex;

/// One layer's weights (`inputs x outputs`, row-major, burn's `Linear` layout) and bias, read in place.
struct Layer {
    weight: FlexTensor,
    bias: FlexTensor,
    inputs: usize,
    outputs: usize,
    ids: (ParamId, ParamId),
    /// The parameters' device: their gradients go there, so the optimiser steps them without a move.
    device: Device,
}

impl Layer {
    fn weight(&self) -> &[f32] {
        &self.weight.storage::<f32>()[..self.inputs * self.outputs]
    }

    fn bias(&self) -> &[f32] {
        &self.bias.storage::<f32>()[..self.outputs]
    }
}

/// An [`Mlp`]'s layers read in place: ReLU after every hidden layer, a linear output.
///
/// The handles share the module's storage: drop the `Net` before the module's optimiser steps, so that the step
/// updates the weights in place instead of copying them.
pub(crate) struct Net {
    layers: Vec<Layer>,
}

/// The outputs of every layer of one forward pass (hidden ones after their ReLU), `rows x width` each.
#[derive(Debug, Default)]
pub(crate) struct Trace {
    rows: usize,
    outputs: Vec<Vec<f32>>,
}

impl Trace {
    /// The network's output of the last pass, `rows x output`.
    pub fn output(&self) -> &[f32] {
        self.outputs.last().map_or(&[], Vec::as_slice)
    }
}

/// The gradients of one [`Net`]'s weights and biases, in its layers' order, reused from update to update.
#[derive(Debug, Default)]
pub(crate) struct Gradients {
    layers: Vec<(Vec<f32>, Vec<f32>)>,
}

/// Buffers for the gradient flowing back through the layers.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
    upper: Vec<f32>,
    lower: Vec<f32>,
}

impl Net {
    /// The layers of `mlp`, or `None` when it is not on burn-flex (another backend keeps the graph's update).
    pub fn of(mlp: &Mlp) -> Option<Self> {
        let layers = mlp
            .layers()
            .iter()
            .map(|linear| {
                let [inputs, outputs] = linear.weight.val().dims();
                let bias = linear.bias.as_ref()?;
                Some(Layer {
                    weight: flex(linear.weight.val())?,
                    bias: flex(bias.val())?,
                    inputs,
                    outputs,
                    ids: (linear.weight.id, bias.id),
                    device: linear.weight.val().device(),
                })
            })
            .collect::<Option<Vec<_>>>()?;
        (!layers.is_empty()).then_some(Self { layers })
    }

    /// Entries of the input.
    pub fn inputs(&self) -> usize {
        self.layers[0].inputs
    }

    /// Entries of the output.
    pub fn outputs(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// The forward pass of `rows` rows of `input` (`rows x inputs`), every layer's output kept in `trace`.
    pub fn forward(&self, input: &[f32], rows: usize, trace: &mut Trace) {
        assert_eq!(input.len(), rows * self.inputs(), "input of {rows} rows");
        trace.rows = rows;
        trace.outputs.resize_with(self.layers.len(), Vec::new);
        let last = self.layers.len() - 1;
        for (l, layer) in self.layers.iter().enumerate() {
            let (done, rest) = trace.outputs.split_at_mut(l);
            let below = if l == 0 { input } else { &done[l - 1] };
            let out = &mut rest[0];
            out.resize(rows * layer.outputs, 0.0);
            product(out, (rows, layer.outputs, layer.inputs), (below, false), (layer.weight(), false), false);
            let bias = layer.bias();
            for row in out.chunks_exact_mut(layer.outputs) {
                for (y, b) in row.iter_mut().zip(bias) {
                    *y += b;
                }
                if l < last {
                    row.iter_mut().for_each(|y| *y = y.max(0.0));
                }
            }
        }
    }

    /// The backward pass of the forward pass in `trace` (on `input`), from `output_grad` (`rows x outputs`, the
    /// loss's gradient with respect to the output): the weights' gradients into `weights` when given, the input's
    /// (`rows x inputs`) into `input_grad` when given.
    pub fn backward(
        &self,
        (input, trace): (&[f32], &Trace),
        output_grad: &[f32],
        mut weights: Option<&mut Gradients>,
        mut input_grad: Option<&mut Vec<f32>>,
        scratch: &mut Scratch,
    ) {
        let rows = trace.rows;
        assert_eq!(output_grad.len(), rows * self.outputs(), "output gradient of {rows} rows");
        if let Some(w) = weights.as_deref_mut() {
            w.layers.resize_with(self.layers.len(), Default::default);
        }
        scratch.upper.clear();
        scratch.upper.extend_from_slice(output_grad);
        for (l, layer) in self.layers.iter().enumerate().rev() {
            let below = if l == 0 { input } else { &trace.outputs[l - 1] };
            let grad = &scratch.upper;
            if let Some(w) = weights.as_deref_mut() {
                let (weight, bias) = &mut w.layers[l];
                weight.resize(layer.inputs * layer.outputs, 0.0);
                // dW = below^T grad: (inputs x rows) (rows x outputs).
                product(weight, (layer.inputs, layer.outputs, rows), (below, true), (grad, false), false);
                bias.clear();
                bias.resize(layer.outputs, 0.0);
                for row in grad.chunks_exact(layer.outputs) {
                    bias.iter_mut().zip(row).for_each(|(b, g)| *b += g);
                }
            }
            let target = match (l, input_grad.as_deref_mut()) {
                (0, None) => break,
                (0, Some(out)) => out,
                _ => &mut scratch.lower,
            };
            // dX = grad W^T: (rows x outputs) (outputs x inputs).
            target.resize(rows * layer.inputs, 0.0);
            product(target, (rows, layer.inputs, layer.outputs), (grad, false), (layer.weight(), true), false);
            if l > 0 {
                // Through the ReLU below: no gradient where its output was 0 (a select, not a branch, so that
                // the loop vectorises: a branch per entry cost 17 % of the update).
                scratch.lower.iter_mut().zip(below).for_each(|(g, &y)| *g = if y > 0.0 { *g } else { 0.0 });
                std::mem::swap(&mut scratch.upper, &mut scratch.lower);
            }
        }
    }

    /// Moves the gradients in `weights` into `grads`, burn's form for this net's module and its optimiser, on the
    /// parameters' device (no copy: the next backward pass refills `weights`).
    pub fn gradients_into(&self, weights: &mut Gradients, grads: &mut GradientsParams) {
        for (layer, (weight, bias)) in self.layers.iter().zip(&mut weights.layers) {
            let (device, shape) = (&layer.device, [layer.inputs, layer.outputs]);
            let weight = TensorData::new(std::mem::take(weight), shape);
            grads.register(layer.ids.0, Tensor::<2>::from_data(weight, device));
            let bias = TensorData::new(std::mem::take(bias), [layer.outputs]);
            grads.register(layer.ids.1, Tensor::<1>::from_data(bias, device));
        }
    }
}

/// `out (m x n) = a (m x k) b (k x n)`, or `out += a b` with `accumulate`, all row-major; `a` and `b` given as
/// stored (`true`: the slice holds the transpose, `k x m` or `n x k`).
fn product(
    out: &mut [f32],
    (m, n, k): (usize, usize, usize),
    (a, a_transposed): (&[f32], bool),
    (b, b_transposed): (&[f32], bool),
    accumulate: bool,
) {
    assert!(out.len() == m * n && a.len() == m * k && b.len() == k * n, "product of {m}x{k} by {k}x{n}");
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            out.fill(0.0);
        }
        return;
    }
    let stride = |s: usize| isize::try_from(s).expect("a slice's length fits isize");
    // (column stride, row stride) of each operand.
    let (a_cs, a_rs) = if a_transposed { (stride(m), 1) } else { (1, stride(k)) };
    let (b_cs, b_rs) = if b_transposed { (stride(k), 1) } else { (1, stride(n)) };
    // burn-flex's rule: matrix products of at least 192^3 multiply-adds go to rayon's pool (one thread in a run).
    let parallelism = if m * n * k >= 192 * 192 * 192 { gemm::Parallelism::Rayon(0) } else { gemm::Parallelism::None };
    // SAFETY: the lengths were checked above against the shapes, so every element the strides address is inside
    // its slice; `out` is borrowed mutably and cannot alias `a` or `b`.
    #[allow(unsafe_code)]
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            out.as_mut_ptr(),
            1,
            stride(n),
            accumulate,
            a.as_ptr(),
            a_cs,
            a_rs,
            b.as_ptr(),
            b_cs,
            b_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::Tensor;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use super::*;
    use crate::MlpConfig;

    fn close(a: &[f32], b: &[f32], what: &str) {
        assert_eq!(a.len(), b.len(), "{what}");
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!((x - y).abs() <= 1e-5 * (1.0 + y.abs()), "{what}[{i}]: {x} against {y}");
        }
    }

    #[test]
    fn products_follow_the_definition_in_every_layout() {
        let (m, n, k) = (3, 4, 5);
        let a: Vec<f32> = (0..m * k).map(|i| i as f32 * 0.5 - 3.0).collect();
        let b: Vec<f32> = (0..k * n).map(|i| 1.0 - i as f32 * 0.25).collect();
        let expected: Vec<f32> =
            (0..m * n).map(|ij| (0..k).map(|p| a[(ij / n) * k + p] * b[p * n + ij % n]).sum()).collect();
        let transpose = |x: &[f32], r: usize, c: usize| (0..r * c).map(|i| x[(i % r) * c + i / r]).collect::<Vec<_>>();
        let (a_t, b_t) = (transpose(&a, m, k), transpose(&b, k, n));
        for (a_given, b_given) in [((&a, false), (&b, false)), ((&a_t, true), (&b, false)), ((&a, false), (&b_t, true))]
        {
            let mut out = vec![7.0; m * n];
            product(&mut out, (m, n, k), (a_given.0, a_given.1), (b_given.0, b_given.1), false);
            close(&out, &expected, "product");
            product(&mut out, (m, n, k), (a_given.0, a_given.1), (b_given.0, b_given.1), true);
            close(&out, &expected.iter().map(|x| 2.0 * x).collect::<Vec<_>>(), "accumulated product");
        }
    }

    /// The net's passes against burn's graph on the same module: output, weight gradients, input gradient.
    #[test]
    fn passes_match_burns_graph() {
        let device = Device::flex().autodiff();
        let config = MlpConfig { input: 6, hidden: vec![16, 12], output: 3, output_gain: 1.0 };
        let mlp = config.init(&device, &mut ChaCha8Rng::seed_from_u64(5));
        let rows = 9;
        let x: Vec<f32> = (0..rows * 6).map(|i| ((i * 37) % 23) as f32 / 7.0 - 1.5).collect();
        let upstream: Vec<f32> = (0..rows * 3).map(|i| ((i * 11) % 7) as f32 / 3.0 - 1.0).collect();

        let input = Tensor::<2>::from_data(TensorData::new(x.clone(), [rows, 6]), &device).require_grad();
        let out = mlp.forward(input.clone());
        let weight = Tensor::<2>::from_data(TensorData::new(upstream.clone(), [rows, 3]), &device);
        let mut graph = (out.clone() * weight).sum().backward();
        let burn_input_grad = input.grad_remove(&mut graph).unwrap().into_data().try_to_vec::<f32>().unwrap();
        let burn_grads = GradientsParams::from_grads(graph, &mlp);

        let net = Net::of(&mlp).expect("on burn-flex");
        let mut trace = Trace::default();
        net.forward(&x, rows, &mut trace);
        close(trace.output(), &out.into_data().try_to_vec::<f32>().unwrap(), "output");
        let (mut grads, mut input_grad, mut scratch) = (Gradients::default(), Vec::new(), Scratch::default());
        net.backward((&x, &trace), &upstream, Some(&mut grads), Some(&mut input_grad), &mut scratch);
        close(&input_grad, &burn_input_grad, "input gradient");
        // Only weights: the same gradients, and no input gradient asked for.
        let mut again = Gradients::default();
        net.backward((&x, &trace), &upstream, Some(&mut again), None, &mut scratch);
        assert_eq!(again.layers, grads.layers);
        let mut ours = GradientsParams::new();
        net.gradients_into(&mut grads, &mut ours);
        let mut compared = 0;
        for linear in mlp.layers() {
            let pick2 = |g: &GradientsParams, id| g.get::<2>(id).unwrap().into_data().try_to_vec::<f32>().unwrap();
            let pick1 = |g: &GradientsParams, id| g.get::<1>(id).unwrap().into_data().try_to_vec::<f32>().unwrap();
            close(&pick2(&ours, linear.weight.id), &pick2(&burn_grads, linear.weight.id), "weight gradient");
            let bias = linear.bias.as_ref().unwrap().id;
            close(&pick1(&ours, bias), &pick1(&burn_grads, bias), "bias gradient");
            compared += 1;
        }
        assert_eq!(compared, 3);
    }
}
