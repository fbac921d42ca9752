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
//! - **settling**: the first step after which a goal component stays at the value it ends at (components that settle
//!   within [`MERGE`] of the episode of each other settle together, as one stage);
//! - **contact**: the step before a component first moves, where another one that moved earlier sits at a fixed
//!   offset from it in every episode (the gripper at the block: `{ now = "block", offset = [..] }`);
//! - **observation reference**: the first step at which a goal component equals an entry of the observation that
//!   is not a copy of a goal component (DoorKey's agent cell at the key: `{ observation = "key" }`);
//! - **via-point**: a point where the component's paths turn, that nearly every episode passes between starting to
//!   move and settling at about the same share of the episode (every episode's Ramer-Douglas-Peucker corners, each
//!   moved to the median of the paths' nearest points; none from a single episode).
//!
//! At a keyframe a component is `final` once it has settled in every episode; the keyframe's own component takes
//! its relation; a component held at one value from the keyframe on (up to it, at a via-point), the same value, in
//! at least [`QUORUM`] of the episodes, is a `constant` (a closed gripper's width, also over the carry to a
//! via-point; a position only from two episodes on); one at a fixed offset from another, the same offset in a
//! quorum of them, is `{ now = .. }`; any other `now`.
//! Consecutive identical subgoals are one; two within [`MERGE`] of the episode are one where the later asks for
//! all the earlier did, or where they ask for different components (their union); the final task ends the list.
//! A keyframe at whose state the final task is already met (the whole goal within the env's threshold) in a quorum
//! of the episodes is the final task, and ends the list there: ChestPick's release (the block in, the finger open)
//! with the gripper already within the threshold of its final place is the hand-written file's last subgoal, and
//! a subgoal of its own before the final task, differing only by the gripper's few centimetres, gives the final
//! goal only once the block is in (the runs with such a file tested lower on the final goal from the reset state;
//! `docs/decompose.md`).

use cairn_demo::{Decomposition, Source, Subgoal};

use crate::context::{
    Component, Context, Keyframe, Relation, centimetres, consensus, median, rounded, task_met, track,
};
use crate::keyframes::{contacts, observation_references, settlings, via_points};
use crate::{DecomposeError, Episodes, RecordedEpisode};

pub use crate::context::{MERGE, QUORUM};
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
    let used: Vec<&RecordedEpisode> =
        episodes.episodes.iter().filter(|e| task_met(e, e.len() - 1, threshold)).collect();
    if used.is_empty() {
        return Err(DecomposeError::NoSuccessfulEpisode { episodes: episodes.episodes.len() });
    }
    let tol = threshold / (components.len() as f64).sqrt();
    let tracks = components.iter().map(|c| used.iter().map(|e| track(e, c, tol)).collect()).collect();
    let context =
        Context { episodes: used, components, tracks, tol, threshold, observation: &episodes.observation_layout };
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
            // Held at one value around the keyframe, the same value, in a quorum of the episodes.
            let held: Vec<Vec<f32>> = showing
                .iter()
                .filter(|&&(e, t)| cx.holds(e, t, c, matches!(k.relation, Relation::Via { .. })))
                .map(|&(e, t)| cx.goal(e, t, c).to_vec())
                .collect();
            // One episode cannot tell a position of the task from one of the episode: values only then.
            let comparable = showing.len() > 1 || cx.width(c) == 1;
            if moved
                && comparable
                && let Some(value) = consensus(&held, cx.tol, cx.quorum())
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
/// component), the same offset in a quorum of the episodes.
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
    let offset = centimetres(&consensus(&offsets, cx.tol, cx.quorum())?);
    let source = Source::now_of(cx.components[anchor].name.clone());
    Some(if offset.iter().all(|o| *o == 0.0) { source } else { source.with_offset(offset) })
}

/// In how many episodes the final task is already met at keyframe `k`'s state, where that is a quorum of them: the
/// keyframe is then the final task's own.
fn completes_task(cx: &Context<'_>, k: &Keyframe) -> Option<usize> {
    let met: Vec<Option<usize>> = k.times.iter().enumerate().map(|(e, t)| t.filter(|&t| cx.task_met(e, t))).collect();
    cx.quorate(&met).then(|| met.iter().flatten().count())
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
    let mut completed_by: Option<(&Keyframe, usize)> = None;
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
        if let Some(met) = completes_task(cx, k) {
            completed_by = Some((k, met));
            break;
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
    let what = match completed_by {
        Some((k, met)) => format!(
            "the final task: every component at its final value (met already as {}, in {met} of {})",
            k.what,
            cx.episodes.len()
        ),
        None => "the final task: every component at its final value".into(),
    };
    evidence.push(Evidence { what, episodes: cx.episodes.len(), of: cx.episodes.len(), at: 1.0, spread: 0.0 });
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
    use crate::context::waypoints;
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
            actions: Vec::new(),
        };
        let c = Component { name: "x".into(), range: 0..1 };
        let track = track(&episode, &c, 0.1);
        assert_eq!((track.settle, track.moved), (3, Some(1)), "at 1.0 at state 1 but not after: settles at 3");
    }

    #[test]
    fn a_track_settles_at_the_value_it_ends_at_not_the_desired_one() {
        // Set down 0.15 off its desired value (within an env threshold over several components, not within this
        // component's tolerance): it settles where it came to rest, at state 2.
        let episode = RecordedEpisode {
            observations: vec![vec![]; 5],
            achieved_goals: vec![vec![0.0], vec![0.5], vec![0.85], vec![0.85], vec![0.85]],
            desired_goals: vec![vec![1.0]; 5],
            actions: Vec::new(),
        };
        let c = Component { name: "x".into(), range: 0..1 };
        assert_eq!(track(&episode, &c, 0.1).settle, 2);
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

    /// Three width-1 components: the door settles at state 2, the block at 6, and the gripper, 0.08 from its final
    /// value until the last state (beyond one component's tolerance, within the env's threshold on the whole goal),
    /// at 9. The block's settling meets the final task already: it is the final task, not a subgoal before it.
    #[test]
    fn a_stage_at_which_the_task_is_already_met_is_the_final_task() {
        let state = |t: usize| {
            let door = if t >= 2 { 1.0 } else { 0.5 * t as f32 };
            let block = if t >= 6 { 2.0 } else { 0.0 };
            let gripper = if t >= 9 { 3.0 } else { 3.08 };
            vec![door, block, gripper]
        };
        let episode = RecordedEpisode {
            observations: vec![vec![9.0]; 10],
            achieved_goals: (0..10).map(state).collect(),
            desired_goals: vec![vec![1.0, 2.0, 3.0]; 10],
            actions: Vec::new(),
        };
        let episodes = Episodes {
            task: None,
            observation_layout: Layout::new([("x", 1)]).unwrap(),
            goal_layout: Layout::new([("door", 1), ("block", 1), ("gripper", 1)]).unwrap(),
            success_threshold: 0.1,
            action_dim: None,
            episodes: vec![episode],
        };
        let inferred = infer(&episodes).unwrap();
        let subgoals = &inferred.decomposition.subgoals;
        assert_eq!(subgoals.len(), 2, "{subgoals:?}");
        assert_eq!(subgoals[0].goal["door"], Source::final_goal());
        assert_eq!(subgoals[0].goal["block"], Source::now());
        let last = inferred.evidence.last().unwrap();
        assert!(last.what.contains("met already as block settle(s) at the final value, in 1 of 1"), "{}", last.what);
        // The gripper 0.2 off instead: the task is not met as the block settles, which stays a stage of its own.
        let mut far = episodes.clone();
        for goal in &mut far.episodes[0].achieved_goals[..9] {
            goal[2] = 3.2;
        }
        let kept = infer(&far).unwrap().decomposition.subgoals;
        assert_eq!(kept.len(), 3, "{kept:?}");
        assert_eq!(
            (kept[1].goal["block"].clone(), kept[1].goal["gripper"].clone()),
            (Source::final_goal(), Source::now())
        );
    }

    #[test]
    fn episodes_that_never_reach_their_goal_are_an_error() {
        let episodes = Episodes {
            task: None,
            observation_layout: Layout::new([("x", 1)]).unwrap(),
            goal_layout: Layout::new([("x", 1)]).unwrap(),
            success_threshold: 0.05,
            action_dim: None,
            episodes: vec![RecordedEpisode {
                observations: vec![vec![0.0], vec![0.1]],
                achieved_goals: vec![vec![0.0], vec![0.1]],
                desired_goals: vec![vec![1.0]; 2],
                actions: Vec::new(),
            }],
        };
        let e = infer(&episodes).unwrap_err();
        assert!(matches!(e, DecomposeError::NoSuccessfulEpisode { episodes: 1 }), "{e}");
    }
}
