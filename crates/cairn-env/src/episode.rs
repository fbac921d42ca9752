//! A recorded episode: the unit that demonstrators produce and replay buffers store.

use serde::{Deserialize, Serialize};

use crate::{EnvError, EnvSpec, GoalObservation};

/// One recorded episode of `len()` transitions, in flat row-major arrays.
///
/// States `s_0 ..= s_T` have an observation, an achieved goal and the desired goal shown in that state each (`T + 1`
/// rows); transitions `0 .. T` have the action taken and the subtask index (`T` rows). The reward of transition `t`
/// is the reward function on (achieved goal of `s_{t+1}`, desired goal of `s_{t+1}`): desired goals whose components
/// follow the scene ("now" entries of a subgoal) are refreshed in every state, as the reference's envs do. `terminated` says whether
/// the last transition ended in a terminal state (a time limit is never terminal).
///
/// ```
/// use cairn_env::{Episode, GoalObservation};
/// let s0 = GoalObservation { observation: vec![0.0], achieved_goal: vec![0.0], desired_goal: vec![1.0] };
/// let s1 = GoalObservation { observation: vec![1.0], achieved_goal: vec![1.0], desired_goal: vec![1.0] };
/// let mut episode = Episode::start(1, 1, 1, &s0);
/// episode.push(&[1.0], 0, &s1).unwrap();
/// assert_eq!(episode.len(), 1);
/// assert_eq!(episode.achieved_goal(1), &[1.0]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Entries of one observation.
    pub observation_dim: usize,
    /// Entries of one goal.
    pub goal_dim: usize,
    /// Entries of one action.
    pub action_dim: usize,
    /// `(len + 1) x observation_dim`: observations of states `s_0 ..= s_T`.
    pub observations: Vec<f32>,
    /// `(len + 1) x goal_dim`: achieved goals of states `s_0 ..= s_T`.
    pub achieved_goals: Vec<f32>,
    /// `(len + 1) x goal_dim`: the desired goal shown in states `s_0 ..= s_T`.
    pub desired_goals: Vec<f32>,
    /// `len x action_dim`: the action of each transition.
    pub actions: Vec<f32>,
    /// `len`: the index of the subtask pursued at each transition.
    pub subtasks: Vec<u16>,
    /// Whether the last transition reached a terminal state.
    pub terminated: bool,
}

impl Episode {
    /// An empty episode starting in state `first`.
    #[must_use]
    pub fn start(observation_dim: usize, goal_dim: usize, action_dim: usize, first: &GoalObservation) -> Self {
        Self {
            observation_dim,
            goal_dim,
            action_dim,
            observations: first.observation.clone(),
            achieved_goals: first.achieved_goal.clone(),
            desired_goals: first.desired_goal.clone(),
            actions: Vec::new(),
            subtasks: Vec::new(),
            terminated: false,
        }
    }

    /// An empty episode with the sizes of `spec`, starting in state `first`.
    #[must_use]
    pub fn start_for(spec: &EnvSpec, first: &GoalObservation) -> Self {
        Self::start(spec.observation_dim(), spec.goal_dim(), spec.action_dim(), first)
    }

    /// Number of transitions.
    #[must_use]
    pub fn len(&self) -> usize {
        self.actions.len() / self.action_dim.max(1)
    }

    /// Whether no transition has been recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.actions.is_empty()
    }

    /// Records a transition: `action` taken under `subtask` in the last state, leading to `next`.
    ///
    /// # Errors
    /// [`EnvError::Contract`] when a vector has the wrong width.
    pub fn push(&mut self, action: &[f32], subtask: u16, next: &GoalObservation) -> Result<(), EnvError> {
        if action.len() != self.action_dim
            || next.observation.len() != self.observation_dim
            || next.achieved_goal.len() != self.goal_dim
            || next.desired_goal.len() != self.goal_dim
        {
            return Err(EnvError::Contract("episode push: a vector has the wrong width".into()));
        }
        self.actions.extend_from_slice(action);
        self.subtasks.push(subtask);
        self.observations.extend_from_slice(&next.observation);
        self.achieved_goals.extend_from_slice(&next.achieved_goal);
        self.desired_goals.extend_from_slice(&next.desired_goal);
        Ok(())
    }

    /// The observation of state `s_t`, `t` in `0 ..= len()`.
    #[must_use]
    pub fn observation(&self, t: usize) -> &[f32] {
        &self.observations[t * self.observation_dim..(t + 1) * self.observation_dim]
    }

    /// The achieved goal of state `s_t`, `t` in `0 ..= len()`.
    #[must_use]
    pub fn achieved_goal(&self, t: usize) -> &[f32] {
        &self.achieved_goals[t * self.goal_dim..(t + 1) * self.goal_dim]
    }

    /// The desired goal shown in state `s_t`, `t` in `0 ..= len()`.
    #[must_use]
    pub fn desired_goal(&self, t: usize) -> &[f32] {
        &self.desired_goals[t * self.goal_dim..(t + 1) * self.goal_dim]
    }

    /// The action of transition `t`.
    #[must_use]
    pub fn action(&self, t: usize) -> &[f32] {
        &self.actions[t * self.action_dim..(t + 1) * self.action_dim]
    }

    /// The first `len` transitions of this episode as an episode of their own (`terminated` is cleared unless the
    /// prefix is the whole episode).
    #[must_use]
    pub fn prefix(&self, len: usize) -> Self {
        let len = len.min(self.len());
        Self {
            observation_dim: self.observation_dim,
            goal_dim: self.goal_dim,
            action_dim: self.action_dim,
            observations: self.observations[..(len + 1) * self.observation_dim].to_vec(),
            achieved_goals: self.achieved_goals[..(len + 1) * self.goal_dim].to_vec(),
            desired_goals: self.desired_goals[..(len + 1) * self.goal_dim].to_vec(),
            actions: self.actions[..len * self.action_dim].to_vec(),
            subtasks: self.subtasks[..len].to_vec(),
            terminated: self.terminated && len == self.len(),
        }
    }

    /// Checks that every array has the length the dimensions and `len()` imply, and that every value is finite.
    ///
    /// # Errors
    /// [`EnvError::Contract`] naming the array.
    pub fn validate(&self) -> Result<(), EnvError> {
        let t = self.len();
        let checks = [
            ("observations", self.observations.len(), (t + 1) * self.observation_dim),
            ("achieved_goals", self.achieved_goals.len(), (t + 1) * self.goal_dim),
            ("desired_goals", self.desired_goals.len(), (t + 1) * self.goal_dim),
            ("actions", self.actions.len(), t * self.action_dim),
            ("subtasks", self.subtasks.len(), t),
        ];
        for (name, got, expected) in checks {
            if got != expected {
                return Err(EnvError::Contract(format!("episode `{name}` has {got} entries, expected {expected}")));
            }
        }
        let arrays = [&self.observations, &self.achieved_goals, &self.desired_goals, &self.actions];
        if arrays.iter().any(|a| a.iter().any(|v| !v.is_finite())) {
            return Err(EnvError::Contract("episode holds a non-finite value".into()));
        }
        Ok(())
    }
}
