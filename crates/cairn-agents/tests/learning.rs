//! Learning tests: small enough for CI, and they fail if a learner is broken.
//!
//! - DQN + HER on bit flipping with 10 bits reaches >= 90 % success; without relabelling it stays under 10 %.
//! - DDPG + HER and SAC + HER on the 2-D point reach reach >= 90 % success.

use burn::tensor::Device;
use cairn_agents::{ActMode, AgentShapes, Ddpg, DdpgConfig, Dqn, DqnConfig, Learner, LearnerConfig, Sac, SacConfig};
use cairn_env::envs::{BitFlip, PointReach};
use cairn_env::{Episode, GoalEnv};
use cairn_explore::{ExplorationConfig, Explorer, Strategy};
use cairn_her::{Batch, GoalStrategy, HerConfig, ReplayBuffer, Shapes};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How the learner's actions become behaviour.
enum Behaviour {
    /// DQN: epsilon-greedy over the learner's greedy action.
    Greedy(Explorer),
    /// DDPG: epsilon-Gaussian around the actor's action.
    Noise(Explorer),
    /// SAC: the policy's own samples.
    Policy,
}

struct Setup {
    episodes: usize,
    updates_per_episode: usize,
    batch: usize,
    her_k: u32,
}

fn shapes_of(env: &dyn GoalEnv) -> AgentShapes {
    let spec = env.spec();
    let action_dim = match spec.action_space {
        cairn_env::ActionSpace::Discrete { n } => n,
        cairn_env::ActionSpace::Box { .. } => spec.action_dim(),
    };
    AgentShapes { observation_dim: spec.observation_dim(), goal_dim: spec.goal_dim(), action_dim }
}

/// Runs one episode; returns it and whether the goal was reached at any step.
fn episode(
    env: &mut dyn GoalEnv,
    learner: &mut dyn Learner,
    behaviour: Option<&Behaviour>,
    seed: u64,
    steps: &mut u64,
    rng: &mut ChaCha8Rng,
) -> (Episode, bool) {
    let spec = env.spec().clone();
    let mut obs = env.reset(seed);
    let mut recorded = Episode::start_for(&spec, &obs);
    let mut success = false;
    for _ in 0..spec.max_episode_steps {
        let mode = match behaviour {
            Some(Behaviour::Policy) => ActMode::Behaviour { std_scale: &[1.0] },
            _ => ActMode::Deterministic,
        };
        let mut action = learner.act(&obs.observation, &obs.desired_goal, mode).unwrap();
        match behaviour {
            Some(Behaviour::Greedy(explorer)) => {
                let n = shapes_of(env).action_dim;
                action[0] = explorer.choose_discrete(action[0] as usize, n, 0, *steps, rng).unwrap() as f32;
            }
            Some(Behaviour::Noise(explorer)) => {
                explorer.perturb_continuous(&mut action, &spec.action_space, 0, rng).unwrap()
            }
            _ => {}
        }
        let step = env.step(&action).unwrap();
        *steps += 1;
        recorded.push(&action, 0, &step.observation).unwrap();
        recorded.terminated = step.terminated;
        success |= step.success;
        obs = step.observation;
        if step.terminated || step.truncated {
            break;
        }
    }
    (recorded, success)
}

/// Trains, then returns the deterministic policy's success rate over 100 fresh episodes.
fn train_and_test(env: &mut dyn GoalEnv, learner: &mut dyn Learner, behaviour: Behaviour, setup: &Setup) -> f64 {
    let spec = env.spec().clone();
    // k = 0 means no relabelling at all (the negative control).
    let strategy = if setup.her_k == 0 { GoalStrategy::None } else { GoalStrategy::Future };
    let her = HerConfig { capacity: 100_000, strategy, k: setup.her_k.max(1), terminal_on_success: true, n_step: 1 };
    let mut buffer = ReplayBuffer::new(Shapes::of_spec(&spec), her).unwrap();
    let mut batch = Batch::new();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut steps = 0;
    for e in 0..setup.episodes {
        let (recorded, _) = episode(env, learner, Some(&behaviour), e as u64, &mut steps, &mut rng);
        learner.observe(&recorded.observations, &recorded.desired_goals).unwrap();
        buffer.push(&recorded).unwrap();
        if buffer.len() >= setup.batch {
            for _ in 0..setup.updates_per_episode {
                buffer.sample_into(setup.batch, &mut rng, &spec.reward, &mut batch).unwrap();
                let stats = learner.update(&(&batch).into()).unwrap();
                assert!(stats.critic_loss.is_finite());
                assert!(stats.q_mean <= 1.0 && stats.q_mean >= -60.0, "Q outside the return range: {}", stats.q_mean);
            }
        }
    }
    let mut solved = 0;
    for e in 0..100 {
        let (_, success) = episode(env, learner, None, 1_000_000 + e, &mut steps, &mut rng);
        solved += usize::from(success);
    }
    solved as f64 / 100.0
}

fn device() -> Device {
    cairn_agents::single_threaded();
    cairn_agents::device_from_env().unwrap()
}

fn dqn_on_bit_flip(her_k: u32) -> f64 {
    let mut env = BitFlip::new(10).unwrap();
    let mut dqn = Dqn::new(shapes_of(&env), DqnConfig::default(), 1, &device()).unwrap();
    let explore = ExplorationConfig {
        strategy: Strategy::EpsilonGreedy,
        greedy_decay_steps: 3_000.0,
        ..ExplorationConfig::default()
    };
    let behaviour = Behaviour::Greedy(explore.init(1).unwrap());
    let setup = Setup { episodes: 800, updates_per_episode: 8, batch: 128, her_k };
    train_and_test(&mut env, &mut dqn, behaviour, &setup)
}

#[test]
fn dqn_with_her_solves_ten_bit_flipping() {
    let success = dqn_on_bit_flip(4);
    println!("DQN + HER, 10 bits: {success}");
    assert!(success >= 0.9, "DQN + HER reached only {success}");
}

#[test]
fn dqn_without_relabelling_fails_ten_bit_flipping() {
    let success = dqn_on_bit_flip(0);
    println!("DQN without HER, 10 bits: {success}");
    assert!(success < 0.1, "without relabelling DQN should not learn 10 bits, got {success}");
}

fn small() -> LearnerConfig {
    LearnerConfig { hidden: vec![64, 64], ..LearnerConfig::default() }
}

const REACH: Setup = Setup { episodes: 200, updates_per_episode: 10, batch: 128, her_k: 4 };

#[test]
fn ddpg_with_her_solves_point_reach() {
    let mut env = PointReach::new();
    let config = DdpgConfig { learner: small(), ..DdpgConfig::default() };
    let mut ddpg = Ddpg::new(shapes_of(&env), config, 2, &device()).unwrap();
    let behaviour = Behaviour::Noise(ExplorationConfig { sigma: 0.2, ..ExplorationConfig::default() }.init(1).unwrap());
    let success = train_and_test(&mut env, &mut ddpg, behaviour, &REACH);
    println!("DDPG + HER, point reach: {success}");
    assert!(success >= 0.9, "DDPG + HER reached only {success}");
}

#[test]
fn sac_with_her_solves_point_reach() {
    let mut env = PointReach::new();
    let config = SacConfig { learner: small(), ..SacConfig::default() };
    let mut sac = Sac::new(shapes_of(&env), config, 3, &device()).unwrap();
    let success = train_and_test(&mut env, &mut sac, Behaviour::Policy, &REACH);
    println!("SAC + HER, point reach: {success}");
    assert!(success >= 0.9, "SAC + HER reached only {success}");
}
