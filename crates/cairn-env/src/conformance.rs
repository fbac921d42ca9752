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

use crate::{ActionSpace, EnvError, EnvSpec, GoalEnv, GoalObservation, RewardFunction, Step};

/// Runs random episodes and checks every clause of the contract, returning the first violation found.
///
/// Before the first reset, `step`, `set_desired_goal` and `observe` must fail. Then, for each seed:
///
/// 1. **The episode's own goal.** Two fresh envs reset with the seed give the same first observation and, under the
///    same random actions, the same episode; each step's reward equals the reward function on (achieved, desired)
///    and `success` matches it; the batched reward over the episode equals the single one; bad actions and bad goals
///    are errors that leave the observation unchanged; a step terminates only when it reaches the final goal sampled
///    by `reset`, and only with `spec.terminates_on_success`; truncation happens exactly at the time limit.
/// 2. **Handed-over goals.** The same seed again, with a goal set by `set_desired_goal` before every step, in turn:
///    the achieved goal the step is about to reach (the twin env takes the step first, so the step must be a
///    success), the current achieved goal, and the final goal again. `observe` must show the goal at once, the step
///    must show it and be rewarded against it, and the step must not terminate unless it reaches the final goal
///    sampled by `reset`: reaching a handed-over goal is a success, never an end. The twin, shown the same goal after
///    its step, must be in the same state: the desired goal does not change the dynamics.
/// 3. **After the end.** Stepping after the end of an episode (terminated or truncated) is an error. At the end of
///    the second episode, `set_desired_goal` succeeds, `observe` shows the new goal, and stepping stays an error.
/// 4. **Resets.** A reset in the middle of an episode, after a goal was handed over, gives the same observation as a
///    fresh env's reset.
///
/// # Errors
/// [`EnvError::Contract`] describing the first violation (seed, step and the clause broken).
pub fn check_env<E: GoalEnv>(
    make: impl Fn() -> E,
    seeds: std::ops::Range<u64>,
    action_seed: u64,
) -> Result<(), EnvError> {
    let mut rng = ChaCha8Rng::seed_from_u64(action_seed);
    let mut env = make();
    let mut twin = make();
    let spec = env.spec().clone();
    check_before_reset(&mut env, &spec, &mut rng).map_err(EnvError::Contract)?;
    for seed in seeds {
        let at_seed = |m: String| EnvError::Contract(format!("seed {seed}: {m}"));
        let first = own_goal_episode(&mut env, &mut twin, &spec, seed, &mut rng).map_err(at_seed)?;
        handed_over_goal_episode(&mut env, &mut twin, &spec, seed, &first, &mut rng).map_err(at_seed)?;
        clean_reset(&mut env, &make, &spec, seed, &mut rng).map_err(at_seed)?;
    }
    Ok(())
}

/// Every call that needs an episode fails before the first reset.
fn check_before_reset<E: GoalEnv>(env: &mut E, spec: &EnvSpec, rng: &mut ChaCha8Rng) -> Result<(), String> {
    if env.step(&spec.action_space.sample(rng)).is_ok() {
        return Err("step before the first reset succeeded".into());
    }
    if env.set_desired_goal(&vec![0.0; spec.goal_dim()]).is_ok() {
        return Err("set_desired_goal before the first reset succeeded".into());
    }
    if env.observe().is_ok() {
        return Err("observe before the first reset succeeded".into());
    }
    Ok(())
}

/// Phase 1: random actions towards the goal `reset` sampled. Returns the first observation.
fn own_goal_episode<E: GoalEnv>(
    env: &mut E,
    twin: &mut E,
    spec: &EnvSpec,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> Result<GoalObservation, String> {
    let first = env.reset(seed);
    if first != twin.reset(seed) {
        return Err("two resets with one seed differ".into());
    }
    check_shapes(spec, &first)?;
    let final_goal = &first.desired_goal;
    let mut achieved = Vec::new();
    let mut desired = Vec::new();
    let mut rewards = Vec::new();
    let mut ended = false;
    for t in 0..spec.max_episode_steps {
        let at = |m: String| format!("step {t}: {m}");
        check_bad_actions(env, &spec.action_space).map_err(at)?;
        let action = spec.action_space.sample(rng);
        let step = env.step(&action).map_err(|e| at(e.to_string()))?;
        let twin_step = twin.step(&action).map_err(|e| at(format!("twin: {e}")))?;
        if step != twin_step {
            return Err(at("one seed and one action sequence gave two episodes".into()));
        }
        let o = &step.observation;
        check_step(env, spec, &step, &o.desired_goal, final_goal, t, false).map_err(at)?;
        achieved.extend_from_slice(&o.achieved_goal);
        desired.extend_from_slice(&o.desired_goal);
        rewards.push(step.reward);
        if step.terminated || step.truncated {
            ended = true;
            break;
        }
    }
    if !ended {
        return Err(format!("the episode did not end within {} steps", spec.max_episode_steps));
    }
    let mut batched = vec![0.0; rewards.len()];
    spec.reward.reward_batch(&achieved, &desired, spec.goal_dim(), &mut batched);
    if batched != rewards {
        return Err("the batched reward differs from the per-step reward".into());
    }
    if env.step(&spec.action_space.sample(rng)).is_ok() {
        return Err("stepping after the end of the episode succeeded".into());
    }
    Ok(first)
}

/// Phase 2: the same seed, with a goal handed over before every step.
fn handed_over_goal_episode<E: GoalEnv>(
    env: &mut E,
    twin: &mut E,
    spec: &EnvSpec,
    seed: u64,
    first: &GoalObservation,
    rng: &mut ChaCha8Rng,
) -> Result<(), String> {
    if env.reset(seed) != *first || twin.reset(seed) != *first {
        return Err("a reset after goals were set by set_desired_goal differs from the first reset with this seed \
                    (reset must sample the final goal again)"
            .into());
    }
    let final_goal = &first.desired_goal;
    let mut ended = false;
    for t in 0..spec.max_episode_steps {
        let at = |m: String| format!("handed-over goals, step {t}: {m}");
        let action = spec.action_space.sample(rng);
        let before = env.observe().map_err(|e| at(format!("observe failed: {e}")))?;
        // The twin takes the step first, showing the previous goal: its outcome is what the env's step will reach.
        let twin_step = twin.step(&action).map_err(|e| at(format!("twin: {e}")))?;
        let goal = match t % 3 {
            0 => twin_step.observation.achieved_goal.clone(),
            1 => before.achieved_goal.clone(),
            _ => final_goal.clone(),
        };
        set_and_observe(env, &goal, &before).map_err(at)?;
        let step = env.step(&action).map_err(|e| at(format!("step after set_desired_goal failed: {e}")))?;
        if step.observation.desired_goal != goal {
            return Err(at(format!(
                "set_desired_goal was ignored by step: it shows the desired goal {:?}, not the goal set {goal:?}",
                step.observation.desired_goal
            )));
        }
        check_step(env, spec, &step, &goal, final_goal, t, true).map_err(at)?;
        twin.set_desired_goal(&goal).map_err(|e| {
            let when = if twin_step.terminated || twin_step.truncated { " after the episode's last step" } else { "" };
            at(format!("twin: set_desired_goal{when} failed ({e}); set_desired_goal must work until the next reset"))
        })?;
        let twin_now = twin.observe().map_err(|e| at(format!("twin: observe failed: {e}")))?;
        if twin_now != step.observation
            || (twin_step.terminated, twin_step.truncated) != (step.terminated, step.truncated)
        {
            return Err(at("one action sequence gave two episodes under two desired goals: the desired goal must \
                           not change the dynamics or the end of an episode"
                .into()));
        }
        if step.terminated || step.truncated {
            ended = true;
            break;
        }
    }
    if !ended {
        return Err(format!("the episode with handed-over goals did not end within {} steps", spec.max_episode_steps));
    }
    check_after_end(env, spec, &[final_goal, &first.achieved_goal], rng)
}

/// Phase 4: a reset in the middle of an episode, after a goal was handed over, is as clean as a fresh env's.
fn clean_reset<E: GoalEnv>(
    env: &mut E,
    make: &impl Fn() -> E,
    spec: &EnvSpec,
    seed: u64,
    rng: &mut ChaCha8Rng,
) -> Result<(), String> {
    let mid = rng.random_range(0..spec.max_episode_steps);
    env.reset(seed.wrapping_add(1_000_003));
    for _ in 0..mid {
        if env.step(&spec.action_space.sample(rng)).is_err() {
            break;
        }
    }
    let now = env.observe().map_err(|e| format!("observe failed: {e}"))?;
    env.set_desired_goal(&now.achieved_goal).map_err(|e| format!("set_desired_goal failed: {e}"))?;
    let mut fresh = make();
    if env.reset(seed) != fresh.reset(seed) {
        return Err(format!(
            "reset after {mid} steps and a set_desired_goal differs from a fresh env's reset (reset must sample the \
             final goal again)"
        ));
    }
    Ok(())
}

/// The checks of one step: shapes, reward and success against `goal` (the goal shown, or the one handed over), the
/// termination clause against `final_goal` (sampled by reset) and the time limit.
fn check_step<E: GoalEnv>(
    env: &E,
    spec: &EnvSpec,
    step: &Step,
    goal: &[f32],
    final_goal: &[f32],
    t: usize,
    handed_over: bool,
) -> Result<(), String> {
    let o = &step.observation;
    check_shapes(spec, o)?;
    let against = if handed_over { " against the goal set by set_desired_goal" } else { "" };
    let expected = spec.reward.reward(&o.achieved_goal, goal);
    if step.reward != expected || step.success != (expected == 0.0) {
        return Err(format!(
            "reward {} success {} but the reward function{against} gives {expected}",
            step.reward, step.success
        ));
    }
    if env.compute_reward(&o.achieved_goal, goal) != expected {
        return Err("compute_reward disagrees with the spec's reward".into());
    }
    if step.terminated {
        if !spec.terminates_on_success {
            return Err(
                "terminated, but the spec says the env never terminates (terminates_on_success is false)".into()
            );
        }
        if !spec.reward.is_success(&o.achieved_goal, final_goal) {
            return Err(if handed_over && step.success {
                "terminated on reaching a goal set by set_desired_goal: only the final goal sampled by reset may end \
                 an episode, a handed-over goal reached is only a success"
                    .into()
            } else {
                "terminated without reaching the final goal sampled by reset".into()
            });
        }
    }
    let at_limit = t + 1 == spec.max_episode_steps;
    if step.truncated != (at_limit && !step.terminated) {
        return Err(format!("truncated = {} at the wrong time", step.truncated));
    }
    Ok(())
}

/// Phase 3: after the end, stepping fails; handing goals over works until the next reset.
fn check_after_end<E: GoalEnv>(
    env: &mut E,
    spec: &EnvSpec,
    goals: &[&[f32]],
    rng: &mut ChaCha8Rng,
) -> Result<(), String> {
    if env.step(&spec.action_space.sample(rng)).is_ok() {
        return Err("stepping after the end of the episode succeeded".into());
    }
    for goal in goals {
        let before = env.observe().map_err(|e| format!("observe after the end of the episode failed: {e}"))?;
        set_and_observe(env, goal, &before).map_err(|m| {
            format!("after the end of the episode (set_desired_goal must work until the next reset): {m}")
        })?;
    }
    if env.step(&spec.action_space.sample(rng)).is_ok() {
        return Err("stepping after a set_desired_goal at the end of the episode succeeded (setting a goal must not \
                    restart the episode)"
            .into());
    }
    Ok(())
}

/// Sets `goal` and checks that `observe` shows it at once and nothing else changed.
fn set_and_observe<E: GoalEnv>(env: &mut E, goal: &[f32], before: &GoalObservation) -> Result<(), String> {
    env.set_desired_goal(goal).map_err(|e| format!("set_desired_goal({goal:?}) failed: {e}"))?;
    let after = env.observe().map_err(|e| format!("observe after set_desired_goal failed: {e}"))?;
    if after.desired_goal != goal {
        return Err(format!(
            "set_desired_goal was ignored: observe shows the desired goal {:?}, not the goal set {goal:?}",
            after.desired_goal
        ));
    }
    if after.observation != before.observation || after.achieved_goal != before.achieved_goal {
        return Err("set_desired_goal changed the observation or the achieved goal".into());
    }
    Ok(())
}

fn check_shapes(spec: &EnvSpec, o: &GoalObservation) -> Result<(), String> {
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
            Err(EnvError::EpisodeOver { .. } | EnvError::NotReset { .. }) => {
                return Err(format!("bad action {action:?} gave an episode-state error"));
            }
            Err(_) => {}
        }
        if env.observe().map_err(|e| e.to_string())? != before {
            return Err(format!("bad action {action:?} changed the state"));
        }
    }
    let goal_dim = before.desired_goal.len();
    for goal in [vec![0.0; goal_dim + 1], vec![f32::NAN; goal_dim], vec![f32::INFINITY; goal_dim]] {
        if env.set_desired_goal(&goal).is_ok() {
            return Err(format!("bad goal {goal:?} was accepted"));
        }
        if env.observe().map_err(|e| e.to_string())? != before {
            return Err(format!("bad goal {goal:?} changed the state"));
        }
    }
    Ok(())
}
