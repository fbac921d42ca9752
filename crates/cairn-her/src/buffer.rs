//! Episode storage: a ring of preallocated state rows, oldest episodes dropped whole.

use std::fmt;

use cairn_env::Episode;

use crate::{HerConfig, HerError, Shapes};

/// The paper's `gamma`, the n-step discount until [`ReplayBuffer::set_discount`] is called.
const DEFAULT_DISCOUNT: f32 = 0.98;

/// The bookkeeping of one state row: which episode it belongs to and where in it.
///
/// 24 bytes: 19 used, 5 of padding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct RowMeta {
    /// The id the episode was given when pushed.
    pub(crate) episode_id: u64,
    /// Index of this state in its episode, `0 ..= episode_len`.
    pub(crate) step: u32,
    /// Transitions of the episode (`T`).
    pub(crate) episode_len: u32,
    /// Subtask of the transition leaving this state (0 for the last state).
    pub(crate) subtask: u16,
    /// Whether the episode's last transition reached a terminal state.
    pub(crate) terminated: bool,
}

impl RowMeta {
    /// Whether a transition leaves this state (it is not its episode's last state).
    pub(crate) const fn starts_transition(&self) -> bool {
        self.step < self.episode_len
    }
}

/// A hindsight experience replay buffer: whole episodes in one ring of preallocated state rows.
///
/// See the crate docs for the layout and the sampling rules. `PartialEq` compares contents: shapes, configuration,
/// the stored episodes in insertion order and the next episode id, not where in the ring they lie.
#[derive(Clone)]
pub struct ReplayBuffer {
    pub(crate) shapes: Shapes,
    pub(crate) config: HerConfig,
    /// `capacity x row_width` floats: per state row observation, achieved goal, desired goal, action.
    pub(crate) values: Vec<f32>,
    /// `capacity` rows of bookkeeping.
    pub(crate) meta: Vec<RowMeta>,
    /// Ring index of the oldest stored state row.
    pub(crate) tail: usize,
    /// State rows in use, from `tail` on (wrapping).
    pub(crate) rows: usize,
    /// Episodes stored.
    pub(crate) episodes: usize,
    /// Transitions stored (`rows - episodes`).
    pub(crate) transitions: usize,
    /// The id the next pushed episode gets.
    pub(crate) next_episode_id: u64,
    /// The discount of n-step rewards (`config.n_step > 1`).
    pub(crate) discount: f32,
}

impl ReplayBuffer {
    /// An empty buffer for vectors of `shapes`, with all `config.capacity` state rows allocated now.
    ///
    /// # Errors
    /// [`HerError::InvalidShape`] or [`HerError::InvalidConfig`] for out-of-range values, [`HerError::Allocation`] when
    /// the memory cannot be had.
    pub fn new(shapes: Shapes, config: HerConfig) -> Result<Self, HerError> {
        shapes.validate()?;
        config.validate()?;
        let capacity = config.capacity;
        let too_big =
            || HerError::Allocation { bytes: capacity.saturating_mul(shapes.row_bytes()), rows: capacity, shapes };
        let floats = capacity.checked_mul(shapes.row_width()).ok_or_else(too_big)?;
        capacity.checked_mul(shapes.row_bytes()).ok_or_else(too_big)?;
        let mut values = Vec::new();
        values.try_reserve_exact(floats).map_err(|_| too_big())?;
        values.resize(floats, 0.0);
        let mut meta = Vec::new();
        meta.try_reserve_exact(capacity).map_err(|_| too_big())?;
        meta.resize(capacity, RowMeta::default());
        Ok(Self {
            shapes,
            config,
            values,
            meta,
            tail: 0,
            rows: 0,
            episodes: 0,
            transitions: 0,
            next_episode_id: 0,
            discount: DEFAULT_DISCOUNT,
        })
    }

    /// The bytes a buffer of `capacity` state rows of `shapes` holds: `capacity * shapes.row_bytes()`.
    ///
    /// ```
    /// use cairn_her::{ReplayBuffer, Shapes};
    /// // ChestPush, the reference's 1e6 rows: 268 MB, about 256 MiB.
    /// assert_eq!(ReplayBuffer::memory_bytes_for(Shapes::new(44, 7, 3), 1_000_000), 268_000_000);
    /// ```
    #[must_use]
    pub const fn memory_bytes_for(shapes: Shapes, capacity: usize) -> usize {
        capacity.saturating_mul(shapes.row_bytes())
    }

    /// The bytes of storage this buffer holds (its arrays; the struct itself adds under 200 bytes).
    #[must_use]
    pub fn memory_bytes(&self) -> usize {
        self.values.capacity() * size_of::<f32>() + self.meta.capacity() * size_of::<RowMeta>()
    }

    /// The widths of the stored vectors.
    #[must_use]
    pub fn shapes(&self) -> Shapes {
        self.shapes
    }

    /// The configuration the buffer was made with.
    #[must_use]
    pub fn config(&self) -> &HerConfig {
        &self.config
    }

    /// The discount `gamma` of the rewards an n-step row sums ([`HerConfig::n_step`]); unused for one-step rows.
    /// Default 0.98, the paper's `gamma`; set the learner's with [`ReplayBuffer::set_discount`].
    #[must_use]
    pub fn discount(&self) -> f32 {
        self.discount
    }

    /// Sets the discount of n-step rewards: the learner's `gamma`, so that a row's summed reward and its bootstrap
    /// `gamma^m` agree. Not saved with the buffer and not compared by `==` (a learner's setting, not contents).
    ///
    /// # Errors
    /// [`HerError::InvalidConfig`] (key `discount`) unless `0 < gamma < 1`.
    pub fn set_discount(&mut self, gamma: f32) -> Result<(), HerError> {
        if !(gamma > 0.0 && gamma < 1.0) {
            return Err(HerError::InvalidConfig {
                key: "discount",
                value: gamma.to_string(),
                allowed: "0 < gamma < 1 (the learner's discount)",
            });
        }
        self.discount = gamma;
        Ok(())
    }

    /// State rows preallocated.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.config.capacity
    }

    /// Transitions stored.
    #[must_use]
    pub fn len(&self) -> usize {
        self.transitions
    }

    /// Whether no transition is stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.transitions == 0
    }

    /// Episodes stored.
    #[must_use]
    pub fn episode_count(&self) -> usize {
        self.episodes
    }

    /// State rows in use: transitions plus one closing state per episode.
    #[must_use]
    pub fn rows_used(&self) -> usize {
        self.rows
    }

    /// The id the next pushed episode will get. Ids start at 0 and grow by one per push.
    #[must_use]
    pub fn next_episode_id(&self) -> u64 {
        self.next_episode_id
    }

    /// The ids of the stored episodes, oldest first. Episodes are dropped oldest first, so they are consecutive.
    #[must_use]
    pub fn episode_ids(&self) -> std::ops::Range<u64> {
        let oldest = self.next_episode_id - self.episodes as u64;
        oldest..self.next_episode_id
    }

    /// Forgets every episode (the memory stays allocated; ids keep counting).
    pub fn clear(&mut self) {
        self.tail = 0;
        self.rows = 0;
        self.episodes = 0;
        self.transitions = 0;
    }

    /// Stores a whole episode and returns the id it was given, dropping the oldest episodes whole when the rows are
    /// needed.
    ///
    /// # Errors
    /// An episode of other shapes, with arrays of inconsistent lengths, with no transition, with more than
    /// `capacity - 1` transitions or with a non-finite value; the buffer is then unchanged.
    pub fn push(&mut self, episode: &Episode) -> Result<u64, HerError> {
        let len = self.check_episode(episode)?;
        let needed = len + 1;
        while self.config.capacity - self.rows < needed {
            self.drop_oldest();
        }
        let id = self.next_episode_id;
        let (o, g, a) = (self.shapes.observation_dim, self.shapes.goal_dim, self.shapes.action_dim);
        let width = self.shapes.row_width();
        let mut row = self.ring(self.tail + self.rows);
        for step in 0..=len {
            let out = &mut self.values[row * width..(row + 1) * width];
            out[..o].copy_from_slice(episode.observation(step));
            out[o..o + g].copy_from_slice(episode.achieved_goal(step));
            out[o + g..o + 2 * g].copy_from_slice(episode.desired_goal(step));
            let action = &mut out[o + 2 * g..];
            if step < len {
                action.copy_from_slice(&episode.actions[step * a..(step + 1) * a]);
            } else {
                action.fill(0.0);
            }
            self.meta[row] = RowMeta {
                episode_id: id,
                step: step as u32,
                episode_len: len as u32,
                subtask: if step < len { episode.subtasks[step] } else { 0 },
                terminated: episode.terminated,
            };
            row = self.ring(row + 1);
        }
        self.rows += needed;
        self.episodes += 1;
        self.transitions += len;
        self.next_episode_id += 1;
        Ok(id)
    }

    /// The stored episode with id `id`, rebuilt as an [`Episode`], or `None` when it is not (or no longer) stored.
    /// A diagnostic: it walks the episodes.
    #[must_use]
    pub fn episode(&self, id: u64) -> Option<Episode> {
        let (o, g, a) = (self.shapes.observation_dim, self.shapes.goal_dim, self.shapes.action_dim);
        let width = self.shapes.row_width();
        let mut start = self.tail;
        for _ in 0..self.episodes {
            let meta = self.meta[start];
            let len = meta.episode_len as usize;
            if meta.episode_id == id {
                let mut episode = Episode {
                    observation_dim: o,
                    goal_dim: g,
                    action_dim: a,
                    observations: Vec::with_capacity((len + 1) * o),
                    achieved_goals: Vec::with_capacity((len + 1) * g),
                    desired_goals: Vec::with_capacity((len + 1) * g),
                    actions: Vec::with_capacity(len * a),
                    subtasks: Vec::with_capacity(len),
                    terminated: meta.terminated,
                };
                for step in 0..=len {
                    let row = self.ring(start + step);
                    let values = &self.values[row * width..(row + 1) * width];
                    episode.observations.extend_from_slice(&values[..o]);
                    episode.achieved_goals.extend_from_slice(&values[o..o + g]);
                    episode.desired_goals.extend_from_slice(&values[o + g..o + 2 * g]);
                    if step < len {
                        episode.actions.extend_from_slice(&values[o + 2 * g..]);
                        episode.subtasks.push(self.meta[row].subtask);
                    }
                }
                return Some(episode);
            }
            start = self.ring(start + len + 1);
        }
        None
    }

    /// Validates an episode against the buffer and returns its transition count.
    fn check_episode(&self, episode: &Episode) -> Result<usize, HerError> {
        let found = Shapes::of_episode(episode);
        if found != self.shapes {
            return Err(HerError::EpisodeShape { expected: self.shapes, found });
        }
        let len = episode.len();
        let checks = [
            ("observations", episode.observations.len(), (len + 1) * self.shapes.observation_dim),
            ("achieved_goals", episode.achieved_goals.len(), (len + 1) * self.shapes.goal_dim),
            ("desired_goals", episode.desired_goals.len(), (len + 1) * self.shapes.goal_dim),
            ("actions", episode.actions.len(), len * self.shapes.action_dim),
            ("subtasks", episode.subtasks.len(), len),
        ];
        for (array, got, expected) in checks {
            if got != expected {
                return Err(HerError::EpisodeArrayLength { array, got, expected, len });
            }
        }
        if len == 0 {
            return Err(HerError::EmptyEpisode);
        }
        if len >= self.config.capacity {
            return Err(HerError::EpisodeTooLong { len, capacity: self.config.capacity });
        }
        let arrays = [
            ("observations", &episode.observations),
            ("achieved_goals", &episode.achieved_goals),
            ("desired_goals", &episode.desired_goals),
            ("actions", &episode.actions),
        ];
        for (array, values) in arrays {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(HerError::NonFinite { array, index, value });
            }
        }
        Ok(len)
    }

    /// Drops the oldest episode. Requires at least one stored.
    fn drop_oldest(&mut self) {
        let len = self.meta[self.tail].episode_len as usize;
        self.tail = self.ring(self.tail + len + 1);
        self.rows -= len + 1;
        self.transitions -= len;
        self.episodes -= 1;
    }

    /// `index` wrapped into the ring; `index < 2 * capacity` is required.
    #[inline]
    pub(crate) fn ring(&self, index: usize) -> usize {
        let capacity = self.config.capacity;
        if index >= capacity { index - capacity } else { index }
    }

    /// The ring row of the `offset`-th stored row, oldest first.
    #[inline]
    pub(crate) fn row_at(&self, offset: usize) -> usize {
        self.ring(self.tail + offset)
    }
}

impl PartialEq for ReplayBuffer {
    fn eq(&self, other: &Self) -> bool {
        if self.shapes != other.shapes
            || self.config != other.config
            || self.rows != other.rows
            || self.episodes != other.episodes
            || self.transitions != other.transitions
            || self.next_episode_id != other.next_episode_id
        {
            return false;
        }
        let width = self.shapes.row_width();
        (0..self.rows).all(|offset| {
            let (a, b) = (self.row_at(offset), other.row_at(offset));
            self.meta[a] == other.meta[b]
                && self.values[a * width..(a + 1) * width] == other.values[b * width..(b + 1) * width]
        })
    }
}

impl fmt::Debug for ReplayBuffer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ReplayBuffer")
            .field("shapes", &self.shapes)
            .field("config", &self.config)
            .field("transitions", &self.transitions)
            .field("episodes", &self.episodes)
            .field("rows_used", &self.rows)
            .field("next_episode_id", &self.next_episode_id)
            .finish_non_exhaustive()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use cairn_env::GoalObservation;

    fn state(x: f32) -> GoalObservation {
        GoalObservation { observation: vec![x, -x], achieved_goal: vec![x], desired_goal: vec![100.0 + x] }
    }

    fn episode(len: usize, marker: f32) -> Episode {
        let mut e = Episode::start(2, 1, 1, &state(marker));
        for t in 1..=len {
            e.push(&[t as f32], t as u16, &state(marker + t as f32 / 1000.0)).unwrap();
        }
        e
    }

    fn buffer(capacity: usize) -> ReplayBuffer {
        ReplayBuffer::new(Shapes::new(2, 1, 1), HerConfig { capacity, ..HerConfig::default() }).unwrap()
    }

    #[test]
    fn push_and_rebuild() {
        let mut b = buffer(20);
        let e = episode(5, 1.0);
        assert_eq!(b.push(&e).unwrap(), 0);
        assert_eq!((b.len(), b.episode_count(), b.rows_used()), (5, 1, 6));
        assert_eq!(b.episode(0).unwrap(), e);
        assert_eq!(b.episode(1), None);
    }

    #[test]
    fn full_buffer_drops_oldest_whole_and_wraps() {
        let mut b = buffer(10);
        for i in 0..7u64 {
            b.push(&episode(3, i as f32)).unwrap(); // 4 rows each: at most two fit
            assert!(b.rows_used() <= 10);
            assert_eq!(b.episode_count(), if i == 0 { 1 } else { 2 });
            assert_eq!(b.episode_ids(), i.saturating_sub(1)..i + 1);
            assert_eq!(b.episode(i).unwrap(), episode(3, i as f32));
            if i > 0 {
                assert_eq!(b.episode(i - 1).unwrap(), episode(3, (i - 1) as f32));
            }
        }
        // A long episode evicts everything before it.
        b.push(&episode(9, 50.0)).unwrap();
        assert_eq!((b.episode_count(), b.len(), b.rows_used()), (1, 9, 10));
        assert_eq!(b.episode(7).unwrap(), episode(9, 50.0));
    }

    #[test]
    fn bad_episodes_are_errors_and_change_nothing() {
        let mut b = buffer(10);
        b.push(&episode(2, 0.0)).unwrap();
        let before = b.clone();
        let too_long = b.push(&episode(10, 1.0)).unwrap_err();
        assert!(matches!(too_long, HerError::EpisodeTooLong { len: 10, capacity: 10 }), "{too_long}");
        assert!(matches!(b.push(&episode(0, 1.0)).unwrap_err(), HerError::EmptyEpisode));
        let mut nan = episode(3, 1.0);
        nan.desired_goals[2] = f32::NAN;
        let message = b.push(&nan).unwrap_err().to_string();
        assert!(
            message.contains("desired_goals") && message.contains("entry 2") && message.contains("NaN"),
            "{message}"
        );
        let mut ragged = episode(3, 1.0);
        ragged.observations.pop();
        assert!(matches!(b.push(&ragged).unwrap_err(), HerError::EpisodeArrayLength { array: "observations", .. }));
        let wide = Episode::start(
            3,
            1,
            1,
            &GoalObservation { observation: vec![0.0; 3], achieved_goal: vec![0.0], desired_goal: vec![0.0] },
        );
        let message = b.push(&wide).unwrap_err().to_string();
        assert!(message.contains("observation 3") && message.contains("observation 2"), "{message}");
        assert_eq!(b, before);
        assert_eq!(b.next_episode_id(), 1);
    }

    #[test]
    fn memory_is_capacity_times_row_bytes() {
        let b = buffer(1000);
        assert_eq!(b.memory_bytes(), 1000 * Shapes::new(2, 1, 1).row_bytes());
        assert_eq!(b.memory_bytes(), ReplayBuffer::memory_bytes_for(b.shapes(), 1000));
    }

    #[test]
    fn impossible_allocation_is_an_error() {
        let shapes = Shapes::new(crate::shapes::MAX_DIM, crate::shapes::MAX_DIM, 1);
        let err =
            ReplayBuffer::new(shapes, HerConfig { capacity: crate::config::MAX_CAPACITY, ..HerConfig::default() })
                .unwrap_err();
        assert!(matches!(err, HerError::Allocation { .. }), "{err}");
    }

    #[test]
    fn clear_keeps_counting_ids() {
        let mut b = buffer(10);
        b.push(&episode(2, 0.0)).unwrap();
        b.clear();
        assert!(b.is_empty());
        assert_eq!(b.push(&episode(2, 0.0)).unwrap(), 1);
        assert_eq!(b.episode_ids(), 1..2);
    }
}
