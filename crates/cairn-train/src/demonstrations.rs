//! Motion-level demonstrations (variants `mo` and `admo`): successful recorded episodes in a replay buffer of their
//! own, beside HER's, sampled as a share of every update batch and relabelled like the agent's own episodes, with
//! the learner's behaviour-cloning term (and Q-filter) on those rows (Nair et al. 2018, "Overcoming exploration in
//! reinforcement learning with demonstrations"; the paper's second named future work, abstract plus motion-level
//! demonstrations, is `admo`).
//!
//! The episodes come from the task's scripted solver (recorded at the run's start, the same every time: a resumed
//! run records them again and checks they did not change) or from a file of recorded episodes with actions
//! (`cairn record`, or a user's own in the format of `cairn_decompose::episodes`).

use std::path::Path;

use cairn_demo::Task;
use cairn_env::EnvSpec;
use cairn_her::{Fnv1a64, HerConfig, ReplayBuffer, Shapes};
use serde::{Deserialize, Serialize};

use crate::TrainError;

/// The most demonstration episodes a run may ask for.
pub const MAX_DEMONSTRATION_EPISODES: usize = 100_000;

/// `[demonstrations]`: where the motion-level demonstrations come from and how much of every batch they are. Read
/// only by the variants `mo` and `admo`; the cloning term's weight and filter are the learner's (`[ddpg.cloning]`,
/// `[sac.cloning]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DemonstrationsConfig {
    /// Successful episodes in the demonstration buffer (Nair et al. record 100 for their stacking tasks; the
    /// issue's default). With `from`, at most this many of the file's, the first.
    pub episodes: usize,
    /// The share of every update batch drawn from the demonstrations (Nair et al.: 128 of 1024, 0.125), rounded to
    /// whole rows, at least one and at most all but one.
    pub batch_share: f64,
    /// Gaussian noise (standard deviation) on the scripted solver's actions while recording, clipped to the action
    /// space; the recorded actions are the noisy ones the env received (0: the solver's own).
    pub noise: f32,
    /// The reset seed of the first recorded episode; episode i tries seeds from `first_seed + i` on until enough
    /// succeed. Apart from the seeds of training and tests (which derive from the run's seed) by default.
    pub first_seed: u64,
    /// A file of recorded episodes with actions (JSON lines, `cairn record`'s format) instead of the solver.
    pub from: Option<String>,
    /// Record the solver in closed loop (deciding every action from the state, correcting the noise) instead of
    /// replaying its plan with `noise` added; the same episodes without noise (default off: the plan, as recorded
    /// before the option existed).
    pub closed_loop: bool,
    /// The share of training episodes that start in a state of a scripted demonstration instead of the reset
    /// state (Nair et al. 2018's resets to demonstration states; 0, the default: every episode from the reset, as
    /// the paper). Such an episode's reset is replayed under the task's scripted solver (never the file's
    /// episodes, whose env states cannot be restored) until a subgoal drawn uniformly from the second to the last
    /// is current; the agent goes on from there, demonstrated episodes handed the subgoals from that one on.
    pub starts: f64,
    /// Which subgoals such a start hands over at (`"uniform"`, the default: any from the second to the last).
    pub starts_from: StartsFrom,
    /// Under `starts_from = "front"`, the chained test success below which a subgoal is the chain's front (0.9,
    /// the success the runs aim at and `schedule.early_stop_success`'s default).
    pub front_success: f64,
}

/// `demonstrations.starts_from`: where in the chain the starts in demonstration states hand over.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartsFrom {
    /// At a subgoal drawn uniformly from the second to the last.
    #[default]
    Uniform,
    /// At a subgoal drawn uniformly from the chain's front to the last: the front is the first subgoal whose
    /// chained test at the end of the last epoch was below `demonstrations.front_success` (the second subgoal at
    /// the least, and before the first test; the last when every test is above). The starts follow the chain as
    /// it closes, practising the subgoals the agent's own episodes seldom reach (a reverse curriculum, as Florensa
    /// et al. 2017 grow theirs backwards from the goal).
    Front,
}

impl StartsFrom {
    /// The first subgoal a start may hand over at, of `subgoals` (at least two), given the last epoch's chained
    /// test success per subgoal (`chained`, empty before the first test) and the front's threshold.
    #[must_use]
    pub fn first_subgoal(self, chained: &[f32], front_success: f64, subgoals: usize) -> usize {
        let last = subgoals.saturating_sub(1).max(1);
        match self {
            Self::Uniform => 1,
            Self::Front if chained.is_empty() => 1,
            // Compared as the test's own f32, so that 27 of 30 is at 0.9.
            Self::Front => chained.iter().position(|&s| s < front_success as f32).unwrap_or(last).clamp(1, last),
        }
    }
}

impl Default for DemonstrationsConfig {
    fn default() -> Self {
        Self {
            episodes: 100,
            batch_share: 0.125,
            noise: 0.0,
            first_seed: 1_000_000,
            from: None,
            closed_loop: false,
            starts: 0.0,
            starts_from: StartsFrom::Uniform,
            front_success: 0.9,
        }
    }
}

impl DemonstrationsConfig {
    /// Whether every key is at its default (the table is then left out of `config.toml`).
    #[must_use]
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every range.
    ///
    /// # Errors
    /// [`TrainError::OutOfRange`] naming the key.
    pub fn validate(&self) -> Result<(), TrainError> {
        if !(1..=MAX_DEMONSTRATION_EPISODES).contains(&self.episodes) {
            let allowed = format!("1 to {MAX_DEMONSTRATION_EPISODES}");
            return Err(TrainError::out_of_range("demonstrations.episodes", self.episodes, allowed));
        }
        if !(self.batch_share > 0.0 && self.batch_share < 1.0) {
            return Err(TrainError::out_of_range("demonstrations.batch_share", self.batch_share, "0 < share < 1"));
        }
        if !(0.0..=1.0).contains(&self.noise) {
            return Err(TrainError::out_of_range("demonstrations.noise", self.noise, "0 to 1"));
        }
        if !(0.0..=1.0).contains(&self.starts) {
            return Err(TrainError::out_of_range("demonstrations.starts", self.starts, "0 to 1"));
        }
        if !(0.0..=1.0).contains(&self.front_success) {
            return Err(TrainError::out_of_range("demonstrations.front_success", self.front_success, "0 to 1"));
        }
        Ok(())
    }

    /// The demonstration rows of a batch of `batch_size` (at least 1, at most `batch_size - 1`; 0 for a batch of
    /// one row, which has no room for both).
    #[must_use]
    pub fn rows(&self, batch_size: usize) -> usize {
        if batch_size < 2 {
            return 0;
        }
        ((batch_size as f64 * self.batch_share).round() as usize).clamp(1, batch_size - 1)
    }
}

/// The demonstration buffer of a run, and how many rows of each batch it gives.
pub(crate) struct Demonstrations {
    /// The replayed episodes, relabelled by the run's HER configuration.
    pub buffer: ReplayBuffer,
    /// Rows of every batch drawn from it.
    pub rows: usize,
    /// Episodes in it.
    pub episodes: usize,
    /// Where they came from, in words (`the scripted solver, seeds from 1000000`, a file).
    pub source: String,
    /// A checksum of every value of every episode: a resumed run must replay the same ones.
    pub digest: u64,
}

impl Demonstrations {
    /// Records (or reads) the demonstrations of a run of `task` and fills their buffer.
    ///
    /// # Errors
    /// [`TrainError::Demonstrations`] when the solver or the file gives no usable episodes (naming why).
    pub(crate) fn load(
        config: &DemonstrationsConfig,
        her: &HerConfig,
        batch_size: usize,
        task: &Task,
        spec: &EnvSpec,
        subtask: u16,
    ) -> Result<Self, TrainError> {
        let fail = |message: String| TrainError::Demonstrations { message };
        if config.starts > 0.0 && !task.has_scripted() {
            return Err(fail(format!(
                "`demonstrations.starts` = {} needs a scripted solver to replay, and task `{}` has none",
                config.starts,
                task.name()
            )));
        }
        let (mut recorded, source) = match &config.from {
            Some(file) => (read(Path::new(file), spec).map_err(fail)?, format!("the file {file}")),
            None => {
                let options = cairn_decompose::RecordOptions {
                    episodes: config.episodes,
                    first_seed: config.first_seed,
                    noise: config.noise,
                    closed_loop: config.closed_loop,
                    ..cairn_decompose::RecordOptions::default()
                };
                let recorded = cairn_decompose::record(task, &options).map_err(|e| fail(e.to_string()))?;
                let how = if config.closed_loop { " in closed loop" } else { "" };
                (recorded, format!("task `{}`'s scripted solver{how}, seeds from {}", task.name(), config.first_seed))
            }
        };
        recorded.episodes.truncate(config.episodes);
        let action_dim = spec.action_space.dim();
        let episodes: Vec<cairn_env::Episode> = recorded
            .episodes
            .iter()
            .enumerate()
            .map(|(i, e)| e.to_episode(i, action_dim, subtask))
            .collect::<Result<_, _>>()
            .map_err(|e| fail(format!("{source}: {e}")))?;
        let states: usize = episodes.iter().map(|e| e.len() + 1).sum();
        let capacity = states + 1;
        let mut buffer = ReplayBuffer::new(Shapes::of_spec(spec), HerConfig { capacity, ..*her })?;
        let mut digest = Fnv1a64::new();
        for episode in &episodes {
            buffer.push(episode)?;
            hash_floats(&mut digest, &episode.observations);
            hash_floats(&mut digest, &episode.achieved_goals);
            hash_floats(&mut digest, &episode.desired_goals);
            hash_floats(&mut digest, &episode.actions);
        }
        Ok(Self { buffer, rows: config.rows(batch_size), episodes: episodes.len(), source, digest: digest.finish() })
    }
}

/// The episodes of a file, checked against the env: its layouts and its action's width.
fn read(path: &Path, spec: &EnvSpec) -> Result<cairn_decompose::Episodes, String> {
    let episodes = cairn_decompose::Episodes::read_file(path).map_err(|e| e.to_string())?;
    let file = path.display();
    if episodes.observation_layout != spec.observation_layout || episodes.goal_layout != spec.goal_layout {
        return Err(format!("{file}: its episodes are of another env's layouts than `{}`'s", spec.name));
    }
    if let Some(width) = episodes.action_dim
        && width != spec.action_space.dim()
    {
        return Err(format!("{file}: actions of {width} values; `{}` takes {}", spec.name, spec.action_space.dim()));
    }
    if episodes.episodes.is_empty() {
        return Err(format!("{file}: no episodes"));
    }
    Ok(episodes)
}

/// Feeds the bits of `values` (little-endian) to `hash`.
fn hash_floats(hash: &mut Fnv1a64, values: &[f32]) {
    for value in values {
        hash.update(&value.to_bits().to_le_bytes());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_share_is_whole_rows_between_one_and_all_but_one() {
        let config = DemonstrationsConfig::default();
        assert_eq!(config.rows(128), 16);
        assert_eq!(config.rows(1024), 128);
        assert_eq!(config.rows(4), 1);
        assert_eq!(config.rows(1), 0);
        let most = DemonstrationsConfig { batch_share: 0.99, ..config };
        assert_eq!(most.rows(10), 9);
    }

    #[test]
    fn out_of_range_values_name_their_key() {
        let config = DemonstrationsConfig::default();
        config.validate().unwrap();
        for (bad, key) in [
            (DemonstrationsConfig { episodes: 0, ..config.clone() }, "demonstrations.episodes"),
            (DemonstrationsConfig { batch_share: 1.0, ..config.clone() }, "demonstrations.batch_share"),
            (DemonstrationsConfig { batch_share: f64::NAN, ..config.clone() }, "demonstrations.batch_share"),
            (DemonstrationsConfig { noise: -0.1, ..config.clone() }, "demonstrations.noise"),
            (DemonstrationsConfig { starts: 1.5, ..config.clone() }, "demonstrations.starts"),
            (DemonstrationsConfig { starts: f64::NAN, ..config.clone() }, "demonstrations.starts"),
            (DemonstrationsConfig { front_success: 1.1, ..config.clone() }, "demonstrations.front_success"),
        ] {
            assert!(bad.validate().unwrap_err().to_string().contains(key), "{key}");
        }
    }

    #[test]
    fn the_front_is_the_first_subgoal_tested_below_its_threshold() {
        let front = |chained: &[f32], threshold: f64| StartsFrom::Front.first_subgoal(chained, threshold, 6);
        assert_eq!(front(&[1.0, 0.93, 0.9, 0.6, 0.1, 0.0], 0.9), 3);
        // 27 of 30 is at 0.9, not below it.
        assert_eq!(front(&[27.0 / 30.0, 0.5, 0.0, 0.0, 0.0, 0.0], 0.9), 1);
        // The first subgoal is never handed over at: the reset state is its start.
        assert_eq!(front(&[0.2, 0.0, 0.0, 0.0, 0.0, 0.0], 0.9), 1);
        assert_eq!(front(&[1.0; 6], 0.9), 5);
        assert_eq!(front(&[0.0; 6], 0.0), 5);
        assert_eq!(front(&[], 0.9), 1);
        for chained in [vec![0.95, 0.2, 0.1, 0.0, 0.0, 0.0], vec![]] {
            assert_eq!(StartsFrom::Uniform.first_subgoal(&chained, 0.9, 6), 1);
        }
        assert_eq!(StartsFrom::Front.first_subgoal(&[1.0, 1.0], 0.9, 2), 1);
    }

    #[test]
    fn starts_from_reads_its_names_and_refuses_others() {
        let read = |text: &str| toml::from_str::<DemonstrationsConfig>(text);
        assert_eq!(read("starts_from = \"front\"").unwrap().starts_from, StartsFrom::Front);
        assert_eq!(read("").unwrap().starts_from, StartsFrom::Uniform);
        assert!(read("starts_from = \"back\"").unwrap_err().to_string().contains("back"));
    }
}
