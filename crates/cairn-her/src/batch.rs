//! A sampled batch in reusable, row-major buffers.

use crate::Shapes;

/// A batch of sampled transitions, row after row, in buffers that are reused from one sample to the next.
///
/// [`crate::ReplayBuffer::sample_into`] resizes the buffers to the batch; once they have grown to a batch size,
/// sampling that size again allocates nothing.
///
/// # Shapes
/// With `n = len()`: observations and next observations `n x observation_dim`; goals, next goals and next achieved
/// goals `n x goal_dim`; actions `n x action_dim`; rewards, dones, return steps, subtasks and the diagnostics `n`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Batch {
    pub(crate) shapes: Option<Shapes>,
    pub(crate) len: usize,
    pub(crate) observations: Vec<f32>,
    pub(crate) next_observations: Vec<f32>,
    pub(crate) goals: Vec<f32>,
    pub(crate) next_goals: Vec<f32>,
    pub(crate) next_achieved_goals: Vec<f32>,
    pub(crate) actions: Vec<f32>,
    pub(crate) rewards: Vec<f32>,
    pub(crate) dones: Vec<bool>,
    pub(crate) subtasks: Vec<u16>,
    pub(crate) episode_ids: Vec<u64>,
    pub(crate) steps: Vec<u32>,
    pub(crate) goal_sources: Vec<Option<u32>>,
    pub(crate) return_steps: Vec<u32>,
}

impl Batch {
    /// An empty batch; its buffers grow on the first sample.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// An empty batch with room for `batch_size` rows of `shapes`, so that even the first sample allocates nothing.
    #[must_use]
    pub fn with_capacity(shapes: Shapes, batch_size: usize) -> Self {
        let (o, g, a) = (shapes.observation_dim, shapes.goal_dim, shapes.action_dim);
        let n = batch_size;
        Self {
            shapes: Some(shapes),
            len: 0,
            observations: Vec::with_capacity(n * o),
            next_observations: Vec::with_capacity(n * o),
            goals: Vec::with_capacity(n * g),
            next_goals: Vec::with_capacity(n * g),
            next_achieved_goals: Vec::with_capacity(n * g),
            actions: Vec::with_capacity(n * a),
            rewards: Vec::with_capacity(n),
            dones: Vec::with_capacity(n),
            subtasks: Vec::with_capacity(n),
            episode_ids: Vec::with_capacity(n),
            steps: Vec::with_capacity(n),
            goal_sources: Vec::with_capacity(n),
            return_steps: Vec::with_capacity(n),
        }
    }

    /// Sizes every buffer for `len` rows of `shapes` (allocating only when a buffer must grow).
    pub(crate) fn resize(&mut self, shapes: Shapes, len: usize) {
        let (o, g, a) = (shapes.observation_dim, shapes.goal_dim, shapes.action_dim);
        self.shapes = Some(shapes);
        self.len = len;
        self.observations.resize(len * o, 0.0);
        self.next_observations.resize(len * o, 0.0);
        self.goals.resize(len * g, 0.0);
        self.next_goals.resize(len * g, 0.0);
        self.next_achieved_goals.resize(len * g, 0.0);
        self.actions.resize(len * a, 0.0);
        self.rewards.resize(len, 0.0);
        self.dones.resize(len, false);
        self.subtasks.resize(len, 0);
        self.episode_ids.resize(len, 0);
        self.steps.resize(len, 0);
        self.goal_sources.resize(len, None);
        self.return_steps.resize(len, 1);
    }

    /// Rows in the batch.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch has no row.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The shapes of the buffer last sampled from (`None` before the first sample).
    #[must_use]
    pub fn shapes(&self) -> Option<Shapes> {
        self.shapes
    }

    /// `len x observation_dim`: the observation of state `s_t` of each row.
    #[must_use]
    pub fn observations(&self) -> &[f32] {
        &self.observations
    }

    /// `len x observation_dim`: the observation of state `s_{t+1}` (of `s_{t+m}` for a row of
    /// [`Batch::return_steps`] `m`; so for every `next_*` below).
    #[must_use]
    pub fn next_observations(&self) -> &[f32] {
        &self.next_observations
    }

    /// `len x goal_dim`: the goal the agent is conditioned on at `s_t` (the desired goal of `s_t`, or the
    /// relabelled goal).
    #[must_use]
    pub fn goals(&self) -> &[f32] {
        &self.goals
    }

    /// `len x goal_dim`: the goal at `s_{t+1}` (the desired goal of `s_{t+1}`, or the relabelled goal); the target
    /// network is conditioned on it.
    #[must_use]
    pub fn next_goals(&self) -> &[f32] {
        &self.next_goals
    }

    /// `len x goal_dim`: the achieved goal of `s_{t+1}`, on which the reward was recomputed.
    #[must_use]
    pub fn next_achieved_goals(&self) -> &[f32] {
        &self.next_achieved_goals
    }

    /// `len x action_dim`: the action of transition `t`.
    #[must_use]
    pub fn actions(&self) -> &[f32] {
        &self.actions
    }

    /// `len`: the reward function on (next achieved goal, next goal); for an n-step row
    /// ([`crate::HerConfig::n_step`]) the discounted sum of its steps' rewards.
    #[must_use]
    pub fn rewards(&self) -> &[f32] {
        &self.rewards
    }

    /// `len`: whether bootstrapping stops after the transition (see the crate docs for the rule).
    #[must_use]
    pub fn dones(&self) -> &[bool] {
        &self.dones
    }

    /// `len`: the subtask index pursued at transition `t`.
    #[must_use]
    pub fn subtasks(&self) -> &[u16] {
        &self.subtasks
    }

    /// `len`: the id of the episode each row comes from (given at push, for tests and diagnostics).
    #[must_use]
    pub fn episode_ids(&self) -> &[u64] {
        &self.episode_ids
    }

    /// `len`: the transition index `t` of each row within its episode.
    #[must_use]
    pub fn steps(&self) -> &[u32] {
        &self.steps
    }

    /// `len`: the index of the state of the same episode whose achieved goal became the goal, or `None` where the
    /// original goal was kept.
    #[must_use]
    pub fn goal_sources(&self) -> &[Option<u32>] {
        &self.goal_sources
    }

    /// `len`: the steps `m` each row's reward sums before its next state `s_{t+m}` (its bootstrap is discounted by
    /// `gamma^m`): 1 for one-step sampling, at most [`crate::HerConfig::n_step`], fewer where the episode ended or a
    /// step was terminal first.
    #[must_use]
    pub fn return_steps(&self) -> &[u32] {
        &self.return_steps
    }

    /// The fraction of rows whose goal was relabelled.
    #[must_use]
    pub fn relabelled_fraction(&self) -> f64 {
        if self.len == 0 {
            return 0.0;
        }
        self.goal_sources.iter().filter(|s| s.is_some()).count() as f64 / self.len as f64
    }

    fn dims(&self) -> (usize, usize, usize) {
        self.shapes.map_or((0, 0, 0), |s| (s.observation_dim, s.goal_dim, s.action_dim))
    }

    /// The observation of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn observation(&self, i: usize) -> &[f32] {
        let o = self.dims().0;
        &self.observations[i * o..(i + 1) * o]
    }

    /// The next observation of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn next_observation(&self, i: usize) -> &[f32] {
        let o = self.dims().0;
        &self.next_observations[i * o..(i + 1) * o]
    }

    /// The goal of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn goal(&self, i: usize) -> &[f32] {
        let g = self.dims().1;
        &self.goals[i * g..(i + 1) * g]
    }

    /// The next goal of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn next_goal(&self, i: usize) -> &[f32] {
        let g = self.dims().1;
        &self.next_goals[i * g..(i + 1) * g]
    }

    /// The next achieved goal of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn next_achieved_goal(&self, i: usize) -> &[f32] {
        let g = self.dims().1;
        &self.next_achieved_goals[i * g..(i + 1) * g]
    }

    /// The action of row `i`.
    ///
    /// # Panics
    /// When `i >= len()`.
    #[must_use]
    pub fn action(&self, i: usize) -> &[f32] {
        let a = self.dims().2;
        &self.actions[i * a..(i + 1) * a]
    }

    /// The buffers' start pointers and capacities, to check that sampling did not reallocate.
    #[must_use]
    pub fn allocation_fingerprint(&self) -> Vec<(usize, usize)> {
        vec![
            (self.observations.as_ptr() as usize, self.observations.capacity()),
            (self.next_observations.as_ptr() as usize, self.next_observations.capacity()),
            (self.goals.as_ptr() as usize, self.goals.capacity()),
            (self.next_goals.as_ptr() as usize, self.next_goals.capacity()),
            (self.next_achieved_goals.as_ptr() as usize, self.next_achieved_goals.capacity()),
            (self.actions.as_ptr() as usize, self.actions.capacity()),
            (self.rewards.as_ptr() as usize, self.rewards.capacity()),
            (self.dones.as_ptr() as usize, self.dones.capacity()),
            (self.subtasks.as_ptr() as usize, self.subtasks.capacity()),
            (self.episode_ids.as_ptr() as usize, self.episode_ids.capacity()),
            (self.steps.as_ptr() as usize, self.steps.capacity()),
            (self.goal_sources.as_ptr() as usize, self.goal_sources.capacity()),
            (self.return_steps.as_ptr() as usize, self.return_steps.capacity()),
        ]
    }
}
