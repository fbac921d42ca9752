//! Statistical and structural properties of the strategies.

use cairn_env::ActionSpace;
use cairn_explore::{ExplorationConfig, Explorer, Strategy as Kind};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const DRAWS: usize = 20_000;

/// An explorer whose record holds exactly `successes` (tau 1 and one update copies them).
fn with_successes(config: ExplorationConfig, successes: &[f32]) -> Explorer {
    let mut e = ExplorationConfig { adaptive: true, tau: 1.0, ..config }.init(successes.len()).unwrap();
    e.update(successes).unwrap();
    assert_eq!(e.record().unwrap().successes(), successes);
    e
}

/// Asserts that a frequency observed over `n` draws matches probability `p` within 5 standard errors.
fn assert_frequency(count: usize, n: usize, p: f64, what: &str) {
    let freq = count as f64 / n as f64;
    let tolerance = 5.0 * (p * (1.0 - p) / n as f64).sqrt() + 1e-9;
    assert!((freq - p).abs() <= tolerance, "{what}: frequency {freq}, expected {p} +- {tolerance}");
}

/// How often epsilon-Gaussian with sigma 0 replaces the action by a random one, for `subtask`.
fn random_action_count(e: &Explorer, subtask: usize, rng: &mut ChaCha8Rng) -> usize {
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    (0..DRAWS)
        .filter(|_| {
            let mut a = [0.3, -0.6];
            e.perturb_continuous(&mut a, &space, subtask, rng).unwrap();
            a != [0.3, -0.6]
        })
        .count()
}

#[test]
fn random_actions_come_with_probability_eps_k() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let config = ExplorationConfig { sigma: 0.0, ..ExplorationConfig::new(Kind::EpsilonGaussian) };
    let e = with_successes(config.clone(), &[0.0, 0.5, 0.75, 1.0]);
    for (k, eps_k) in [(0, 0.2), (1, 0.1), (2, 0.05), (3, 0.0)] {
        assert!((e.parameters(k, 0).unwrap().epsilon - eps_k as f32).abs() < 1e-7);
        assert_frequency(random_action_count(&e, k, &mut rng), DRAWS, eps_k, &format!("subtask {k}"));
    }
    let plain = config.init(1).unwrap();
    assert_frequency(random_action_count(&plain, 0, &mut rng), DRAWS, 0.2, "without AE");
}

/// Mean and std of the noise on a centred action.
fn noise_moments(e: &Explorer, subtask: usize, rng: &mut ChaCha8Rng) -> (f64, f64) {
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    let mut samples = Vec::with_capacity(2 * DRAWS);
    for _ in 0..DRAWS {
        let mut a = [0.0, 0.0];
        e.perturb_continuous(&mut a, &space, subtask, rng).unwrap();
        samples.extend(a.iter().map(|&v| f64::from(v)));
    }
    let n = samples.len() as f64;
    let mean = samples.iter().sum::<f64>() / n;
    let var = samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn gaussian_noise_has_std_sigma_k() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let cases = [
        (ExplorationConfig::new(Kind::Gaussian), 0.4, 0.05 * 0.6),
        (ExplorationConfig::new(Kind::Gaussian), 0.0, 0.05),
        (ExplorationConfig { epsilon: 0.0, sigma: 0.1, ..ExplorationConfig::new(Kind::EpsilonGaussian) }, 0.5, 0.05),
    ];
    for (config, s, sigma_k) in cases {
        let e = with_successes(config, &[s]);
        assert!((f64::from(e.parameters(0, 0).unwrap().sigma) - sigma_k).abs() < 1e-7);
        let (mean, std) = noise_moments(&e, 0, &mut rng);
        // Standard error of the mean: sigma / sqrt(2 DRAWS); of the std: about sigma / sqrt(4 DRAWS).
        assert!(mean.abs() < 5.0 * sigma_k / (2.0 * DRAWS as f64).sqrt(), "mean {mean} for sigma {sigma_k}");
        assert!((std / sigma_k - 1.0).abs() < 0.03, "std {std}, expected {sigma_k}");
    }
    let plain = ExplorationConfig::new(Kind::Gaussian).init(1).unwrap();
    let (_, std) = noise_moments(&plain, 0, &mut rng);
    assert!((std / 0.05 - 1.0).abs() < 0.03, "std {std} without AE");
}

#[test]
fn a_learnt_subtask_is_not_explored() {
    let space = ActionSpace::uniform_box(3, -1.0, 1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for kind in [Kind::EpsilonGaussian, Kind::Gaussian, Kind::PolicyStd] {
        let e = with_successes(ExplorationConfig::new(kind), &[1.0, 0.0]);
        let p = e.parameters(0, 0).unwrap();
        assert_eq!((p.epsilon, p.sigma), (0.0, 0.0), "{kind}");
        for _ in 0..2_000 {
            let mut a = [0.25, -0.5, 1.0];
            e.perturb_continuous(&mut a, &space, 0, &mut rng).unwrap();
            assert_eq!(a, [0.25, -0.5, 1.0], "{kind}");
        }
    }
    let sac = with_successes(ExplorationConfig::new(Kind::PolicyStd), &[1.0, 0.25]);
    assert_eq!(sac.std_scale(0).unwrap(), 0.0);
    assert_eq!(sac.std_scale(1).unwrap(), 0.75);
}

#[test]
fn epsilon_greedy_adaptive_ranges_from_one_to_the_floor() {
    let e = with_successes(ExplorationConfig::new(Kind::EpsilonGreedy), &[0.0, 0.5, 1.0]);
    for (k, eps_k) in [(0, 1.0), (1, 0.525), (2, 0.05)] {
        for steps in [0, 500_000, u64::MAX] {
            let eps = e.parameters(k, steps).unwrap().epsilon;
            assert!((eps - eps_k).abs() < 1e-6, "subtask {k} steps {steps}: {eps}, expected {eps_k}");
        }
    }
    // At the floor, a uniformly random choice among 4 differs from the greedy one with probability 0.05 * 3 / 4.
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let changed = (0..DRAWS).filter(|_| e.choose_discrete(2, 4, 2, 0, &mut rng).unwrap() != 2).count();
    assert_frequency(changed, DRAWS, 0.05 * 0.75, "floor");
    let changed = (0..DRAWS).filter(|_| e.choose_discrete(2, 4, 0, 0, &mut rng).unwrap() != 2).count();
    assert_frequency(changed, DRAWS, 0.75, "s = 0");
}

#[test]
fn epsilon_greedy_decays_with_env_steps_without_the_record() {
    let e = ExplorationConfig::new(Kind::EpsilonGreedy).init(2).unwrap();
    let at = |steps| e.parameters(1, steps).unwrap().epsilon;
    assert_eq!(at(0), 1.0);
    let expected = 0.05 + 0.95 * (-1.0f64).exp();
    assert!((f64::from(at(500_000)) - expected).abs() < 1e-6, "{} vs {expected}", at(500_000));
    assert!((at(u64::MAX) - 0.05).abs() < 1e-7);
    assert!((1..50).all(|i| at(i * 100_000) < at((i - 1) * 100_000)), "the decay is strictly decreasing");

    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let changed = (0..DRAWS).filter(|_| e.choose_discrete(0, 3, 1, 500_000, &mut rng).unwrap() != 0).count();
    assert_frequency(changed, DRAWS, expected * 2.0 / 3.0, "at 5e5 steps");
}

#[test]
fn same_seed_same_actions() {
    let space = ActionSpace::uniform_box(4, -1.0, 1.0);
    let e = with_successes(ExplorationConfig::new(Kind::EpsilonGaussian), &[0.2, 0.6]);
    let run = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut out = Vec::new();
        for _ in 0..200 {
            let mut actions = [0.1f32; 12];
            e.perturb_batch(&mut actions, &space, &[0, 1, 1], &mut rng).unwrap();
            out.extend(actions);
        }
        out
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));

    let d = ExplorationConfig::new(Kind::EpsilonGreedy).init(1).unwrap();
    let choose = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..200).map(|t| d.choose_discrete(0, 5, 0, t * 1_000, &mut rng).unwrap()).collect::<Vec<_>>()
    };
    assert_eq!(choose(5), choose(5));
    assert_ne!(choose(5), choose(6));
}

#[test]
fn a_batch_is_the_sequence_of_its_rows() {
    let space = ActionSpace::Box { low: vec![-1.0, 0.0], high: vec![1.0, 2.0] };
    let e = with_successes(ExplorationConfig::new(Kind::EpsilonGaussian), &[0.0, 0.5, 0.9]);
    let subtasks = [2, 0, 1, 1, 0];
    let start: Vec<f32> = (0..10).map(|i| i as f32 * 0.1).collect();
    let mut batch = start.clone();
    e.perturb_batch(&mut batch, &space, &subtasks, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
    let mut rows = start;
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for (row, &k) in rows.chunks_exact_mut(2).zip(&subtasks) {
        e.perturb_continuous(row, &space, k, &mut rng).unwrap();
    }
    assert_eq!(batch, rows);

    let d = with_successes(ExplorationConfig::new(Kind::EpsilonGreedy), &[0.0, 0.5, 0.9]);
    let mut chosen = [0, 1, 2, 3, 0];
    d.choose_discrete_batch(&mut chosen, 4, &subtasks, 0, &mut ChaCha8Rng::seed_from_u64(9)).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let one_by_one: Vec<usize> = [0, 1, 2, 3, 0]
        .iter()
        .zip(&subtasks)
        .map(|(&g, &k)| d.choose_discrete(g, 4, k, 0, &mut rng).unwrap())
        .collect();
    assert_eq!(chosen.to_vec(), one_by_one);
}

fn continuous_kind() -> impl Strategy<Value = Kind> {
    prop_oneof![Just(Kind::Gaussian), Just(Kind::EpsilonGaussian), Just(Kind::PolicyStd)]
}

proptest! {
    #[test]
    fn behaviour_actions_stay_in_the_box(
        kind in continuous_kind(),
        bounds in proptest::collection::vec((-5.0f32..5.0, 0.0f32..3.0), 1..5),
        raw in proptest::collection::vec(-10.0f32..10.0, 20),
        epsilon in 0.0f32..=1.0,
        sigma in 0.0f32..3.0,
        success in 0.0f32..=1.0,
        seed in any::<u64>(),
    ) {
        let low: Vec<f32> = bounds.iter().map(|b| b.0).collect();
        let high: Vec<f32> = bounds.iter().map(|b| b.0 + b.1).collect();
        let space = ActionSpace::Box { low: low.clone(), high: high.clone() };
        let e = with_successes(ExplorationConfig { epsilon, sigma, ..ExplorationConfig::new(kind) }, &[success, 0.0]);
        let dim = low.len();
        let rows = raw.len() / dim;
        let mut actions = raw[..rows * dim].to_vec();
        let subtasks: Vec<usize> = (0..rows).map(|i| i % 2).collect();
        e.perturb_batch(&mut actions, &space, &subtasks, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
        for (i, a) in actions.iter().enumerate() {
            prop_assert!(low[i % dim] <= *a && *a <= high[i % dim], "entry {i}: {a} not in [{}, {}]", low[i % dim], high[i % dim]);
        }
    }

    #[test]
    fn discrete_choices_stay_in_range(
        n in 1usize..10,
        greedy in 0usize..10,
        success in 0.0f32..=1.0,
        steps in any::<u64>(),
        adaptive in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let greedy = greedy % n;
        let e = if adaptive {
            with_successes(ExplorationConfig::new(Kind::EpsilonGreedy), &[success])
        } else {
            ExplorationConfig::new(Kind::EpsilonGreedy).init(1).unwrap()
        };
        let eps = e.parameters(0, steps).unwrap().epsilon;
        prop_assert!((0.05..=1.0).contains(&eps), "{eps}");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        for _ in 0..20 {
            prop_assert!(e.choose_discrete(greedy, n, 0, steps, &mut rng).unwrap() < n);
        }
    }
}
