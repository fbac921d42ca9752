//! [`DoorKey`]: the [`World`] behind the [`GoalEnv`] contract.

use cairn_env::{
    ActionSpace, EnvError, EnvSpec, EpisodeClock, Frame, GoalEnv, GoalObservation, Layout, SparseReward, Step,
    make_step,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::{Cell, GridAction, GridError, World};

/// The sizes of the paper and their step limits (reference: 15 / 25 / 35 with 40 / 50 / 70 steps).
pub const PAPER_SIZES: [(usize, usize); 3] = [(15, 40), (25, 50), (35, 70)];

/// Size and time limit of a DoorKey world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoorKeyConfig {
    /// Side of the square grid, walls included (default 15, the paper's smallest; at least 5).
    pub size: usize,
    /// Steps before truncation (default 40, the reference's limit for size 15).
    pub max_steps: usize,
}

impl Default for DoorKeyConfig {
    fn default() -> Self {
        Self { size: 15, max_steps: 40 }
    }
}

impl DoorKeyConfig {
    /// The paper's configuration for `size` 15, 25 or 35.
    ///
    /// # Errors
    /// [`GridError::InvalidConfig`] for any other size.
    pub fn paper(size: usize) -> Result<Self, GridError> {
        PAPER_SIZES.iter().find(|(s, _)| *s == size).map(|&(size, max_steps)| Self { size, max_steps }).ok_or_else(
            || GridError::InvalidConfig {
                key: "size".into(),
                value: size.to_string(),
                allowed: "15, 25 or 35 (the paper's sizes)".into(),
            },
        )
    }

    /// Checks the ranges.
    ///
    /// # Errors
    /// [`GridError::InvalidConfig`] naming the key.
    pub fn validate(&self) -> Result<(), GridError> {
        if !(5..=255).contains(&self.size) {
            return Err(GridError::InvalidConfig {
                key: "size".into(),
                value: self.size.to_string(),
                allowed: "5..=255".into(),
            });
        }
        if self.max_steps == 0 {
            return Err(GridError::InvalidConfig {
                key: "max_steps".into(),
                value: "0".into(),
                allowed: ">= 1".into(),
            });
        }
        Ok(())
    }
}

/// The DoorKey gridworld of the paper as a goal-conditioned env.
///
/// - Observation (9 values, positions divided by the size): `agent: 2`, `direction: 1` (index / 3), `has_key: 1`,
///   `door_open: 1`, `door: 2`, `key: 2`.
/// - Goal (`cell: 2`): the agent's cell, divided by the size. The desired goal of a reset is the goal cell; the
///   threshold is half a cell, so success means standing on the cell.
/// - Actions: `discrete(3)`, 0 turn left, 1 turn right, 2 forward.
/// - Reaching the goal cell terminates the episode (as the reference does); reaching a desired goal set from outside
///   (a subgoal such as the key) is a success but does not.
///
/// ```
/// use cairn_env::GoalEnv;
/// use cairn_grid::{DoorKey, DoorKeyConfig};
/// let mut env = DoorKey::new(DoorKeyConfig::paper(15).unwrap()).unwrap();
/// let obs = env.reset(11);
/// assert_eq!(obs.observation.len(), 9);
/// println!("{}", env.world().unwrap());
/// ```
#[derive(Clone)]
pub struct DoorKey {
    config: DoorKeyConfig,
    spec: EnvSpec,
    world: Option<World>,
    desired_goal: [f32; 2],
    clock: EpisodeClock,
}

impl std::fmt::Debug for DoorKey {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "DoorKey {{ size: {}, max_steps: {}, steps: {} }}",
            self.config.size,
            self.config.max_steps,
            self.clock.steps()
        )?;
        match &self.world {
            Some(w) => write!(f, "{w}"),
            None => write!(f, "(not reset)"),
        }
    }
}

impl DoorKey {
    /// A DoorKey env.
    ///
    /// # Errors
    /// [`GridError::InvalidConfig`] when the configuration is out of range.
    pub fn new(config: DoorKeyConfig) -> Result<Self, GridError> {
        config.validate()?;
        let spec = EnvSpec {
            name: format!("door-key-{}", config.size),
            observation_layout: Layout::new([
                ("agent", 2),
                ("direction", 1),
                ("has_key", 1),
                ("door_open", 1),
                ("door", 2),
                ("key", 2),
            ])?,
            goal_layout: Layout::new([("cell", 2)])?,
            action_space: ActionSpace::Discrete { n: 3 },
            max_episode_steps: config.max_steps,
            reward: SparseReward::new(0.5 / config.size as f32),
            terminates_on_success: true,
        };
        Ok(Self { config, spec, world: None, desired_goal: [0.0; 2], clock: EpisodeClock::new() })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> DoorKeyConfig {
        self.config
    }

    /// The current world, after a reset.
    #[must_use]
    pub fn world(&self) -> Option<&World> {
        self.world.as_ref()
    }

    /// The normalised goal vector of a cell.
    #[must_use]
    pub fn cell_goal(&self, cell: Cell) -> [f32; 2] {
        let s = self.config.size as f32;
        [cell.x as f32 / s, cell.y as f32 / s]
    }

    /// The subgoal positions of the current episode, in order: the key, the door, the goal cell.
    #[must_use]
    pub fn subgoal_cells(&self) -> Option<[Cell; 3]> {
        self.world.as_ref().map(|w| [w.key, w.door, w.goal])
    }

    fn current(&self, w: &World) -> GoalObservation {
        let s = self.config.size as f32;
        let observation = vec![
            w.agent.x as f32 / s,
            w.agent.y as f32 / s,
            w.direction.index() as f32 / 3.0,
            f32::from(u8::from(w.has_key)),
            f32::from(u8::from(w.door_open)),
            w.door.x as f32 / s,
            w.door.y as f32 / s,
            w.key.x as f32 / s,
            w.key.y as f32 / s,
        ];
        GoalObservation {
            observation,
            achieved_goal: self.cell_goal(w.agent).to_vec(),
            desired_goal: self.desired_goal.to_vec(),
        }
    }
}

impl GoalEnv for DoorKey {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let world = World::sample(self.config.size, &mut rng);
        self.desired_goal = self.cell_goal(world.goal);
        let obs = self.current(&world);
        self.world = Some(world);
        self.clock.reset();
        obs
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        let index = self.spec.action_space.discrete_index(action)?;
        self.clock.check_running()?;
        let Some(mut world) = self.world.take() else { return Err(EnvError::NotReset { call: "step" }) };
        world.apply(GridAction::ALL[index]);
        let obs = self.current(&world);
        let reached = world.at_goal();
        self.world = Some(world);
        Ok(make_step(&self.spec, obs, reached, &mut self.clock))
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        self.spec.validate_goal(goal)?;
        self.clock.check_started("set_desired_goal")?;
        self.desired_goal.copy_from_slice(goal);
        Ok(())
    }

    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.world.as_ref().map(|w| self.current(w)).ok_or(EnvError::NotReset { call: "observe" })
    }

    /// The world as text ([`World`]'s `Display`), after a reset.
    fn render(&self) -> Option<Frame> {
        self.world.as_ref().map(|w| Frame::Text(w.to_string()))
    }
}
