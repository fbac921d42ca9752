//! [`ManipEnv`]: a task and its scene behind the [`GoalEnv`] contract.

use cairn_env::{
    EnvError, EnvSpec, EpisodeClock, Frame, GoalEnv, GoalObservation, RewardFunction, SparseReward, Step, make_step,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::geometry::{ACTION_SCALE, BLOCK_HALF, BLOCK_REST_Z, MAX_WIDTH, SPAWN_SEPARATION};
use crate::placement::sample_apart;
use crate::scene::{ChestKind, Scene};
use crate::{ManipError, ManipTask, PhysicsConfig};

/// Steps of an episode (reference: 50).
pub const EPISODE_STEPS: usize = 50;
/// Observation entries are clipped to `[-OBSERVATION_CLIP, OBSERVATION_CLIP]` (reference: 5).
pub const OBSERVATION_CLIP: f32 = 5.0;
/// Finger width of a released block in ChestPick's final goal (reference: 0.06).
pub const RELEASED_WIDTH: f32 = 0.06;
/// Finger width of a grasped block (the block's side, 0.03).
pub const GRASPED_WIDTH: f32 = 2.0 * BLOCK_HALF;

/// A task, its physics and its episode length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManipConfig {
    /// The task.
    pub task: ManipTask,
    /// The physics parameters.
    #[serde(default)]
    pub physics: PhysicsConfig,
    /// Steps before truncation (default 50, the reference's).
    #[serde(default = "default_steps")]
    pub max_steps: usize,
}

fn default_steps() -> usize {
    EPISODE_STEPS
}

impl ManipConfig {
    /// The task with default physics and its episode length ([`ManipTask::episode_steps`]: the reference's 50).
    #[must_use]
    pub fn new(task: ManipTask) -> Self {
        Self { task, physics: PhysicsConfig::default(), max_steps: task.episode_steps() }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] naming the key.
    pub fn validate(&self) -> Result<(), ManipError> {
        self.task.validate()?;
        self.physics.validate()?;
        if self.max_steps == 0 {
            return Err(ManipError::InvalidConfig {
                key: "max_steps".into(),
                value: "0".into(),
                allowed: ">= 1".into(),
            });
        }
        Ok(())
    }
}

/// One of the manipulation tasks as a goal-conditioned env.
///
/// Actions move the tip target by 5 cm per unit (entries are clipped to [-1, 1], as the reference clips them; the
/// fourth, where there is one, sets the finger width from 0 at -1 to 0.07 m at +1). Layouts, thresholds and action
/// spaces are the [`ManipTask`]'s; the reward is the cairn-env sparse reward on the
/// whole goal vector; episodes last 50 steps and never terminate early. The door coordinate is the door's (or
/// lid's) displacement from closed in metres; the final goal asks for the open limit (0.12 / 0.10), and once the
/// door comes within 1 cm of it the door latches there exactly, so "open" costs nothing of the threshold.
///
/// ```
/// use cairn_env::GoalEnv;
/// use cairn_manip::{ManipEnv, ManipTask};
/// let mut env = ManipEnv::new(ManipTask::CHEST_PICK).unwrap();
/// let first = env.reset(3);
/// assert_eq!((first.observation.len(), first.desired_goal.len()), (44, 8));
/// assert!(env.step(&[0.0, 0.0, f32::NAN, 0.0]).is_err());
/// let step = env.step(&[0.0, 0.0, 1.0, 1.0]).unwrap();
/// assert_eq!(step.reward, -1.0);
/// ```
pub struct ManipEnv {
    config: ManipConfig,
    spec: EnvSpec,
    scene: Option<Scene>,
    /// Physical block index of each role (role 0 goes down first).
    order: Vec<usize>,
    final_goal: Vec<f32>,
    desired_goal: Vec<f32>,
    clock: EpisodeClock,
    camera: crate::draw::Camera,
}

impl std::fmt::Debug for ManipEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ManipEnv")
            .field("task", &self.config.task)
            .field("steps", &self.clock.steps())
            .field("scene", &self.scene)
            .finish_non_exhaustive()
    }
}

impl ManipEnv {
    /// The task with default physics.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] for a bad block count.
    pub fn new(task: ManipTask) -> Result<Self, ManipError> {
        Self::with_config(ManipConfig::new(task))
    }

    /// The env of a task name (see [`ManipTask::names`]).
    ///
    /// # Errors
    /// [`ManipError::UnknownTask`].
    pub fn from_name(name: &str) -> Result<Self, ManipError> {
        Self::new(ManipTask::from_name(name)?)
    }

    /// An env from a full configuration.
    ///
    /// # Errors
    /// [`ManipError::InvalidConfig`] naming the key.
    pub fn with_config(config: ManipConfig) -> Result<Self, ManipError> {
        config.validate()?;
        let task = config.task;
        let spec = EnvSpec {
            name: task.name(),
            observation_layout: task.observation_layout()?,
            goal_layout: task.goal_layout()?,
            action_space: task.action_space(),
            max_episode_steps: config.max_steps,
            reward: SparseReward::new(task.threshold()),
            terminates_on_success: false,
        };
        Ok(Self {
            config,
            spec,
            scene: None,
            order: Vec::new(),
            final_goal: Vec::new(),
            desired_goal: Vec::new(),
            clock: EpisodeClock::new(),
            camera: crate::draw::Camera::front(RENDER_WIDTH, RENDER_HEIGHT),
        })
    }

    /// The same env drawing [`GoalEnv::render`]'s pictures with `camera` instead of the front camera.
    #[must_use]
    pub fn with_camera(mut self, camera: crate::draw::Camera) -> Self {
        self.camera = camera;
        self
    }

    /// The desired goal's block positions, with the physical index of each block (for its colour).
    pub(crate) fn goal_blocks(&self) -> Vec<(usize, [f32; 3])> {
        let layout = &self.spec().goal_layout;
        let goal = self.desired_goal();
        self.task()
            .block_names()
            .iter()
            .zip(self.block_order())
            .filter_map(|(name, &block)| layout.slice(goal, name).ok().map(|s| (block, [s[0], s[1], s[2]])))
            .collect()
    }

    /// The scene drawn by `camera`, with the desired goal's markers ([`crate::render::render_env`]).
    pub(crate) fn picture(&self, camera: &crate::draw::Camera) -> Result<image::RgbImage, ManipError> {
        let scene = self.scene().ok_or(cairn_env::EnvError::NotReset { call: "render_env" })?;
        Ok(crate::draw::render(scene, &self.goal_blocks(), camera))
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ManipConfig {
        &self.config
    }

    /// The task.
    #[must_use]
    pub fn task(&self) -> ManipTask {
        self.config.task
    }

    /// The scene, after a reset.
    #[must_use]
    pub fn scene(&self) -> Option<&Scene> {
        self.scene.as_ref()
    }

    /// The final goal sampled by the last reset (the desired goal may since have been replaced by a subgoal).
    #[must_use]
    pub fn final_goal(&self) -> &[f32] {
        &self.final_goal
    }

    /// The desired goal now.
    #[must_use]
    pub fn desired_goal(&self) -> &[f32] {
        &self.desired_goal
    }

    /// Physical block index of each role, in role order (BlockStack's stacking order; `[0]` otherwise).
    #[must_use]
    pub fn block_order(&self) -> &[usize] {
        &self.order
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> usize {
        self.clock.steps()
    }

    fn sample(&mut self, seed: u64) -> Scene {
        let task = self.config.task;
        let setup = task.setup();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (start, width) = setup.start;
        let mut taken = vec![[start[0], start[1]]];
        let mut blocks = Vec::new();
        for _ in 0..task.num_blocks() {
            let p = sample_apart(&mut rng, setup.block_area, &taken, SPAWN_SEPARATION);
            taken.push(p);
            blocks.push([p[0], p[1], BLOCK_REST_Z]);
        }
        self.order = (0..blocks.len()).collect();
        let goal = task.definition().final_goal(task.num_blocks(), &mut rng, &taken[1..], &mut self.order);
        self.final_goal = goal.clone();
        self.desired_goal = goal;
        Scene::new(self.config.physics, setup.chest, start, width, &blocks)
    }

    /// The achieved goal of a scene, by the task's layout.
    fn achieved(&self, scene: &Scene) -> Vec<f32> {
        let task = self.config.task;
        let mut g = Vec::with_capacity(self.spec.goal_dim());
        if task.chest() != ChestKind::None {
            g.push(scene.door_coordinate());
        }
        for &b in &self.order {
            g.extend(scene.block(b));
        }
        if task.setup().gripper_in_goal {
            g.extend(scene.tip());
        }
        if task.uses_fingers() {
            g.push(scene.finger_width());
        }
        g
    }

    fn current(&self, scene: &Scene) -> GoalObservation {
        let mut o = Vec::with_capacity(self.spec.observation_dim());
        let tip = scene.tip();
        let tip_v = scene.tip_velocity();
        o.extend(tip);
        o.push(scene.finger_width());
        o.extend(tip_v);
        o.push(scene.finger_velocity());
        for &b in &self.order {
            let p = scene.block(b);
            let (v, w) = scene.block_velocity(b);
            o.extend(p);
            o.extend([0, 1, 2].map(|i| p[i] - tip[i]));
            o.extend(scene.block_rotation(b));
            o.extend([0, 1, 2].map(|i| v[i] - tip_v[i]));
            o.extend(w);
        }
        if scene.chest_kind() != ChestKind::None {
            o.push(scene.door_coordinate());
            o.push(scene.door_velocity());
            let (points, v) = scene.door_keypoints();
            for p in points {
                o.extend(p);
                o.extend(v);
            }
        }
        for x in &mut o {
            // A NaN stays a NaN (and fails the robustness checks) rather than being hidden.
            *x = x.clamp(-OBSERVATION_CLIP, OBSERVATION_CLIP);
        }
        GoalObservation { observation: o, achieved_goal: self.achieved(scene), desired_goal: self.desired_goal.clone() }
    }
}

impl GoalEnv for ManipEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: u64) -> GoalObservation {
        let scene = self.sample(seed);
        let obs = self.current(&scene);
        self.scene = Some(scene);
        self.clock.reset();
        obs
    }

    fn step(&mut self, action: &[f32]) -> Result<Step, EnvError> {
        self.spec.action_space.validate(action)?;
        self.clock.check_running()?;
        let Some(scene) = self.scene.as_mut() else { return Err(EnvError::NotReset { call: "step" }) };
        let tip = scene.tip();
        let target = [0, 1, 2].map(|i| tip[i] + action[i].clamp(-1.0, 1.0) * ACTION_SCALE);
        let width =
            if self.config.task.uses_fingers() { (action[3].clamp(-1.0, 1.0) + 1.0) / 2.0 * MAX_WIDTH } else { 0.0 };
        scene.advance(target, width);
        let Some(scene) = self.scene.as_ref() else { return Err(EnvError::NotReset { call: "step" }) };
        let obs = self.current(scene);
        let reached_final = self.spec.reward.is_success(&obs.achieved_goal, &self.final_goal);
        Ok(make_step(&self.spec, obs, reached_final, &mut self.clock))
    }

    fn set_desired_goal(&mut self, goal: &[f32]) -> Result<(), EnvError> {
        self.spec.validate_goal(goal)?;
        self.clock.check_started("set_desired_goal")?;
        self.desired_goal.copy_from_slice(goal);
        Ok(())
    }

    fn observe(&self) -> Result<GoalObservation, EnvError> {
        self.scene.as_ref().map(|s| self.current(s)).ok_or(EnvError::NotReset { call: "observe" })
    }

    /// The scene with the desired goal's markers, after a reset; from the front camera
    /// ([`crate::draw::Camera::front`], [`RENDER_WIDTH`] x [`RENDER_HEIGHT`]) unless [`ManipEnv::with_camera`]
    /// chose another.
    fn render(&self) -> Option<Frame> {
        let image = self.picture(&self.camera).ok()?;
        Some(Frame::Rgb { width: image.width(), height: image.height(), pixels: image.into_raw() })
    }
}

/// The width of [`GoalEnv::render`]'s picture, in pixels.
pub const RENDER_WIDTH: u32 = 480;
/// The height of [`GoalEnv::render`]'s picture, in pixels.
pub const RENDER_HEIGHT: u32 = 360;
