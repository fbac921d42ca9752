//! A reusable check of the [`GoalEnv`] contract, for this crate's envs, the other Cairn crates' and your own.
//!
//! ```
//! # #[cfg(feature = "test-envs")] {
//! use cairn_env::{conformance::check_env, envs::BitFlip};
//! check_env(|| BitFlip::new(6).unwrap(), 0..20, 1).unwrap();
//! # }
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::{ActionSpace, EnvError, GoalEnv, GoalObservation, RewardFunction};

/// Runs random episodes and checks every clause of the contract, returning the first violation found.
///
/// For each seed: two fresh envs reset with it give the same first observation and, under the same random actions,
/// the same episode; each step's reward equals the reward function on (achieved, desired) and `success` matches it;
/// the batched reward over the episode equals the single one; bad actions are errors that leave the observation
/// unchanged; truncation happens exactly at the time limit; stepping after the end is an error; a reset in the
/// middle of an episode gives the same observation as a fresh env's reset.
///
/// # Errors
/// [`EnvError::Contract`] describing the first violation.
pub fn check_env<E: GoalEnv>(
    make: impl Fn() -> E,
    seeds: std::ops::Range<u64>,
    action_seed: u64,
) -> Result<(), EnvError> {
    let fail = |msg: String| Err(EnvError::Contract(msg));
    let mut rng = ChaCha8Rng::seed_from_u64(action_seed);
    let mut env = make();
    let mut twin = make();
    let spec = env.spec().clone();
    if env.step(&spec.action_space.sample(&mut rng)).is_ok() {
        return fail("step before the first reset succeeded".into());
    }
    for seed in seeds {
        let first = env.reset(seed);
        if first != twin.reset(seed) {
            return fail(format!("seed {seed}: two resets with one seed differ"));
        }
        check_shapes(&spec, &first).map_err(|m| EnvError::Contract(format!("seed {seed}: {m}")))?;
        let mut achieved = Vec::new();
        let mut desired = Vec::new();
        let mut rewards = Vec::new();
        let mut ended = false;
        for t in 0..spec.max_episode_steps {
            check_bad_actions(&mut env, &spec.action_space)
                .map_err(|m| EnvError::Contract(format!("seed {seed} step {t}: {m}")))?;
            let action = spec.action_space.sample(&mut rng);
            let step = env.step(&action).map_err(|e| EnvError::Contract(format!("seed {seed} step {t}: {e}")))?;
            let twin_step = twin.step(&action).map_err(|e| EnvError::Contract(format!("twin step {t}: {e}")))?;
            if step != twin_step {
                return fail(format!("seed {seed} step {t}: one seed and one action sequence gave two episodes"));
            }
            let o = &step.observation;
            check_shapes(&spec, o).map_err(|m| EnvError::Contract(format!("seed {seed} step {t}: {m}")))?;
            let expected = spec.reward.reward(&o.achieved_goal, &o.desired_goal);
            if step.reward != expected || step.success != (expected == 0.0) {
                return fail(format!(
                    "seed {seed} step {t}: reward {} success {} but the reward function gives {expected}",
                    step.reward, step.success
                ));
            }
            if env.compute_reward(&o.achieved_goal, &o.desired_goal) != expected {
                return fail("compute_reward disagrees with the spec's reward".into());
            }
            if step.terminated && !spec.terminates_on_success {
                return fail(format!("seed {seed} step {t}: terminated, but the env never terminates"));
            }
            if step.terminated && !step.success {
                return fail(format!("seed {seed} step {t}: terminated without success"));
            }
            let at_limit = t + 1 == spec.max_episode_steps;
            if step.truncated != (at_limit && !step.terminated) {
                return fail(format!("seed {seed} step {t}: truncated = {} at the wrong time", step.truncated));
            }
            achieved.extend_from_slice(&o.achieved_goal);
            desired.extend_from_slice(&o.desired_goal);
            rewards.push(step.reward);
            if step.terminated || step.truncated {
                ended = true;
                break;
            }
        }
        if !ended {
            return fail(format!("seed {seed}: the episode did not end within {} steps", spec.max_episode_steps));
        }
        if env.step(&spec.action_space.sample(&mut rng)).is_ok() {
            return fail(format!("seed {seed}: stepping after the end of the episode succeeded"));
        }
        let mut batched = vec![0.0; rewards.len()];
        spec.reward.reward_batch(&achieved, &desired, spec.goal_dim(), &mut batched);
        if batched != rewards {
            return fail(format!("seed {seed}: the batched reward differs from the per-step reward"));
        }
        // A reset in the middle of an episode is as clean as a fresh env's.
        let mid = rng.random_range(0..spec.max_episode_steps);
        env.reset(seed.wrapping_add(1_000_003));
        for _ in 0..mid {
            if env.step(&spec.action_space.sample(&mut rng)).is_err() {
                break;
            }
        }
        let mut fresh = make();
        if env.reset(seed) != fresh.reset(seed) {
            return fail(format!("seed {seed}: reset after {mid} steps differs from a fresh env's reset"));
        }
        twin.reset(seed);
    }
    Ok(())
}

fn check_shapes(spec: &crate::EnvSpec, o: &GoalObservation) -> Result<(), String> {
    if o.observation.len() != spec.observation_dim() {
        return Err(format!("observation has {} entries, layout says {}", o.observation.len(), spec.observation_dim()));
    }
    if o.achieved_goal.len() != spec.goal_dim() || o.desired_goal.len() != spec.goal_dim() {
        return Err("a goal does not have the goal layout's width".into());
    }
    let all = o.observation.iter().chain(&o.achieved_goal).chain(&o.desired_goal);
    if all.clone().any(|v| !v.is_finite()) {
        return Err("non-finite value in an observation".into());
    }
    Ok(())
}

fn check_bad_actions<E: GoalEnv>(env: &mut E, space: &ActionSpace) -> Result<(), String> {
    let before = env.observe().map_err(|e| e.to_string())?;
    let dim = space.dim();
    let mut bad = vec![vec![0.0; dim + 1], vec![f32::NAN; dim], vec![f32::INFINITY; dim], vec![f32::NEG_INFINITY; dim]];
    if dim > 1 {
        bad.push(vec![0.0; dim - 1]);
    }
    if let ActionSpace::Discrete { n } = space {
        bad.push(vec![*n as f32]);
        bad.push(vec![0.5]);
    }
    for action in bad {
        match env.step(&action) {
            Ok(_) => return Err(format!("bad action {action:?} was accepted")),
            Err(EnvError::EpisodeOver { .. } | EnvError::NotReset) => {
                return Err(format!("bad action {action:?} gave an episode-state error"));
            }
            Err(_) => {}
        }
        if env.observe().map_err(|e| e.to_string())? != before {
            return Err(format!("bad action {action:?} changed the state"));
        }
    }
    for goal in [vec![0.0; before.desired_goal.len() + 1], vec![f32::NAN; before.desired_goal.len()]] {
        if env.set_desired_goal(&goal).is_ok() {
            return Err(format!("bad goal {goal:?} was accepted"));
        }
    }
    Ok(())
}
