//! The fused update (`ddpg.fused`, `sac.fused`) against the graph's: the same learner, seed and batches give the
//! same losses and the same policy to float rounding, in every setting, cloning rows and their Q-filter included;
//! and a fused learner's checkpoint resumes it exactly.

use burn::tensor::Device;
use cairn_agents::{
    ActMode, ActorValue, AgentShapes, Ddpg, DdpgConfig, Learner, Sac, SacConfig, TransitionBatch, UpdateStats,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SHAPES: AgentShapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
const ROWS: usize = 24;

/// Random transitions: some terminal, some of three return steps.
struct Data {
    values: [Vec<f32>; 6],
    dones: Vec<bool>,
    steps: Vec<u32>,
}

impl Data {
    fn new(rng: &mut ChaCha8Rng) -> Self {
        let mut v = |n: usize, low: f32, high: f32| (0..n).map(|_| rng.random_range(low..high)).collect::<Vec<f32>>();
        let values = [
            v(ROWS * SHAPES.observation_dim, -2.0, 2.0),
            v(ROWS * SHAPES.goal_dim, -1.0, 1.0),
            v(ROWS * SHAPES.action_dim, -1.0, 1.0),
            (0..ROWS).map(|i| if i % 3 == 0 { 0.0 } else { -1.0 }).collect(),
            v(ROWS * SHAPES.observation_dim, -2.0, 2.0),
            v(ROWS * SHAPES.goal_dim, -1.0, 1.0),
        ];
        let dones = (0..ROWS).map(|i| i % 7 == 3).collect();
        let steps = (0..ROWS).map(|i| 1 + (i % 3) as u32).collect();
        Self { values, dones, steps }
    }

    fn batch(&self, demonstrations: usize) -> TransitionBatch<'_> {
        TransitionBatch {
            len: ROWS,
            observations: &self.values[0],
            goals: &self.values[1],
            actions: &self.values[2],
            rewards: &self.values[3],
            next_observations: &self.values[4],
            next_goals: &self.values[5],
            dones: &self.dones,
            demonstrations,
            return_steps: &self.steps,
        }
    }
}

/// A learner's table, DDPG's or SAC's.
#[derive(Clone)]
enum Config {
    Ddpg(DdpgConfig),
    Sac(SacConfig),
}

fn learner(config: &Config, fused: bool) -> Box<dyn Learner> {
    let mut learner: Box<dyn Learner> = match config {
        Config::Ddpg(c) => Box::new(Ddpg::new(SHAPES, DdpgConfig { fused, ..c.clone() }, 17, &Device::flex()).unwrap()),
        Config::Sac(c) => Box::new(Sac::new(SHAPES, SacConfig { fused, ..c.clone() }, 17, &Device::flex()).unwrap()),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let data = Data::new(&mut rng);
    learner.observe(&data.values[0], &data.values[1]).unwrap();
    learner
}

fn small(config: DdpgConfig) -> Config {
    let mut config = config;
    config.learner.hidden = vec![32, 24];
    Config::Ddpg(config)
}

fn small_sac(config: SacConfig) -> Config {
    let mut config = config;
    config.learner.hidden = vec![32, 24];
    Config::Sac(config)
}

fn close(a: f32, b: f32, what: &str) {
    assert!((a - b).abs() <= 2e-4 * (1.0 + b.abs()), "{what}: {a} (fused) against {b} (graph)");
}

fn same_stats(fused: &UpdateStats, graph: &UpdateStats, update: usize) {
    close(fused.critic_loss, graph.critic_loss, &format!("critic loss at update {update}"));
    close(fused.q_mean, graph.q_mean, &format!("mean Q at update {update}"));
    assert_eq!(fused.actor_loss.is_some(), graph.actor_loss.is_some(), "actor stepped at update {update}");
    if let (Some(f), Some(g)) = (fused.actor_loss, graph.actor_loss) {
        close(f, g, &format!("actor loss at update {update}"));
    }
    assert_eq!(fused.cloning_loss.is_some(), graph.cloning_loss.is_some());
    if let (Some(f), Some(g)) = (fused.cloning_loss, graph.cloning_loss) {
        close(f, g, &format!("cloning loss at update {update}"));
    }
    assert_eq!(fused.cloning_accepted, graph.cloning_accepted, "the Q-filter's share at update {update}");
    assert_eq!(fused.temperature_loss.is_some(), graph.temperature_loss.is_some());
    if let (Some(f), Some(g)) = (fused.temperature_loss, graph.temperature_loss) {
        close(f, g, &format!("temperature loss at update {update}"));
    }
    if let (Some(f), Some(g)) = (fused.temperature, graph.temperature) {
        close(f, g, &format!("temperature at update {update}"));
    }
}

fn same_policy(fused: &mut dyn Learner, graph: &mut dyn Learner, probe: &Data) {
    let a = fused.act(&probe.values[0], &probe.values[1], ActMode::Deterministic).unwrap();
    let b = graph.act(&probe.values[0], &probe.values[1], ActMode::Deterministic).unwrap();
    for (x, y) in a.iter().zip(&b) {
        close(*x, *y, "action");
    }
}

/// Runs `updates` updates on both sides, comparing as it goes; returns the two learners.
fn side_by_side(config: &Config, updates: usize, demonstrations: usize) -> (Box<dyn Learner>, Box<dyn Learner>) {
    let (mut fused, mut graph) = (learner(config, true), learner(config, false));
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let probe = Data::new(&mut rng);
    for u in 0..updates {
        let data = Data::new(&mut rng);
        let f = fused.update(&data.batch(demonstrations)).unwrap();
        let g = graph.update(&data.batch(demonstrations)).unwrap();
        same_stats(&f, &g, u);
    }
    same_policy(fused.as_mut(), graph.as_mut(), &probe);
    assert_eq!(fused.updates(), graph.updates());
    (fused, graph)
}

#[test]
fn the_fused_update_follows_the_graphs_in_every_setting_it_covers() {
    cairn_agents::flush_denormals();
    let settings = [
        ("the paper's", small(DdpgConfig::default())),
        ("one critic", small(DdpgConfig { critics: 1, ..DdpgConfig::default() })),
        (
            "three critics, actor every 2nd update",
            small(DdpgConfig { critics: 3, actor_interval: 2, ..DdpgConfig::default() }),
        ),
        ("actor on the first critic", small(DdpgConfig { actor_value: ActorValue::First, ..DdpgConfig::default() })),
        ("action penalty", small(DdpgConfig { action_l2: 0.5, ..DdpgConfig::default() })),
        ("SAC, the paper's", small_sac(SacConfig::default())),
        ("SAC, actor every update", small_sac(SacConfig { actor_interval: 1, ..SacConfig::default() })),
        (
            "SAC, one critic, fixed temperature",
            small_sac(SacConfig { critics: 1, learn_temperature: false, ..SacConfig::default() }),
        ),
        (
            "SAC, actor on the first critic, narrow log-std",
            small_sac(SacConfig {
                actor_value: ActorValue::First,
                log_std_min: -0.5,
                log_std_max: 0.2,
                ..SacConfig::default()
            }),
        ),
    ];
    for (name, config) in settings {
        eprintln!("{name}");
        let (mut fused, _) = side_by_side(&config, 30, 0);
        // It learned something: the policy moved from its initial one.
        let mut fresh = learner(&config, true);
        let probe = Data::new(&mut ChaCha8Rng::seed_from_u64(2));
        let moved = fused.act(&probe.values[0], &probe.values[1], ActMode::Deterministic).unwrap();
        let initial = fresh.act(&probe.values[0], &probe.values[1], ActMode::Deterministic).unwrap();
        assert!(moved.iter().zip(&initial).any(|(a, b)| (a - b).abs() > 1e-3), "{name}: the actor moved");
    }
    // The clipping of the target off: the same again.
    let mut unclipped = DdpgConfig::default();
    unclipped.learner.clip_target = false;
    side_by_side(&small(unclipped), 10, 0);
}

#[test]
fn the_cloning_term_on_demonstration_rows_follows_the_graphs_with_and_without_its_filter() {
    cairn_agents::flush_denormals();
    let (mut ddpg, mut sac) = (DdpgConfig::default(), SacConfig::default());
    for q_filter in [true, false] {
        (ddpg.cloning.q_filter, sac.cloning.q_filter) = (q_filter, q_filter);
        (ddpg.cloning.weight, sac.cloning.weight) = (2.0, 2.0);
        for config in [small(ddpg.clone()), small_sac(sac.clone())] {
            let (fused, graph) = side_by_side(&config, 10, 6);
            assert_eq!(fused.updates(), graph.updates());
        }
    }
    // Demonstration rows with cloning weight 0 are plain experience.
    (ddpg.cloning.weight, sac.cloning.weight) = (0.0, 0.0);
    side_by_side(&small(ddpg), 8, 6);
    side_by_side(&small_sac(sac), 8, 6);
}

#[test]
fn a_fused_learners_checkpoint_resumes_it_exactly_and_names_its_table() {
    cairn_agents::flush_denormals();
    for config in [small(DdpgConfig::default()), small_sac(SacConfig::default())] {
        let (fused, _) = side_by_side(&config, 12, 0);
        let dir = tempfile::tempdir().unwrap();
        fused.save(dir.path()).unwrap();
        // The graph's learner refuses it: the table differs (`fused`), and the checkpoint says so.
        assert!(learner(&config, false).load(dir.path()).is_err());
        // Two resumed fused learners go on alike.
        let (mut on, mut on_again) = (learner(&config, true), learner(&config, true));
        on.load(dir.path()).unwrap();
        on_again.load(dir.path()).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for u in 0..6 {
            let data = Data::new(&mut rng);
            let a = on.update(&data.batch(0)).unwrap();
            let b = on_again.update(&data.batch(0)).unwrap();
            assert_eq!(a, b, "update {u} after resuming: the fused update is deterministic");
        }
        assert_eq!(on.updates(), 18);
    }
}

#[test]
fn a_diverging_critic_loss_is_an_error_and_steps_nothing() {
    cairn_agents::flush_denormals();
    let mut ddpg = DdpgConfig::default();
    ddpg.learner.clip_target = false;
    let mut sac = SacConfig::default();
    sac.learner.clip_target = false;
    for config in [small(ddpg), small_sac(sac)] {
        let data = Data::new(&mut ChaCha8Rng::seed_from_u64(3));
        let mut huge = Data::new(&mut ChaCha8Rng::seed_from_u64(3));
        huge.values[3] = vec![f32::MAX; ROWS];
        let mut fused = learner(&config, true);
        let err = fused.update(&huge.batch(0)).unwrap_err();
        assert!(err.to_string().contains("critic loss is not finite"), "{err}");
        assert_eq!(fused.updates(), 0);
        // And a sound batch afterwards still updates.
        assert!(fused.update(&data.batch(0)).unwrap().critic_loss.is_finite());
    }
}
