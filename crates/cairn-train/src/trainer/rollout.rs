//! Training rollouts: episodes stepped in lockstep under the demonstrator, stored in the replay, then updates.

use std::time::Instant;

use cairn_agents::{ActMode, TransitionBatch};
use cairn_demo::{Demonstrator, Plan, Recording, Rollout};
use cairn_env::{ActionSpace, EnvSpec, GoalEnv, GoalObservation, RewardFunction};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::{Progress, Trainer};
use crate::TrainError;

/// Why episodes are stepped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mode {
    /// Training: the behaviour policy acts, transitions are recorded.
    Train,
    /// A test of subgoal `subgoal`: the deterministic policy acts; the states that achieve the subgoal while it is
    /// pursued are counted.
    Test {
        /// The subgoal tested.
        subgoal: usize,
    },
}

/// One env of a lockstep vector, in an episode.
pub(super) struct Slot {
    pub(super) rollout: Rollout,
    /// Test mode: states achieving the tested subgoal while it was pursued.
    pub(super) hits: usize,
    /// Training mode: whether some state of the episode achieved the final goal.
    pub(super) reached_final: bool,
}

/// The learner's action space: `[-1, 1]` boxes for continuous learners, the env's choices for DQN.
pub(super) fn learner_space(spec: &EnvSpec) -> ActionSpace {
    match &spec.action_space {
        ActionSpace::Discrete { n } => ActionSpace::Discrete { n: *n },
        ActionSpace::Box { low, .. } => ActionSpace::uniform_box(low.len(), -1.0, 1.0),
    }
}

/// Maps a learner action in `[-1, 1]` to the env's box.
pub(super) fn to_env_action(space: &ActionSpace, action: &[f32], out: &mut Vec<f32>) {
    out.clear();
    match space {
        ActionSpace::Discrete { .. } => out.extend_from_slice(action),
        ActionSpace::Box { low, high } => {
            out.extend(
                action
                    .iter()
                    .zip(low.iter().zip(high))
                    .map(|(a, (l, h))| l + (a.clamp(-1.0, 1.0) + 1.0) * 0.5 * (h - l)),
            );
        }
    }
}

/// Refuses an observation with a NaN or an infinity (a simulator's blow-up), naming where it happened, before it
/// reaches the learner or the replay.
fn check_finite(seen: &GoalObservation, progress: &Progress, mode: Mode, env: usize) -> Result<(), TrainError> {
    let parts = [
        ("observation", &seen.observation),
        ("achieved_goal", &seen.achieved_goal),
        ("desired_goal", &seen.desired_goal),
    ];
    for (what, values) in parts {
        if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(TrainError::NonFiniteObservation {
                epoch: progress.epoch + 1,
                cycle: progress.cycle + 1,
                phase: if mode == Mode::Train { "training" } else { "test" },
                env,
                what,
                index,
                value,
            });
        }
    }
    Ok(())
}

impl Trainer {
    /// Starts an episode in every slot of `envs` with the plans given, from fresh seeds.
    pub(super) fn start_slots(
        envs: &mut [Box<dyn GoalEnv>],
        plans: &[Plan],
        demonstrator: &Demonstrator,
        rng: &mut ChaCha8Rng,
        recording: Recording,
    ) -> Result<Vec<Slot>, TrainError> {
        envs.iter_mut()
            .zip(plans)
            .map(|(env, &plan)| {
                let rollout = Rollout::start(env.as_mut(), demonstrator, plan, rng.random(), recording)?;
                Ok(Slot { rollout, hits: 0, reached_final: false })
            })
            .collect()
    }

    /// Steps every running slot once with the learner's batched actions (the behaviour policy in training, the
    /// deterministic one in tests); returns how many were stepped.
    pub(super) fn step_slots(&mut self, slots: &mut [Slot], mode: Mode) -> Result<usize, TrainError> {
        let active: Vec<usize> = (0..slots.len()).filter(|&i| !slots[i].rollout.is_done()).collect();
        if active.is_empty() {
            return Ok(0);
        }
        let mut observations = Vec::with_capacity(active.len() * self.spec.observation_dim());
        let mut goals = Vec::with_capacity(active.len() * self.spec.goal_dim());
        let mut subtasks = Vec::with_capacity(active.len());
        for &i in &active {
            let seen = slots[i].rollout.observation();
            observations.extend_from_slice(&seen.observation);
            goals.extend_from_slice(&seen.desired_goal);
            subtasks.push(slots[i].rollout.subtask());
        }
        let space = learner_space(&self.spec);
        let mut actions = match mode {
            Mode::Train => self.behaviour(&observations, &goals, &subtasks, &space)?,
            Mode::Test { .. } => self.learner.act(&observations, &goals, ActMode::Deterministic)?,
        };
        let width = space.dim();
        let mut env_action = Vec::with_capacity(width);
        let mut subgoal = vec![0.0; self.spec.goal_dim()];
        let envs = if mode == Mode::Train { &mut self.train_envs } else { &mut self.test_envs };
        for (row, &i) in active.iter().enumerate() {
            let slot = &mut slots[i];
            let action = &mut actions[row * width..(row + 1) * width];
            if let ActionSpace::Box { .. } = space {
                action.iter_mut().for_each(|a| *a = a.clamp(-1.0, 1.0));
            }
            to_env_action(&self.spec.action_space, action, &mut env_action);
            slot.rollout.step_recording(envs[i].as_mut(), &self.demonstrator, &env_action, action)?;
            check_finite(slot.rollout.observation(), &self.progress, mode, i)?;
            if mode == Mode::Train && !slot.reached_final {
                let now = &slot.rollout.observation().achieved_goal;
                slot.reached_final = self.spec.reward.is_success(now, slot.rollout.final_goal());
            }
            if let Mode::Test { subgoal: k } = mode
                && slot.rollout.subtask() == k
            {
                let now = slot.rollout.observation();
                self.demonstrator.decomposition().subgoal_into(
                    k,
                    &now.achieved_goal,
                    slot.rollout.final_goal(),
                    &now.observation,
                    &mut subgoal,
                )?;
                slot.hits += usize::from(self.spec.reward.is_success(&now.achieved_goal, &subgoal));
            }
        }
        Ok(active.len())
    }

    /// The behaviour policy's actions: the learner's own exploration (SAC's scaled std), then the explorer's.
    fn behaviour(
        &mut self,
        observations: &[f32],
        goals: &[f32],
        subtasks: &[usize],
        space: &ActionSpace,
    ) -> Result<Vec<f32>, TrainError> {
        let scales = subtasks.iter().map(|&k| self.explorer.std_scale(k)).collect::<Result<Vec<_>, _>>()?;
        let mut actions = self.learner.act(observations, goals, ActMode::Behaviour { std_scale: &scales })?;
        self.explorer.explore(&mut actions, space, subtasks, self.progress.env_steps, &mut self.rng)?;
        Ok(actions)
    }

    /// One cycle: its episodes in groups of `schedule.lockstep`, each group followed by its updates.
    pub(super) fn train_cycle(&mut self) -> Result<(), TrainError> {
        let width = self.train_envs.len();
        for group in 0..self.config.demonstrator.episodes_per_cycle / width {
            let plans: Vec<Plan> = (group * width..(group + 1) * width).map(|i| self.demonstrator.plan(i)).collect();
            self.train_group(&plans)?;
        }
        Ok(())
    }

    /// Starts the training episodes of `plans` in `envs`: from fresh seeds, each in the reset state or, for a share
    /// `demonstrations.starts`, in a state of the scripted solver's episode from that seed
    /// ([`Rollout::start_after`]), handed over at a subgoal drawn from those `demonstrations.starts_from` allows.
    /// At share 0 the draws are [`Trainer::start_slots`]'s, so runs without it are unchanged.
    fn start_training_slots(&mut self, envs: &mut [Box<dyn GoalEnv>], plans: &[Plan]) -> Result<Vec<Slot>, TrainError> {
        let share = if self.demonstrations.is_some() { self.config.demonstrations.starts } else { 0.0 };
        if share <= 0.0 {
            return Self::start_slots(envs, plans, &self.demonstrator, &mut self.rng, Recording::On);
        }
        let subgoals = self.demonstrator.decomposition().num_subgoals();
        let d = &self.config.demonstrations;
        let first = d.starts_from.first_subgoal(&self.progress.chained, d.front_success, subgoals);
        envs.iter_mut()
            .zip(plans)
            .map(|(env, &plan)| {
                let seed: u64 = self.rng.random();
                let replay = subgoals > 1 && self.rng.random_bool(share);
                // A seed the solver fails on starts from its reset state, as every episode without the share.
                let scripted = if replay {
                    let until = self.rng.random_range(first..subgoals);
                    self.task.scripted(seed).ok().map(|actions| (actions, until))
                } else {
                    None
                };
                let rollout = match scripted {
                    Some((actions, until)) => {
                        let (rollout, _) = Rollout::start_after(
                            env.as_mut(),
                            &self.demonstrator,
                            plan,
                            seed,
                            &actions,
                            until,
                            Recording::On,
                        )?;
                        let counts = &mut self.progress.accumulator.demonstration_starts_at;
                        counts.resize(subgoals, 0);
                        counts[until] += 1;
                        self.progress.accumulator.demonstration_starts += 1;
                        rollout
                    }
                    None => Rollout::start(env.as_mut(), &self.demonstrator, plan, seed, Recording::On)?,
                };
                Ok(Slot { rollout, hits: 0, reached_final: false })
            })
            .collect()
    }

    /// Runs one episode per plan side by side, stores them, and updates.
    fn train_group(&mut self, plans: &[Plan]) -> Result<(), TrainError> {
        let mut envs = std::mem::take(&mut self.train_envs);
        let started = self.start_training_slots(&mut envs, plans);
        self.train_envs = envs;
        let mut slots = started?;
        loop {
            let stepped = self.step_slots(&mut slots, Mode::Train)?;
            if stepped == 0 {
                break;
            }
            self.progress.env_steps += stepped as u64;
        }
        for (slot, plan) in slots.iter().zip(plans) {
            let demonstrated = matches!(plan, Plan::Demonstrated);
            self.progress.accumulator.training.record(demonstrated, slot.reached_final);
            for stored in slot.rollout.finish(&self.demonstrator)? {
                self.buffer.push(&stored)?;
            }
            if let Some(episode) = slot.rollout.episode() {
                self.learner.observe_episode(episode)?;
            }
        }
        self.progress.episodes += plans.len() as u64;
        if self.buffer.len() >= self.config.schedule.warmup_transitions {
            self.update(plans.len() * self.config.schedule.updates_per_episode)?;
        }
        Ok(())
    }

    /// `updates` learner updates on batches from the replay, timed.
    fn update(&mut self, updates: usize) -> Result<(), TrainError> {
        let clock = Instant::now();
        let demonstration_rows = self.demonstrations.as_ref().map_or(0, |d| d.rows);
        for _ in 0..updates {
            let own_rows = self.config.schedule.batch_size - demonstration_rows;
            self.buffer.sample_into(own_rows, &mut self.rng, &self.spec.reward, &mut self.batch)?;
            if let Some(d) = &self.demonstrations {
                d.buffer.sample_append(d.rows, &mut self.rng, &self.spec.reward, &mut self.batch)?;
            }
            let batch = TransitionBatch { demonstrations: demonstration_rows, ..(&self.batch).into() };
            let stats = self.learner.update(&batch).map_err(|e| self.diverged(e))?;
            let acc = &mut self.progress.accumulator;
            acc.critic_loss += f64::from(stats.critic_loss);
            acc.q_mean += f64::from(stats.q_mean);
            acc.updates += 1;
            if let Some(a) = stats.actor_loss {
                acc.actor_loss += f64::from(a);
                acc.actor_updates += 1;
            }
            acc.temperature = stats.temperature;
            if let (Some(loss), Some(accepted)) = (stats.cloning_loss, stats.cloning_accepted) {
                acc.cloning_loss += f64::from(loss);
                acc.cloning_accepted += f64::from(accepted);
                acc.cloning_updates += 1;
            }
            self.progress.updates += 1;
        }
        self.update_clock.seconds += clock.elapsed().as_secs_f64();
        self.update_clock.updates += updates as u64;
        Ok(())
    }
}
