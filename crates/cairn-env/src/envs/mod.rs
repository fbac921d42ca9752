//! Tiny environments for testing learners and replay buffers (feature `test-envs`).

mod bit_flip;
mod point_reach;

pub use bit_flip::BitFlip;
pub use point_reach::PointReach;
