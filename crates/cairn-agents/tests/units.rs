//! Unit checks of the learners' building blocks against direct computations.

use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use cairn_agents::{
    ActMode, AgentShapes, Ddpg, DdpgConfig, Dqn, DqnConfig, Learner, MlpConfig, Sac, SacConfig, polyak_update,
    squashed_gaussian,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn device() -> Device {
    cairn_agents::single_threaded();
    cairn_agents::device_from_env().unwrap()
}

fn weights<M: Module>(m: &M) -> Vec<f32> {
    let mut out = Vec::new();
    struct V<'a>(&'a mut Vec<f32>);
    impl burn::module::ModuleVisitor for V<'_> {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<Tensor<D>>) {
            self.0.extend(p.val().into_data().try_to_vec::<f32>().unwrap());
        }
    }
    m.visit(&mut V(&mut out));
    out
}

#[test]
fn polyak_with_tau_zero_keeps_and_one_copies() {
    let d = device();
    let config = MlpConfig { input: 3, hidden: vec![5], output: 2, output_gain: 1.0 };
    let online = config.init(&d, &mut ChaCha8Rng::seed_from_u64(1));
    let target = config.init(&d, &mut ChaCha8Rng::seed_from_u64(2));
    let before = weights(&target);
    assert_eq!(weights(&polyak_update(target.clone(), &online, 0.0)), before);
    assert_eq!(weights(&polyak_update(target.clone(), &online, 1.0)), weights(&online));
    let mixed = weights(&polyak_update(target, &online, 0.25));
    for ((m, t), o) in mixed.iter().zip(&before).zip(weights(&online)) {
        assert!((m - (0.75 * t + 0.25 * o)).abs() < 1e-6);
    }
}

#[test]
fn squashed_gaussian_log_probability_matches_the_closed_form() {
    let d = device();
    let points = [(0.0f32, 0.0f32, 0.0f32), (0.5, -1.0, 1.3), (-2.0, 0.7, -0.4), (1.0, -6.0, 2.0), (3.0, 1.0, 1.5)];
    let col = |f: fn(&(f32, f32, f32)) -> f32| {
        Tensor::<2>::from_data(TensorData::new(points.iter().map(f).collect::<Vec<_>>(), [points.len(), 1]), &d)
    };
    let (action, log_prob) = squashed_gaussian(col(|p| p.0), col(|p| p.1), col(|p| p.2));
    let action = action.into_data().try_to_vec::<f32>().unwrap();
    let log_prob = log_prob.into_data().try_to_vec::<f32>().unwrap();
    for (i, &(mean, log_std, noise)) in points.iter().enumerate() {
        let (mean, log_std, noise) = (f64::from(mean), f64::from(log_std), f64::from(noise));
        let u = mean + log_std.exp() * noise;
        let gaussian = -0.5 * noise * noise - log_std - 0.5 * (2.0 * std::f64::consts::PI).ln();
        let expected = gaussian - (1.0 - u.tanh().powi(2)).ln();
        assert!((f64::from(action[i]) - u.tanh()).abs() < 1e-6);
        assert!(
            (f64::from(log_prob[i]) - expected).abs() < 1e-3 * expected.abs().max(1.0),
            "{i}: {} vs {expected}",
            log_prob[i]
        );
    }
}

fn small_ddpg() -> DdpgConfig {
    let mut c = DdpgConfig::default();
    c.learner.hidden = vec![32, 32];
    c
}

fn batch_data(shapes: AgentShapes, rows: usize, discrete: bool) -> [Vec<f32>; 7] {
    // dones are the last entry, as 0/1, turned into bools by `batch`.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    use rand::Rng;
    let mut v = |n: usize| (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect::<Vec<_>>();
    let actions = if discrete {
        (0..rows).map(|i| (i % shapes.action_dim) as f32).collect()
    } else {
        v(rows * shapes.action_dim)
    };
    [
        v(rows * shapes.observation_dim),
        v(rows * shapes.goal_dim),
        actions,
        vec![-1.0; rows],
        v(rows * shapes.observation_dim),
        v(rows * shapes.goal_dim),
        vec![0.0; rows],
    ]
}

fn batch<'a>(data: &'a [Vec<f32>; 7], dones: &'a [bool], rows: usize) -> cairn_agents::TransitionBatch<'a> {
    cairn_agents::TransitionBatch {
        len: rows,
        observations: &data[0],
        goals: &data[1],
        actions: &data[2],
        rewards: &data[3],
        next_observations: &data[4],
        next_goals: &data[5],
        dones,
        demonstrations: 0,
        return_steps: &[],
    }
}

fn save_load_gives_identical_actions<L: Learner>(mut a: L, mut b: L, discrete: bool) {
    let shapes = a.shapes();
    let data = batch_data(shapes, 16, discrete);
    a.observe(&data[0], &data[1]).unwrap();
    for _ in 0..3 {
        a.update(&batch(&data, &[false; 16], 16)).unwrap();
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent");
    a.save(&path).unwrap();
    b.load(&path).unwrap();
    assert_eq!(b.updates(), 3);
    let act_a = a.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    let act_b = b.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    assert_eq!(act_a, act_b);
    // Training continues identically too.
    let sa = a.update(&batch(&data, &[false; 16], 16)).unwrap();
    let sb = b.update(&batch(&data, &[false; 16], 16)).unwrap();
    assert_eq!(sa, sb);
}

#[test]
fn ddpg_save_then_load_gives_identical_actions() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
    save_load_gives_identical_actions(
        Ddpg::new(shapes, small_ddpg(), 1, &d).unwrap(),
        Ddpg::new(shapes, small_ddpg(), 2, &d).unwrap(),
        false,
    );
}

#[test]
fn sac_save_then_load_gives_identical_actions() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
    let mut c = SacConfig::default();
    c.learner.hidden = vec![32, 32];
    save_load_gives_identical_actions(
        Sac::new(shapes, c.clone(), 1, &d).unwrap(),
        Sac::new(shapes, c, 2, &d).unwrap(),
        false,
    );
}

#[test]
fn dqn_save_then_load_gives_identical_actions() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 3 };
    save_load_gives_identical_actions(
        Dqn::new(shapes, DqnConfig::default(), 1, &d).unwrap(),
        Dqn::new(shapes, DqnConfig::default(), 2, &d).unwrap(),
        true,
    );
}

#[test]
fn loading_another_tasks_or_a_corrupt_checkpoint_is_an_error() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
    let a = Ddpg::new(shapes, small_ddpg(), 1, &d).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("agent");
    a.save(&path).unwrap();
    let other = AgentShapes { observation_dim: 6, ..shapes };
    let err = Ddpg::new(other, small_ddpg(), 1, &d).unwrap().load(&path).unwrap_err().to_string();
    assert!(err.contains("shapes"), "{err}");
    let mut sac = Sac::new(shapes, SacConfig::default(), 1, &d).unwrap();
    assert!(sac.load(&path).unwrap_err().to_string().contains("ddpg"));
    // Truncate a weight file: a clear error, and the learner is unchanged.
    let file = path.join("actor.bpk");
    let bytes = std::fs::read(&file).unwrap();
    std::fs::write(&file, &bytes[..bytes.len() / 2]).unwrap();
    let mut b = Ddpg::new(shapes, small_ddpg(), 9, &d).unwrap();
    let obs = vec![0.1; 5];
    let goal = vec![0.2; 3];
    let before = b.act(&obs, &goal, ActMode::Deterministic).unwrap();
    assert!(b.load(&path).is_err());
    assert_eq!(b.act(&obs, &goal, ActMode::Deterministic).unwrap(), before);
    std::fs::write(path.join("meta.json"), "{ not json").unwrap();
    assert!(b.load(&path).unwrap_err().to_string().contains("malformed"));
}

#[test]
fn bad_inputs_are_errors() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
    let mut a = Ddpg::new(shapes, small_ddpg(), 1, &d).unwrap();
    assert!(a.act(&[0.0; 4], &[0.0; 3], ActMode::Deterministic).is_err());
    assert!(a.act(&[0.0; 5], &[0.0, f32::NAN, 0.0], ActMode::Deterministic).is_err());
    let mut data = batch_data(shapes, 4, false);
    data[2][1] = f32::INFINITY;
    assert!(a.update(&batch(&data, &[false; 4], 4)).is_err());
    assert_eq!(a.updates(), 0);
}

#[test]
fn sac_behaviour_std_scale_zero_is_the_deterministic_action() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 5, goal_dim: 3, action_dim: 2 };
    let mut sac = Sac::new(shapes, SacConfig::default(), 1, &d).unwrap();
    let data = batch_data(shapes, 4, false);
    let det = sac.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    let zero = sac.act(&data[0], &data[1], ActMode::Behaviour { std_scale: &[0.0; 4] }).unwrap();
    let one = sac.act(&data[0], &data[1], ActMode::Behaviour { std_scale: &[1.0; 4] }).unwrap();
    for (a, b) in det.iter().zip(&zero) {
        assert!((a - b).abs() < 1e-6);
    }
    assert!(det.iter().zip(&one).any(|(a, b)| (a - b).abs() > 1e-3));
}

/// An episode whose desired goal is a constant (as ChestPush's final goal is) while the achieved goal moves.
fn constant_goal_episode(steps: usize) -> cairn_env::Episode {
    let observation = |t: usize| cairn_env::GoalObservation {
        observation: vec![t as f32 * 0.1, 1.0, -(t as f32)],
        achieved_goal: vec![0.3 * (t as f32).sin(), 0.02 * t as f32],
        desired_goal: vec![0.5, 0.5],
    };
    let mut episode = cairn_env::Episode::start(3, 2, 2, &observation(0));
    for t in 1..=steps {
        episode.push(&[0.0, 0.0], 0, &observation(t)).unwrap();
    }
    episode
}

#[test]
fn the_goal_normaliser_learns_from_achieved_goals_so_relabelled_goals_are_not_clipped() {
    let shapes = AgentShapes { observation_dim: 3, goal_dim: 2, action_dim: 2 };
    let mut ddpg = Ddpg::new(shapes, small_ddpg(), 1, &device()).unwrap();
    let episode = constant_goal_episode(20);
    ddpg.observe_episode(&episode).unwrap();
    let (observation, goal) = ddpg.normalizers();
    // Every state after the reset, and nothing else.
    assert_eq!(observation.count(), 20);
    assert_eq!(goal.count(), 20);
    assert!((observation.mean()[0] - 1.05).abs() < 1e-5, "{:?}", observation.mean());
    let std = goal.std();
    assert!(std.iter().all(|&s| s > 10.0 * goal.epsilon), "goal std at the floor: {std:?}");
    // Hindsight goals are achieved goals of the episode: each normalises well inside the clip range.
    for t in 1..=20 {
        for (i, &g) in episode.achieved_goal(t).iter().enumerate() {
            let z = (g - goal.mean()[i]) / std[i];
            assert!(z.abs() < 0.6 * goal.clip, "state {t}, entry {i}: normalised to {z}");
        }
    }
}

#[test]
fn an_empty_episode_changes_no_statistics() {
    let shapes = AgentShapes { observation_dim: 3, goal_dim: 2, action_dim: 2 };
    let mut ddpg = Ddpg::new(shapes, small_ddpg(), 1, &device()).unwrap();
    ddpg.observe_episode(&constant_goal_episode(0)).unwrap();
    assert_eq!(ddpg.normalizers().1.count(), 0);
}

/// Demonstrated actions a policy should copy: a fixed action per row, far from what an untrained actor does.
fn cloned_after<L: Learner>(mut learner: L, updates: usize, demonstrations: usize) -> (f32, L) {
    let shapes = learner.shapes();
    let rows = 32;
    let mut data = batch_data(shapes, rows, false);
    data[2] = (0..rows * shapes.action_dim).map(|i| if i % 2 == 0 { 0.6 } else { -0.6 }).collect();
    let dones = vec![false; rows];
    let mut last = None;
    for _ in 0..updates {
        let batch = cairn_agents::TransitionBatch { demonstrations, ..batch(&data, &dones, rows) };
        last = learner.update(&batch).unwrap().cloning_loss.or(last);
    }
    let acted = learner.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    // Measured on the last half of the rows, the demonstration rows where there are 16.
    let from = rows / 2 * shapes.action_dim;
    let error = acted[from..].iter().zip(&data[2][from..]).map(|(a, b)| (a - b).abs()).sum::<f32>()
        / (acted.len() - from) as f32;
    if demonstrations > 0 {
        assert!(last.is_some_and(f32::is_finite), "the cloning loss is reported");
    }
    (error, learner)
}

#[test]
fn behaviour_cloning_pulls_ddpg_and_sac_towards_the_demonstrated_actions_and_only_on_demonstration_rows() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 4, goal_dim: 2, action_dim: 2 };
    let mut ddpg = small_ddpg();
    ddpg.cloning.q_filter = false;
    let (cloned, _) = cloned_after(Ddpg::new(shapes, ddpg.clone(), 5, &d).unwrap(), 150, 16);
    let (not_cloned, _) = cloned_after(Ddpg::new(shapes, small_ddpg(), 5, &d).unwrap(), 150, 0);
    assert!(cloned < 0.1, "DDPG's actions on the demonstration rows are {cloned} from the demonstrated ones");
    assert!(not_cloned > 2.0 * cloned, "without demonstration rows: {not_cloned}, with: {cloned}");

    let mut sac = SacConfig::default();
    sac.learner.hidden = vec![32, 32];
    sac.cloning.q_filter = false;
    let (cloned, _) = cloned_after(Sac::new(shapes, sac, 5, &d).unwrap(), 150, 16);
    assert!(cloned < 0.15, "SAC's mean actions on the demonstration rows are {cloned} from the demonstrated ones");
}

#[test]
fn the_q_filter_reports_the_share_it_keeps_and_a_zero_weight_is_no_cloning() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 4, goal_dim: 2, action_dim: 2 };
    let data = batch_data(shapes, 16, false);
    let dones = vec![false; 16];
    let mut ddpg = Ddpg::new(shapes, small_ddpg(), 5, &d).unwrap();
    let stats = ddpg.update(&cairn_agents::TransitionBatch { demonstrations: 8, ..batch(&data, &dones, 16) }).unwrap();
    let accepted = stats.cloning_accepted.expect("the filter's share");
    assert!((0.0..=1.0).contains(&accepted) && (accepted * 8.0).fract() == 0.0, "{accepted}");

    let mut off = small_ddpg();
    off.cloning.weight = 0.0;
    let mut a = Ddpg::new(shapes, off.clone(), 5, &d).unwrap();
    let mut b = Ddpg::new(shapes, off, 5, &d).unwrap();
    let with = a.update(&cairn_agents::TransitionBatch { demonstrations: 8, ..batch(&data, &dones, 16) }).unwrap();
    let without = b.update(&batch(&data, &dones, 16)).unwrap();
    assert_eq!(with, without, "weight 0: demonstration rows are replayed experience only");
    let too_many = a.update(&cairn_agents::TransitionBatch { demonstrations: 17, ..batch(&data, &dones, 16) });
    assert!(too_many.unwrap_err().to_string().contains("demonstration"));
}

#[test]
fn a_delayed_ddpg_actor_steps_every_interval_and_the_first_critic_is_the_minimum_of_one() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 4, goal_dim: 2, action_dim: 2 };
    let data = batch_data(shapes, 16, false);
    let dones = vec![false; 16];
    let delayed = DdpgConfig { actor_interval: 2, ..small_ddpg() };
    let mut ddpg = Ddpg::new(shapes, delayed, 5, &d).unwrap();
    let stepped: Vec<bool> =
        (0..6).map(|_| ddpg.update(&batch(&data, &dones, 16)).unwrap().actor_loss.is_some()).collect();
    assert_eq!(stepped, [true, false, true, false, true, false]);
    // A skipped update leaves the actor (and so its actions) as they were.
    let before = ddpg.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    ddpg.update(&batch(&data, &dones, 16)).unwrap();
    assert_ne!(ddpg.act(&data[0], &data[1], ActMode::Deterministic).unwrap(), before, "update 6 steps the actor");
    let before = ddpg.act(&data[0], &data[1], ActMode::Deterministic).unwrap();
    ddpg.update(&batch(&data, &dones, 16)).unwrap();
    assert_eq!(ddpg.act(&data[0], &data[1], ActMode::Deterministic).unwrap(), before, "update 7 does not");

    // With one critic, climbing the first critic is climbing the minimum.
    let one = |value| DdpgConfig { critics: 1, actor_value: value, ..small_ddpg() };
    let mut min = Ddpg::new(shapes, one(cairn_agents::ActorValue::Min), 5, &d).unwrap();
    let mut first = Ddpg::new(shapes, one(cairn_agents::ActorValue::First), 5, &d).unwrap();
    for _ in 0..3 {
        assert_eq!(min.update(&batch(&data, &dones, 16)).unwrap(), first.update(&batch(&data, &dones, 16)).unwrap());
    }
    // With two, the actors part.
    let two = |value| DdpgConfig { actor_value: value, ..small_ddpg() };
    let mut min = Ddpg::new(shapes, two(cairn_agents::ActorValue::Min), 5, &d).unwrap();
    let mut first = Ddpg::new(shapes, two(cairn_agents::ActorValue::First), 5, &d).unwrap();
    let (a, b) = (min.update(&batch(&data, &dones, 16)).unwrap(), first.update(&batch(&data, &dones, 16)).unwrap());
    assert_ne!(a.actor_loss, b.actor_loss);
    let err = toml::from_str::<DdpgConfig>("actor_value = \"mean\"").unwrap_err().to_string();
    assert!(err.contains("mean"), "{err}");
    assert!(
        DdpgConfig { actor_interval: 0, ..DdpgConfig::default() }
            .validate()
            .unwrap_err()
            .to_string()
            .contains("ddpg.actor_interval")
    );
}

#[test]
fn an_n_step_row_bootstraps_with_gamma_to_the_power_of_its_steps_for_every_learner() {
    let d = device();
    let shapes = AgentShapes { observation_dim: 4, goal_dim: 2, action_dim: 3 };
    let rows = 16;
    let (continuous, discrete) = (batch_data(shapes, rows, false), batch_data(shapes, rows, true));
    let mut dones = vec![false; rows];
    dones[3] = true;
    let (twos, ones) = (vec![2_u32; rows], vec![1_u32; rows]);
    let gamma = 0.9_f32;
    let with_steps = |data, steps| cairn_agents::TransitionBatch { return_steps: steps, ..batch(data, &dones, rows) };
    // Two steps at gamma bootstrap as one step at gamma^2; all-ones steps are the one-step update.
    let ddpg = |g: f32| {
        let mut c = small_ddpg();
        c.learner.gamma = g;
        Ddpg::new(shapes, c, 9, &d).unwrap()
    };
    let sac = |g: f32| {
        let mut c = SacConfig::default();
        c.learner.hidden = vec![32, 32];
        c.learner.gamma = g;
        Sac::new(shapes, c, 9, &d).unwrap()
    };
    let dqn = |g: f32| {
        let mut c = DqnConfig::default();
        c.learner.hidden = vec![32, 32];
        c.learner.gamma = g;
        Dqn::new(shapes, c, 9, &d).unwrap()
    };
    assert_eq!(
        ddpg(gamma).update(&with_steps(&continuous, &twos)).unwrap(),
        ddpg(gamma.powi(2)).update(&with_steps(&continuous, &[])).unwrap()
    );
    assert_eq!(
        ddpg(gamma).update(&with_steps(&continuous, &ones)).unwrap(),
        ddpg(gamma).update(&with_steps(&continuous, &[])).unwrap()
    );
    assert_ne!(
        ddpg(gamma).update(&with_steps(&continuous, &twos)).unwrap(),
        ddpg(gamma).update(&with_steps(&continuous, &[])).unwrap(),
        "the steps change the target"
    );
    assert_eq!(
        sac(gamma).update(&with_steps(&continuous, &twos)).unwrap(),
        sac(gamma.powi(2)).update(&with_steps(&continuous, &[])).unwrap()
    );
    assert_eq!(
        dqn(gamma).update(&with_steps(&discrete, &twos)).unwrap(),
        dqn(gamma.powi(2)).update(&with_steps(&discrete, &[])).unwrap()
    );
    for bad in [vec![2_u32; rows - 1], vec![0_u32; rows]] {
        let refused = cairn_agents::TransitionBatch { return_steps: &bad, ..batch(&continuous, &dones, rows) };
        let message = ddpg(gamma).update(&refused).unwrap_err().to_string();
        assert!(message.contains("return steps"), "{message}");
    }
}
