//! The keyframes of the episodes: settlings, contacts, observation references and via-points, each with its state
//! in every episode that shows it.

use crate::context::{
    Context, Keyframe, Relation, STEADY, VIA_SPREAD, centimetres, consistent, distance, median, median_vector, rounded,
    waypoints,
};
use crate::infer::MERGE;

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

/// Contact keyframes: the state before an object first moves, where a position that moved earlier keeps one offset
/// from it while it moves (the gripper pushing or carrying the block), the same offset in the episodes that show
/// it, while the object's own position differs between them. Positions only (components of two or more values).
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

/// Via-point keyframes: waypoints of the first episode's path of a component, between starting to move and
/// settling, that every other episode passes (within the tolerance) at about the same share of the episode
/// ([`VIA_SPREAD`]), that are neither its start nor its final value: "a point every episode passes", so no quorum
/// here. Positions only (components of two or more values), and from two episodes on.
pub(crate) fn via_points(cx: &Context<'_>) -> Vec<Keyframe> {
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
