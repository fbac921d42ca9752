//! Where a reset puts things: points drawn in an area, apart from the ones already placed.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

fn sample_xy(rng: &mut ChaCha8Rng, area: [[f32; 2]; 2]) -> [f32; 2] {
    [rng.random_range(area[0][0]..area[0][1]), rng.random_range(area[1][0]..area[1][1])]
}

fn far_from(p: [f32; 2], others: &[[f32; 2]], d: f32) -> bool {
    others.iter().all(|o| (p[0] - o[0]).hypot(p[1] - o[1]) >= d)
}

/// Rejection sampling with a bounded number of tries (the areas are large enough that it never runs out; the
/// last candidate is taken if it does).
pub(crate) fn sample_apart(rng: &mut ChaCha8Rng, area: [[f32; 2]; 2], others: &[[f32; 2]], d: f32) -> [f32; 2] {
    let mut p = sample_xy(rng, area);
    for _ in 0..1000 {
        if far_from(p, others, d) {
            break;
        }
        p = sample_xy(rng, area);
    }
    p
}
