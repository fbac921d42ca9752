//! Two small goal envs: [`BitFlip`] (Andrychowicz et al.'s bit flipping, the classic HER test) and [`PointReach`]
//! (a 2-D point moved to a goal). Shipped as the catalogue's sanity tasks `bit-flip-10` and `point-reach`, and the
//! envs the learners' and replay buffer's tests run on.

mod bit_flip;
mod point_reach;

pub use bit_flip::BitFlip;
pub use point_reach::PointReach;
