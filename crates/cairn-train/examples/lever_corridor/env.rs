//! A goal env written only against `cairn-env`'s public API: a corridor whose far end counts only once a lever at
//! the other end has been pulled.

use cairn_env::{
    ActionSpace, EnvError, EnvSpec, EpisodeClock, GoalEnv, GoalObservation, Layout, RewardFunction, SparseReward, Step,
    make_step,
};

/// Cells of the corridor; the agent starts in the middle, the lever is in cell 0, goals are near the far end.
pub const CELLS: usize = 31;
const START: usize = 15;
const GOALS: std::ops::RangeInclusive<usize> = 26..=30;

/// A corridor of [`CELLS`] cells. Actions: 0 steps left, 1 steps right, 2 pulls the lever, which works only on
/// cell 0 (elsewhere it does nothing); the lever stays pulled. The goal is a cell near the far end *with the lever pulled*: goal layout `cell: 1, lever: 1`
/// (the cell divided by `CELLS - 1`, the lever 0 or 1). An episode lasts 50 steps and ends early on its own goal.
///
/// A random walk from the middle rarely pulls the lever and then reaches the far end in 50 steps, and a policy
/// that heads for the goal cell walks away from the lever: the lever is the subgoal an abstract demonstration
/// hands over, as DoorKey's key.
#[derive(Debug, Clone)]
pub struct LeverCorridor {
    spec: EnvSpec,
    cell: usize,
    lever: bool,
    final_goal: [f32; 2],
    desired: [f32; 2],
    clock: EpisodeClock,
}

impl Default for LeverCorridor {
    fn default() -> Self {
        Self::new()
    }
}

impl LeverCorridor {
    /// A corridor before its first reset.
    #[must_use]
    pub fn new() -> Self {
        let spec = EnvSpec {
            name: "lever-corridor".into(),
            observation_layout: Layout::new([("cell", 1), ("lever", 1)]).expect("valid layout"),
            goal_layout: Layout::new([("cell", 1), ("lever", 1)]).expect("valid layout"),
            action_space: ActionSpace::Discrete { n: 3 },
            max_episode_steps: 50,
            // Half a cell: a goal is one cell with the lever in the goal's state.
            reward: SparseReward::new(0.5 / (CELLS - 1) as f32),
            terminates_on_success: true,
        };
        Self { spec, cell: START, lever: false, final_goal: [0.0; 2], desired: [0.0; 2], clock: EpisodeClock::new() }
    }

    fn achieved(&self) -> [f32; 2] {
        [self.cell as f32 / (CELLS - 1) as f32, f32::from(u8::from(self.lever))]
    }

    fn current(&self) -> GoalObservation {
        let achieved = self.achieved().to_vec();
        GoalObservation { observation: achieved.clone(), achieved_goal: achieved, desired_goal: self.desired.to_vec() }
    }
}

impl GoalEnv for LeverCorridor {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let goals = GOALS.end() - GOALS.start() + 1;
        // A tiny deterministic mix of the seed: no RNG crate needed for five goal cells.
        let goal = GOALS.start() + (seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 60) as usize % goals;
        self.cell = START;
        self.lever = false;
        self.final_goal = [goal as f32 / (CELLS - 1) as f32, 1.0];
        self.desired = self.final_goal;
        self.clock.reset();
        self.current()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let index = self.spec.action_space.discrete_index(action)?;
        self.clock.check_running()?;
        match index {
            0 => self.cell = self.cell.saturating_sub(1),
            1 => self.cell = (self.cell + 1).min(CELLS - 1),
            _ => self.lever |= self.cell == 0,
        }
        let reached_final = self.spec.reward.is_success(&self.achieved(), &self.final_goal);
        Ok(make_step(&self.spec, self.current(), reached_final, &mut self.clock))
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        self.spec.validate_goal(goal)?;
        self.clock.check_started("set_desired_goal")?;
        self.desired.copy_from_slice(goal);
        Ok(())
    }

    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.clock.check_started("observe")?;
        Ok(self.current())
    }
}
