//! The two element-wise loops of every update, Adam's step and polyak averaging, compiled twice: for the baseline
//! x86-64 target (SSE2, four floats a vector) and for AVX-512 (sixteen), chosen at run time.
//!
//! Adam's loop has a square root and a division per element; at four lanes it was 4.6 % of the paper's DDPG
//! update (`docs/performance.md`). Both copies are the same source and IEEE arithmetic without contraction into
//! fused multiply-adds, so they give bit-identical results (a test below checks it).

/// Adam's constants for one step (see `optim::FusedAdam::step` for their derivation).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AdamStep {
    pub beta_1: f32,
    pub beta_2: f32,
    /// `sqrt(1 - beta2^t) / (1 - beta1^t)`.
    pub factor: f32,
    /// `epsilon * sqrt(1 - beta2^t)`.
    pub epsilon: f32,
    pub learning_rate: f32,
}

/// `m <- b1 m + (1 - b1) g`, `v <- b2 v + (1 - b2) g^2`, `p <- p - lr (m factor) / (sqrt v + eps)`, element-wise.
pub(crate) fn adam(step: AdamStep, params: &mut [f32], m: &mut [f32], v: &mut [f32], grads: &[f32]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the running processor has AVX-512F, checked just above; the function is otherwise safe code.
        #[allow(unsafe_code)]
        unsafe {
            return adam_avx512(step, params, m, v, grads);
        }
    }
    adam_loop(step, params, m, v, grads);
}

/// `target <- keep target + tau online`, element-wise.
pub(crate) fn polyak(target: &mut [f32], online: &[f32], keep: f32, tau: f32) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: as in `adam`.
        #[allow(unsafe_code)]
        unsafe {
            return polyak_avx512(target, online, keep, tau);
        }
    }
    polyak_loop(target, online, keep, tau);
}

#[inline(always)]
fn adam_loop(step: AdamStep, params: &mut [f32], m: &mut [f32], v: &mut [f32], grads: &[f32]) {
    let AdamStep { beta_1: b1, beta_2: b2, factor, epsilon, learning_rate: lr } = step;
    let (c1, c2) = (1.0 - b1, 1.0 - b2);
    for (((p, m), v), &g) in params.iter_mut().zip(m.iter_mut()).zip(v.iter_mut()).zip(grads) {
        *m = *m * b1 + g * c1;
        *v = *v * b2 + g * g * c2;
        *p -= (*m * factor) / (v.sqrt() + epsilon) * lr;
    }
}

#[inline(always)]
fn polyak_loop(target: &mut [f32], online: &[f32], keep: f32, tau: f32) {
    for (t, &o) in target.iter_mut().zip(online) {
        *t = *t * keep + o * tau;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn adam_avx512(step: AdamStep, params: &mut [f32], m: &mut [f32], v: &mut [f32], grads: &[f32]) {
    adam_loop(step, params, m, v, grads);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn polyak_avx512(target: &mut [f32], online: &[f32], keep: f32, tau: f32) {
    polyak_loop(target, online, keep, tau);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, seed: u32) -> Vec<f32> {
        (0..n)
            .map(|i| ((i as u32).wrapping_mul(2_654_435_761).wrapping_add(seed) % 2001) as f32 / 1000.0 - 1.0)
            .collect()
    }

    #[test]
    fn the_dispatched_passes_equal_the_baseline_loops_bit_for_bit() {
        let step = AdamStep { beta_1: 0.9, beta_2: 0.999, factor: 0.3, epsilon: 1e-6, learning_rate: 1e-3 };
        // 1,037 elements: whole vectors and a remainder.
        let (p, m, v, g) =
            (data(1037, 1), data(1037, 2), data(1037, 3).iter().map(|x| x.abs()).collect::<Vec<f32>>(), data(1037, 4));
        let (mut p1, mut m1, mut v1) = (p.clone(), m.clone(), v.clone());
        let (mut p2, mut m2, mut v2) = (p.clone(), m.clone(), v.clone());
        adam(step, &mut p1, &mut m1, &mut v1, &g);
        adam_loop(step, &mut p2, &mut m2, &mut v2, &g);
        let bits = |x: &[f32]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!((bits(&p1), bits(&m1), bits(&v1)), (bits(&p2), bits(&m2), bits(&v2)));
        assert_ne!(bits(&p1), bits(&p), "the step moved the parameters");

        let (mut t1, mut t2) = (data(1037, 5), data(1037, 5));
        polyak(&mut t1, &g, 0.95, 0.05);
        polyak_loop(&mut t2, &g, 0.95, 0.05);
        assert_eq!(bits(&t1), bits(&t2));
    }
}
