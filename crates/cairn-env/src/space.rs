//! Action spaces: a bounded box of reals or a finite set of choices.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::EnvError;

/// The actions an environment accepts.
///
/// Actions travel as `&[f32]` in both cases so that vectorised rollouts and replay buffers store them alike: a
/// discrete action is one entry holding the index of the choice (`[2.0]` is choice 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ActionSpace {
    /// A box `low[i] <= a[i] <= high[i]`. Environments clip entries to the box; only non-finite entries are errors.
    Box {
        /// Lower bounds, one per entry.
        low: Vec<f32>,
        /// Upper bounds, one per entry.
        high: Vec<f32>,
    },
    /// One of `n` choices, sent as a single entry holding the index.
    Discrete {
        /// Number of choices.
        n: usize,
    },
}

impl ActionSpace {
    /// A box with the same bounds `[low, high]` on each of `dim` entries.
    #[must_use]
    pub fn uniform_box(dim: usize, low: f32, high: f32) -> Self {
        Self::Box { low: vec![low; dim], high: vec![high; dim] }
    }

    /// Number of entries of an action (1 for discrete spaces).
    #[must_use]
    pub fn dim(&self) -> usize {
        match self {
            Self::Box { low, .. } => low.len(),
            Self::Discrete { .. } => 1,
        }
    }

    /// Whether this is a discrete space.
    #[must_use]
    pub fn is_discrete(&self) -> bool {
        matches!(self, Self::Discrete { .. })
    }

    /// Checks an action: its length, that every entry is finite, and for discrete spaces that it is an index.
    ///
    /// # Errors
    /// [`EnvError::ActionLength`], [`EnvError::NonFiniteAction`] or [`EnvError::InvalidDiscreteAction`].
    pub fn validate(&self, action: &[f32]) -> Result<(), EnvError> {
        if action.len() != self.dim() {
            return Err(EnvError::ActionLength { expected: self.dim(), got: action.len(), space: self.to_string() });
        }
        if let Some((index, &value)) = action.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(EnvError::NonFiniteAction { index, value });
        }
        if let Self::Discrete { n } = *self {
            let v = action[0];
            if v < 0.0 || v.fract() != 0.0 || v as usize >= n {
                return Err(EnvError::InvalidDiscreteAction { value: v, n });
            }
        }
        Ok(())
    }

    /// The index of a discrete action after [`ActionSpace::validate`].
    ///
    /// # Errors
    /// As [`ActionSpace::validate`]; also [`EnvError::InvalidDiscreteAction`] on a box space.
    pub fn discrete_index(&self, action: &[f32]) -> Result<usize, EnvError> {
        self.validate(action)?;
        match self {
            Self::Discrete { .. } => Ok(action[0] as usize),
            Self::Box { .. } => Err(EnvError::InvalidDiscreteAction { value: action[0], n: 0 }),
        }
    }

    /// Writes a uniformly random action into `out` (which must have [`ActionSpace::dim`] entries).
    pub fn sample_into(&self, rng: &mut impl Rng, out: &mut [f32]) {
        match self {
            Self::Box { low, high } => {
                for ((o, l), h) in out.iter_mut().zip(low).zip(high) {
                    *o = rng.random_range(*l..=*h);
                }
            }
            Self::Discrete { n } => out[0] = rng.random_range(0..*n) as f32,
        }
    }

    /// A uniformly random action.
    pub fn sample(&self, rng: &mut impl Rng) -> Vec<f32> {
        let mut out = vec![0.0; self.dim()];
        self.sample_into(rng, &mut out);
        out
    }
}

impl std::fmt::Display for ActionSpace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Box { low, .. } => write!(f, "box({})", low.len()),
            Self::Discrete { n } => write!(f, "discrete({n})"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn validation_catches_bad_actions() {
        let b = ActionSpace::uniform_box(3, -1.0, 1.0);
        assert!(b.validate(&[0.0, 5.0, -7.0]).is_ok(), "out-of-box entries are clipped by the env, not errors");
        assert!(matches!(b.validate(&[0.0; 2]), Err(EnvError::ActionLength { expected: 3, got: 2, .. })));
        assert!(matches!(b.validate(&[0.0, f32::NAN, 0.0]), Err(EnvError::NonFiniteAction { index: 1, .. })));
        assert!(matches!(b.validate(&[f32::INFINITY, 0.0, 0.0]), Err(EnvError::NonFiniteAction { index: 0, .. })));
        let d = ActionSpace::Discrete { n: 3 };
        assert_eq!(d.discrete_index(&[2.0]).unwrap(), 2);
        for bad in [3.0, -1.0, 0.5] {
            assert!(matches!(d.validate(&[bad]), Err(EnvError::InvalidDiscreteAction { .. })), "{bad}");
        }
    }

    #[test]
    fn samples_are_valid() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let b = ActionSpace::uniform_box(4, -1.0, 1.0);
        let d = ActionSpace::Discrete { n: 5 };
        for _ in 0..1000 {
            let a = b.sample(&mut rng);
            assert!(a.iter().all(|v| (-1.0..=1.0).contains(v)));
            d.validate(&d.sample(&mut rng)).unwrap();
        }
    }
}
