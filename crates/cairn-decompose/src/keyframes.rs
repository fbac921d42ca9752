//! The keyframes of the episodes: settlings, contacts, observation references and via-points, each with its state
//! in every episode that shows it.

use crate::context::{
    Context, Keyframe, MERGE, Relation, STEADY, VIA_QUORUM, VIA_REACH, VIA_SPREAD, centimetres, consistent, distance,
    median, median_vector, rounded, waypoints,
};

/// Settling keyframes: components that reach their final value during the episode (not at its start), grouped
/// when they settle within [`MERGE`] of each other.
pub(crate) fn settlings(cx: &Context<'_>) -> Vec<Keyframe> {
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

/// Contact keyframes: the state before an object first moves, where a position that moved earlier and is not yet
/// at rest keeps one offset from it while it moves (the gripper pushing or carrying the block), about the same
/// offset (within the success threshold: a noisy grasp holds the block a centimetre or two off centre) in the
/// episodes that show it, while the object's own position differs between them. Positions only (components of two or more values).
pub(crate) fn contacts(cx: &Context<'_>) -> Vec<Keyframe> {
    let n = cx.components.len();
    let mut found = Vec::new();
    for object in (0..n).filter(|&c| cx.width(c) >= 2) {
        let spans: Vec<Option<(usize, usize)>> =
            cx.tracks[object].iter().map(|t| t.moved.filter(|&m| m < t.settle).map(|m| (m, t.settle))).collect();
        for actor in (0..n).filter(|&a| a != object && cx.width(a) == cx.width(object)) {
            let offset_at = |e: usize, t: usize| -> Vec<f32> {
                cx.goal(e, t, actor).iter().zip(cx.goal(e, t, object)).map(|(a, o)| a - o).collect()
            };
            // Each episode's offset over the object's motion, where the actor moved first, has not come to rest
            // (a block already placed moves nothing), and kept the offset.
            let steady: Vec<Option<Vec<f32>>> = spans
                .iter()
                .enumerate()
                .map(|(e, span)| {
                    let (from, to) = (*span)?;
                    let track = &cx.tracks[actor][e];
                    track.moved.filter(|&m| m < from && track.settle > from)?;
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
                        .filter(|o| distance(o, &offset) <= cx.threshold)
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
pub(crate) fn observation_references(cx: &Context<'_>) -> Vec<Keyframe> {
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

/// Via-point keyframes: points that at least [`VIA_QUORUM`] of the episodes' paths of a component pass (nine of
/// ten, all of three: a path crosses many points, and two noisy paths of three meet by chance), turning there in
/// at least [`QUORUM`](crate::context::QUORUM) of them (a point on the straight run between two corners is no step of the task), between
/// starting to move and settling, at about the same share of the episode ([`VIA_SPREAD`]), neither at the start
/// nor at the final value. A path passes a point when it comes within [`VIA_REACH`] success thresholds of it, and
/// turns there when one of its corners (Ramer-Douglas-Peucker waypoints at twice the tolerance) is as near.
///
/// Every episode's corners are candidates; each is moved to the median of the nearest points of the paths that pass
/// it, so no one noisy path decides where it lies; those passed by the most episodes, nearest, are kept first, one
/// per place. Positions only, and from two episodes on.
pub(crate) fn via_points(cx: &Context<'_>) -> Vec<Keyframe> {
    let mut found: Vec<Keyframe> = Vec::new();
    if cx.episodes.len() < 2 {
        return found; // one path's waypoints are its own: nothing says another episode passes them
    }
    for c in (0..cx.components.len()).filter(|&c| cx.width(c) >= 2) {
        let spans: Vec<Option<(usize, usize)>> =
            cx.tracks[c].iter().map(|t| t.moved.filter(|&m| m < t.settle).map(|m| (m, t.settle))).collect();
        let corners: Vec<Vec<&[f32]>> = spans.iter().enumerate().map(|(e, span)| corners(cx, e, c, *span)).collect();
        let paths = Paths { cx, c, spans: &spans, corners: &corners };
        let mut candidates: Vec<(Passage, Vec<f32>)> = Vec::new();
        for corner in corners.iter().flatten() {
            let first = paths.passage(corner);
            if !cx.quorate(&first.times) {
                continue;
            }
            let nearest: Vec<Vec<f32>> =
                Context::showing(&first.times).into_iter().map(|(e, t)| cx.goal(e, t, c).to_vec()).collect();
            let point = rounded(&median_vector(&nearest));
            let passage = paths.passage(&point);
            let shares = cx.shares(&passage.times);
            let spread = shares.iter().copied().fold(0.0, f64::max) - shares.iter().copied().fold(1.0, f64::min);
            if cx.quorate_by(&passage.times, VIA_QUORUM) && cx.quorate(&passage.turns) && spread <= VIA_SPREAD {
                candidates.push((passage, point));
            }
        }
        candidates.sort_by(|a, b| b.0.shown().cmp(&a.0.shown()).then(a.0.mean().total_cmp(&b.0.mean())));
        for (passage, point) in candidates {
            let near = |k: &Keyframe| matches!(&k.relation, Relation::Via { c: kc, point: p } if *kc == c && distance(p, &point) <= 2.0 * cx.threshold);
            if !found.iter().any(near) {
                let what = format!("{} passes {:?}", cx.components[c].name, point);
                found.push(Keyframe { times: passage.times, relation: Relation::Via { c, point }, what });
            }
        }
    }
    found
}

/// The inner Ramer-Douglas-Peucker waypoints (at twice the tolerance) of episode `e`'s path of component `c` over
/// its moving `span`: where the path turns. The endpoints are where it starts to move and where it settles, the
/// other keyframes' business.
fn corners<'a>(cx: &'a Context<'_>, e: usize, c: usize, span: Option<(usize, usize)>) -> Vec<&'a [f32]> {
    let Some((from, to)) = span else { return Vec::new() };
    let path: Vec<&[f32]> = (from..=to).map(|t| cx.goal(e, t, c)).collect();
    let inner = waypoints(&path, 2.0 * cx.tol);
    inner.iter().filter(|&&i| i != 0 && i != path.len() - 1).map(|&i| path[i]).collect()
}

/// Every episode's path of one component over its moving span, with its corners.
struct Paths<'a, 'c> {
    cx: &'a Context<'c>,
    c: usize,
    spans: &'a [Option<(usize, usize)>],
    corners: &'a [Vec<&'a [f32]>],
}

/// How the paths pass one point.
struct Passage {
    /// Per episode, the state nearest the point where the path passes it.
    times: Vec<Option<usize>>,
    /// Per episode, the same where the path also turns there.
    turns: Vec<Option<usize>>,
    /// The sum of the passing paths' nearest distances.
    total: f64,
}

impl Passage {
    fn shown(&self) -> usize {
        self.times.iter().flatten().count()
    }

    fn mean(&self) -> f64 {
        self.total / self.shown().max(1) as f64
    }
}

impl Paths<'_, '_> {
    /// Where each path passes `point`: its nearest state, within [`VIA_REACH`] success thresholds, the point neither
    /// the episode's start nor its final value.
    fn passage(&self, point: &[f32]) -> Passage {
        let (cx, c) = (self.cx, self.c);
        let reach = VIA_REACH * cx.threshold;
        let mut passage = Passage { times: Vec::new(), turns: Vec::new(), total: 0.0 };
        for (e, span) in self.spans.iter().enumerate() {
            let passed = span.and_then(|(from, to)| {
                let (t, d) = (from..=to)
                    .map(|t| (t, distance(cx.goal(e, t, c), point)))
                    .fold((from, f64::INFINITY), |best, x| if x.1 < best.1 { x } else { best });
                let at_start = distance(cx.goal(e, 0, c), point) <= cx.threshold;
                let at_final = distance(cx.final_of(e, c), point) <= cx.threshold;
                (d <= reach && !at_start && !at_final).then_some((t, d))
            });
            let turns = passed.filter(|_| self.corners[e].iter().any(|corner| distance(corner, point) <= reach));
            passage.total += passed.map_or(0.0, |(_, d)| d);
            passage.times.push(passed.map(|(t, _)| t));
            passage.turns.push(turns.map(|(t, _)| t));
        }
        passage
    }
}
