//! Tests of the current policy: per subgoal, chained from the reset state and direct; single episodes to render.

use std::sync::atomic::{AtomicBool, Ordering};

use cairn_agents::ActMode;
use cairn_demo::{Plan, Recording};
use cairn_run_dir::FinalEvaluation;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::Trainer;
use super::rollout::{Mode, to_env_action};
use crate::TrainError;

/// The results of one epoch's tests.
pub(super) struct EpochTests {
    /// Chained success per subgoal.
    pub(super) chained: Vec<f32>,
    /// Direct success per subgoal (subgoal 0's direct test is its chained one).
    pub(super) direct: Vec<f32>,
    /// Mean return of the final goal's direct test.
    pub(super) final_return: f32,
}

impl Trainer {
    /// Runs `episodes` test episodes of `plan` with the deterministic policy; returns the success rate on subgoal
    /// `k` and the mean return. `stop`, checked after every step of the episodes, ends it with
    /// [`TrainError::Interrupted`] (the caller puts its random stream back).
    pub(super) fn test(
        &mut self,
        plan: Plan,
        k: usize,
        episodes: usize,
        stop: &AtomicBool,
    ) -> Result<(f32, f32), TrainError> {
        let plans = vec![plan; episodes.min(self.test_envs.len())];
        let mut envs = std::mem::take(&mut self.test_envs);
        let started = Self::start_slots(&mut envs, &plans, &self.demonstrator, &mut self.rng, Recording::Off);
        self.test_envs = envs;
        let mut slots = started?;
        while self.step_slots(&mut slots, Mode::Test { subgoal: k })? > 0 {
            if stop.load(Ordering::SeqCst) {
                return Err(self.interrupted());
            }
            self.renew_lease()?;
        }
        let needed = if self.spec.terminates_on_success { 1 } else { self.config.schedule.success_hold_steps };
        let successes = slots.iter().filter(|s| s.hits >= needed).count();
        let mean_return = slots.iter().map(|s| s.rollout.return_sum()).sum::<f32>() / slots.len() as f32;
        Ok((successes as f32 / slots.len() as f32, mean_return))
    }

    /// The tests after an epoch: every subgoal chained and direct, `schedule.test_episodes` each. Stopped by
    /// `stop`, the run's random stream is put back as it was before them, so a resume tests the same episodes.
    pub(super) fn epoch_tests(&mut self, stop: &AtomicBool) -> Result<EpochTests, TrainError> {
        let before = self.rng.clone();
        let tests = self.epoch_tests_from(stop);
        if tests.is_err() {
            self.rng = before;
        }
        tests
    }

    fn epoch_tests_from(&mut self, stop: &AtomicBool) -> Result<EpochTests, TrainError> {
        let count = self.subgoal_names.len();
        let episodes = self.config.schedule.test_episodes;
        let mut tests =
            EpochTests { chained: Vec::with_capacity(count), direct: Vec::with_capacity(count), final_return: 0.0 };
        for k in 0..count {
            let (chained, _) = self.test(Plan::Chained { up_to: k }, k, episodes, stop)?;
            let (direct, mean_return) =
                if k == 0 { (chained, 0.0) } else { self.test(Plan::Direct { subtask: k }, k, episodes, stop)? };
            tests.chained.push(chained);
            tests.direct.push(direct);
            tests.final_return = mean_return;
        }
        if count == 1 {
            tests.final_return = self.test(Plan::Direct { subtask: 0 }, 0, episodes, stop)?.1;
        }
        Ok(tests)
    }

    /// Makes sure there is an env for each of `episodes` test episodes.
    fn ensure_test_envs(&mut self, episodes: usize) {
        if episodes > self.test_envs.len() {
            let more = episodes - self.test_envs.len();
            self.test_envs.extend((0..more).map(|_| self.task.make_env()));
        }
    }

    /// The final evaluation (`schedule.final_test_episodes` episodes of the final goal, direct and chained), drawn
    /// from a random stream of its own so that the run's own stream, and so any later extension of the run, is
    /// what it would have been without it. `None` when `schedule.final_test_episodes` is 0. `stop` ends it with
    /// [`TrainError::Interrupted`]; the last epoch's checkpoint is the run's, and a resume makes the evaluation.
    pub(super) fn final_evaluation(&mut self, stop: &AtomicBool) -> Result<Option<FinalEvaluation>, TrainError> {
        /// The stream of the final evaluation's resets (the run's own is stream 0).
        const FINAL_EVALUATION_STREAM: u64 = 0xF1A1;
        let episodes = self.config.schedule.final_test_episodes;
        if episodes == 0 {
            return Ok(None);
        }
        self.ensure_test_envs(episodes);
        let mut own = ChaCha8Rng::seed_from_u64(self.config.run.seed);
        own.set_stream(FINAL_EVALUATION_STREAM);
        let run_rng = std::mem::replace(&mut self.rng, own);
        let last = self.subgoal_names.len() - 1;
        let direct = self.test(Plan::Direct { subtask: last }, last, episodes, stop);
        let chained = if direct.is_ok() {
            self.test(Plan::Chained { up_to: last }, last, episodes, stop)
        } else {
            Ok((0.0, 0.0))
        };
        self.rng = run_rng;
        Ok(Some(FinalEvaluation {
            epoch: self.progress.epoch,
            episodes,
            final_success: direct?.0,
            chained_success: chained?.0,
        }))
    }

    /// The per-subgoal success of the current policy in both test modes: `(chained, direct)`, `episodes` each.
    ///
    /// # Errors
    /// Env or learner failures.
    pub fn evaluate(&mut self, episodes: usize) -> Result<(Vec<f32>, Vec<f32>), TrainError> {
        self.ensure_test_envs(episodes);
        let never = AtomicBool::new(false);
        let mut chained = Vec::new();
        let mut direct = Vec::new();
        for k in 0..self.subgoal_names.len() {
            chained.push(self.test(Plan::Chained { up_to: k }, k, episodes, &never)?.0);
            direct.push(self.test(Plan::Direct { subtask: k }, k, episodes, &never)?.0);
        }
        Ok((chained, direct))
    }

    /// Plays one test episode of the current policy on the final goal from `reset(seed)` and returns the env
    /// actions taken, so that a caller can replay them in its own env (for rendering): envs are deterministic per
    /// seed and actions.
    ///
    /// # Errors
    /// Env or learner failures.
    pub fn play(&mut self, seed: u64) -> Result<Vec<Vec<f32>>, TrainError> {
        let mut envs = std::mem::take(&mut self.test_envs);
        let played = self.play_in(envs[0].as_mut(), seed);
        self.test_envs = envs;
        played
    }

    fn play_in(&mut self, env: &mut dyn cairn_env::GoalEnv, seed: u64) -> Result<Vec<Vec<f32>>, TrainError> {
        let mut observation = env.reset(seed);
        let mut actions = Vec::new();
        for _ in 0..self.spec.max_episode_steps {
            let action = self.act(&observation)?;
            let step = env.step(&action)?;
            actions.push(action);
            observation = step.observation;
            if step.terminated || step.truncated {
                break;
            }
        }
        Ok(actions)
    }

    /// The env action of the current policy, deterministic, at `observation` for its desired goal: how a caller
    /// acts with a trained run in its own env (`cairn record --run DIR` records its episodes this way).
    ///
    /// # Errors
    /// An observation or goal of the wrong length (the learner's error).
    pub fn act(&mut self, observation: &cairn_env::GoalObservation) -> Result<Vec<f32>, TrainError> {
        let action = self.learner.act(&observation.observation, &observation.desired_goal, ActMode::Deterministic)?;
        let mut env_action = Vec::new();
        to_env_action(&self.spec.action_space, &action, &mut env_action);
        Ok(env_action)
    }
}
