//! A goal env that Cairn does not ship, written here against `cairn-env`'s public API only: a square room whose
//! goal cell counts only once a button in one of its bottom corners has been pressed.

use cairn_env::{
    ActionSpace, EnvError, EnvSpec, EpisodeClock, GoalEnv, GoalObservation, Layout, RewardFunction, SparseReward, Step,
    make_step,
};

/// Cells of the room's side.
pub const SIDE: usize = 11;
/// Steps of an episode.
pub const STEPS: usize = 50;
/// The agent starts in the middle of the row below the top one, near the goals and far from the button.
const START: (usize, usize) = (SIDE / 2, SIDE - 2);

/// A `SIDE` x `SIDE` room. Actions: 0 up, 1 down, 2 left, 3 right, 4 press (works on the button's cell only; the
/// button stays pressed). Each episode puts the button in one bottom corner and the goal on a cell of the top row.
///
/// Observation `agent: 2, pressed: 1, button: 2`; goal `agent: 2, pressed: 1` (cells divided by `SIDE - 1`, pressed
/// 0 or 1); the goal's `pressed` is 1, so walking to the goal cell without pressing is no success. The agent starts
/// near the top row: a random walk rarely reaches a bottom corner, presses and climbs back in 50 steps, and a
/// policy that heads for the goal cell never passes the button; an agent handed the button as a subgoal learns
/// both legs.
#[derive(Debug, Clone)]
pub struct ButtonRoom {
    spec: EnvSpec,
    agent: (usize, usize),
    button: (usize, usize),
    pressed: bool,
    final_goal: [f32; 3],
    desired: [f32; 3],
    clock: EpisodeClock,
}

impl Default for ButtonRoom {
    fn default() -> Self {
        Self::new()
    }
}

fn scaled(cell: usize) -> f32 {
    cell as f32 / (SIDE - 1) as f32
}

impl ButtonRoom {
    /// A room before its first reset.
    #[must_use]
    pub fn new() -> Self {
        let spec = EnvSpec {
            name: "button-room".into(),
            observation_layout: Layout::new([("agent", 2), ("pressed", 1), ("button", 2)]).expect("valid layout"),
            goal_layout: Layout::new([("agent", 2), ("pressed", 1)]).expect("valid layout"),
            action_space: ActionSpace::Discrete { n: 5 },
            max_episode_steps: STEPS,
            // Half a cell: a goal is one cell, in the goal's pressed state.
            reward: SparseReward::new(0.5 / (SIDE - 1) as f32),
            terminates_on_success: true,
        };
        Self {
            spec,
            agent: START,
            button: (0, 0),
            pressed: false,
            final_goal: [0.0; 3],
            desired: [0.0; 3],
            clock: EpisodeClock::new(),
        }
    }

    fn achieved(&self) -> [f32; 3] {
        [scaled(self.agent.0), scaled(self.agent.1), f32::from(u8::from(self.pressed))]
    }

    fn current(&self) -> GoalObservation {
        let achieved = self.achieved().to_vec();
        let mut observation = achieved.clone();
        observation.extend([scaled(self.button.0), scaled(self.button.1)]);
        GoalObservation { observation, achieved_goal: achieved, desired_goal: self.desired.to_vec() }
    }
}

impl GoalEnv for ButtonRoom {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        // A small deterministic mix of the seed: which corner, which goal cell.
        let mixed = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15).rotate_left(17);
        self.button = if mixed & 1 == 0 { (0, 0) } else { (SIDE - 1, 0) };
        let goal_x = ((mixed >> 8) % SIDE as u64) as usize;
        self.agent = START;
        self.pressed = false;
        self.final_goal = [scaled(goal_x), 1.0, 1.0];
        self.desired = self.final_goal;
        self.clock.reset();
        self.current()
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let index = self.spec.action_space.discrete_index(action)?;
        self.clock.check_running()?;
        let (x, y) = self.agent;
        match index {
            0 => self.agent.1 = (y + 1).min(SIDE - 1),
            1 => self.agent.1 = y.saturating_sub(1),
            2 => self.agent.0 = x.saturating_sub(1),
            3 => self.agent.0 = (x + 1).min(SIDE - 1),
            _ => self.pressed |= self.agent == self.button,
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

/// The scripted way through the room: to the button, press, then to the goal cell; where both axes are left to go,
/// vertically first or horizontally first (`vertical_first`), as a person's demonstrations would vary.
#[must_use]
pub fn scripted(obs: &GoalObservation, vertical_first: bool) -> Vec<f32> {
    let cell = |v: f32| (v * (SIDE - 1) as f32).round() as i64;
    let (x, y, pressed) = (cell(obs.observation[0]), cell(obs.observation[1]), obs.observation[2] > 0.5);
    let target = if pressed {
        (cell(obs.desired_goal[0]), cell(obs.desired_goal[1]))
    } else {
        (cell(obs.observation[3]), cell(obs.observation[4]))
    };
    let (dx, dy) = (target.0 - x, target.1 - y);
    let action = match (dx, dy) {
        (0, 0) => 4,
        (dx, dy) if dy != 0 && (vertical_first || dx == 0) => {
            if dy > 0 {
                0
            } else {
                1
            }
        }
        (dx, _) if dx < 0 => 2,
        _ => 3,
    };
    vec![action as f32]
}
