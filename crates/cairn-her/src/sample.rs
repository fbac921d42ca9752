//! Batch sampling with goal relabelling and reward recomputation.

use cairn_env::RewardFunction;
use rand::Rng;

use crate::{Batch, GoalStrategy, HerError, ReplayBuffer};

/// What [`ReplayBuffer::n_step_return`] finds for one row.
struct NStepReturn {
    /// The ring row of the state the row bootstraps from, `s_{t+steps}`.
    last: usize,
    /// The discounted sum of the steps' rewards.
    reward: f32,
    /// Whether a step was terminal (no bootstrap).
    done: bool,
    /// Transitions summed.
    steps: u32,
}

impl ReplayBuffer {
    /// Samples `batch_size` transitions into `batch`, relabelling goals by the configured strategy and recomputing
    /// rewards with `reward` on the next achieved goal.
    ///
    /// Transitions are drawn uniformly over all stored transitions, with replacement. Per row, in this order, `rng`
    /// gives the transition (one draw per try; a try that hits an episode's last state is drawn again), then, unless
    /// the strategy is `none`, whether to relabel (probability `k / (k + 1)`), then the goal's source state. The same
    /// buffer contents and RNG state give the same batch. Once `batch` has grown to `batch_size`, nothing is
    /// allocated.
    ///
    /// `rng` is a **rand 0.9** RNG (rand 0.10's do not implement 0.9's `Rng`; the compiler then speaks of an unmet
    /// `DerefMut` bound). Use the re-exports [`crate::rand`] and [`crate::rand_chacha`]:
    ///
    /// ```
    /// use cairn_env::{Episode, GoalObservation, SparseReward};
    /// use cairn_her::rand::SeedableRng;
    /// use cairn_her::rand_chacha::ChaCha8Rng;
    /// use cairn_her::{Batch, HerConfig, ReplayBuffer, Shapes};
    ///
    /// let state = |x: f32| GoalObservation { observation: vec![x], achieved_goal: vec![x], desired_goal: vec![2.0] };
    /// let mut episode = Episode::start(1, 1, 1, &state(0.0));
    /// episode.push(&[1.0], 0, &state(1.0))?;
    /// episode.push(&[1.0], 0, &state(2.0))?;
    /// let mut buffer = ReplayBuffer::new(Shapes::new(1, 1, 1), HerConfig { capacity: 16, ..HerConfig::default() })?;
    /// buffer.push(&episode)?;
    ///
    /// let mut rng = ChaCha8Rng::seed_from_u64(0);
    /// let mut batch = Batch::new();
    /// buffer.sample_into(8, &mut rng, &SparseReward::new(0.5), &mut batch)?;
    /// assert_eq!(batch.len(), 8);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`HerError::EmptyBuffer`] when no transition is stored; `batch` is then unchanged.
    pub fn sample_into(
        &self,
        batch_size: usize,
        rng: &mut (impl Rng + ?Sized),
        reward: &(impl RewardFunction + ?Sized),
        batch: &mut Batch,
    ) -> Result<(), HerError> {
        if self.is_empty() {
            return Err(HerError::EmptyBuffer);
        }
        batch.resize(self.shapes, batch_size);
        self.fill(0, rng, reward, batch);
        Ok(())
    }

    /// Samples `rows` more transitions onto the end of `batch`, as [`ReplayBuffer::sample_into`] samples them,
    /// keeping the rows already there: a batch mixed from two buffers (the agent's episodes and a demonstration
    /// buffer's, a share of every batch as in Nair et al. 2018), each relabelled by its own configuration.
    ///
    /// ```
    /// use cairn_env::{Episode, GoalObservation, SparseReward};
    /// use cairn_her::rand::SeedableRng;
    /// use cairn_her::rand_chacha::ChaCha8Rng;
    /// use cairn_her::{Batch, HerConfig, ReplayBuffer, Shapes};
    ///
    /// let state = |x: f32| GoalObservation { observation: vec![x], achieved_goal: vec![x], desired_goal: vec![2.0] };
    /// let buffer_of = |start: f32| -> Result<ReplayBuffer, Box<dyn std::error::Error>> {
    ///     let mut episode = Episode::start(1, 1, 1, &state(start));
    ///     episode.push(&[1.0], 0, &state(start + 1.0))?;
    ///     let mut buffer = ReplayBuffer::new(Shapes::new(1, 1, 1), HerConfig { capacity: 8, ..HerConfig::default() })?;
    ///     buffer.push(&episode)?;
    ///     Ok(buffer)
    /// };
    /// let (agent, demonstrations) = (buffer_of(0.0)?, buffer_of(10.0)?);
    /// let (mut rng, reward) = (ChaCha8Rng::seed_from_u64(0), SparseReward::new(0.5));
    /// let mut batch = Batch::new();
    /// agent.sample_into(6, &mut rng, &reward, &mut batch)?;
    /// demonstrations.sample_append(2, &mut rng, &reward, &mut batch)?;
    /// assert_eq!(batch.len(), 8);
    /// assert_eq!(batch.observation(5), &[0.0]);
    /// assert_eq!(batch.observation(6), &[10.0]); // the last two rows are the demonstrations'
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// [`HerError::EmptyBuffer`] when no transition is stored; [`HerError::BatchShapes`] when `batch` holds rows of
    /// other shapes. `batch` is then unchanged.
    pub fn sample_append(
        &self,
        rows: usize,
        rng: &mut (impl Rng + ?Sized),
        reward: &(impl RewardFunction + ?Sized),
        batch: &mut Batch,
    ) -> Result<(), HerError> {
        if self.is_empty() {
            return Err(HerError::EmptyBuffer);
        }
        let from = batch.len();
        if from > 0 && batch.shapes() != Some(self.shapes) {
            return Err(HerError::BatchShapes { batch: batch.shapes(), buffer: self.shapes });
        }
        batch.resize(self.shapes, from + rows);
        self.fill(from, rng, reward, batch);
        Ok(())
    }

    /// Samples rows `from..batch.len()` of `batch`.
    fn fill(
        &self,
        from: usize,
        rng: &mut (impl Rng + ?Sized),
        reward: &(impl RewardFunction + ?Sized),
        batch: &mut Batch,
    ) {
        let (o, g, a) = (self.shapes.observation_dim, self.shapes.goal_dim, self.shapes.action_dim);
        let (achieved, desired, action) =
            (self.shapes.achieved_offset(), self.shapes.desired_offset(), self.shapes.action_offset());
        let width = self.shapes.row_width();
        let strategy = self.config.strategy;
        let k = self.config.k;
        let capacity = self.config.capacity;

        for i in from..batch.len() {
            let row = self.random_transition_row(rng);
            let meta = self.meta[row];
            let t = meta.step as usize;
            let len = meta.episode_len as usize;
            let relabel = strategy != GoalStrategy::None && rng.random_range(0..=k) != 0;
            let source = if relabel { strategy.relabel_source(t, len, rng) } else { None };
            let relabelled_row = source.map(|s| {
                let start = if row >= t { row - t } else { row + capacity - t };
                self.ring(start + s)
            });
            // The state the row bootstraps from: s_{t+1}, or s_{t+m} for an n-step row (its reward and end with it).
            let n_step = (self.config.n_step > 1).then(|| self.n_step_return(row, relabelled_row, reward));
            let next = n_step.as_ref().map_or_else(|| self.ring(row + 1), |n| n.last);

            let current = &self.values[row * width..(row + 1) * width];
            let following = &self.values[next * width..(next + 1) * width];
            batch.observations[i * o..(i + 1) * o].copy_from_slice(&current[..o]);
            batch.next_observations[i * o..(i + 1) * o].copy_from_slice(&following[..o]);
            batch.next_achieved_goals[i * g..(i + 1) * g].copy_from_slice(&following[achieved..achieved + g]);
            batch.actions[i * a..(i + 1) * a].copy_from_slice(&current[action..action + a]);
            match relabelled_row {
                Some(source_row) => {
                    let goal = &self.values[source_row * width + achieved..source_row * width + achieved + g];
                    batch.goals[i * g..(i + 1) * g].copy_from_slice(goal);
                    batch.next_goals[i * g..(i + 1) * g].copy_from_slice(goal);
                }
                None => {
                    batch.goals[i * g..(i + 1) * g].copy_from_slice(&current[desired..desired + g]);
                    batch.next_goals[i * g..(i + 1) * g].copy_from_slice(&following[desired..desired + g]);
                }
            }
            batch.subtasks[i] = meta.subtask;
            batch.episode_ids[i] = meta.episode_id;
            batch.steps[i] = meta.step;
            batch.goal_sources[i] = source.map(|s| s as u32);
            match n_step {
                Some(n_step) => {
                    batch.rewards[i] = n_step.reward;
                    batch.dones[i] = n_step.done;
                    batch.return_steps[i] = n_step.steps;
                }
                None => {
                    batch.return_steps[i] = 1;
                    // Termination counts only for the original goal: a relabelled goal ends nothing by itself.
                    batch.dones[i] = source.is_none() && meta.terminated && t + 1 == len;
                }
            }
        }
        if self.config.n_step > 1 {
            return;
        }

        // For both kinds of row the reward's goal is the next goal: the desired goal of s_{t+1}, or the relabelled one.
        reward.reward_batch(
            &batch.next_achieved_goals[from * g..],
            &batch.next_goals[from * g..],
            g,
            &mut batch.rewards[from..],
        );
        if self.config.terminal_on_success {
            for (done, &r) in batch.dones[from..].iter_mut().zip(&batch.rewards[from..]) {
                *done |= r == 0.0;
            }
        }
    }

    /// The n-step return of the transition leaving ring row `row`: the rewards of up to `n_step` transitions of its
    /// episode, each recomputed for the relabelled goal of ring row `relabelled_row` or, for the original goal, for
    /// the desired goal of the state it reaches, discounted by [`ReplayBuffer::discount`]. It stops after the
    /// episode's last transition and after a terminal one (by the one-step rule), so its first step alone is exactly
    /// the one-step row.
    fn n_step_return(
        &self,
        row: usize,
        relabelled_row: Option<usize>,
        reward: &(impl RewardFunction + ?Sized),
    ) -> NStepReturn {
        let g = self.shapes.goal_dim;
        let (achieved, desired) = (self.shapes.achieved_offset(), self.shapes.desired_offset());
        let width = self.shapes.row_width();
        let meta = self.meta[row];
        let (t, len) = (meta.step as usize, meta.episode_len as usize);
        let goal_of = |r: usize, offset: usize| &self.values[r * width + offset..r * width + offset + g];
        let n_step = self.config.n_step as usize;
        let (mut total, mut scale, mut steps, mut at) = (0.0_f32, 1.0_f32, 0_usize, row);
        loop {
            let next = self.ring(at + 1);
            let goal = relabelled_row.map_or_else(|| goal_of(next, desired), |source| goal_of(source, achieved));
            let r = reward.reward(goal_of(next, achieved), goal);
            total += scale * r;
            scale *= self.discount;
            steps += 1;
            at = next;
            let done = (relabelled_row.is_none() && meta.terminated && t + steps == len)
                || (self.config.terminal_on_success && r == 0.0);
            if done || steps == n_step || t + steps == len {
                return NStepReturn { last: at, reward: total, done, steps: steps as u32 };
            }
        }
    }

    /// A freshly allocated batch of `batch_size` transitions; see [`ReplayBuffer::sample_into`], which reuses one.
    ///
    /// `rng` is a **rand 0.9** RNG, as for [`ReplayBuffer::sample_into`]: take one from [`crate::rand_chacha`] (or
    /// any RNG of the re-exported [`crate::rand`]).
    ///
    /// # Errors
    /// [`HerError::EmptyBuffer`] when no transition is stored.
    pub fn sample(
        &self,
        batch_size: usize,
        rng: &mut (impl Rng + ?Sized),
        reward: &(impl RewardFunction + ?Sized),
    ) -> Result<Batch, HerError> {
        let mut batch = Batch::with_capacity(self.shapes, batch_size);
        self.sample_into(batch_size, rng, reward, &mut batch)?;
        Ok(batch)
    }

    /// A ring row uniform over the stored transitions: a uniform stored row, drawn again while it is an episode's
    /// last state. At least half of the rows start a transition, so this takes under two draws on average
    /// (`(T + 1) / T` for episodes of `T` transitions).
    fn random_transition_row(&self, rng: &mut (impl Rng + ?Sized)) -> usize {
        loop {
            let row = self.row_at(rng.random_range(0..self.rows));
            if self.meta[row].starts_transition() {
                return row;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use cairn_env::{Episode, GoalObservation, RewardFunction, SparseReward};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    use crate::{Batch, GoalStrategy, HerConfig, HerError, ReplayBuffer, Shapes};

    /// An episode whose states carry (marker, index) in the observation and achieved goal.
    fn marked(len: usize, marker: f32, terminated: bool) -> Episode {
        let state = |t: usize| GoalObservation {
            observation: vec![marker, t as f32],
            achieved_goal: vec![marker, t as f32],
            desired_goal: vec![marker, 1000.0 + t as f32],
        };
        let mut e = Episode::start(2, 2, 1, &state(0));
        for t in 1..=len {
            e.push(&[t as f32 - 1.0], (t % 3) as u16, &state(t)).unwrap();
        }
        e.terminated = terminated;
        e
    }

    fn buffer(config: HerConfig) -> ReplayBuffer {
        ReplayBuffer::new(Shapes::new(2, 2, 1), config).unwrap()
    }

    #[test]
    fn empty_buffer_is_an_error() {
        let b = buffer(HerConfig { capacity: 10, ..HerConfig::default() });
        let mut batch = Batch::new();
        let err = b.sample_into(4, &mut ChaCha8Rng::seed_from_u64(0), &SparseReward::new(0.1), &mut batch);
        assert!(matches!(err, Err(HerError::EmptyBuffer)));
        assert!(batch.is_empty());
    }

    #[test]
    fn rows_are_consistent() {
        let mut b = buffer(HerConfig { capacity: 64, ..HerConfig::default() });
        for (i, len) in [1, 5, 12, 3, 30, 7].into_iter().enumerate() {
            b.push(&marked(len, i as f32, i % 2 == 0)).unwrap();
        }
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let batch = b.sample(500, &mut rng, &SparseReward::new(0.5)).unwrap();
        for i in 0..batch.len() {
            let t = batch.steps()[i] as f32;
            let marker = batch.observation(i)[0];
            assert_eq!(batch.observation(i), &[marker, t]);
            assert_eq!(batch.next_observation(i), &[marker, t + 1.0]);
            assert_eq!(batch.action(i), &[t]);
            assert_eq!(batch.subtasks()[i], ((t as usize + 1) % 3) as u16);
            match batch.goal_sources()[i] {
                Some(s) => {
                    assert!(s as f32 > t);
                    assert_eq!(batch.goal(i), &[marker, s as f32]);
                    assert_eq!(batch.next_goal(i), batch.goal(i));
                }
                None => {
                    assert_eq!(batch.goal(i), &[marker, 1000.0 + t]);
                    assert_eq!(batch.next_goal(i), &[marker, 1001.0 + t]);
                }
            }
        }
    }

    #[test]
    fn strategies_pick_their_states() {
        for strategy in [GoalStrategy::Final, GoalStrategy::Episode, GoalStrategy::None] {
            let mut b = buffer(HerConfig { capacity: 64, strategy, ..HerConfig::default() });
            b.push(&marked(6, 0.0, false)).unwrap();
            let batch = b.sample(400, &mut ChaCha8Rng::seed_from_u64(1), &SparseReward::new(0.5)).unwrap();
            let sources: Vec<Option<u32>> = batch.goal_sources().to_vec();
            match strategy {
                GoalStrategy::Final => assert!(sources.iter().flatten().all(|&s| s == 6)),
                GoalStrategy::Episode => {
                    assert!(sources.iter().flatten().all(|&s| (1..=6).contains(&s)));
                    let early =
                        batch.goal_sources().iter().zip(batch.steps()).filter(|(s, t)| s.is_some_and(|s| s <= **t));
                    assert!(early.count() > 0, "episode strategy also picks earlier states");
                }
                _ => assert!(sources.iter().all(Option::is_none)),
            }
        }
    }

    #[test]
    fn appended_rows_are_the_rows_a_sample_of_their_own_gives_and_the_first_rows_stay() {
        let mut agent = buffer(HerConfig { capacity: 64, ..HerConfig::default() });
        agent.push(&marked(9, 1.0, false)).unwrap();
        let mut demonstrations = buffer(HerConfig { capacity: 64, k: 1, ..HerConfig::default() });
        demonstrations.push(&marked(12, 2.0, true)).unwrap();
        let reward = SparseReward::new(0.5);
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut mixed = Batch::new();
            agent.sample_into(24, &mut rng, &reward, &mut mixed).unwrap();
            demonstrations.sample_append(8, &mut rng, &reward, &mut mixed).unwrap();

            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let first = agent.sample(24, &mut rng, &reward).unwrap();
            let appended = demonstrations.sample(8, &mut rng, &reward).unwrap();
            assert_eq!(mixed.len(), 32);
            for i in 0..32 {
                let (from, j) = if i < 24 { (&first, i) } else { (&appended, i - 24) };
                assert_eq!(mixed.observation(i), from.observation(j));
                assert_eq!(mixed.goal(i), from.goal(j));
                assert_eq!(mixed.next_goal(i), from.next_goal(j));
                assert_eq!(mixed.action(i), from.action(j));
                assert_eq!(mixed.rewards()[i], from.rewards()[j]);
                assert_eq!(mixed.dones()[i], from.dones()[j]);
                assert_eq!(mixed.goal_sources()[i], from.goal_sources()[j]);
            }
        }
        let mut other =
            ReplayBuffer::new(Shapes::new(3, 2, 1), HerConfig { capacity: 64, ..HerConfig::default() }).unwrap();
        let state =
            |t: f32| GoalObservation { observation: vec![t; 3], achieved_goal: vec![t; 2], desired_goal: vec![9.0; 2] };
        let mut episode = Episode::start(3, 2, 1, &state(0.0));
        episode.push(&[0.0], 0, &state(1.0)).unwrap();
        other.push(&episode).unwrap();
        let mut batch = agent.sample(4, &mut ChaCha8Rng::seed_from_u64(0), &reward).unwrap();
        let before = batch.clone();
        let refused = other.sample_append(2, &mut ChaCha8Rng::seed_from_u64(0), &reward, &mut batch);
        assert!(matches!(refused, Err(HerError::BatchShapes { .. })), "{refused:?}");
        assert_eq!(batch, before);
    }

    #[test]
    fn n_step_rows_sum_the_one_step_rewards_of_their_episode_and_draw_nothing_more() {
        let reward = SparseReward::new(0.5);
        for terminal_on_success in [true, false] {
            let config = |n_step| HerConfig { capacity: 256, terminal_on_success, n_step, ..HerConfig::default() };
            let (mut one, mut three) = (buffer(config(1)), buffer(config(3)));
            three.set_discount(0.9).unwrap();
            let lens = [1, 2, 5, 12, 3, 30, 7];
            for (i, len) in lens.into_iter().enumerate() {
                one.push(&marked(len, i as f32, i % 2 == 0)).unwrap();
                three.push(&marked(len, i as f32, i % 2 == 0)).unwrap();
            }
            let one_step = one.sample(600, &mut ChaCha8Rng::seed_from_u64(5), &reward).unwrap();
            let batch = three.sample(600, &mut ChaCha8Rng::seed_from_u64(5), &reward).unwrap();
            assert_eq!((batch.steps(), batch.goal_sources()), (one_step.steps(), one_step.goal_sources()));
            let mut longer = 0;
            for i in 0..batch.len() {
                let (marker, t) = (batch.observation(i)[0], batch.steps()[i] as usize);
                let len = lens[marker as usize];
                // Each step's goal: the relabelled state's achieved goal, or the desired goal of the state reached.
                let goal_at = |u: usize| match batch.goal_sources()[i] {
                    Some(s) => [marker, s as f32],
                    None => [marker, 1000.0 + u as f32],
                };
                let (mut expected, mut scale, mut m, mut done) = (0.0_f32, 1.0_f32, 0, false);
                while m < 3 && t + m < len && !done {
                    let r = reward.reward(&[marker, (t + m + 1) as f32], &goal_at(t + m + 1));
                    expected += scale * r;
                    scale *= 0.9;
                    m += 1;
                    let terminated = (marker as usize).is_multiple_of(2) && batch.goal_sources()[i].is_none();
                    done = (terminated && t + m == len) || (terminal_on_success && r == 0.0);
                }
                assert_eq!(batch.return_steps()[i] as usize, m, "row {i}");
                assert!((batch.rewards()[i] - expected).abs() < 1e-6, "row {i}: {} != {expected}", batch.rewards()[i]);
                assert_eq!(batch.dones()[i], done, "row {i}");
                assert_eq!(batch.next_observation(i), &[marker, (t + m) as f32]);
                assert_eq!(batch.next_achieved_goal(i), &[marker, (t + m) as f32]);
                assert_eq!(batch.next_goal(i), &goal_at(t + m));
                if m == 1 {
                    assert_eq!(
                        (batch.rewards()[i], batch.dones()[i], batch.next_goal(i)),
                        (one_step.rewards()[i], one_step.dones()[i], one_step.next_goal(i)),
                        "a one-step row of an n-step sample is the one-step row"
                    );
                }
                longer += usize::from(m == 3);
            }
            assert!(longer > 100, "{longer} rows summed three steps");
            assert!(one_step.return_steps().iter().all(|&m| m == 1));
        }
    }

    #[test]
    fn the_discount_must_be_a_discount() {
        let mut b = buffer(HerConfig::default());
        assert_eq!(b.discount(), 0.98);
        for bad in [0.0, 1.0, -0.5, f32::NAN] {
            let message = b.set_discount(bad).unwrap_err().to_string();
            assert!(message.contains("discount"), "{message}");
        }
        assert_eq!(b.discount(), 0.98);
    }

    #[test]
    fn sampling_reuses_the_batch() {
        let mut b = buffer(HerConfig { capacity: 64, ..HerConfig::default() });
        b.push(&marked(20, 0.0, false)).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let reward = SparseReward::new(0.5);
        let mut batch = Batch::new();
        b.sample_into(128, &mut rng, &reward, &mut batch).unwrap();
        let grown = batch.allocation_fingerprint();
        for size in [128, 64, 128, 1] {
            b.sample_into(size, &mut rng, &reward, &mut batch).unwrap();
            assert_eq!(batch.len(), size);
            assert_eq!(batch.allocation_fingerprint(), grown);
        }
        let mut presized = Batch::with_capacity(b.shapes(), 256);
        let before = presized.allocation_fingerprint();
        b.sample_into(256, &mut rng, &reward, &mut presized).unwrap();
        assert_eq!(presized.allocation_fingerprint(), before);
    }
}
