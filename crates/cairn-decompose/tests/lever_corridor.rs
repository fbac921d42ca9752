//! A goal env Cairn does not ship, given only its recorded episodes: the lever corridor of cairn-train's
//! `lever_corridor` example (written against `cairn-env`'s public API alone), acted by a user's controller with and
//! without noise. The decomposition inferred from its episodes has its hand-written file's two stages (the
//! example's `lever-corridor.toml`): pull the lever, then the goal cell.

#[allow(dead_code)] // the example's env: this test uses its type, not every constant
#[path = "../../cairn-train/examples/lever_corridor/env.rs"]
mod env;

use cairn_decompose::{RecordOptions, decompose, record_acting};
use cairn_demo::{Decomposition, Task};
use cairn_env::{GoalEnv, GoalObservation};

use env::{CELLS, LeverCorridor};

const HAND_WRITTEN: &str = include_str!("../../cairn-train/examples/lever_corridor/lever-corridor.toml");

fn task() -> Task {
    Task::new("lever-corridor", || Box::new(LeverCorridor::new()), Decomposition::from_toml_str(HAND_WRITTEN).unwrap())
}

/// The user's controller, closed loop: walk to cell 0 and pull the lever, then walk to the goal's cell.
fn controller(_seed: u64, _t: usize, now: &GoalObservation) -> Option<Vec<f32>> {
    let (cell, lever) = (now.observation[0], now.observation[1]);
    let goal = now.desired_goal[0];
    let half_cell = 0.5 / (CELLS - 1) as f32;
    let action = if lever < 0.5 {
        if cell > half_cell { 0 } else { 2 }
    } else if cell < goal - half_cell {
        1
    } else {
        0
    };
    Some(vec![action as f32])
}

#[test]
fn the_inferred_decomposition_is_the_hand_written_one_from_clean_and_noisy_episodes() {
    let task = task();
    let hand_written = Decomposition::from_toml_str(HAND_WRITTEN).unwrap();
    for (k, noise) in [(1, 0.0), (3, 0.0), (10, 0.0), (3, 0.1), (10, 0.1), (10, 0.3)] {
        let options = RecordOptions { episodes: k, noise, ..RecordOptions::default() };
        let episodes = record_acting(&task, &options, &mut controller).unwrap();
        let (inferred, text) = decompose(&episodes).unwrap();
        println!("=== k = {k}, noise {noise}\n{text}");
        let spec = LeverCorridor::new().spec().clone();
        let parsed = Decomposition::from_toml_str(&text).unwrap();
        parsed.bind(&spec.goal_layout, &spec.observation_layout).unwrap();
        let (got, want) = (&inferred.decomposition.subgoals, &hand_written.subgoals);
        assert_eq!(got.len(), want.len(), "k = {k}, noise {noise}:\n{text}");
        // Pull the lever first, as the hand-written file; the cell left free (`"now"`) where the hand-written file
        // also names cell 0: the lever works only there, so the subgoal is the same, but a width-1 component's
        // turn is no via-point and the agent stays on cell 0 for one state only, so no constant is held there.
        assert_eq!(got[0].goal["lever"], want[0].goal["lever"], "k = {k}, noise {noise}:\n{text}");
        assert_eq!(got[0].goal["cell"], cairn_demo::Source::now(), "k = {k}, noise {noise}:\n{text}");
        assert_eq!(want[0].goal["cell"], cairn_demo::Source::constant(vec![0.0]));
        assert_eq!(got[1].goal, want[1].goal, "k = {k}, noise {noise}: the final task:\n{text}");
        assert_eq!(decompose(&episodes).unwrap().1, text, "deterministic");
    }
}
