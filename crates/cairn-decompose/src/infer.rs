//! Inference: from successful episodes to a decomposition.
//!
//! Every quantity is measured per episode and kept where at least [`QUORUM`] of the episodes agree (a consensus
//! over the k episodes that one odd demonstration does not break): each *keyframe* is an event with a time in the
//! episodes that show it, and each becomes a subgoal, computed over those episodes.
//! Tolerances come from the env's success threshold: a component of the goal counts as at a value when it is
//! within `threshold / sqrt(number of goal components)` of it, so a goal whose every component is that close is a
//! success.
//!
//! The keyframes:
//! - **settling**: the first step after which a goal component stays at its final value (components that settle
//!   within [`MERGE`] of the episode of each other settle together, as one stage);
//! - **contact**: the step before a component first moves, where another one that moved earlier sits at a fixed
//!   offset from it in every episode (the gripper at the block: `{ now = "block", offset = [..] }`);
//! - **observation reference**: the first step at which a goal component equals an entry of the observation that
//!   is not a copy of a goal component (DoorKey's agent cell at the key: `{ observation = "key" }`);
//! - **via-point**: a point every episode's component passes between starting to move and settling (the waypoints
//!   of one episode by the Ramer-Douglas-Peucker rule, kept where every other episode passes them at about the same
//!   share of the episode; none from a single episode).
//!
//! At a keyframe a component is `final` once it has settled in every episode; the keyframe's own component takes
//! its relation; a component held at one value around the keyframe in every episode, the same value in all, is a
//! `constant` (a closed gripper's width; a position only from two episodes on); one at a fixed offset from another
//! is `{ now = .. }`; any other `now`.
//! Consecutive identical subgoals are one; two within [`MERGE`] of the episode are one where the later asks for
//! all the earlier did, or where they ask for different components (their union); the final task ends the list.

use std::ops::Range;

use cairn_demo::{Decomposition, Source, Subgoal};

use crate::{DecomposeError, Episodes, RecordedEpisode};

/// Keyframes (and settlings) closer than this share of an episode are one.
pub const MERGE: f64 = 0.05;
/// The share of the episodes that must show a keyframe (two of three, seven of ten; one of one): a consensus
/// that one odd demonstration (a detour, a slip) does not break.
pub const QUORUM: f64 = 2.0 / 3.0;
/// Steps from a keyframe on that a component must keep its value to count as held there.
const HOLD: usize = 2;
/// The widest spread of a via-point's time over the episodes (as a share of the episode): a point passed at
/// unrelated times is a place the path happens to cross, not a step of the task.
const VIA_SPREAD: f64 = 0.15;
/// The share of an object's motion during which its mover must keep one offset from it, for a contact.
const STEADY: f64 = 0.6;

/// Why a subgoal is there: what was seen, in how many episodes, where in them.
#[derive(Debug, Clone, PartialEq)]
pub struct Evidence {
    /// What was seen, in words (`the gripper at the block (offset [0.03, 0, 0])`).
    pub what: String,
    /// In how many of the episodes it was seen (at least [`QUORUM`] of them).
    pub episodes: usize,
    /// The episodes used (successful ones).
    pub of: usize,
    /// Where in the episodes, as the median share of the episode's length.
    pub at: f64,
    /// The spread of that share over the episodes (largest minus smallest).
    pub spread: f64,
}

/// An inferred decomposition with its evidence, a subgoal each (the final task's last).
#[derive(Debug, Clone, PartialEq)]
pub struct Inferred {
    /// The decomposition.
    pub decomposition: Decomposition,
    /// The evidence of each subgoal, in order.
    pub evidence: Vec<Evidence>,
    /// Episodes used (successful).
    pub used: usize,
    /// Episodes passed over because they did not end at their final goal.
    pub unsuccessful: usize,
}

/// One goal component.
#[derive(Debug, Clone)]
struct Component {
    name: String,
    range: Range<usize>,
}

/// What a keyframe sets.
#[derive(Debug, Clone, PartialEq)]
enum Relation {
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
struct Keyframe {
    /// The state it happens at in each used episode, `None` in an episode that does not show it.
    times: Vec<Option<usize>>,
    relation: Relation,
    what: String,
}

fn distance(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(x, y)| f64::from(x - y).powi(2)).sum::<f64>().sqrt()
}

fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let m = values.len() / 2;
    if values.len() % 2 == 1 { values[m] } else { (values[m - 1] + values[m]) / 2.0 }
}

/// The element-wise median of vectors of one width.
fn median_vector(vectors: &[Vec<f32>]) -> Vec<f32> {
    let width = vectors.first().map_or(0, Vec::len);
    (0..width)
        .map(|i| {
            let mut column: Vec<f64> = vectors.iter().map(|v| f64::from(v[i])).collect();
            median(&mut column) as f32
        })
        .collect()
}

/// Whether every vector is within `tol` of their median.
fn consistent(vectors: &[Vec<f32>], tol: f64) -> Option<Vec<f32>> {
    let centre = median_vector(vectors);
    vectors.iter().all(|v| distance(v, &centre) <= tol).then_some(centre)
}

/// Rounds to 3 decimals, so a written file reads cleanly and noise below a millimetre does not show.
fn rounded(v: &[f32]) -> Vec<f32> {
    v.iter().map(|x| ((x * 1000.0).round() / 1000.0) + 0.0).collect()
}

/// An offset rounded to 0.01: below that it is the noise of contact, not a relation (the shipped files' offsets
/// are whole centimetres).
fn centimetres(v: &[f32]) -> Vec<f32> {
    v.iter().map(|x| ((x * 100.0).round() / 100.0) + 0.0).collect()
}

/// The Ramer-Douglas-Peucker waypoints of `points` (indices, endpoints included) at tolerance `epsilon`.
fn waypoints(points: &[&[f32]], epsilon: f64) -> Vec<usize> {
    fn split(points: &[&[f32]], from: usize, to: usize, epsilon: f64, out: &mut Vec<usize>) {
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
struct Track {
    /// The first state from which it stays within tolerance of its final value.
    settle: usize,
    /// The first state at which it is away from its starting value, if any.
    moved: Option<usize>,
}

struct Context<'a> {
    episodes: Vec<&'a RecordedEpisode>,
    components: Vec<Component>,
    tracks: Vec<Vec<Track>>,
    tol: f64,
    observation: &'a cairn_env::Layout,
}

impl Context<'_> {
    fn goal<'e>(&self, e: usize, t: usize, c: usize) -> &'e [f32]
    where
        Self: 'e,
    {
        &self.episodes[e].achieved_goals[t][self.components[c].range.clone()]
    }

    fn final_of(&self, e: usize, c: usize) -> &[f32] {
        &self.episodes[e].final_goal()[self.components[c].range.clone()]
    }

    fn steps(&self, e: usize) -> usize {
        self.episodes[e].len() - 1
    }

    fn share(&self, e: usize, t: usize) -> f64 {
        t as f64 / self.steps(e).max(1) as f64
    }

    /// The shares of the episode at which the showing episodes show `times`.
    fn shares(&self, times: &[Option<usize>]) -> Vec<f64> {
        times.iter().enumerate().filter_map(|(e, t)| t.map(|t| self.share(e, t))).collect()
    }

    /// Whether enough episodes show a keyframe at `times` ([`QUORUM`]).
    fn quorate(&self, times: &[Option<usize>]) -> bool {
        let shown = times.iter().filter(|t| t.is_some()).count();
        shown > 0 && shown as f64 >= (QUORUM * self.episodes.len() as f64).ceil() - 1e-9
    }

    /// `(episode, state)` of the episodes that show a keyframe.
    fn showing(times: &[Option<usize>]) -> Vec<(usize, usize)> {
        times.iter().enumerate().filter_map(|(e, t)| t.map(|t| (e, t))).collect()
    }

    fn width(&self, c: usize) -> usize {
        self.components[c].range.len()
    }

    /// Whether component `c` keeps its value at `t` over the next `HOLD` states of episode `e`.
    fn holds(&self, e: usize, t: usize, c: usize) -> bool {
        let from = t;
        let to = (t + HOLD).min(self.steps(e));
        let at = self.goal(e, t, c);
        (from..=to).all(|s| distance(self.goal(e, s, c), at) <= self.tol)
    }
}

fn track(episode: &RecordedEpisode, c: &Component, tol: f64) -> Track {
    let last = episode.len() - 1;
    let goal = &episode.final_goal()[c.range.clone()];
    let at = |t: usize| &episode.achieved_goals[t][c.range.clone()];
    let mut settle = last + 1;
    while settle > 0 && distance(at(settle - 1), goal) <= tol {
        settle -= 1;
    }
    let moved = (0..=last).find(|&t| distance(at(t), at(0)) > tol);
    Track { settle: settle.min(last), moved }
}

/// Infers a decomposition from the successful episodes of `episodes`.
///
/// # Errors
/// [`DecomposeError::NoSuccessfulEpisode`] when none ends at its final goal; [`DecomposeError::Episode`] for
/// episodes that do not fit the layouts.
pub fn infer(episodes: &Episodes) -> Result<Inferred, DecomposeError> {
    episodes.validate()?;
    let threshold = f64::from(episodes.success_threshold);
    let components: Vec<Component> = episodes
        .goal_layout
        .components()
        .iter()
        .map(|c| Component { name: c.name.clone(), range: episodes.goal_layout.range(&c.name).unwrap() })
        .collect();
    let used: Vec<&RecordedEpisode> = episodes
        .episodes
        .iter()
        .filter(|e| distance(&e.achieved_goals[e.len() - 1], e.final_goal()) <= threshold)
        .collect();
    if used.is_empty() {
        return Err(DecomposeError::NoSuccessfulEpisode { episodes: episodes.episodes.len() });
    }
    let tol = threshold / (components.len() as f64).sqrt();
    let tracks = components.iter().map(|c| used.iter().map(|e| track(e, c, tol)).collect()).collect();
    let context = Context { episodes: used, components, tracks, tol, observation: &episodes.observation_layout };
    let mut keyframes = settlings(&context);
    keyframes.extend(contacts(&context));
    keyframes.extend(observation_references(&context));
    keyframes.extend(via_points(&context));
    let keyframes = order_and_merge(&context, keyframes);
    let (decomposition, evidence) = subgoals(&context, &keyframes, episodes.task.clone());
    Ok(Inferred {
        decomposition,
        evidence,
        used: context.episodes.len(),
        unsuccessful: episodes.episodes.len() - context.episodes.len(),
    })
}

/// Settling keyframes: components that reach their final value during the episode (not at its start), grouped
/// when they settle within [`MERGE`] of each other.
fn settlings(cx: &Context<'_>) -> Vec<Keyframe> {
    let at = |c: usize, e: usize| Some(cx.tracks[c][e].settle).filter(|&t| t > 0);
    let mut settling: Vec<(f64, usize)> = (0..cx.components.len())
        .filter_map(|c| {
            let times: Vec<Option<usize>> = (0..cx.episodes.len()).map(|e| at(c, e)).collect();
            cx.quorate(&times).then(|| (median(&mut cx.shares(&times)), c))
        })
        .collect();
    settling.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut last = f64::NEG_INFINITY;
    for (share, c) in settling {
        match groups.last_mut() {
            Some(group) if share - last <= MERGE => group.push(c),
            _ => groups.push(vec![c]),
        }
        last = share;
    }
    groups
        .into_iter()
        .map(|group| {
            let times = (0..cx.episodes.len())
                .map(|e| {
                    group.iter().map(|&c| at(c, e)).collect::<Option<Vec<usize>>>().and_then(|t| t.into_iter().max())
                })
                .collect();
            let names: Vec<&str> = group.iter().map(|&c| cx.components[c].name.as_str()).collect();
            let what = format!("{} settle(s) at the final value", names.join(", "));
            Keyframe { times, relation: Relation::Settles(group), what }
        })
        .filter(|k| cx.quorate(&k.times))
        .collect()
}

/// Contact keyframes: the state before an object first moves, where a position that moved earlier keeps one offset
/// from it while it moves (the gripper pushing or carrying the block), the same offset in the episodes that show
/// it, while the object's own position differs between them. Positions only (components of two or more values).
fn contacts(cx: &Context<'_>) -> Vec<Keyframe> {
    let n = cx.components.len();
    let mut found = Vec::new();
    for object in (0..n).filter(|&c| cx.width(c) >= 2) {
        let spans: Vec<Option<(usize, usize)>> =
            cx.tracks[object].iter().map(|t| t.moved.filter(|&m| m < t.settle).map(|m| (m, t.settle))).collect();
        for actor in (0..n).filter(|&a| a != object && cx.width(a) == cx.width(object)) {
            let offset_at = |e: usize, t: usize| -> Vec<f32> {
                cx.goal(e, t, actor).iter().zip(cx.goal(e, t, object)).map(|(a, o)| a - o).collect()
            };
            // Each episode's offset over the object's motion, where the actor moved first and kept it.
            let steady: Vec<Option<Vec<f32>>> = spans
                .iter()
                .enumerate()
                .map(|(e, span)| {
                    let (from, to) = (*span)?;
                    cx.tracks[actor][e].moved.filter(|&m| m < from)?;
                    let offsets: Vec<Vec<f32>> = (from..to).map(|t| offset_at(e, t)).collect();
                    let centre = median_vector(&offsets);
                    let kept = offsets.iter().filter(|o| distance(o, &centre) <= 2.0 * cx.tol).count();
                    (kept as f64 >= STEADY * offsets.len() as f64).then_some(centre)
                })
                .collect();
            let offsets: Vec<Vec<f32>> = steady.iter().flatten().cloned().collect();
            if offsets.is_empty() {
                continue;
            }
            let offset = median_vector(&offsets);
            let times: Vec<Option<usize>> = steady
                .iter()
                .zip(&spans)
                .map(|(o, span)| {
                    o.as_ref()
                        .filter(|o| distance(o, &offset) <= cx.tol)
                        .and(span.map(|(from, _)| from.saturating_sub(1)))
                })
                .collect();
            if !cx.quorate(&times) {
                continue;
            }
            let positions: Vec<Vec<f32>> =
                Context::showing(&times).into_iter().map(|(e, t)| cx.goal(e, t, object).to_vec()).collect();
            if positions.len() > 1 && consistent(&positions, cx.tol).is_some() {
                continue; // a fixed object: a via-point, not a contact
            }
            let what = format!("{} at {} as it moves", cx.components[actor].name, cx.components[object].name);
            found.push(Keyframe {
                times,
                relation: Relation::Contact { actor, object, offset: centimetres(&offset) },
                what,
            });
            break;
        }
    }
    found
}

/// Observation-reference keyframes: a goal component first equals an observation entry that is no copy of a goal
/// component and does not equal it at the start.
fn observation_references(cx: &Context<'_>) -> Vec<Keyframe> {
    let mut found = Vec::new();
    for entry in cx.observation.components() {
        let range = cx.observation.range(&entry.name).unwrap();
        let observed = |e: usize, t: usize| &cx.episodes[e].observations[t][range.clone()];
        let mirror = (0..cx.components.len()).any(|c| {
            cx.width(c) == entry.width
                && (0..cx.episodes.len()).all(|e| distance(observed(e, 0), cx.goal(e, 0, c)) <= cx.tol)
        });
        if mirror {
            continue;
        }
        for c in (0..cx.components.len()).filter(|&c| cx.width(c) == entry.width) {
            let times: Vec<Option<usize>> = (0..cx.episodes.len())
                .map(|e| (1..cx.steps(e)).find(|&t| distance(observed(e, t), cx.goal(e, t, c)) <= cx.tol))
                .collect();
            if cx.quorate(&times) {
                let what = format!("{} at the observation's {}", cx.components[c].name, entry.name);
                found.push(Keyframe { times, relation: Relation::Observation { c, entry: entry.name.clone() }, what });
            }
        }
    }
    found
}

/// Via-point keyframes: waypoints of the first episode's path of a component, between starting to move and
/// settling, that every other episode passes (within the tolerance) at about the same share of the episode
/// ([`VIA_SPREAD`]), that are neither its start nor its final value: "a point every episode passes", so no quorum
/// here. Positions only (components of two or more values), and from two episodes on.
fn via_points(cx: &Context<'_>) -> Vec<Keyframe> {
    let mut found: Vec<Keyframe> = Vec::new();
    if cx.episodes.len() < 2 {
        return found; // one path's waypoints are its own: nothing says another episode passes them
    }
    for c in (0..cx.components.len()).filter(|&c| cx.width(c) >= 2) {
        let spans: Vec<Option<(usize, usize)>> =
            cx.tracks[c].iter().map(|t| t.moved.filter(|&m| m < t.settle).map(|m| (m, t.settle))).collect();
        // The first episode that moves it proposes the waypoints; a via-point needs every episode.
        if let Some((source, Some((from, to)))) = spans.iter().enumerate().find(|(_, s)| s.is_some()) {
            let (source, from, to) = (source, *from, *to);
            let path: Vec<&[f32]> = (from..=to).map(|t| cx.goal(source, t, c)).collect();
            let inner = waypoints(&path, 2.0 * cx.tol);
            // The endpoints are where it starts to move and where it settles: the other keyframes' business.
            for &index in inner.iter().filter(|&&i| i != 0 && i != path.len() - 1) {
                let point = path[index].to_vec();
                let times: Vec<Option<usize>> = spans
                    .iter()
                    .enumerate()
                    .map(|(e, span)| {
                        let (from, to) = (*span)?;
                        let (t, d) = (from..=to)
                            .map(|t| (t, distance(cx.goal(e, t, c), &point)))
                            .fold((from, f64::INFINITY), |best, x| if x.1 < best.1 { x } else { best });
                        let at_start = distance(cx.goal(e, 0, c), &point) <= 2.0 * cx.tol;
                        let at_final = distance(cx.final_of(e, c), &point) <= 2.0 * cx.tol;
                        (d <= cx.tol && !at_start && !at_final).then_some(t)
                    })
                    .collect();
                let shares = cx.shares(&times);
                let spread = shares.iter().copied().fold(0.0, f64::max) - shares.iter().copied().fold(1.0, f64::min);
                if times.iter().any(Option::is_none) || spread > VIA_SPREAD {
                    continue;
                }
                let positions: Vec<Vec<f32>> =
                    Context::showing(&times).into_iter().map(|(e, t)| cx.goal(e, t, c).to_vec()).collect();
                let point = rounded(&median_vector(&positions));
                let known = found.iter().any(|k| matches!(&k.relation, Relation::Via { c: kc, point: p } if *kc == c && distance(p, &point) <= 2.0 * cx.tol));
                if !known {
                    let what = format!("{} passes {:?}", cx.components[c].name, point);
                    found.push(Keyframe { times, relation: Relation::Via { c, point }, what });
                }
            }
        }
    }
    found
}

/// Sorts keyframes by their median share of the episode; two of one relation closer than [`MERGE`] are one.
fn order_and_merge(cx: &Context<'_>, mut keyframes: Vec<Keyframe>) -> Vec<Keyframe> {
    let at = |k: &Keyframe| median(&mut cx.shares(&k.times));
    keyframes.sort_by(|a, b| at(a).total_cmp(&at(b)));
    let mut out: Vec<Keyframe> = Vec::new();
    for k in keyframes {
        if let Some(last) = out.last()
            && (at(&k) - at(last)).abs() <= MERGE
            && last.relation == k.relation
        {
            continue;
        }
        out.push(k);
    }
    out
}

/// Whether subgoal `b` asks for everything `a` does: every entry of `a` that is not `now` is the same in `b`.
fn implies(b: &Subgoal, a: &Subgoal) -> bool {
    a.goal.iter().all(|(c, source)| *source == Source::now() || b.goal.get(c) == Some(source))
}

/// `a` and `b` as one subgoal, where no component is asked for differently by the two (`now` asks nothing).
fn union(a: &Subgoal, b: &Subgoal) -> Option<Subgoal> {
    let mut goal = a.goal.clone();
    for (c, source) in &b.goal {
        match goal.get(c) {
            Some(mine) if *mine == *source || *source == Source::now() => {}
            Some(mine) if *mine == Source::now() => {
                goal.insert(c.clone(), source.clone());
            }
            _ => return None,
        }
    }
    Some(Subgoal { name: None, goal })
}

/// The subgoal at one keyframe, over the episodes that show it.
fn subgoal_at(cx: &Context<'_>, k: &Keyframe) -> Subgoal {
    let mut goal = std::collections::BTreeMap::new();
    let showing = Context::showing(&k.times);
    for c in 0..cx.components.len() {
        let name = cx.components[c].name.clone();
        let settled = showing.iter().all(|&(e, t)| cx.tracks[c][e].settle <= t);
        let own = match &k.relation {
            Relation::Contact { actor, object, offset } if *actor == c => {
                let source = Source::now_of(cx.components[*object].name.clone());
                Some(if offset.iter().all(|o| *o == 0.0) { source } else { source.with_offset(offset.clone()) })
            }
            Relation::Contact { object, .. } if *object == c => Some(Source::now()),
            Relation::Observation { c: own, entry } if *own == c => Some(Source::observation(entry.clone())),
            Relation::Via { c: own, point } if *own == c => Some(Source::constant(point.clone())),
            _ => None,
        };
        let source = own.unwrap_or_else(|| {
            if settled {
                return Source::final_goal();
            }
            let moved = showing.iter().all(|&(e, t)| cx.tracks[c][e].moved.is_some_and(|m| m <= t));
            let values: Vec<Vec<f32>> = showing.iter().map(|&(e, t)| cx.goal(e, t, c).to_vec()).collect();
            let held = showing.iter().all(|&(e, t)| cx.holds(e, t, c));
            // One episode cannot tell a position of the task from one of the episode: values only then.
            let comparable = showing.len() > 1 || cx.width(c) == 1;
            if moved
                && held
                && comparable
                && let Some(value) = consistent(&values, cx.tol)
            {
                return Source::constant(rounded(&value));
            }
            if moved && let Some(source) = relative(cx, k, c) {
                return source;
            }
            Source::now()
        });
        goal.insert(name, source);
    }
    Subgoal { name: None, goal }
}

/// `c` at a fixed offset from a position that the keyframe places (its via-point's, contact's or settling
/// component), the same offset in every episode.
fn relative(cx: &Context<'_>, k: &Keyframe, c: usize) -> Option<Source> {
    let anchor = match &k.relation {
        Relation::Via { c, .. } => *c,
        Relation::Contact { object, .. } => *object,
        Relation::Settles(settling) => *settling.iter().find(|&&s| s != c && cx.width(s) == cx.width(c))?,
        Relation::Observation { .. } => return None,
    };
    if anchor == c || cx.width(anchor) != cx.width(c) || cx.width(c) < 2 {
        return None;
    }
    let offsets: Vec<Vec<f32>> = Context::showing(&k.times)
        .into_iter()
        .map(|(e, t)| cx.goal(e, t, c).iter().zip(cx.goal(e, t, anchor)).map(|(a, b)| a - b).collect())
        .collect();
    let offset = centimetres(&consistent(&offsets, cx.tol)?);
    let source = Source::now_of(cx.components[anchor].name.clone());
    Some(if offset.iter().all(|o| *o == 0.0) { source } else { source.with_offset(offset) })
}

fn subgoals(cx: &Context<'_>, keyframes: &[Keyframe], task: Option<String>) -> (Decomposition, Vec<Evidence>) {
    let final_task: Subgoal = Subgoal {
        name: Some("final".into()),
        goal: cx.components.iter().map(|c| (c.name.clone(), Source::final_goal())).collect(),
    };
    let mut subgoals: Vec<Subgoal> = Vec::new();
    let mut evidence: Vec<Evidence> = Vec::new();
    // A component once asked to be at its final value stays there: the subgoals are a sequence, and a later one
    // that let it go would undo an earlier (an episode whose object settled late says otherwise; the order wins).
    let mut finished: std::collections::BTreeSet<String> = std::collections::BTreeSet::new();
    for k in keyframes {
        let mut subgoal = subgoal_at(cx, k);
        for (c, source) in &mut subgoal.goal {
            if finished.contains(c) {
                *source = Source::final_goal();
            }
        }
        if subgoal.goal == final_task.goal || subgoals.last().is_some_and(|s| s.goal == subgoal.goal) {
            continue;
        }
        let mut shares = cx.shares(&k.times);
        // Moments after the last one: if this one asks for all the last did, it replaces it; if the two ask for
        // different components, they are one subgoal (standing on the button, and pressed).
        let mut what = k.what.clone();
        if let (Some(last), Some(seen)) = (subgoals.last(), evidence.last())
            && median(&mut shares.clone()) - seen.at <= MERGE
        {
            let merged = if implies(&subgoal, last) { Some(subgoal.clone()) } else { union(last, &subgoal) };
            if let Some(merged) = merged {
                what = format!("{}; then {}", seen.what, what);
                subgoal = merged;
                subgoals.pop();
                evidence.pop();
            }
        }
        let spread = shares.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - shares.iter().copied().fold(f64::INFINITY, f64::min);
        evidence.push(Evidence {
            what,
            episodes: k.times.iter().filter(|t| t.is_some()).count(),
            of: cx.episodes.len(),
            at: median(&mut shares),
            spread,
        });
        finished.extend(subgoal.goal.iter().filter(|(c, s)| s.is_final_of_itself(c)).map(|(c, _)| c.clone()));
        subgoals.push(subgoal);
    }
    evidence.push(Evidence {
        what: "the final task: every component at its final value".into(),
        episodes: cx.episodes.len(),
        of: cx.episodes.len(),
        at: 1.0,
        spread: 0.0,
    });
    for (i, subgoal) in subgoals.iter_mut().enumerate() {
        subgoal.name = Some(format!("step-{}", i + 1));
    }
    subgoals.push(final_task);
    let mut decomposition = Decomposition::default();
    decomposition.task = task;
    decomposition.subgoals = subgoals;
    (decomposition, evidence)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cairn_env::Layout;

    #[test]
    fn the_waypoints_of_an_l_are_its_corner() {
        let points: Vec<Vec<f32>> =
            (0..=10).map(|i| vec![i as f32 / 10.0, 0.0]).chain((1..=10).map(|i| vec![1.0, i as f32 / 10.0])).collect();
        let refs: Vec<&[f32]> = points.iter().map(Vec::as_slice).collect();
        assert_eq!(waypoints(&refs, 0.05), vec![0, 10, 20]);
        let line: Vec<&[f32]> = refs[..11].to_vec();
        assert_eq!(waypoints(&line, 0.05), vec![0, 10], "a straight path has no waypoint");
    }

    #[test]
    fn a_track_settles_where_it_stays_at_its_final_value() {
        let episode = RecordedEpisode {
            observations: vec![vec![]; 5],
            achieved_goals: vec![vec![0.0], vec![1.0], vec![0.5], vec![1.0], vec![1.0]],
            desired_goals: vec![vec![1.0]; 5],
        };
        let c = Component { name: "x".into(), range: 0..1 };
        let track = track(&episode, &c, 0.1);
        assert_eq!((track.settle, track.moved), (3, Some(1)), "at 1.0 at state 1 but not after: settles at 3");
    }

    #[test]
    fn subgoals_merge_only_where_they_do_not_disagree() {
        let goal = |pairs: &[(&str, Source)]| Subgoal {
            name: None,
            goal: pairs.iter().map(|(c, s)| (c.to_string(), s.clone())).collect(),
        };
        let at_button = goal(&[("agent", Source::observation("button")), ("pressed", Source::now())]);
        let pressed = goal(&[("agent", Source::now()), ("pressed", Source::final_goal())]);
        let both = union(&at_button, &pressed).unwrap();
        assert_eq!(both.goal["agent"], Source::observation("button"));
        assert_eq!(both.goal["pressed"], Source::final_goal());
        let elsewhere = goal(&[("agent", Source::constant(vec![0.5, 0.0])), ("pressed", Source::now())]);
        assert!(union(&at_button, &elsewhere).is_none(), "two places for the agent");
        assert!(implies(&both, &at_button) && !implies(&at_button, &both));
    }

    #[test]
    fn episodes_that_never_reach_their_goal_are_an_error() {
        let episodes = Episodes {
            task: None,
            observation_layout: Layout::new([("x", 1)]).unwrap(),
            goal_layout: Layout::new([("x", 1)]).unwrap(),
            success_threshold: 0.05,
            episodes: vec![RecordedEpisode {
                observations: vec![vec![0.0], vec![0.1]],
                achieved_goals: vec![vec![0.0], vec![0.1]],
                desired_goals: vec![vec![1.0]; 2],
            }],
        };
        let e = infer(&episodes).unwrap_err();
        assert!(matches!(e, DecomposeError::NoSuccessfulEpisode { episodes: 1 }), "{e}");
    }
}
