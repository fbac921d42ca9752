//! Multi-layer perceptrons with orthogonal initialisation.

use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::{Device, Tensor, TensorData, activation::relu};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

/// A fully connected network: ReLU after every hidden layer, a linear output.
#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    /// A placeholder with no layers, for moving a network out of a field while it is stepped.
    pub(crate) fn empty() -> Self {
        Self { layers: Vec::new() }
    }

    /// The layers, input side first.
    pub(crate) fn layers(&self) -> &[Linear] {
        &self.layers
    }
}

/// Sizes of an [`Mlp`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MlpConfig {
    /// Entries of the input.
    pub input: usize,
    /// Widths of the hidden layers (reference: 3 x 256 for actors and critics, 64-128-64 for DQN).
    pub hidden: Vec<usize>,
    /// Entries of the output.
    pub output: usize,
    /// Gain of the orthogonal initialisation of the output layer (hidden layers use sqrt 2, the ReLU gain).
    pub output_gain: f32,
}

impl MlpConfig {
    /// Builds the network on `device`, initialised from `rng`: orthogonal weights, zero biases.
    pub fn init(&self, device: &Device, rng: &mut impl Rng) -> Mlp {
        let mut sizes = vec![self.input];
        sizes.extend(&self.hidden);
        sizes.push(self.output);
        let last = sizes.len() - 2;
        let layers = sizes
            .windows(2)
            .enumerate()
            .map(|(i, w)| {
                let gain = if i == last { self.output_gain } else { std::f32::consts::SQRT_2 };
                let mut layer = LinearConfig::new(w[0], w[1]).init(device);
                let weight = orthogonal(w[0], w[1], gain, rng);
                layer.weight = Param::from_tensor(Tensor::from_data(TensorData::new(weight, [w[0], w[1]]), device));
                layer.bias = Some(Param::from_tensor(Tensor::zeros([w[1]], device)));
                layer
            })
            .collect();
        Mlp { layers }
    }
}

impl Mlp {
    /// # Shapes
    /// - input: `[batch, input]`
    /// - output: `[batch, output]`
    #[must_use]
    pub fn forward(&self, input: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut x = input;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = relu(x);
            }
        }
        x
    }
}

/// A `rows x cols` matrix (row-major) with orthonormal rows or columns, scaled by `gain`: Gram-Schmidt on a
/// standard normal matrix, as `torch.nn.init.orthogonal_` does with a QR decomposition.
#[must_use]
pub fn orthogonal(rows: usize, cols: usize, gain: f32, rng: &mut impl Rng) -> Vec<f32> {
    // Orthonormalise the vectors along the longer side's complement: `n` vectors of length `m`, n <= m.
    let (n, m, transpose) = if rows <= cols { (rows, cols, false) } else { (cols, rows, true) };
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(n);
    while q.len() < n {
        let mut v: Vec<f64> = (0..m).map(|_| StandardNormal.sample(rng)).collect();
        for u in &q {
            let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|a| *a /= norm);
            q.push(v);
        }
    }
    let mut out = vec![0.0; rows * cols];
    for (i, v) in q.iter().enumerate() {
        for (j, &x) in v.iter().enumerate() {
            let (r, c) = if transpose { (j, i) } else { (i, j) };
            out[r * cols + c] = (x as f32) * gain;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn orthogonal_matrices_are_orthonormal() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        for (r, c) in [(4, 7), (7, 4), (5, 5)] {
            let w = orthogonal(r, c, 1.0, &mut rng);
            let (n, along_rows) = if r <= c { (r, true) } else { (c, false) };
            for a in 0..n {
                for b in 0..n {
                    let dot: f32 = if along_rows {
                        (0..c).map(|k| w[a * c + k] * w[b * c + k]).sum()
                    } else {
                        (0..r).map(|k| w[k * c + a] * w[k * c + b]).sum()
                    };
                    let expected = if a == b { 1.0 } else { 0.0 };
                    assert!((dot - expected).abs() < 1e-4, "{r}x{c} [{a},{b}] = {dot}");
                }
            }
        }
    }
}
