//! The demonstrator: which subgoal to show in each state, when to switch, and the prefix episodes to store.

use cairn_env::{Episode, RewardFunction};

use crate::{BoundDecomposition, DemoError, DemonstratorConfig};

/// Which subgoals an episode is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plan {
    /// A demonstrated episode: subgoals `0, 1, ...` in order, switching to the next when the current one is
    /// achieved, up to the last one (the final task).
    Demonstrated,
    /// An episode that is not demonstrated: the final goal (the last subgoal) throughout, with the last subtask
    /// index.
    FinalGoal,
    /// A demonstrated episode that starts where subgoals `0 .. subtask` are already achieved, in a state of a
    /// scripted demonstration ([`crate::Rollout::start_after`]): subgoals `subtask, subtask + 1, ...` in order,
    /// switching as in [`Plan::Demonstrated`], up to the last one.
    DemonstratedFrom {
        /// The first subgoal handed over.
        subtask: usize,
    },
    /// Subgoals `0 ..= up_to` in order, switching as in [`Plan::Demonstrated`] but never past `up_to`: the chained
    /// test mode for subtask `up_to`.
    Chained {
        /// The last subgoal handed over.
        up_to: usize,
    },
    /// Subgoal `subtask` throughout: the direct test mode.
    Direct {
        /// The subgoal handed over.
        subtask: usize,
    },
}

impl Plan {
    /// The first and the last subgoal index the plan hands over, for a decomposition of `count` subgoals.
    fn range(self, count: usize) -> Result<(usize, usize), DemoError> {
        let last = count - 1;
        let (first, stop) = match self {
            Self::Demonstrated => (0, last),
            Self::DemonstratedFrom { subtask } => (subtask, last),
            Self::FinalGoal => (last, last),
            Self::Chained { up_to } => (0, up_to),
            Self::Direct { subtask } => (subtask, subtask),
        };
        if stop > last || first > stop {
            return Err(DemoError::SubgoalIndex { index: stop.max(first), count });
        }
        Ok((first, stop))
    }
}

/// The state of one episode under a [`Plan`]: the current subgoal, its value in the current state, and the steps
/// at which subgoals were achieved.
///
/// Start it with [`EpisodeTracker::start`] (or [`Demonstrator::start`]) in the first state, show the agent
/// [`EpisodeTracker::desired_goal`], call [`EpisodeTracker::step`] with each new state, and at the end turn the
/// recorded episode into the episodes to store with [`EpisodeTracker::finish`].
///
/// Switching follows the reference: after each env step, the current subgoal is recomputed in the new state (so its
/// "now" entries match the scene) and checked with the reward function's `is_success` (for the sparse reward:
/// reward 0); if it holds and the plan has a next subgoal, a switch is recorded at that step and the next subgoal
/// becomes current. **At most one switch happens per step**, even when the next subgoal also holds in that state:
/// it is checked after the following step. The first state is not checked (a switch needs a step, and a prefix of
/// zero transitions would be useless to store).
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeTracker {
    plan: Plan,
    first: usize,
    stop: usize,
    current: usize,
    steps: usize,
    switches: Vec<usize>,
    desired: Vec<f32>,
    num_subgoals: usize,
}

impl EpisodeTracker {
    /// Starts an episode in state `s_0` (its achieved goal and observation), aiming at `final_goal`.
    ///
    /// # Errors
    /// [`DemoError::SubgoalIndex`] when the plan names a subgoal the decomposition does not have, or
    /// [`DemoError::Length`] when a slice has the wrong width.
    pub fn start(
        decomposition: &BoundDecomposition,
        plan: Plan,
        final_goal: &[f32],
        achieved: &[f32],
        observation: &[f32],
    ) -> Result<Self, DemoError> {
        let num_subgoals = decomposition.num_subgoals();
        let (first, stop) = plan.range(num_subgoals)?;
        let mut desired = vec![0.0; decomposition.goal_dim()];
        decomposition.subgoal_into(first, achieved, final_goal, observation, &mut desired)?;
        Ok(Self {
            plan,
            first,
            stop,
            current: first,
            steps: 0,
            switches: Vec::with_capacity(stop - first),
            desired,
            num_subgoals,
        })
    }

    fn check(&self, decomposition: &BoundDecomposition) -> Result<(), DemoError> {
        if decomposition.num_subgoals() != self.num_subgoals || decomposition.goal_dim() != self.desired.len() {
            return Err(DemoError::Episode(format!(
                "the tracker was started with a decomposition of {} subgoals over {} goal entries, not this one of {} over {}",
                self.num_subgoals,
                self.desired.len(),
                decomposition.num_subgoals(),
                decomposition.goal_dim()
            )));
        }
        Ok(())
    }

    /// Takes the state reached by the next env step: checks whether the current subgoal holds there and, if so
    /// (and the plan goes further), records a switch at this step and moves to the next subgoal; then updates
    /// [`EpisodeTracker::desired_goal`] to the current subgoal in this state. Returns whether it switched.
    /// Allocates nothing.
    ///
    /// # Errors
    /// [`DemoError::Length`] when a slice has the wrong width, [`DemoError::Episode`] when `decomposition` is not
    /// the one the tracker was started with; the tracker is unchanged on error.
    pub fn step<R: RewardFunction + ?Sized>(
        &mut self,
        decomposition: &BoundDecomposition,
        reward: &R,
        final_goal: &[f32],
        achieved: &[f32],
        observation: &[f32],
    ) -> Result<bool, DemoError> {
        self.check(decomposition)?;
        decomposition.subgoal_into(self.current, achieved, final_goal, observation, &mut self.desired)?;
        self.steps += 1;
        let switched = self.current < self.stop && reward.is_success(achieved, &self.desired);
        if switched {
            self.switches.push(self.steps);
            self.current += 1;
            // Cannot fail: the index is in range and the widths were checked above.
            decomposition.subgoal_into(self.current, achieved, final_goal, observation, &mut self.desired)?;
        }
        Ok(switched)
    }

    /// The goal to show the agent in the current state: the current subgoal recomputed from that state.
    #[must_use]
    pub fn desired_goal(&self) -> &[f32] {
        &self.desired
    }

    /// The index of the current subgoal, the subtask index to record with the next action.
    #[must_use]
    pub fn subtask(&self) -> usize {
        self.current
    }

    /// [`EpisodeTracker::subtask`] as the `u16` that [`Episode::push`] takes (decompositions have at most
    /// `u16::MAX` subgoals).
    #[must_use]
    pub fn subtask_u16(&self) -> u16 {
        u16::try_from(self.current).unwrap_or(u16::MAX)
    }

    /// The plan the episode follows.
    #[must_use]
    pub fn plan(&self) -> Plan {
        self.plan
    }

    /// Whether the episode is demonstrated ([`Plan::Demonstrated`], or [`Plan::DemonstratedFrom`] a
    /// demonstration's state).
    #[must_use]
    pub fn is_demonstrated(&self) -> bool {
        matches!(self.plan, Plan::Demonstrated | Plan::DemonstratedFrom { .. })
    }

    /// Steps taken so far.
    #[must_use]
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The switch steps `t_0 < t_1 < ...`: the subgoal `first + j` was achieved in state `s_{t_j}` (`first` is 0
    /// for a demonstrated or chained episode).
    #[must_use]
    pub fn switches(&self) -> &[usize] {
        &self.switches
    }

    /// Whether the plan's last subgoal is current (no switch is left to make).
    #[must_use]
    pub fn on_last_subgoal(&self) -> bool {
        self.current == self.stop
    }

    /// What the replay must store for the recorded `episode` (the states and actions this tracker followed), per
    /// the reference: for each switch at step `t_j`, the prefix `s_0 ..= s_{t_j}` labelled with the subgoal achieved
    /// there; then the whole episode labelled with the current subgoal (the last one given). An episode with `K`
    /// switches gives `K + 1` nested prefixes; one that is not demonstrated gives itself, labelled with the final
    /// goal.
    ///
    /// "Labelled with subgoal `k`" means (see [`BoundDecomposition::relabel`]): the desired goal of every state
    /// `s_t` is subgoal `k` recomputed from that state's achieved goal and observation and `final_goal`, and the
    /// subtask index of every transition is `k`, the subgoal the prefix is labelled with (not the one that was being
    /// pursued at that step). The desired goals recorded in `episode` are ignored. A prefix is `terminated` only
    /// when it spans the whole episode and that terminated. Rewards are for the replay to recompute from the desired
    /// goals.
    ///
    /// # Errors
    /// [`DemoError::Episode`] when `episode` does not have the tracker's number of steps or the decomposition's
    /// widths, or is inconsistent; [`DemoError::Length`] for a `final_goal` of the wrong width.
    pub fn finish(
        &self,
        decomposition: &BoundDecomposition,
        final_goal: &[f32],
        episode: &Episode,
    ) -> Result<Vec<Episode>, DemoError> {
        self.check(decomposition)?;
        if episode.len() != self.steps {
            return Err(DemoError::Episode(format!(
                "the episode has {} transitions, the tracker followed {} steps",
                episode.len(),
                self.steps
            )));
        }
        let mut stored = Vec::with_capacity(self.switches.len() + 1);
        for (j, &t) in self.switches.iter().enumerate() {
            stored.push(decomposition.relabel(episode, t, self.first + j, final_goal)?);
        }
        stored.push(decomposition.relabel(episode, episode.len(), self.current, final_goal)?);
        Ok(stored)
    }
}

/// Abstract demonstrations for one task: the configuration (which episodes are demonstrated) and the bound
/// decomposition (which subgoals they are given).
///
/// A thin front to [`EpisodeTracker`]: `start` picks the plan from the episode's index in its cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrator {
    config: DemonstratorConfig,
    decomposition: BoundDecomposition,
}

impl Demonstrator {
    /// A demonstrator with a validated configuration.
    ///
    /// # Errors
    /// [`DemoError::InvalidConfig`] naming the key out of range.
    pub fn new(config: DemonstratorConfig, decomposition: BoundDecomposition) -> Result<Self, DemoError> {
        config.validate()?;
        Ok(Self { config, decomposition })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &DemonstratorConfig {
        &self.config
    }

    /// The decomposition.
    #[must_use]
    pub fn decomposition(&self) -> &BoundDecomposition {
        &self.decomposition
    }

    /// Whether episode `episode_index_in_cycle` is demonstrated (see [`DemonstratorConfig::is_demonstrated`]).
    #[must_use]
    pub fn is_demonstrated(&self, episode_index_in_cycle: usize) -> bool {
        self.config.is_demonstrated(episode_index_in_cycle)
    }

    /// The plan of episode `episode_index_in_cycle`: [`Plan::Demonstrated`] or [`Plan::FinalGoal`].
    #[must_use]
    pub fn plan(&self, episode_index_in_cycle: usize) -> Plan {
        if self.is_demonstrated(episode_index_in_cycle) { Plan::Demonstrated } else { Plan::FinalGoal }
    }

    /// Starts a training episode, demonstrated or not by its index in the cycle, in state `s_0`.
    ///
    /// # Errors
    /// As [`EpisodeTracker::start`].
    pub fn start(
        &self,
        episode_index_in_cycle: usize,
        final_goal: &[f32],
        achieved: &[f32],
        observation: &[f32],
    ) -> Result<EpisodeTracker, DemoError> {
        self.start_plan(self.plan(episode_index_in_cycle), final_goal, achieved, observation)
    }

    /// Starts an episode with an explicit plan (the test modes: [`Plan::Chained`], [`Plan::Direct`]).
    ///
    /// # Errors
    /// As [`EpisodeTracker::start`].
    pub fn start_plan(
        &self,
        plan: Plan,
        final_goal: &[f32],
        achieved: &[f32],
        observation: &[f32],
    ) -> Result<EpisodeTracker, DemoError> {
        EpisodeTracker::start(&self.decomposition, plan, final_goal, achieved, observation)
    }

    /// [`EpisodeTracker::step`] with this demonstrator's decomposition.
    ///
    /// # Errors
    /// As [`EpisodeTracker::step`].
    pub fn step<R: RewardFunction + ?Sized>(
        &self,
        tracker: &mut EpisodeTracker,
        reward: &R,
        final_goal: &[f32],
        achieved: &[f32],
        observation: &[f32],
    ) -> Result<bool, DemoError> {
        tracker.step(&self.decomposition, reward, final_goal, achieved, observation)
    }

    /// [`EpisodeTracker::finish`] with this demonstrator's decomposition.
    ///
    /// # Errors
    /// As [`EpisodeTracker::finish`].
    pub fn finish(
        &self,
        tracker: &EpisodeTracker,
        final_goal: &[f32],
        episode: &Episode,
    ) -> Result<Vec<Episode>, DemoError> {
        tracker.finish(&self.decomposition, final_goal, episode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Decomposition;
    use cairn_env::{Layout, SparseReward};

    /// Goal `a: 1`, observation `o: 1`; subgoals a = 1, a = 2, a = final.
    fn bound() -> BoundDecomposition {
        Decomposition::from_toml_str(
            r#"
            [[subgoal]]
            goal = { a = { constant = [1.0] } }
            [[subgoal]]
            goal = { a = { constant = [2.0] } }
            [[subgoal]]
            goal = { a = "final" }
            "#,
        )
        .unwrap()
        .bind(&Layout::new([("a", 1)]).unwrap(), &Layout::new([("o", 1)]).unwrap())
        .unwrap()
    }

    #[test]
    fn switches_at_most_once_per_step_and_never_past_the_stop() {
        let d = bound();
        let r = SparseReward::new(0.1);
        let f = [3.0];
        let mut t = EpisodeTracker::start(&d, Plan::Demonstrated, &f, &[0.0], &[0.0]).unwrap();
        assert_eq!((t.subtask(), t.desired_goal()), (0, &[1.0][..]));
        // Subgoal 0 holds; subgoal 1 would not, subgoal 2 would: still one switch.
        assert!(t.step(&d, &r, &f, &[1.0], &[0.0]).unwrap());
        assert_eq!((t.subtask(), t.desired_goal()), (1, &[2.0][..]));
        assert!(!t.step(&d, &r, &f, &[3.0], &[0.0]).unwrap());
        assert!(t.step(&d, &r, &f, &[2.0], &[0.0]).unwrap());
        assert!(t.on_last_subgoal());
        assert!(!t.step(&d, &r, &f, &[3.0], &[0.0]).unwrap());
        assert_eq!(t.subtask(), 2);
        assert_eq!(t.switches(), &[1, 3]);

        let mut c = EpisodeTracker::start(&d, Plan::Chained { up_to: 0 }, &f, &[0.0], &[0.0]).unwrap();
        assert!(!c.step(&d, &r, &f, &[1.0], &[0.0]).unwrap());
        assert_eq!((c.subtask(), c.switches()), (0, &[][..]));

        let mut n = EpisodeTracker::start(&d, Plan::FinalGoal, &f, &[0.0], &[0.0]).unwrap();
        assert_eq!((n.subtask(), n.desired_goal()), (2, &f[..]));
        assert!(!n.step(&d, &r, &f, &[1.0], &[0.0]).unwrap());
        assert!(!n.is_demonstrated());

        let direct = EpisodeTracker::start(&d, Plan::Direct { subtask: 1 }, &f, &[0.0], &[0.0]).unwrap();
        assert_eq!((direct.subtask(), direct.desired_goal()), (1, &[2.0][..]));
    }

    #[test]
    fn bad_plans_and_inputs_are_errors() {
        let d = bound();
        let r = SparseReward::new(0.1);
        let e = EpisodeTracker::start(&d, Plan::Direct { subtask: 3 }, &[0.0], &[0.0], &[0.0]).unwrap_err();
        assert_eq!(e, DemoError::SubgoalIndex { index: 3, count: 3 });
        assert!(EpisodeTracker::start(&d, Plan::Chained { up_to: 5 }, &[0.0], &[0.0], &[0.0]).is_err());
        assert!(EpisodeTracker::start(&d, Plan::Demonstrated, &[0.0, 1.0], &[0.0], &[0.0]).is_err());
        let mut t = EpisodeTracker::start(&d, Plan::Demonstrated, &[0.0], &[0.0], &[0.0]).unwrap();
        let before = t.clone();
        assert!(t.step(&d, &r, &[0.0], &[0.0, 1.0], &[0.0]).is_err());
        assert!(t.step(&d, &r, &[0.0], &[1.0], &[]).is_err());
        assert_eq!(t, before);
        let other = Decomposition::from_toml_str("[[subgoal]]\ngoal = { a = \"final\" }")
            .unwrap()
            .bind(d.goal_layout(), d.observation_layout())
            .unwrap();
        assert!(matches!(t.step(&other, &r, &[0.0], &[1.0], &[0.0]), Err(DemoError::Episode(_))));
        assert_eq!(t, before);
    }

    #[test]
    fn demonstrator_picks_the_plan_from_the_index() {
        let demo = Demonstrator::new(DemonstratorConfig::default(), bound()).unwrap();
        assert_eq!(demo.plan(3), Plan::FinalGoal);
        assert_eq!(demo.plan(4), Plan::Demonstrated);
        let t = demo.start(0, &[3.0], &[0.0], &[0.0]).unwrap();
        assert_eq!(t.subtask(), 2);
        let bad = DemonstratorConfig { eta: 2.0, ..DemonstratorConfig::default() };
        assert!(matches!(Demonstrator::new(bad, bound()), Err(DemoError::InvalidConfig { key: "eta", .. })));
    }
}
