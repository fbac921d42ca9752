//! What inference measures: the goal components, their per-episode tracks (when each settles and first moves),
//! the keyframes' types, and the small geometry the detectors share.

use std::ops::Range;

use crate::RecordedEpisode;

/// Keyframes (and settlings) closer than this share of an episode are one.
pub const MERGE: f64 = 0.05;
/// The share of the episodes that must show a keyframe (two of three, seven of ten; one of one): a consensus
/// that one odd demonstration (a detour, a slip) does not break.
pub const QUORUM: f64 = 2.0 / 3.0;
/// Steps from a keyframe on that a component must keep its value to count as held there.
pub(crate) const HOLD: usize = 2;
/// The widest spread of a via-point's time over the episodes (as a share of the episode): a point passed at
/// unrelated times is a place the path happens to cross, not a step of the task.
pub(crate) const VIA_SPREAD: f64 = 0.15;
/// The share of the episodes that must pass a via-point (nine of ten; all of two or three).
pub(crate) const VIA_QUORUM: f64 = 0.9;
/// How near a path must come to a via-point to pass it, in success thresholds: noisy demonstrations carry a block
/// over the chest at heights 4 cm apart, while the subgoal at their median is reached within one threshold.
pub(crate) const VIA_REACH: f64 = 1.5;
/// The share of an object's motion during which its mover must keep one offset from it, for a contact.
pub(crate) const STEADY: f64 = 0.6;

/// One goal component.
#[derive(Debug, Clone)]
pub(crate) struct Component {
    pub(crate) name: String,
    pub(crate) range: Range<usize>,
}

/// What a keyframe sets.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Relation {
    /// Components settle (these).
    Settles(Vec<usize>),
    /// `actor` sits at `object` plus `offset`; `object` is about to move.
    Contact { actor: usize, object: usize, offset: Vec<f32> },
    /// Component `c` equals observation entry `entry`.
    Observation { c: usize, entry: String },
    /// Component `c` passes `point`.
    Via { c: usize, point: Vec<f32> },
}

#[derive(Debug, Clone)]
pub(crate) struct Keyframe {
    /// The state it happens at in each used episode, `None` in an episode that does not show it.
    pub(crate) times: Vec<Option<usize>>,
    pub(crate) relation: Relation,
    pub(crate) what: String,
}

pub(crate) fn distance(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| f64::from(x - y).powi(2)).sum::<f64>().sqrt()
}

pub(crate) fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    if values.len() % 2 == 1 { values[m] } else { (values[m - 1] + values[m]) / 2.0 }
}

/// The element-wise median of vectors of one width.
pub(crate) fn median_vector(vectors: &[Vec<f32>]) -> Vec<f32> {
    let width = vectors.first().map_or(0, Vec::len);
    (0..width)
        .map(|i| {
            let mut column: Vec<f64> = vectors.iter().map(|v| f64::from(v[i])).collect();
            median(&mut column) as f32
        })
        .collect()
}

/// Whether every vector is within `tol` of their median.
pub(crate) fn consistent(vectors: &[Vec<f32>], tol: f64) -> Option<Vec<f32>> {
    let centre = median_vector(vectors);
    vectors.iter().all(|v| distance(v, &centre) <= tol).then_some(centre)
}

/// The value that at least `needed` of the vectors share: their median, where that many are within `tol` of it,
/// moved to the median of those (a consensus one odd episode does not break: a noisy demonstration that let the
/// block go a step before the others).
pub(crate) fn consensus(vectors: &[Vec<f32>], tol: f64, needed: usize) -> Option<Vec<f32>> {
    let centre = median_vector(vectors);
    let agreeing: Vec<Vec<f32>> = vectors.iter().filter(|v| distance(v, &centre) <= tol).cloned().collect();
    if agreeing.len() < needed.max(1) {
        return None;
    }
    let centre = median_vector(&agreeing);
    agreeing.iter().all(|v| distance(v, &centre) <= tol).then_some(centre)
}

/// Rounds to 3 decimals, so a written file reads cleanly and noise below a millimetre does not show.
pub(crate) fn rounded(v: &[f32]) -> Vec<f32> {
    v.iter().map(|x| ((x * 1000.0).round() / 1000.0) + 0.0).collect()
}

/// An offset rounded to 0.01: below that it is the noise of contact, not a relation (the shipped files' offsets
/// are whole centimetres).
pub(crate) fn centimetres(v: &[f32]) -> Vec<f32> {
    v.iter().map(|x| ((x * 100.0).round() / 100.0) + 0.0).collect()
}

/// The Ramer-Douglas-Peucker waypoints of `points` (indices, endpoints included) at tolerance `epsilon`.
pub(crate) fn waypoints(points: &[&[f32]], epsilon: f64) -> Vec<usize> {
    pub(crate) fn split(points: &[&[f32]], from: usize, to: usize, epsilon: f64, out: &mut Vec<usize>) {
        if to <= from + 1 {
            return;
        }
        let (a, b) = (points[from], points[to]);
        let ab = distance(a, b);
        let deviation = |p: &[f32]| -> f64 {
            if ab < 1e-12 {
                return distance(p, a);
            }
            // Distance from p to the segment a-b.
            let t =
                a.iter().zip(b).zip(p).map(|((a, b), p)| f64::from(p - a) * f64::from(b - a)).sum::<f64>() / (ab * ab);
            let t = t.clamp(0.0, 1.0);
            a.iter()
                .zip(b)
                .zip(p)
                .map(|((a, b), p)| (f64::from(*a) + t * f64::from(b - a) - f64::from(*p)).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        let (worst, far) = (from + 1..to)
            .map(|i| (i, deviation(points[i])))
            .fold((from, 0.0), |best, x| if x.1 > best.1 { x } else { best });
        if far > epsilon {
            split(points, from, worst, epsilon, out);
            out.push(worst);
            split(points, worst, to, epsilon, out);
        }
    }
    if points.is_empty() {
        return Vec::new();
    }
    let mut out = vec![0];
    split(points, 0, points.len() - 1, epsilon, &mut out);
    out.push(points.len() - 1);
    out
}

/// Per-episode measurements of one goal component.
pub(crate) struct Track {
    /// The first state from which it stays within tolerance of its final value.
    pub(crate) settle: usize,
    /// The first state at which it is away from its starting value, if any.
    pub(crate) moved: Option<usize>,
}

pub(crate) struct Context<'a> {
    pub(crate) episodes: Vec<&'a RecordedEpisode>,
    pub(crate) components: Vec<Component>,
    pub(crate) tracks: Vec<Vec<Track>>,
    pub(crate) tol: f64,
    /// The env's success threshold on the whole goal: a subgoal that differs from a state in one component is
    /// achieved there when that component is this close.
    pub(crate) threshold: f64,
    pub(crate) observation: &'a cairn_env::Layout,
}

impl Context<'_> {
    pub(crate) fn goal<'e>(&self, e: usize, t: usize, c: usize) -> &'e [f32]
    where
        Self: 'e,
    {
        &self.episodes[e].achieved_goals[t][self.components[c].range.clone()]
    }

    pub(crate) fn final_of(&self, e: usize, c: usize) -> &[f32] {
        &self.episodes[e].final_goal()[self.components[c].range.clone()]
    }

    pub(crate) fn steps(&self, e: usize) -> usize {
        self.episodes[e].len() - 1
    }

    pub(crate) fn share(&self, e: usize, t: usize) -> f64 {
        t as f64 / self.steps(e).max(1) as f64
    }

    /// The shares of the episode at which the showing episodes show `times`.
    pub(crate) fn shares(&self, times: &[Option<usize>]) -> Vec<f64> {
        times.iter().enumerate().filter_map(|(e, t)| t.map(|t| self.share(e, t))).collect()
    }

    /// How many of the episodes make a quorum ([`QUORUM`]).
    pub(crate) fn quorum(&self) -> usize {
        ((QUORUM * self.episodes.len() as f64) - 1e-9).ceil() as usize
    }

    /// Whether enough episodes show a keyframe at `times` ([`QUORUM`]).
    pub(crate) fn quorate(&self, times: &[Option<usize>]) -> bool {
        self.quorate_by(times, QUORUM)
    }

    /// Whether at least `quorum` of the episodes show a keyframe at `times`.
    pub(crate) fn quorate_by(&self, times: &[Option<usize>], quorum: f64) -> bool {
        let shown = times.iter().filter(|t| t.is_some()).count();
        shown > 0 && shown as f64 >= (quorum * self.episodes.len() as f64).ceil() - 1e-9
    }

    /// `(episode, state)` of the episodes that show a keyframe.
    pub(crate) fn showing(times: &[Option<usize>]) -> Vec<(usize, usize)> {
        times.iter().enumerate().filter_map(|(e, t)| t.map(|t| (e, t))).collect()
    }

    pub(crate) fn width(&self, c: usize) -> usize {
        self.components[c].range.len()
    }

    /// Whether the final task is met at state `t` of episode `e`, by the env's own test: the whole achieved goal
    /// within the success threshold of the final goal.
    pub(crate) fn task_met(&self, e: usize, t: usize) -> bool {
        task_met(self.episodes[e], t, self.threshold)
    }

    /// Whether component `c` keeps its value at `t` of episode `e` over the next `HOLD` states (held from a
    /// settling or a contact on: the fingers closed on the block at the grasp), or with `up_to`, over the `HOLD`
    /// before it (held up to a via-point: still closed on the block at the carry's end, where the next step lets go).
    pub(crate) fn holds(&self, e: usize, t: usize, c: usize, up_to: bool) -> bool {
        let at = self.goal(e, t, c);
        let states = if up_to { t.saturating_sub(HOLD)..=t } else { t..=(t + HOLD).min(self.steps(e)) };
        states.into_iter().all(|s| distance(self.goal(e, s, c), at) <= self.tol)
    }
}

/// Whether the final task is met at state `t` of `episode`: the whole achieved goal within `threshold` of the final
/// goal (the env's own test of success).
pub(crate) fn task_met(episode: &RecordedEpisode, t: usize, threshold: f64) -> bool {
    distance(&episode.achieved_goals[t], episode.final_goal()) <= threshold
}

/// A component's track in one episode. It settles at the value it ends at, not at the desired goal's: a successful
/// episode ends within the env's threshold of its goal as a whole, so one component may end further than the
/// per-component tolerance from its desired value (a block set down 2 cm off the chest's centre, which succeeds),
/// and would otherwise never settle.
pub(crate) fn track(episode: &RecordedEpisode, c: &Component, tol: f64) -> Track {
    let last = episode.len() - 1;
    let goal = &episode.achieved_goals[last][c.range.clone()];
    let at = |t: usize| &episode.achieved_goals[t][c.range.clone()];
    let mut settle = last + 1;
    while settle > 0 && distance(at(settle - 1), goal) <= tol {
        settle -= 1;
    }
    let moved = (0..=last).find(|&t| distance(at(t), at(0)) > tol);
    Track { settle: settle.min(last), moved }
}
