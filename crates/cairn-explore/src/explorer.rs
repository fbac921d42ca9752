//! The explorer: a validated strategy plus an optional adaptive record, turning policy outputs into behaviour
//! actions.

use cairn_env::ActionSpace;
use rand::Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::record::check_successes;
use crate::{AdaptiveRecord, ExplorationConfig, ExploreError, Strategy};

/// The exploration parameters in force for one subtask at one moment, as the trainer logs them.
///
/// Every strategy fills all three fields; a field the strategy does not use holds its neutral value (epsilon 0,
/// sigma 0, std scale 1), so "no exploration of this kind" reads the same for every strategy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExplorationParameters {
    /// Probability of a uniformly random action: `eps_k` (epsilon-Gaussian, epsilon-greedy), else 0.
    pub epsilon: f32,
    /// Std of the Gaussian noise added to the policy action, in action units: `sigma_k` (Gaussian,
    /// epsilon-Gaussian), else 0.
    pub sigma: f32,
    /// Factor on the stochastic policy's std: `1 - s_k` with the adaptive record, 1 without (policy-std), else 1.
    pub std_scale: f32,
}

/// A strategy with its parameters and, for adaptive exploration, the per-subtask [`AdaptiveRecord`]; built by
/// [`ExplorationConfig::init`].
///
/// Every method takes the index of the subtask the current step pursues (`0..num_subtasks`); episodes that are not
/// demonstrated pursue the final goal and so use the last index, `num_subtasks - 1` (the caller's concern). The
/// index is checked with or without the adaptive record. Methods that return an error leave their inputs
/// unchanged and draw nothing from the random number generator.
#[derive(Debug, Clone, PartialEq)]
pub struct Explorer {
    config: ExplorationConfig,
    num_subtasks: usize,
    record: Option<AdaptiveRecord>,
}

impl Explorer {
    /// Assembles an explorer from a validated configuration.
    pub(crate) fn from_parts(config: ExplorationConfig, num_subtasks: usize, record: Option<AdaptiveRecord>) -> Self {
        Self { config, num_subtasks, record }
    }

    /// The configuration the explorer was built from.
    #[must_use]
    pub fn config(&self) -> &ExplorationConfig {
        &self.config
    }

    /// The strategy.
    #[must_use]
    pub fn strategy(&self) -> Strategy {
        self.config.strategy
    }

    /// Number of subtasks.
    #[must_use]
    pub fn num_subtasks(&self) -> usize {
        self.num_subtasks
    }

    /// The adaptive record, when the configuration is adaptive (save it in checkpoints).
    #[must_use]
    pub fn record(&self) -> Option<&AdaptiveRecord> {
        self.record.as_ref()
    }

    /// Puts back a record saved from this explorer's twin (resuming from a checkpoint).
    ///
    /// # Errors
    /// [`ExploreError::RecordMismatch`] when the explorer is not adaptive, or the record's number of subtasks or tau
    /// differ from the explorer's.
    pub fn restore_record(&mut self, record: AdaptiveRecord) -> Result<(), ExploreError> {
        let reason = if !self.config.adaptive {
            "the explorer is not adaptive (`adaptive` = false)".to_owned()
        } else if record.num_subtasks() != self.num_subtasks {
            format!("the record has {} subtasks, the explorer {}", record.num_subtasks(), self.num_subtasks)
        } else if record.tau() != self.config.tau {
            format!("the record's tau is {}, the configuration's is {}", record.tau(), self.config.tau)
        } else {
            self.record = Some(record);
            return Ok(());
        };
        Err(ExploreError::RecordMismatch { reason })
    }

    /// Folds one epoch's per-subtask test success rates (chained test mode) into the adaptive record; see
    /// [`AdaptiveRecord::update`]. Without the adaptive record the rates are checked and otherwise ignored, so a
    /// trainer can call this every epoch whatever the configuration.
    ///
    /// # Errors
    /// [`ExploreError::SuccessCount`] or [`ExploreError::InvalidSuccess`].
    pub fn update(&mut self, successes: &[f32]) -> Result<(), ExploreError> {
        match &mut self.record {
            Some(record) => record.update(successes),
            None => check_successes(successes, self.num_subtasks),
        }
    }

    /// The parameters in force for `subtask` after `env_steps` environment steps (only epsilon-greedy without the
    /// adaptive record reads `env_steps`):
    ///
    /// | strategy | epsilon | sigma | std scale |
    /// |---|---|---|---|
    /// | Gaussian | 0 | `sigma (1 - s_k)` | 1 |
    /// | epsilon-Gaussian | `epsilon (1 - s_k)` | `sigma (1 - s_k)` | 1 |
    /// | epsilon-greedy, adaptive | `end + (start - end) (1 - s_k)` | 0 | 1 |
    /// | epsilon-greedy, not adaptive | `end + (start - end) exp(-env_steps / decay_steps)` | 0 | 1 |
    /// | policy std | 0 | 0 | `1 - s_k` |
    ///
    /// Without the adaptive record, `1 - s_k` is read as 1.
    ///
    /// # Errors
    /// [`ExploreError::SubtaskOutOfRange`].
    pub fn parameters(&self, subtask: usize, env_steps: u64) -> Result<ExplorationParameters, ExploreError> {
        let scale = self.scale(subtask)?;
        let c = &self.config;
        let k = scale.unwrap_or(1.0);
        let (epsilon, sigma, std_scale) = match c.strategy {
            Strategy::Gaussian => (0.0, c.sigma * k, 1.0),
            Strategy::EpsilonGaussian => (c.epsilon * k, c.sigma * k, 1.0),
            Strategy::EpsilonGreedy => {
                let weight = match scale {
                    Some(k) => f64::from(k),
                    None => (-(env_steps as f64) / c.greedy_decay_steps).exp(),
                };
                let (start, end) = (f64::from(c.greedy_epsilon_start), f64::from(c.greedy_epsilon_end));
                let eps = (end + (start - end) * weight) as f32;
                let (lo, hi) = (
                    c.greedy_epsilon_start.min(c.greedy_epsilon_end),
                    c.greedy_epsilon_start.max(c.greedy_epsilon_end),
                );
                (eps.clamp(lo, hi), 0.0, 1.0)
            }
            Strategy::PolicyStd => (0.0, 0.0, k),
        };
        Ok(ExplorationParameters { epsilon, sigma, std_scale })
    }

    /// The factor by which a stochastic policy's std is multiplied for `subtask`: `1 - s_k` for the policy-std
    /// strategy with the adaptive record, 1 otherwise. Learning uses the unscaled policy; tests use its mean.
    ///
    /// # Errors
    /// [`ExploreError::SubtaskOutOfRange`].
    pub fn std_scale(&self, subtask: usize) -> Result<f32, ExploreError> {
        self.parameters(subtask, 0).map(|p| p.std_scale)
    }

    /// Turns the policy's continuous action into the behaviour action, in place: with probability `epsilon` a
    /// uniformly random action in the box, else the action plus Gaussian noise of std `sigma` (in action units) on
    /// each entry; the result is always clipped to the box (so the policy-std strategy only clips).
    ///
    /// # Errors
    /// [`ExploreError::WrongActionKind`] for the epsilon-greedy strategy or a discrete space,
    /// [`ExploreError::InvalidBounds`], [`ExploreError::ActionLength`], [`ExploreError::NonFiniteAction`] (a NaN or
    /// infinite policy output) or [`ExploreError::SubtaskOutOfRange`]; the action is then unchanged.
    pub fn perturb_continuous(
        &self,
        action: &mut [f32],
        space: &ActionSpace,
        subtask: usize,
        rng: &mut impl Rng,
    ) -> Result<(), ExploreError> {
        self.perturb_batch(action, space, &[subtask], rng)
    }

    /// [`Explorer::perturb_continuous`] for a batch: `actions` holds `subtasks.len()` actions one after the other
    /// (row-major, `subtasks.len() x dim`), and action `i` pursues `subtasks[i]`. Everything is checked before any
    /// action is touched.
    ///
    /// # Errors
    /// As [`Explorer::perturb_continuous`]; [`ExploreError::BatchLength`] when the number of actions and of subtask
    /// indices differ. [`ExploreError::NonFiniteAction`] gives the index within `actions`.
    pub fn perturb_batch(
        &self,
        actions: &mut [f32],
        space: &ActionSpace,
        subtasks: &[usize],
        rng: &mut impl Rng,
    ) -> Result<(), ExploreError> {
        self.expect(false)?;
        let (low, high) = box_bounds(self.config.strategy, space)?;
        let dim = low.len();
        if actions.len() != subtasks.len() * dim {
            return Err(if dim > 0 && actions.len().is_multiple_of(dim) {
                ExploreError::BatchLength { actions: actions.len() / dim, subtasks: subtasks.len() }
            } else {
                ExploreError::ActionLength { expected: subtasks.len() * dim, got: actions.len() }
            });
        }
        for &subtask in subtasks {
            self.check_subtask(subtask)?;
        }
        if let Some((index, &value)) = actions.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ExploreError::NonFiniteAction { index, value });
        }
        if dim == 0 {
            return Ok(());
        }
        for (action, &subtask) in actions.chunks_exact_mut(dim).zip(subtasks) {
            let p = self.parameters(subtask, 0)?;
            if p.epsilon > 0.0 && rng.random_bool(f64::from(p.epsilon)) {
                space.sample_into(rng, action);
                continue;
            }
            for ((a, &l), &h) in action.iter_mut().zip(low).zip(high) {
                let noise = if p.sigma > 0.0 { p.sigma * rng.sample::<f32, _>(StandardNormal) } else { 0.0 };
                *a = (*a + noise).clamp(l, h);
            }
        }
        Ok(())
    }

    /// The behaviour action for a discrete policy: with probability `epsilon` a uniformly random action in
    /// `0..n_actions` (which may be the greedy one), else `greedy_action`. `env_steps` is the number of environment
    /// steps taken so far (read by the time decay of the non-adaptive epsilon-greedy strategy).
    ///
    /// # Errors
    /// [`ExploreError::WrongActionKind`] for a continuous strategy, [`ExploreError::InvalidDiscreteAction`] when
    /// `greedy_action >= n_actions`, or [`ExploreError::SubtaskOutOfRange`].
    pub fn choose_discrete(
        &self,
        greedy_action: usize,
        n_actions: usize,
        subtask: usize,
        env_steps: u64,
        rng: &mut impl Rng,
    ) -> Result<usize, ExploreError> {
        let mut action = [greedy_action];
        self.choose_discrete_batch(&mut action, n_actions, &[subtask], env_steps, rng)?;
        Ok(action[0])
    }

    /// [`Explorer::choose_discrete`] for a batch, in place: `actions[i]` holds the greedy action of the `i`-th
    /// env on entry and its behaviour action on return; action `i` pursues `subtasks[i]`. Everything is checked
    /// before any action is touched.
    ///
    /// # Errors
    /// As [`Explorer::choose_discrete`]; [`ExploreError::BatchLength`] when the lengths differ.
    pub fn choose_discrete_batch(
        &self,
        actions: &mut [usize],
        n_actions: usize,
        subtasks: &[usize],
        env_steps: u64,
        rng: &mut impl Rng,
    ) -> Result<(), ExploreError> {
        self.expect(true)?;
        if actions.len() != subtasks.len() {
            return Err(ExploreError::BatchLength { actions: actions.len(), subtasks: subtasks.len() });
        }
        if let Some(&action) = actions.iter().find(|&&a| a >= n_actions) {
            return Err(ExploreError::InvalidDiscreteAction { action, n: n_actions });
        }
        for &subtask in subtasks {
            self.check_subtask(subtask)?;
        }
        for (action, &subtask) in actions.iter_mut().zip(subtasks) {
            let epsilon = self.parameters(subtask, env_steps)?.epsilon;
            if epsilon > 0.0 && rng.random_bool(f64::from(epsilon)) {
                *action = rng.random_range(0..n_actions);
            }
        }
        Ok(())
    }

    /// `Some(1 - s_k)` with the adaptive record, `None` without; checks the index either way.
    fn scale(&self, subtask: usize) -> Result<Option<f32>, ExploreError> {
        self.check_subtask(subtask)?;
        self.record.as_ref().map(|r| r.scale(subtask)).transpose()
    }

    fn check_subtask(&self, subtask: usize) -> Result<(), ExploreError> {
        if subtask < self.num_subtasks {
            Ok(())
        } else {
            Err(ExploreError::SubtaskOutOfRange { index: subtask, num_subtasks: self.num_subtasks })
        }
    }

    /// Checks that the strategy acts on the asked kind of action.
    fn expect(&self, discrete: bool) -> Result<(), ExploreError> {
        let strategy = self.config.strategy;
        if strategy.is_discrete() == discrete {
            Ok(())
        } else {
            Err(ExploreError::WrongActionKind {
                strategy,
                handles: kind_name(strategy.is_discrete()),
                asked: kind_name(discrete),
            })
        }
    }
}

fn kind_name(discrete: bool) -> &'static str {
    if discrete { "discrete" } else { "continuous" }
}

/// The bounds of a box space, checked: equal lengths, finite, `low <= high`.
fn box_bounds(strategy: Strategy, space: &ActionSpace) -> Result<(&[f32], &[f32]), ExploreError> {
    let ActionSpace::Box { low, high } = space else {
        return Err(ExploreError::WrongActionKind { strategy, handles: "continuous", asked: "discrete" });
    };
    for index in 0..low.len().max(high.len()) {
        let l = low.get(index).copied().unwrap_or(f32::NAN);
        let h = high.get(index).copied().unwrap_or(f32::NAN);
        if !(l.is_finite() && h.is_finite() && l <= h) {
            return Err(ExploreError::InvalidBounds { index, low: l, high: h });
        }
    }
    Ok((low, high))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn explorer(strategy: Strategy, adaptive: bool, n: usize) -> Explorer {
        ExplorationConfig::new(strategy).with_adaptive(adaptive).init(n).unwrap()
    }

    #[test]
    fn parameters_follow_the_reference_table() {
        let mut e = explorer(Strategy::EpsilonGaussian, true, 2);
        let p = e.parameters(1, 0).unwrap();
        assert_eq!((p.epsilon, p.sigma, p.std_scale), (0.2, 0.05, 1.0));
        e.update(&[1.0, 0.0]).unwrap(); // s = [0.3, 0]
        let p = e.parameters(0, 0).unwrap();
        assert!((p.epsilon - 0.14).abs() < 1e-6 && (p.sigma - 0.035).abs() < 1e-6, "{p:?}");

        let g = explorer(Strategy::Gaussian, false, 1);
        assert_eq!(g.parameters(0, 123).unwrap(), ExplorationParameters { epsilon: 0.0, sigma: 0.05, std_scale: 1.0 });

        let mut s = explorer(Strategy::PolicyStd, true, 1);
        s.update(&[0.5]).unwrap();
        assert!((s.std_scale(0).unwrap() - 0.85).abs() < 1e-6);
        assert_eq!(explorer(Strategy::PolicyStd, false, 1).std_scale(0).unwrap(), 1.0);
        assert_eq!(explorer(Strategy::EpsilonGaussian, true, 1).std_scale(0).unwrap(), 1.0);
    }

    #[test]
    fn policy_std_only_clips() {
        let e = explorer(Strategy::PolicyStd, false, 1);
        let space = ActionSpace::uniform_box(3, -1.0, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let mut a = [0.5, 3.0, -2.0];
        e.perturb_continuous(&mut a, &space, 0, &mut rng).unwrap();
        assert_eq!(a, [0.5, 1.0, -1.0]);
    }

    #[test]
    fn an_error_draws_nothing_and_changes_nothing() {
        let e = explorer(Strategy::EpsilonGaussian, false, 2);
        let space = ActionSpace::uniform_box(2, -1.0, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut twin = rng.clone();
        let mut actions = [0.1, 0.2, 0.3, f32::NAN];
        let before = actions;
        let err = e.perturb_batch(&mut actions, &space, &[0, 1], &mut rng).unwrap_err();
        assert!(matches!(err, ExploreError::NonFiniteAction { index: 3, value } if value.is_nan()), "{err}");
        assert!(e.perturb_batch(&mut actions[..2], &space, &[0, 2], &mut rng).is_err());
        assert_eq!(actions[..3], before[..3]);
        assert!(actions[3].is_nan());
        assert_eq!(rng.random::<u64>(), twin.random::<u64>());
    }
}
