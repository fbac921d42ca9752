//! A decomposition checked against an env's layouts: the interpreter that computes subgoals.

use cairn_env::{Episode, Layout};

use crate::error::subgoal_label;
use crate::{Decomposition, DemoError, Origin};

/// Where one segment of a subgoal reads its value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Read {
    /// From the final goal, starting at this index.
    Final(usize),
    /// From the current achieved goal, starting at this index.
    Now(usize),
    /// From the current observation, starting at this index.
    Observation(usize),
    /// From the constant pool, starting at this index.
    Constant(usize),
}

/// One goal component of one subgoal, compiled: `out[dst..dst + width] = read + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Segment {
    dst: usize,
    width: usize,
    read: Read,
    /// Start of the offset in the constant pool.
    offset: Option<usize>,
}

/// A [`Decomposition`] checked against an env's goal and observation layouts (by [`Decomposition::bind`]) and
/// compiled into index arithmetic: computing a subgoal allocates nothing.
///
/// ```
/// use cairn_demo::Decomposition;
/// use cairn_env::Layout;
///
/// let goal = Layout::new([("door", 1), ("block", 3), ("gripper", 3)]).unwrap();
/// let observation = Layout::new([("state", 10)]).unwrap();
/// let decomposition = Decomposition::from_toml_str(r#"
///     [[subgoal]]
///     goal = { door = "final", block = "now", gripper = "now" }
///     [[subgoal]]
///     goal = { door = "final", block = "now", gripper = { now = "block", offset = [0.03, 0.0, 0.0] } }
///     [[subgoal]]
///     goal = { door = "final", block = "final", gripper = "final" }
/// "#).unwrap();
/// let bound = decomposition.bind(&goal, &observation).unwrap();
/// assert_eq!(bound.num_subgoals(), 3);
///
/// let achieved = [0.0, -0.5, 0.1, 0.18, -0.52, 0.0, 0.175];
/// let final_goal = [0.12, -0.65, 0.0, 0.175, -0.62, 0.0, 0.175];
/// let mut subgoal = [0.0; 7];
/// bound.subgoal_into(1, &achieved, &final_goal, &[0.0; 10], &mut subgoal).unwrap();
/// // Door from the final goal, block now, gripper at the block + (0.03, 0, 0).
/// assert_eq!(&subgoal[..4], &[0.12, -0.5, 0.1, 0.18]);
/// assert!((subgoal[4] - -0.47).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BoundDecomposition {
    decomposition: Decomposition,
    goal_layout: Layout,
    observation_layout: Layout,
    subgoals: Vec<Vec<Segment>>,
    pool: Vec<f32>,
}

fn known(layout: &Layout) -> String {
    layout.names().collect::<Vec<_>>().join(", ")
}

impl BoundDecomposition {
    /// Compiles a validated decomposition; see [`Decomposition::bind`] for what is checked.
    pub(crate) fn compile(
        decomposition: Decomposition,
        goal_layout: Layout,
        observation_layout: Layout,
    ) -> Result<Self, DemoError> {
        let mut subgoals = Vec::with_capacity(decomposition.subgoals.len());
        let mut pool = Vec::new();
        for (i, subgoal) in decomposition.subgoals.iter().enumerate() {
            let label = || subgoal_label(i, subgoal.name.as_deref());
            if let Some(unknown) = subgoal.goal.keys().find(|k| goal_layout.get(k).is_none()) {
                return Err(DemoError::UnknownComponent {
                    subgoal: label(),
                    component: unknown.clone(),
                    known: known(&goal_layout),
                });
            }
            let mut segments = Vec::with_capacity(goal_layout.components().len());
            let mut dst = 0;
            for component in goal_layout.components() {
                let name = component.name.as_str();
                let width = component.width;
                let source = subgoal
                    .goal
                    .get(name)
                    .ok_or_else(|| DemoError::MissingComponent { subgoal: label(), component: name.to_string() })?;
                let mismatch = |what: String, got: usize| DemoError::WidthMismatch {
                    subgoal: label(),
                    component: name.to_string(),
                    what,
                    got,
                    expected: width,
                };
                let lookup = |layout: &Layout, which: &'static str, keyword: &str, other: Option<&str>| {
                    let other = other.unwrap_or(name);
                    let range = layout.get(other).ok_or_else(|| DemoError::UnknownSource {
                        subgoal: label(),
                        component: name.to_string(),
                        layout: which,
                        name: other.to_string(),
                        known: known(layout),
                    })?;
                    if range.len() != width {
                        return Err(mismatch(format!("{which} component `{other}` (from `{keyword}`)"), range.len()));
                    }
                    Ok(range.start)
                };
                let read = match &source.origin {
                    Origin::Final(other) => Read::Final(lookup(&goal_layout, "goal", "final", other.as_deref())?),
                    Origin::Now(other) => Read::Now(lookup(&goal_layout, "goal", "now", other.as_deref())?),
                    Origin::Observation(other) => Read::Observation(lookup(
                        &observation_layout,
                        "observation",
                        "observation",
                        Some(other.as_str()),
                    )?),
                    Origin::Constant(value) => {
                        if value.len() != width {
                            return Err(mismatch("`constant`".into(), value.len()));
                        }
                        pool.extend_from_slice(value);
                        Read::Constant(pool.len() - width)
                    }
                };
                let offset = match &source.offset {
                    Some(offset) if offset.len() != width => return Err(mismatch("`offset`".into(), offset.len())),
                    Some(offset) => {
                        pool.extend_from_slice(offset);
                        Some(pool.len() - width)
                    }
                    None => None,
                };
                segments.push(Segment { dst, width, read, offset });
                dst += width;
            }
            subgoals.push(segments);
        }
        let last = decomposition.subgoals.len() - 1;
        let last_subgoal = &decomposition.subgoals[last];
        for component in goal_layout.names() {
            let source = &last_subgoal.goal[component];
            if !source.is_final_of_itself(component) {
                return Err(DemoError::LastNotFinal {
                    subgoal: subgoal_label(last, last_subgoal.name.as_deref()),
                    component: component.to_string(),
                    source_text: source.to_string(),
                });
            }
        }
        Ok(Self { decomposition, goal_layout, observation_layout, subgoals, pool })
    }

    /// Number of subgoals (at least 1; the last one is the final task).
    #[must_use]
    pub fn num_subgoals(&self) -> usize {
        self.subgoals.len()
    }

    /// Index of the last subgoal, the final task: the subtask index of episodes that are not demonstrated.
    #[must_use]
    pub fn last_index(&self) -> usize {
        self.subgoals.len() - 1
    }

    /// The name of subgoal `k`, if it has one (and `k` is in range).
    #[must_use]
    pub fn name(&self, k: usize) -> Option<&str> {
        self.decomposition.subgoals.get(k).and_then(|s| s.name.as_deref())
    }

    /// A label for reports: the name of subgoal `k`, or `subgoal k` when it has none.
    #[must_use]
    pub fn label(&self, k: usize) -> String {
        self.name(k).map_or_else(|| format!("subgoal {k}"), str::to_string)
    }

    /// The labels of all subgoals, in order (see [`BoundDecomposition::label`]).
    #[must_use]
    pub fn labels(&self) -> Vec<String> {
        (0..self.num_subgoals()).map(|k| self.label(k)).collect()
    }

    /// The decomposition this was bound from.
    #[must_use]
    pub fn decomposition(&self) -> &Decomposition {
        &self.decomposition
    }

    /// The goal layout it was bound to.
    #[must_use]
    pub fn goal_layout(&self) -> &Layout {
        &self.goal_layout
    }

    /// The observation layout it was bound to.
    #[must_use]
    pub fn observation_layout(&self) -> &Layout {
        &self.observation_layout
    }

    /// Entries of a goal.
    #[must_use]
    pub fn goal_dim(&self) -> usize {
        self.goal_layout.dim()
    }

    /// Entries of an observation.
    #[must_use]
    pub fn observation_dim(&self) -> usize {
        self.observation_layout.dim()
    }

    pub(crate) fn check_len(what: &'static str, got: usize, expected: usize) -> Result<(), DemoError> {
        if got == expected { Ok(()) } else { Err(DemoError::Length { what, expected, got }) }
    }

    /// Writes subgoal `k` at the current state (its achieved goal and observation) into `out`. Allocates nothing.
    ///
    /// Values are copied as they are: non-finite inputs give non-finite outputs.
    ///
    /// # Errors
    /// [`DemoError::SubgoalIndex`] when `k >= num_subgoals()`, [`DemoError::Length`] when a slice does not have the
    /// goal's (or for `observation`, the observation's) number of entries. `out` is unchanged on error.
    pub fn subgoal_into(
        &self,
        k: usize,
        achieved: &[f32],
        final_goal: &[f32],
        observation: &[f32],
        out: &mut [f32],
    ) -> Result<(), DemoError> {
        let segments = self.subgoals.get(k).ok_or(DemoError::SubgoalIndex { index: k, count: self.num_subgoals() })?;
        let goal_dim = self.goal_dim();
        Self::check_len("achieved goal", achieved.len(), goal_dim)?;
        Self::check_len("final goal", final_goal.len(), goal_dim)?;
        Self::check_len("observation", observation.len(), self.observation_dim())?;
        Self::check_len("output subgoal", out.len(), goal_dim)?;
        for segment in segments {
            let (from, start) = match segment.read {
                Read::Final(start) => (final_goal, start),
                Read::Now(start) => (achieved, start),
                Read::Observation(start) => (observation, start),
                Read::Constant(start) => (self.pool.as_slice(), start),
            };
            let dst = &mut out[segment.dst..segment.dst + segment.width];
            dst.copy_from_slice(&from[start..start + segment.width]);
            if let Some(offset) = segment.offset {
                for (d, o) in dst.iter_mut().zip(&self.pool[offset..offset + segment.width]) {
                    *d += o;
                }
            }
        }
        Ok(())
    }

    /// Subgoal `k` at the current state, as a new vector (see [`BoundDecomposition::subgoal_into`]).
    ///
    /// # Errors
    /// As [`BoundDecomposition::subgoal_into`].
    pub fn subgoal(
        &self,
        k: usize,
        achieved: &[f32],
        final_goal: &[f32],
        observation: &[f32],
    ) -> Result<Vec<f32>, DemoError> {
        let mut out = vec![0.0; self.goal_dim()];
        self.subgoal_into(k, achieved, final_goal, observation, &mut out)?;
        Ok(out)
    }

    /// Checks that `episode` has this decomposition's goal and observation widths and consistent, finite arrays.
    pub(crate) fn check_episode(&self, episode: &Episode) -> Result<(), DemoError> {
        if episode.goal_dim != self.goal_dim() || episode.observation_dim != self.observation_dim() {
            return Err(DemoError::Episode(format!(
                "the episode has goals of {} and observations of {} entries, the decomposition's layouts have {} and {}",
                episode.goal_dim,
                episode.observation_dim,
                self.goal_dim(),
                self.observation_dim()
            )));
        }
        episode.validate().map_err(|e| DemoError::Episode(e.to_string()))
    }

    /// The first `len` transitions of `episode` labelled with subgoal `k`: the desired goal of every state `s_t`
    /// (`t` in `0 ..= len`) is subgoal `k` recomputed from that state's achieved goal and observation and from
    /// `final_goal`, and every transition's subtask index is `k`. `terminated` is kept only when the prefix is the
    /// whole episode (as [`Episode::prefix`]). Rewards are not stored: the replay recomputes them from these desired
    /// goals.
    ///
    /// # Errors
    /// [`DemoError::Episode`] when the episode does not fit the layouts, is inconsistent or `len > episode.len()`;
    /// [`DemoError::SubgoalIndex`] or [`DemoError::Length`] as [`BoundDecomposition::subgoal_into`].
    pub fn relabel(&self, episode: &Episode, len: usize, k: usize, final_goal: &[f32]) -> Result<Episode, DemoError> {
        self.check_episode(episode)?;
        if len > episode.len() {
            return Err(DemoError::Episode(format!(
                "a prefix of {len} transitions was asked of an episode of {}",
                episode.len()
            )));
        }
        if k >= self.num_subgoals() {
            return Err(DemoError::SubgoalIndex { index: k, count: self.num_subgoals() });
        }
        let subtask = u16::try_from(k).map_err(|_| DemoError::SubgoalIndex { index: k, count: self.num_subgoals() })?;
        Self::check_len("final goal", final_goal.len(), self.goal_dim())?;
        let mut prefix = episode.prefix(len);
        let goal_dim = self.goal_dim();
        let obs_dim = self.observation_dim();
        for t in 0..=len {
            let goal = t * goal_dim..(t + 1) * goal_dim;
            self.subgoal_into(
                k,
                &prefix.achieved_goals[goal.clone()],
                final_goal,
                &prefix.observations[t * obs_dim..(t + 1) * obs_dim],
                &mut prefix.desired_goals[goal],
            )?;
        }
        prefix.subtasks.fill(subtask);
        Ok(prefix)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Source, Subgoal};

    fn layouts() -> (Layout, Layout) {
        (Layout::new([("a", 1), ("b", 2)]).unwrap(), Layout::new([("x", 2), ("y", 1)]).unwrap())
    }

    fn decomposition() -> Decomposition {
        Decomposition::new(
            None,
            vec![
                Subgoal::new(
                    Some("mix"),
                    [
                        ("a", Source::now_of("a").with_offset([0.5])),
                        ("b", Source::observation("x").with_offset([1.0, -1.0])),
                    ],
                ),
                Subgoal::new(None, [("a", Source::constant([7.0])), ("b", Source::final_of("b"))]),
                Subgoal::new(Some("last"), [("a", Source::final_goal()), ("b", Source::final_goal())]),
            ],
        )
    }

    #[test]
    fn computes_each_source() {
        let (g, o) = layouts();
        let bound = decomposition().bind(&g, &o).unwrap();
        let achieved = [1.0, 2.0, 3.0];
        let final_goal = [10.0, 20.0, 30.0];
        let observation = [100.0, 200.0, 300.0];
        assert_eq!(bound.subgoal(0, &achieved, &final_goal, &observation).unwrap(), vec![1.5, 101.0, 199.0]);
        assert_eq!(bound.subgoal(1, &achieved, &final_goal, &observation).unwrap(), vec![7.0, 20.0, 30.0]);
        assert_eq!(bound.subgoal(2, &achieved, &final_goal, &observation).unwrap(), final_goal.to_vec());
        assert_eq!(bound.labels(), ["mix", "subgoal 1", "last"]);
        assert_eq!(bound.name(1), None);
        assert_eq!(bound.name(9), None);
        assert_eq!(bound.last_index(), 2);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let (g, o) = layouts();
        let bound = decomposition().bind(&g, &o).unwrap();
        let mut out = [0.0; 3];
        let e = bound.subgoal_into(3, &[0.0; 3], &[0.0; 3], &[0.0; 3], &mut out).unwrap_err();
        assert_eq!(e, DemoError::SubgoalIndex { index: 3, count: 3 });
        let e = bound.subgoal_into(0, &[0.0; 2], &[0.0; 3], &[0.0; 3], &mut out).unwrap_err();
        assert_eq!(e, DemoError::Length { what: "achieved goal", expected: 3, got: 2 });
        let e = bound.subgoal_into(0, &[0.0; 3], &[0.0; 4], &[0.0; 3], &mut out).unwrap_err();
        assert_eq!(e, DemoError::Length { what: "final goal", expected: 3, got: 4 });
        let e = bound.subgoal_into(0, &[0.0; 3], &[0.0; 3], &[0.0; 1], &mut out).unwrap_err();
        assert_eq!(e, DemoError::Length { what: "observation", expected: 3, got: 1 });
        let e = bound.subgoal_into(0, &[0.0; 3], &[0.0; 3], &[0.0; 3], &mut [0.0; 2]).unwrap_err();
        assert_eq!(e, DemoError::Length { what: "output subgoal", expected: 3, got: 2 });
        assert_eq!(out, [0.0; 3]);
    }

    #[test]
    fn relabel_rewrites_desired_goals_and_subtasks() {
        use cairn_env::GoalObservation;
        let (g, o) = layouts();
        let bound = decomposition().bind(&g, &o).unwrap();
        let state = |v: f32| GoalObservation {
            observation: vec![v, 0.0, 0.0],
            achieved_goal: vec![v, v, v],
            desired_goal: vec![-9.0; 3],
        };
        let mut episode = Episode::start(3, 3, 1, &state(0.0));
        for t in 1..=3 {
            episode.push(&[t as f32], 2, &state(t as f32)).unwrap();
        }
        episode.terminated = true;
        let final_goal = [5.0, 6.0, 7.0];
        let p = bound.relabel(&episode, 2, 0, &final_goal).unwrap();
        assert_eq!(p.len(), 2);
        assert_eq!(p.subtasks, [0, 0]);
        assert!(!p.terminated);
        assert_eq!(p.desired_goals, [0.5, 1.0, -1.0, 1.5, 2.0, -1.0, 2.5, 3.0, -1.0]);
        let whole = bound.relabel(&episode, 3, 2, &final_goal).unwrap();
        assert!(whole.terminated);
        assert_eq!(whole.desired_goals, final_goal.repeat(4));
        assert!(matches!(bound.relabel(&episode, 4, 0, &final_goal), Err(DemoError::Episode(_))));
        assert!(matches!(bound.relabel(&episode, 1, 3, &final_goal), Err(DemoError::SubgoalIndex { .. })));
        let mut broken = episode.clone();
        broken.actions.pop();
        assert!(matches!(bound.relabel(&broken, 1, 0, &final_goal), Err(DemoError::Episode(_))));
    }
}
