//! N envs of one task stepped together, their observations in flat row-major arrays: what the Python vector env
//! steps with the interpreter's lock released.

use cairn_demo::Task;
use cairn_env::{EnvError, EnvSpec, GoalObservation, Step};

use crate::{BindingError, EnvHandle, MAX_ENVS};

/// The observations of every env, `num_envs` rows each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observations {
    /// `num_envs x observation_dim`.
    pub observation: Vec<f32>,
    /// `num_envs x goal_dim`.
    pub achieved_goal: Vec<f32>,
    /// `num_envs x goal_dim`.
    pub desired_goal: Vec<f32>,
}

impl Observations {
    fn with_capacity(rows: usize, spec: &EnvSpec) -> Self {
        Self {
            observation: Vec::with_capacity(rows * spec.observation_dim()),
            achieved_goal: Vec::with_capacity(rows * spec.goal_dim()),
            desired_goal: Vec::with_capacity(rows * spec.goal_dim()),
        }
    }

    fn push(&mut self, row: &GoalObservation) {
        self.observation.extend_from_slice(&row.observation);
        self.achieved_goal.extend_from_slice(&row.achieved_goal);
        self.desired_goal.extend_from_slice(&row.desired_goal);
    }
}

/// One step of every env.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VecStep {
    /// The observations after the step (of an episode that ended: its last state).
    pub observations: Observations,
    /// The sparse rewards, one per env.
    pub reward: Vec<f32>,
    /// Which episodes reached their final goal in an env that ends on success.
    pub terminated: Vec<bool>,
    /// Which episodes hit the time limit.
    pub truncated: Vec<bool>,
    /// Which envs' achieved goal meets their desired goal (`info["is_success"]`).
    pub success: Vec<bool>,
}

/// Where one env of the vector stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Status {
    NotReset,
    Running,
    Over,
}

/// `num_envs` envs of one task. A step checks every action and every env before it steps any, so a refused step
/// changes nothing; the caller resets the envs whose episodes ended (autoreset is the Python layer's, which knows
/// Gymnasium's modes). With more than one thread ([`VecEnv::with_threads`]) a step splits the envs into that many
/// contiguous groups and steps each group on its own thread; every env's episode is its own, so the results are
/// the same as on one thread.
pub struct VecEnv {
    envs: Vec<EnvHandle>,
    status: Vec<Status>,
    spec: EnvSpec,
    threads: usize,
}

impl std::fmt::Debug for VecEnv {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VecEnv").field("task", &self.spec.name).field("num_envs", &self.envs.len()).finish()
    }
}

impl VecEnv {
    /// `num_envs` fresh envs of `task`.
    ///
    /// # Errors
    /// [`BindingError::NumEnvs`] outside 1 to [`MAX_ENVS`]; [`BindingError::Decomposition`] when the task's
    /// decomposition does not fit its env.
    pub fn new(task: &Task, num_envs: usize) -> Result<Self, BindingError> {
        if !(1..=MAX_ENVS).contains(&num_envs) {
            return Err(BindingError::NumEnvs { got: num_envs });
        }
        let envs = (0..num_envs).map(|_| EnvHandle::new(task)).collect::<Result<Vec<_>, _>>()?;
        let spec = envs[0].spec().clone();
        Ok(Self { status: vec![Status::NotReset; num_envs], envs, spec, threads: 1 })
    }

    /// The same envs stepped on `threads` threads (at most one per env is used).
    ///
    /// # Errors
    /// [`BindingError::Threads`] outside 1 to [`MAX_THREADS`](crate::MAX_THREADS).
    pub fn with_threads(mut self, threads: usize) -> Result<Self, BindingError> {
        if !(1..=crate::MAX_THREADS).contains(&threads) {
            return Err(BindingError::Threads { got: threads });
        }
        self.threads = threads;
        Ok(self)
    }

    /// The threads a step uses.
    #[must_use]
    pub fn threads(&self) -> usize {
        self.threads.min(self.envs.len())
    }

    /// Entries of one env's action.
    #[must_use]
    pub fn action_dim(&self) -> usize {
        self.spec.action_dim()
    }

    /// The number of envs.
    #[must_use]
    pub fn num_envs(&self) -> usize {
        self.envs.len()
    }

    /// The spec every env shares.
    #[must_use]
    pub fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    /// Env `index`, to read (its decomposition, its final goal, a picture).
    ///
    /// # Errors
    /// [`BindingError::EnvIndex`] out of range.
    pub fn env(&self, index: usize) -> Result<&EnvHandle, BindingError> {
        self.envs.get(index).ok_or(BindingError::EnvIndex { index, count: self.envs.len() })
    }

    /// Resets env `indices[i]` with `seeds[i]`, and returns every env's current observation (an env never reset
    /// yet shows zeros).
    ///
    /// # Errors
    /// [`BindingError::Size`] when the two lists differ in length, [`BindingError::EnvIndex`] for an index out of
    /// range (nothing is reset then).
    pub fn reset(&mut self, indices: &[usize], seeds: &[u64]) -> Result<Observations, BindingError> {
        if seeds.len() != indices.len() {
            return Err(BindingError::Size { what: "seeds", expected: indices.len(), got: seeds.len() });
        }
        if let Some(&index) = indices.iter().find(|&&i| i >= self.envs.len()) {
            return Err(BindingError::EnvIndex { index, count: self.envs.len() });
        }
        for (&index, &seed) in indices.iter().zip(seeds) {
            self.envs[index].reset(seed);
            self.status[index] = Status::Running;
        }
        Ok(self.observe())
    }

    /// Every env's current observation (zeros for an env never reset).
    #[must_use]
    pub fn observe(&self) -> Observations {
        let mut all = Observations::with_capacity(self.envs.len(), &self.spec);
        for env in &self.envs {
            all.push(&env.observe().unwrap_or_else(|_| self.blank()));
        }
        all
    }

    /// What an env never reset shows: zeros.
    fn blank(&self) -> GoalObservation {
        GoalObservation {
            observation: vec![0.0; self.spec.observation_dim()],
            achieved_goal: vec![0.0; self.spec.goal_dim()],
            desired_goal: vec![0.0; self.spec.goal_dim()],
        }
    }

    /// Steps every env with its row of `actions` (`num_envs x action_dim`, row-major).
    ///
    /// # Errors
    /// As [`VecEnv::step_some`].
    pub fn step(&mut self, actions: &[f32]) -> Result<VecStep, BindingError> {
        let all = vec![true; self.envs.len()];
        self.step_some(actions, &all)
    }

    /// Steps the envs where `active` is true with their rows of `actions` (`num_envs x action_dim`); the others
    /// keep their state and show it, with reward 0 and no end (Gymnasium's next-step autoreset resets them instead
    /// of stepping them).
    ///
    /// # Errors
    /// Nothing is stepped when: `actions` or `active` has the wrong length ([`BindingError::Size`]); an active
    /// env's action is refused by the action space, or the env was never reset or its episode ended
    /// ([`BindingError::Env`] naming the env).
    pub fn step_some(&mut self, actions: &[f32], active: &[bool]) -> Result<VecStep, BindingError> {
        let action_dim = self.spec.action_dim();
        let expected = self.envs.len() * action_dim;
        if actions.len() != expected {
            return Err(BindingError::Size { what: "actions", expected, got: actions.len() });
        }
        if active.len() != self.envs.len() {
            return Err(BindingError::Size { what: "active", expected: self.envs.len(), got: active.len() });
        }
        for (index, (action, status)) in actions.chunks_exact(action_dim).zip(&self.status).enumerate() {
            if !active[index] {
                continue;
            }
            let refused = match status {
                Status::NotReset => Some(EnvError::NotReset { call: "step" }),
                Status::Over => Some(EnvError::EpisodeOver { steps: self.spec.max_episode_steps }),
                Status::Running => self.spec.action_space.validate(action).err(),
            };
            if let Some(source) = refused {
                return Err(BindingError::env(Some(index), source));
            }
        }
        let n = self.envs.len();
        let mut out = VecStep {
            observations: Observations::with_capacity(n, &self.spec),
            reward: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            success: Vec::with_capacity(n),
        };
        let steps = self.step_envs(actions, active);
        for (index, step) in steps.into_iter().enumerate() {
            let Some(step) = step else {
                let here = self.envs[index].observe().unwrap_or_else(|_| self.blank());
                out.observations.push(&here);
                out.reward.push(0.0);
                out.terminated.push(false);
                out.truncated.push(false);
                out.success.push(false);
                continue;
            };
            let step = step.map_err(|e| match e {
                BindingError::Env { source, .. } => BindingError::env(Some(index), source),
                other => other,
            })?;
            if step.terminated || step.truncated {
                self.status[index] = Status::Over;
            }
            out.observations.push(&step.observation);
            out.reward.push(step.reward);
            out.terminated.push(step.terminated);
            out.truncated.push(step.truncated);
            out.success.push(step.success);
        }
        Ok(out)
    }

    /// Steps the active envs with their rows of `actions`, on [`VecEnv::threads`] threads; `None` for an inactive
    /// env. The actions were checked.
    fn step_envs(&mut self, actions: &[f32], active: &[bool]) -> Vec<Option<Result<Step, BindingError>>> {
        let action_dim = self.spec.action_dim();
        let step_group = |envs: &mut [EnvHandle], actions: &[f32], active: &[bool]| {
            envs.iter_mut()
                .zip(actions.chunks_exact(action_dim))
                .zip(active)
                .map(|((env, action), &on)| on.then(|| env.step(action)))
                .collect::<Vec<_>>()
        };
        let threads = self.threads();
        if threads <= 1 {
            return step_group(&mut self.envs, actions, active);
        }
        let group = self.envs.len().div_ceil(threads);
        std::thread::scope(|scope| {
            let running: Vec<_> = self
                .envs
                .chunks_mut(group)
                .zip(actions.chunks(group * action_dim))
                .zip(active.chunks(group))
                .map(|((envs, actions), active)| scope.spawn(move || step_group(envs, actions, active)))
                .collect();
            running
                .into_iter()
                .flat_map(|thread| thread.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
                .collect()
        })
    }

    /// The reward of every pair of goals (see [`EnvHandle::compute_rewards`]).
    ///
    /// # Errors
    /// As [`EnvHandle::compute_rewards`].
    pub fn compute_rewards(&self, achieved: &[f32], desired: &[f32]) -> Result<Vec<f32>, BindingError> {
        self.envs[0].compute_rewards(achieved, desired)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vector_env_steps_as_its_envs_would_one_by_one() {
        let task = cairn_tasks::find("point-reach").unwrap();
        let mut vector = VecEnv::new(&task, 3).unwrap();
        let mut singles: Vec<EnvHandle> = (0..3).map(|_| EnvHandle::new(&task).unwrap()).collect();
        let seeds = [5, 6, 7];
        let start = vector.reset(&[0, 1, 2], &seeds).unwrap();
        for (single, &seed) in singles.iter_mut().zip(&seeds) {
            single.reset(seed);
        }
        assert_eq!(start.desired_goal.len(), 6);
        for t in 0..10 {
            let actions: Vec<f32> = (0..6).map(|i| ((t * 6 + i) as f32 * 0.37).sin()).collect();
            let step = vector.step(&actions).unwrap();
            let width = vector.spec().observation_dim();
            for (i, single) in singles.iter_mut().enumerate() {
                let one = single.step(&actions[i * 2..i * 2 + 2]).unwrap();
                let row = &step.observations.observation[i * width..(i + 1) * width];
                assert_eq!(row, one.observation.observation.as_slice());
                assert_eq!(step.reward[i], one.reward);
                assert_eq!(step.truncated[i], one.truncated);
            }
        }
    }

    /// Seven ChestPush envs on three threads (groups of 3, 3 and 1), some inactive, step as on one thread.
    #[test]
    fn threads_step_the_envs_as_one_thread_does() {
        let task = cairn_tasks::find("chest-push").unwrap();
        let mut one = VecEnv::new(&task, 7).unwrap();
        let mut three = VecEnv::new(&task, 7).unwrap().with_threads(3).unwrap();
        assert_eq!((one.threads(), three.threads()), (1, 3));
        let seeds: Vec<u64> = (20..27).collect();
        let indices: Vec<usize> = (0..7).collect();
        assert_eq!(one.reset(&indices, &seeds).unwrap(), three.reset(&indices, &seeds).unwrap());
        let width = one.spec().action_dim();
        for t in 0..12 {
            let actions: Vec<f32> = (0..7 * width).map(|i| ((t * 31 + i) as f32 * 0.73).sin()).collect();
            let active: Vec<bool> = (0..7).map(|i| (i + t) % 4 != 0).collect();
            assert_eq!(one.step_some(&actions, &active).unwrap(), three.step_some(&actions, &active).unwrap(), "{t}");
        }
        // More threads than envs use one per env; none, or too many, is refused.
        assert_eq!(VecEnv::new(&task, 2).unwrap().with_threads(8).unwrap().threads(), 2);
        assert!(matches!(VecEnv::new(&task, 2).unwrap().with_threads(0), Err(BindingError::Threads { got: 0 })));
        let err = VecEnv::new(&task, 2).unwrap().with_threads(1000).err().unwrap().to_string();
        assert_eq!(err, "a vector env steps on 1 to 256 threads, not 1000");
    }

    #[test]
    fn inactive_envs_keep_their_state() {
        let task = cairn_tasks::find("point-reach").unwrap();
        let mut vector = VecEnv::new(&task, 2).unwrap();
        let start = vector.reset(&[0, 1], &[1, 2]).unwrap();
        // env 1's action is not looked at: not even a NaN is refused.
        let step = vector.step_some(&[0.5, 0.5, f32::NAN, 0.0], &[true, false]).unwrap();
        let width = vector.spec().observation_dim();
        assert_eq!(step.observations.observation[width..], start.observation[width..]);
        assert_ne!(step.observations.observation[..width], start.observation[..width]);
        assert_eq!((step.reward[1], step.terminated[1], step.truncated[1]), (0.0, false, false));
        assert!(vector.step_some(&[0.0; 4], &[true]).is_err());
    }

    #[test]
    fn a_refused_step_steps_no_env() {
        let task = cairn_tasks::find("point-reach").unwrap();
        let mut vector = VecEnv::new(&task, 2).unwrap();
        let err = vector.step(&[0.0; 4]).unwrap_err().to_string();
        assert_eq!(err, "env 0: step called before the first reset");
        let before = vector.reset(&[0, 1], &[1, 2]).unwrap();
        let err = vector.step(&[0.1, 0.1, f32::NAN, 0.0]).unwrap_err().to_string();
        assert!(err.starts_with("env 1: "), "{err}");
        assert_eq!(vector.observe(), before, "env 0 was not stepped either");
        assert_eq!(vector.step(&[0.0; 3]).unwrap_err().to_string(), "actions has 3 entries, expected 4");
        assert!(vector.reset(&[2], &[0]).is_err());
        assert!(vector.reset(&[0], &[]).is_err());
        assert!(matches!(VecEnv::new(&task, 0), Err(BindingError::NumEnvs { got: 0 })));
    }

    #[test]
    fn an_ended_episode_is_refused_until_it_is_reset() {
        let task = cairn_tasks::find("bit-flip-10").unwrap();
        let mut vector = VecEnv::new(&task, 2).unwrap();
        vector.reset(&[0, 1], &[3, 4]).unwrap();
        let steps = vector.spec().max_episode_steps;
        let mut ended = [false; 2];
        for _ in 0..steps {
            if ended.iter().any(|&e| e) {
                break;
            }
            let step = vector.step(&[0.0, 0.0]).unwrap();
            for (i, ended) in ended.iter_mut().enumerate() {
                *ended = step.terminated[i] || step.truncated[i];
            }
        }
        let over = ended.iter().position(|&e| e).unwrap();
        let err = vector.step(&[0.0, 0.0]).unwrap_err().to_string();
        assert!(err.starts_with(&format!("env {over}: ")), "{err}");
        vector.reset(&[0, 1], &[5, 6]).unwrap();
        vector.step(&[1.0, 1.0]).unwrap();
    }
}
