//! Episodes recorded from a task's scripted solver, clean or with noisy actions.

use cairn_demo::Task;
use cairn_env::{ActionSpace, GoalEnv, GoalObservation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::{DecomposeError, Episodes, RecordedEpisode};

/// How to record: how many successful episodes, from which reset seeds, with how much noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordOptions {
    /// Successful episodes wanted.
    pub episodes: usize,
    /// The first reset seed; episode i tries seeds `first_seed + i, ...` until enough succeed.
    pub first_seed: u64,
    /// Noise on the solver's actions: Gaussian with this standard deviation on continuous actions (clipped to the
    /// action space), and on discrete ones the chance of a uniformly random action instead. 0 is the solver's own.
    pub noise: f32,
    /// Seeds tried at most, a multiple of `episodes`, before giving up (noisy open-loop solvers fail often).
    pub attempts_per_episode: usize,
    /// Record the task's closed-loop expert ([`cairn_demo::ExpertEnv`]: the scripted solver deciding every action
    /// from the state it is in, so that it corrects the noise) instead of replaying its plan with noise added.
    /// The same episodes without noise.
    pub closed_loop: bool,
}

impl Default for RecordOptions {
    fn default() -> Self {
        Self { episodes: 3, first_seed: 1, noise: 0.0, attempts_per_episode: 50, closed_loop: false }
    }
}

fn noisy(action: &[f32], space: &ActionSpace, noise: f32, rng: &mut ChaCha8Rng) -> Vec<f32> {
    if noise <= 0.0 {
        return action.to_vec();
    }
    match space {
        ActionSpace::Box { low, high } => {
            // A positive, finite standard deviation: `Normal::new` cannot fail.
            let normal = Normal::new(0.0, noise).unwrap();
            action.iter().zip(low.iter().zip(high)).map(|(a, (l, h))| (a + normal.sample(rng)).clamp(*l, *h)).collect()
        }
        ActionSpace::Discrete { n } => {
            if rng.random::<f32>() < noise {
                vec![rng.random_range(0..*n) as f32]
            } else {
                action.to_vec()
            }
        }
    }
}

/// What acts in a recorded episode: given the episode's seed, the step and the observation, the env action (with
/// the action space's bounds), or `None` to give the episode up. A scripted solver's plan is one
/// ([`record`]); a trained policy another (`cairn record --run DIR`).
pub type Acting<'a> = dyn FnMut(u64, usize, &GoalObservation) -> Option<Vec<f32>> + 'a;

/// What acts inside the recorder: as [`Acting`], with the env to ask (a closed-loop expert asks it).
type ActingIn<'a, E> = dyn FnMut(&mut E, u64, usize, &GoalObservation) -> Option<Vec<f32>> + 'a;

/// Plays `act` (with noise on every action, which the next observation sees) in `env` from `seed`; the recorded
/// states, and whether it ended at its goal.
fn play<E: GoalEnv + ?Sized>(
    env: &mut E,
    seed: u64,
    act: &mut ActingIn<'_, E>,
    noise: f32,
    rng: &mut ChaCha8Rng,
) -> (RecordedEpisode, bool) {
    let space = env.spec().action_space.clone();
    let mut now = env.reset(seed);
    let mut episode = RecordedEpisode::default();
    let record = |o: &GoalObservation, e: &mut RecordedEpisode| {
        e.observations.push(o.observation.clone());
        e.achieved_goals.push(o.achieved_goal.clone());
        e.desired_goals.push(o.desired_goal.clone());
    };
    record(&now, &mut episode);
    let mut success = false;
    for t in 0..env.spec().max_episode_steps {
        let Some(action) = act(env, seed, t, &now) else { break };
        let applied = noisy(&action, &space, noise, rng);
        let Ok(step) = env.step(&applied) else { break };
        now = step.observation.clone();
        record(&now, &mut episode);
        episode.actions.push(applied);
        success = step.success;
        if step.terminated || step.truncated {
            break;
        }
    }
    (episode, success)
}

/// Successful episodes of `task`'s scripted solver.
///
/// # Errors
/// [`DecomposeError::NoSolver`] when the task has none; [`DecomposeError::TooFewSuccesses`] when fewer than
/// `options.episodes` succeed within the attempts.
pub fn record(task: &Task, options: &RecordOptions) -> Result<Episodes, DecomposeError> {
    if options.closed_loop {
        let Some(mut env) = task.make_expert_env() else {
            return Err(DecomposeError::NoExpert { task: task.name().into() });
        };
        return record_in(task, env.as_mut(), options, &mut |env, _, _, _| env.expert_action());
    }
    if !task.has_scripted() {
        return Err(DecomposeError::NoSolver { task: task.name().into() });
    }
    let mut plan: (u64, Vec<Vec<f32>>) = (u64::MAX, Vec::new());
    let mut scripted = |seed: u64, t: usize, _: &GoalObservation| {
        if plan.0 != seed || t == 0 {
            plan = (seed, task.scripted(seed).ok()?);
        }
        plan.1.get(t).cloned()
    };
    record_acting(task, options, &mut scripted)
}

/// Successful episodes of `task` acted by `act`, closed loop: a trained policy's (`cairn record --run DIR`), or
/// any controller's. Noise goes on every action, and the next observation sees it.
///
/// # Errors
/// [`DecomposeError::TooFewSuccesses`] when fewer than `options.episodes` succeed within the attempts.
pub fn record_acting(task: &Task, options: &RecordOptions, act: &mut Acting<'_>) -> Result<Episodes, DecomposeError> {
    let mut env = task.make_env();
    record_in(task, env.as_mut(), options, &mut |_, seed, t, now| act(seed, t, now))
}

/// Successful episodes of `task` in `env`, acted by `act` (which may ask the env: a closed-loop expert).
fn record_in<E: GoalEnv + ?Sized>(
    task: &Task,
    env: &mut E,
    options: &RecordOptions,
    act: &mut ActingIn<'_, E>,
) -> Result<Episodes, DecomposeError> {
    let mut episodes = Episodes::for_spec(env.spec());
    episodes.task = Some(task.name().into());
    let mut rng = ChaCha8Rng::seed_from_u64(options.first_seed ^ u64::from(options.noise.to_bits()));
    let attempts = options.episodes * options.attempts_per_episode.max(1);
    let mut tried = 0;
    for seed in options.first_seed.. {
        if episodes.episodes.len() == options.episodes || tried == attempts {
            break;
        }
        tried += 1;
        let (episode, success) = play(env, seed, act, options.noise, &mut rng);
        if success {
            episodes.episodes.push(episode);
        }
    }
    if episodes.episodes.len() < options.episodes {
        return Err(DecomposeError::TooFewSuccesses {
            task: task.name().into(),
            wanted: options.episodes,
            got: episodes.episodes.len(),
            tried,
        });
    }
    Ok(episodes)
}
