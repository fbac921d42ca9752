//! The demonstrator: which episodes are demonstrated, when it switches, and exactly what it hands the replay.

use cairn_demo::{
    BoundDecomposition, Decomposition, DemoError, Demonstrator, DemonstratorConfig, EpisodeTracker, Plan,
};
use cairn_env::{Episode, GoalObservation, Layout, SparseReward};
use proptest::prelude::*;

/// Goal `a: 1, b: 1`, observation `x: 1`:
/// - subgoal 0 `lift`: a = b + 1 (now + offset), b = now;
/// - subgoal 1 `park`: a = 5 (constant), b = x (observation);
/// - subgoal 2: the final goal.
const TOY: &str = r#"
    [[subgoal]]
    name = "lift"
    goal = { a = { now = "b", offset = [1.0] }, b = "now" }

    [[subgoal]]
    name = "park"
    goal = { a = { constant = [5.0] }, b = { observation = "x" } }

    [[subgoal]]
    name = "done"
    goal = { a = "final", b = "final" }
"#;

const FINAL: [f32; 2] = [9.0, 9.0];

fn toy() -> BoundDecomposition {
    Decomposition::from_toml_str(TOY)
        .unwrap()
        .bind(&Layout::new([("a", 1), ("b", 1)]).unwrap(), &Layout::new([("x", 1)]).unwrap())
        .unwrap()
}

fn reward() -> SparseReward {
    SparseReward::new(0.1)
}

/// Runs `plan` over the scripted states (achieved `a, b` and observation `x` per state), recording the episode as
/// a trainer would (desired goal of each state as the tracker shows it, subtask of each transition as pursued).
fn run(d: &BoundDecomposition, plan: Plan, states: &[[f32; 3]]) -> (EpisodeTracker, Episode) {
    let obs = |s: &[f32; 3], desired: &[f32]| GoalObservation {
        observation: vec![s[2]],
        achieved_goal: vec![s[0], s[1]],
        desired_goal: desired.to_vec(),
    };
    let s0 = &states[0];
    let mut tracker = EpisodeTracker::start(d, plan, &FINAL, &s0[..2], &s0[2..]).unwrap();
    let mut episode = Episode::start(1, 2, 1, &obs(s0, tracker.desired_goal()));
    for (t, s) in states.iter().enumerate().skip(1) {
        let subtask = tracker.subtask_u16();
        tracker.step(d, &reward(), &FINAL, &s[..2], &s[2..]).unwrap();
        episode.push(&[t as f32], subtask, &obs(s, tracker.desired_goal())).unwrap();
    }
    (tracker, episode)
}

/// s_0 .. s_5 as (a, b, x).
const SCRIPT: [[f32; 3]; 6] = [
    [0.0, 0.0, 0.0], // start (not checked)
    [0.5, 0.0, 0.0], // lift asks (1, 0): not yet
    [2.0, 1.0, 3.0], // lift asks (2, 1): achieved -> switch at 2, park asks (5, 3)
    [5.0, 3.0, 3.0], // park achieved -> switch at 3, done asks (9, 9)
    [9.0, 9.0, 0.0], // done achieved: the last subgoal, no switch
    [8.0, 9.0, 0.0], // time runs out
];

#[test]
fn the_tracker_shows_each_subgoal_in_the_current_state() {
    let (tracker, episode) = run(&toy(), Plan::Demonstrated, &SCRIPT);
    assert_eq!(tracker.switches(), &[2, 3]);
    assert_eq!(tracker.subtask(), 2);
    assert_eq!(episode.subtasks, [0, 0, 1, 2, 2]);
    let shown: Vec<f32> = episode.desired_goals.clone();
    assert_eq!(shown, [1.0, 0.0, 1.0, 0.0, 5.0, 3.0, 9.0, 9.0, 9.0, 9.0, 9.0, 9.0]);
}

#[test]
fn the_prefix_episodes_of_a_scripted_episode_are_exactly_as_specified() {
    let d = toy();
    let (tracker, mut episode) = run(&d, Plan::Demonstrated, &SCRIPT);
    episode.terminated = true;
    let stored = tracker.finish(&d, &FINAL, &episode).unwrap();
    assert_eq!(stored.len(), 3);

    // Prefix s_0..=s_2, labelled `lift`: a = b + 1, b = b in every state.
    let lift = &stored[0];
    assert_eq!(lift.len(), 2);
    assert_eq!(lift.desired_goals, [1.0, 0.0, 1.0, 0.0, 2.0, 1.0]);
    assert_eq!(lift.subtasks, [0, 0]);
    assert!(!lift.terminated);

    // Prefix s_0..=s_3, labelled `park`: a = 5, b = x of each state.
    let park = &stored[1];
    assert_eq!(park.len(), 3);
    assert_eq!(park.desired_goals, [5.0, 0.0, 5.0, 0.0, 5.0, 3.0, 5.0, 3.0]);
    assert_eq!(park.subtasks, [1, 1, 1]);
    assert!(!park.terminated);

    // The whole episode, labelled with the final goal.
    let done = &stored[2];
    assert_eq!(done.len(), 5);
    assert_eq!(done.desired_goals, FINAL.repeat(6));
    assert_eq!(done.subtasks, [2; 5]);
    assert!(done.terminated);

    // States and actions are the recorded ones.
    for prefix in &stored {
        let n = prefix.len();
        assert_eq!(prefix.observations, episode.observations[..=n]);
        assert_eq!(prefix.achieved_goals, episode.achieved_goals[..2 * (n + 1)]);
        assert_eq!(prefix.actions, episode.actions[..n]);
        prefix.validate().unwrap();
    }
}

#[test]
fn at_most_one_switch_happens_per_step_even_when_the_next_subgoal_holds_too() {
    // In (5, 4) with x = 4 both `lift` (a = b + 1) and `park` (a = 5, b = x) hold.
    let (tracker, episode) = run(&toy(), Plan::Demonstrated, &[[0.0, 0.0, 0.0], [5.0, 4.0, 4.0], [5.0, 4.0, 4.0]]);
    assert_eq!(tracker.switches(), &[1, 2]);
    assert_eq!(episode.subtasks, [0, 1]);
    assert_eq!(episode.desired_goal(1), &[5.0, 4.0]); // `park`, shown after the first switch
    assert_eq!(episode.desired_goal(2), &FINAL);
}

#[test]
fn an_episode_that_is_not_demonstrated_is_stored_as_it_is() {
    let d = toy();
    let (tracker, episode) = run(&d, Plan::FinalGoal, &SCRIPT);
    assert!(tracker.switches().is_empty());
    assert_eq!(episode.subtasks, [2; 5]);
    assert_eq!(tracker.finish(&d, &FINAL, &episode).unwrap(), vec![episode]);
}

#[test]
fn a_chained_test_episode_stops_at_its_subgoal() {
    let d = toy();
    let (tracker, episode) = run(&d, Plan::Chained { up_to: 1 }, &SCRIPT);
    assert_eq!(tracker.switches(), &[2]);
    assert_eq!(episode.subtasks, [0, 0, 1, 1, 1]);
    let stored = tracker.finish(&d, &FINAL, &episode).unwrap();
    assert_eq!(stored.iter().map(Episode::len).collect::<Vec<_>>(), [2, 5]);
    assert_eq!(stored[1].subtasks, [1; 5]);
}

#[test]
fn finish_rejects_an_episode_that_does_not_fit() {
    let d = toy();
    let (tracker, episode) = run(&d, Plan::Demonstrated, &SCRIPT);
    let short = episode.prefix(4);
    assert!(matches!(tracker.finish(&d, &FINAL, &short), Err(DemoError::Episode(_))));
    let mut broken = episode.clone();
    broken.observations.push(0.0);
    assert!(matches!(tracker.finish(&d, &FINAL, &broken), Err(DemoError::Episode(_))));
    let mut wide = episode.clone();
    wide.goal_dim = 1;
    assert!(matches!(tracker.finish(&d, &FINAL, &wide), Err(DemoError::Episode(_))));
    let e = tracker.finish(&d, &[9.0], &episode).unwrap_err();
    assert_eq!(e, DemoError::Length { what: "final goal", expected: 2, got: 1 });
}

fn demonstrated_in_cycle(eta: f64) -> Vec<usize> {
    let demo = Demonstrator::new(DemonstratorConfig { eta, episodes_per_cycle: 16 }, toy()).unwrap();
    (0..16).filter(|&i| demo.is_demonstrated(i)).collect()
}

#[test]
fn eta_says_how_many_episodes_are_demonstrated() {
    assert_eq!(demonstrated_in_cycle(0.0), Vec::<usize>::new());
    assert_eq!(demonstrated_in_cycle(1.0), (0..16).collect::<Vec<_>>());
    assert_eq!(demonstrated_in_cycle(0.75), (4..16).collect::<Vec<_>>());
    assert_eq!(demonstrated_in_cycle(0.75).len(), 12);
}

#[test]
fn the_demonstrator_starts_each_episode_by_its_plan() {
    let demo = Demonstrator::new(DemonstratorConfig::default(), toy()).unwrap();
    for i in 0..16 {
        let tracker = demo.start(i, &FINAL, &[0.0, 0.0], &[0.0]).unwrap();
        assert_eq!(tracker.is_demonstrated(), i >= 4);
        assert_eq!(tracker.subtask(), if i >= 4 { 0 } else { 2 });
    }
    let mut tracker = demo.start(10, &FINAL, &[0.0, 0.0], &[0.0]).unwrap();
    assert!(demo.step(&mut tracker, &reward(), &FINAL, &[1.0, 0.0], &[0.0]).unwrap());
    let mut episode = Episode::start(
        1,
        2,
        1,
        &GoalObservation { observation: vec![0.0], achieved_goal: vec![0.0, 0.0], desired_goal: vec![0.0, 0.0] },
    );
    episode
        .push(
            &[0.0],
            0,
            &GoalObservation { observation: vec![0.0], achieved_goal: vec![1.0, 0.0], desired_goal: vec![0.0, 0.0] },
        )
        .unwrap();
    let stored = demo.finish(&tracker, &FINAL, &episode).unwrap();
    assert_eq!(stored.len(), 2);
    assert_eq!((stored[0].len(), stored[1].len()), (1, 1));
}

prop_compose! {
    /// Episodes over small integer values, so that subgoals are hit often.
    fn script()(len in 1usize..30)(
        states in proptest::collection::vec((0u8..=5, 0u8..=3, 0u8..=3), len + 1),
    ) -> Vec<[f32; 3]> {
        states.into_iter().map(|(a, b, x)| [f32::from(a), f32::from(b), f32::from(x)]).collect()
    }
}

proptest! {
    #[test]
    fn stored_prefixes_are_nested_and_one_more_than_the_switches(states in script(), terminated in any::<bool>()) {
        let d = toy();
        let (tracker, mut episode) = run(&d, Plan::Demonstrated, &states);
        episode.terminated = terminated;
        let switches = tracker.switches();
        // At most one switch per step, never past the last subgoal.
        prop_assert!(switches.windows(2).all(|w| w[0] < w[1]));
        prop_assert!(switches.len() <= d.last_index());
        prop_assert!(switches.iter().all(|&t| t >= 1 && t <= episode.len()));

        let stored = tracker.finish(&d, &FINAL, &episode).unwrap();
        prop_assert_eq!(stored.len(), switches.len() + 1);
        prop_assert_eq!(stored.last().unwrap().len(), episode.len());
        for (j, prefix) in stored.iter().enumerate() {
            prefix.validate().unwrap();
            if j < switches.len() {
                prop_assert_eq!(prefix.len(), switches[j]);
                // The labelled subgoal holds in the last state of its prefix.
                let n = prefix.len();
                prop_assert!(cairn_env::RewardFunction::is_success(
                    &reward(), prefix.achieved_goal(n), prefix.desired_goal(n)
                ));
            }
            prop_assert!(prefix.subtasks.iter().all(|&k| usize::from(k) == j));
            prop_assert_eq!(prefix.terminated, terminated && prefix.len() == episode.len());
            for t in 0..=prefix.len() {
                let expected = d.subgoal(j, prefix.achieved_goal(t), &FINAL, prefix.observation(t)).unwrap();
                prop_assert_eq!(prefix.desired_goal(t), &expected[..]);
            }
        }
        for pair in stored.windows(2) {
            let (short, long) = (&pair[0], &pair[1]);
            prop_assert!(short.len() <= long.len());
            prop_assert_eq!(&short.observations[..], &long.observations[..short.observations.len()]);
            prop_assert_eq!(&short.achieved_goals[..], &long.achieved_goals[..short.achieved_goals.len()]);
            prop_assert_eq!(&short.actions[..], &long.actions[..short.actions.len()]);
        }
    }

    #[test]
    fn the_shown_goal_is_the_current_subgoal_in_the_current_state(states in script()) {
        let d = toy();
        let (tracker, episode) = run(&d, Plan::Demonstrated, &states);
        // Replay the subtask of each state from the switches: s_t shows the subgoal current after step t.
        let mut k = 0;
        for t in 0..=episode.len() {
            if tracker.switches().contains(&t) {
                k += 1;
            }
            let expected = d.subgoal(k, episode.achieved_goal(t), &FINAL, episode.observation(t)).unwrap();
            prop_assert_eq!(episode.desired_goal(t), &expected[..]);
            if t < episode.len() {
                prop_assert_eq!(usize::from(episode.subtasks[t]), k);
            }
        }
        prop_assert_eq!(k, tracker.subtask());
    }
}
