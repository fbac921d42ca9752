//! The adaptive record: a per-subtask success estimate that scales exploration down as each subtask is learnt.

use serde::{Deserialize, Serialize};

use crate::ExploreError;
use crate::config::{check_num_subtasks, check_unit};

/// Per subtask `k` a success estimate `s_k` in `[0, 1]`, starting at 0 and updated once per epoch from the test
/// run by Polyak averaging: `s_k <- (1 - tau) s_k + tau success_k`.
///
/// Exploration of subtask `k` is scaled by `1 - s_k` ([`AdaptiveRecord::scale`]): a subtask the agent already
/// solves is explored little, one it does not solve is explored fully.
///
/// The record serialises (for checkpoints) as `{ "tau": .., "successes": [..] }`; deserialising checks the same
/// ranges as [`AdaptiveRecord::new`] and [`AdaptiveRecord::update`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RecordData")]
pub struct AdaptiveRecord {
    tau: f32,
    successes: Vec<f32>,
}

/// The unchecked serialised form of [`AdaptiveRecord`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordData {
    tau: f32,
    successes: Vec<f32>,
}

impl TryFrom<RecordData> for AdaptiveRecord {
    type Error = ExploreError;

    fn try_from(data: RecordData) -> Result<Self, ExploreError> {
        let mut record = Self::new(data.successes.len(), data.tau)?;
        check_successes(&data.successes, record.successes.len())?;
        record.successes = data.successes;
        Ok(record)
    }
}

impl AdaptiveRecord {
    /// A record of `num_subtasks` subtasks, every `s_k = 0`, with Polyak rate `tau`.
    ///
    /// # Errors
    /// [`ExploreError::InvalidParameter`] for `num_subtasks` = 0 or `tau` outside `[0, 1]`.
    pub fn new(num_subtasks: usize, tau: f32) -> Result<Self, ExploreError> {
        check_num_subtasks(num_subtasks)?;
        check_unit("tau", tau)?;
        Ok(Self { tau, successes: vec![0.0; num_subtasks] })
    }

    /// Folds one epoch's per-subtask test success rates into the record: `s_k <- (1 - tau) s_k + tau success_k`.
    ///
    /// The result always lies between the old `s_k` and `success_k` (computed in `f64`, then clamped to that
    /// interval, so rounding cannot push it out); `tau = 0` keeps the record and `tau = 1` copies the successes.
    /// Repeated with a constant success and `0 < tau < 1`, `s_k` approaches it geometrically, stopping within an
    /// `f32` rounding step (about 1e-7) of it.
    ///
    /// # Errors
    /// [`ExploreError::SuccessCount`] when `successes` does not have one entry per subtask,
    /// [`ExploreError::InvalidSuccess`] for an entry that is NaN, infinite or outside `[0, 1]`. On error the record
    /// is unchanged.
    pub fn update(&mut self, successes: &[f32]) -> Result<(), ExploreError> {
        check_successes(successes, self.successes.len())?;
        let tau = f64::from(self.tau);
        for (s, &x) in self.successes.iter_mut().zip(successes) {
            let blended = ((1.0 - tau) * f64::from(*s) + tau * f64::from(x)) as f32;
            *s = blended.clamp(s.min(x), s.max(x));
        }
        Ok(())
    }

    /// The success estimate `s_k` of subtask `k`.
    ///
    /// # Errors
    /// [`ExploreError::SubtaskOutOfRange`].
    pub fn success(&self, k: usize) -> Result<f32, ExploreError> {
        self.successes
            .get(k)
            .copied()
            .ok_or(ExploreError::SubtaskOutOfRange { index: k, num_subtasks: self.successes.len() })
    }

    /// The exploration scale `1 - s_k` of subtask `k`.
    ///
    /// # Errors
    /// [`ExploreError::SubtaskOutOfRange`].
    pub fn scale(&self, k: usize) -> Result<f32, ExploreError> {
        self.success(k).map(|s| 1.0 - s)
    }

    /// Every `s_k`, in subtask order.
    #[must_use]
    pub fn successes(&self) -> &[f32] {
        &self.successes
    }

    /// Number of subtasks.
    #[must_use]
    pub fn num_subtasks(&self) -> usize {
        self.successes.len()
    }

    /// The Polyak rate.
    #[must_use]
    pub fn tau(&self) -> f32 {
        self.tau
    }
}

/// Checks a vector of success rates: one per subtask, each in `[0, 1]`.
pub(crate) fn check_successes(successes: &[f32], expected: usize) -> Result<(), ExploreError> {
    if successes.len() != expected {
        return Err(ExploreError::SuccessCount { expected, got: successes.len() });
    }
    match successes.iter().enumerate().find(|(_, v)| !(0.0..=1.0).contains(*v)) {
        Some((index, &value)) => Err(ExploreError::InvalidSuccess { index, value }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_at_zero_and_follows_the_reference_rule() {
        let mut r = AdaptiveRecord::new(3, 0.3).unwrap();
        assert_eq!(r.successes(), &[0.0; 3]);
        r.update(&[1.0, 0.5, 0.0]).unwrap();
        assert_eq!(r.successes(), &[0.3, 0.15, 0.0]);
        r.update(&[1.0, 0.5, 0.0]).unwrap();
        // 0.7 * 0.3 + 0.3 = 0.51; 0.7 * 0.15 + 0.15 = 0.255.
        assert!((r.success(0).unwrap() - 0.51).abs() < 1e-6);
        assert!((r.success(1).unwrap() - 0.255).abs() < 1e-6);
        assert!((r.scale(0).unwrap() - 0.49).abs() < 1e-6);
        assert_eq!(r.num_subtasks(), 3);
        assert_eq!(r.tau(), 0.3);
    }

    #[test]
    fn a_failed_update_leaves_the_record_alone() {
        let mut r = AdaptiveRecord::new(2, 0.3).unwrap();
        r.update(&[1.0, 1.0]).unwrap();
        let before = r.clone();
        assert!(r.update(&[0.5, f32::NAN]).is_err());
        assert!(r.update(&[0.5]).is_err());
        assert_eq!(r, before);
    }

    #[test]
    fn serde_round_trip_and_checked_deserialisation() {
        let mut r = AdaptiveRecord::new(4, 0.3).unwrap();
        r.update(&[1.0, 0.25, 0.0, 0.7]).unwrap();
        let json = serde_json::to_string(&r).unwrap();
        assert_eq!(serde_json::from_str::<AdaptiveRecord>(&json).unwrap(), r);
        for bad in [
            r#"{"tau": 0.3, "successes": [0.5, 1.5]}"#,
            r#"{"tau": 1.3, "successes": [0.5]}"#,
            r#"{"tau": 0.3, "successes": []}"#,
            r#"{"tau": 0.3, "successes": [0.5], "extra": 1}"#,
        ] {
            assert!(serde_json::from_str::<AdaptiveRecord>(bad).is_err(), "{bad}");
        }
    }
}
