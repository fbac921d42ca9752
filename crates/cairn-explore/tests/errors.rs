//! Every error: when it is raised, that it names the offending value, and that it leaves the inputs alone.

use cairn_env::ActionSpace;
use cairn_explore::{AdaptiveRecord, ExplorationConfig, ExploreError as E, Explorer, Strategy};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng() -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(0)
}

fn continuous(n: usize) -> Explorer {
    ExplorationConfig::new(Strategy::EpsilonGaussian).with_adaptive(true).init(n).unwrap()
}

fn discrete(n: usize) -> Explorer {
    ExplorationConfig::new(Strategy::EpsilonGreedy).with_adaptive(true).init(n).unwrap()
}

/// Checks the message: it contains every `needle` and does not end with a period.
fn says(err: &E, needles: &[&str]) {
    let msg = err.to_string();
    assert!(!msg.ends_with('.'), "trailing period: {msg}");
    for needle in needles {
        assert!(msg.contains(needle), "`{msg}` does not name `{needle}`");
    }
}

#[test]
fn invalid_parameters_name_the_key_and_value() {
    let err = ExplorationConfig { epsilon: 1.5, ..Default::default() }.init(2).unwrap_err();
    assert_eq!(err, E::InvalidParameter { key: "epsilon", value: 1.5, allowed: "a number in [0, 1]" });
    says(&err, &["`epsilon`", "1.5", "[0, 1]"]);
    let err = ExplorationConfig { sigma: -0.25, ..Default::default() }.validate().unwrap_err();
    says(&err, &["`sigma`", "-0.25"]);
    let err = ExplorationConfig { tau: f32::NAN, ..Default::default() }.validate().unwrap_err();
    says(&err, &["`tau`", "NaN"]);
    let err = ExplorationConfig { greedy_decay_steps: -1.0, ..Default::default() }.validate().unwrap_err();
    says(&err, &["`greedy_decay_steps`", "-1"]);
    let err = ExplorationConfig::default().init(0).unwrap_err();
    says(&err, &["`num_subtasks`", "0"]);
    let err = AdaptiveRecord::new(0, 0.3).unwrap_err();
    assert!(matches!(err, E::InvalidParameter { key: "num_subtasks", .. }));
    let err = AdaptiveRecord::new(2, -0.1).unwrap_err();
    assert!(matches!(err, E::InvalidParameter { key: "tau", .. }), "{err}");
    says(&err, &["`tau`", "-0.1"]);
}

#[test]
fn subtask_out_of_range_everywhere() {
    let expect = E::SubtaskOutOfRange { index: 3, num_subtasks: 3 };
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    for adaptive in [true, false] {
        let c = ExplorationConfig::new(Strategy::EpsilonGaussian).with_adaptive(adaptive).init(3).unwrap();
        assert_eq!(c.parameters(3, 0), Err(expect.clone()));
        assert_eq!(c.std_scale(3), Err(expect.clone()));
        let mut a = [0.5, 0.5];
        assert_eq!(c.perturb_continuous(&mut a, &space, 3, &mut rng()), Err(expect.clone()));
        let mut batch = [0.5, 0.5, 0.25, 0.25];
        assert_eq!(c.perturb_batch(&mut batch, &space, &[0, 3], &mut rng()), Err(expect.clone()));
        assert_eq!((a, batch), ([0.5, 0.5], [0.5, 0.5, 0.25, 0.25]));

        let d = ExplorationConfig::new(Strategy::EpsilonGreedy).with_adaptive(adaptive).init(3).unwrap();
        assert_eq!(d.choose_discrete(0, 4, 3, 0, &mut rng()), Err(expect.clone()));
        let mut greedy = [1, 2];
        assert_eq!(d.choose_discrete_batch(&mut greedy, 4, &[3, 0], 0, &mut rng()), Err(expect.clone()));
        assert_eq!(greedy, [1, 2]);
    }
    let r = AdaptiveRecord::new(3, 0.3).unwrap();
    assert_eq!(r.success(3), Err(expect.clone()));
    assert_eq!(r.scale(3), Err(expect.clone()));
    says(&expect, &["3 is out of range", "3 subtasks"]);
}

#[test]
fn bad_success_rates() {
    let mut r = AdaptiveRecord::new(2, 0.3).unwrap();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -0.1, 1.1] {
        let err = r.update(&[0.5, bad]).unwrap_err();
        assert!(matches!(err, E::InvalidSuccess { index: 1, value } if value.to_bits() == bad.to_bits()), "{err}");
        says(&err, &["subtask 1", &bad.to_string()]);
    }
    let err = r.update(&[0.5, 0.5, 0.5]).unwrap_err();
    assert_eq!(err, E::SuccessCount { expected: 2, got: 3 });
    says(&err, &["3 success rates", "2 subtasks"]);
    assert_eq!(r.successes(), &[0.0, 0.0]);
    let mut e = continuous(2);
    assert_eq!(e.update(&[0.5]), Err(E::SuccessCount { expected: 2, got: 1 }));
    let mut plain = ExplorationConfig::default().init(2).unwrap();
    assert!(matches!(plain.update(&[0.5, 2.0]), Err(E::InvalidSuccess { index: 1, .. })));
}

#[test]
fn bad_continuous_actions() {
    let e = continuous(1);
    let space = ActionSpace::uniform_box(3, -1.0, 1.0);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut a = [0.0, bad, 0.5];
        let err = e.perturb_continuous(&mut a, &space, 0, &mut rng()).unwrap_err();
        assert!(matches!(err, E::NonFiniteAction { index: 1, value } if value.to_bits() == bad.to_bits()), "{err}");
        says(&err, &["entry 1", &bad.to_string()]);
        assert_eq!((a[0], a[2]), (0.0, 0.5));
    }
    let mut batch = [0.0, 0.0, 0.0, 0.0, f32::NAN, 0.0];
    let err = e.perturb_batch(&mut batch, &space, &[0, 0], &mut rng()).unwrap_err();
    assert!(matches!(err, E::NonFiniteAction { index: 4, .. }), "the index is within the batch: {err}");

    let mut short = [0.0, 0.0];
    let err = e.perturb_continuous(&mut short, &space, 0, &mut rng()).unwrap_err();
    assert_eq!(err, E::ActionLength { expected: 3, got: 2 });
    says(&err, &["2 entries", "expects 3"]);
    let mut ragged = [0.0; 7];
    assert_eq!(e.perturb_batch(&mut ragged, &space, &[0, 0], &mut rng()), Err(E::ActionLength { expected: 6, got: 7 }));
    let mut three = [0.0; 9];
    let err = e.perturb_batch(&mut three, &space, &[0, 0], &mut rng()).unwrap_err();
    assert_eq!(err, E::BatchLength { actions: 3, subtasks: 2 });
    says(&err, &["2 subtask indices", "3 actions"]);
}

#[test]
fn bad_action_boxes() {
    let e = continuous(1);
    let cases = [
        (ActionSpace::Box { low: vec![0.0, 1.0], high: vec![1.0, 0.5] }, 1, "[1, 0.5]"),
        (ActionSpace::Box { low: vec![f32::NAN], high: vec![1.0] }, 0, "NaN"),
        (ActionSpace::Box { low: vec![0.0], high: vec![f32::INFINITY] }, 0, "inf"),
        (ActionSpace::Box { low: vec![0.0, 0.0], high: vec![1.0] }, 1, "NaN"),
    ];
    for (space, index, shown) in cases {
        let mut a = vec![0.5; space.dim()];
        let err = e.perturb_continuous(&mut a, &space, 0, &mut rng()).unwrap_err();
        assert!(matches!(err, E::InvalidBounds { index: i, .. } if i == index), "{err}");
        says(&err, &[&format!("entry {index}"), shown]);
        assert!(a.iter().all(|&v| v == 0.5));
    }
}

#[test]
fn bad_discrete_actions() {
    let d = discrete(1);
    let err = d.choose_discrete(4, 4, 0, 0, &mut rng()).unwrap_err();
    assert_eq!(err, E::InvalidDiscreteAction { action: 4, n: 4 });
    says(&err, &["4 is not in 0..4"]);
    assert_eq!(d.choose_discrete(0, 0, 0, 0, &mut rng()), Err(E::InvalidDiscreteAction { action: 0, n: 0 }));
    let mut actions = [0, 1, 2];
    let err = d.choose_discrete_batch(&mut actions, 3, &[0, 0], 0, &mut rng()).unwrap_err();
    assert_eq!(err, E::BatchLength { actions: 3, subtasks: 2 });
    assert_eq!(actions, [0, 1, 2]);
}

#[test]
fn strategies_refuse_the_other_kind_of_action() {
    let mut a = [0.0, 0.0];
    let err =
        discrete(1).perturb_continuous(&mut a, &ActionSpace::uniform_box(2, -1.0, 1.0), 0, &mut rng()).unwrap_err();
    assert_eq!(err, E::WrongActionKind { strategy: Strategy::EpsilonGreedy, handles: "discrete", asked: "continuous" });
    says(&err, &["`epsilon_greedy`", "discrete", "continuous"]);
    for kind in [Strategy::Gaussian, Strategy::EpsilonGaussian, Strategy::PolicyStd] {
        let e = ExplorationConfig::new(kind).init(1).unwrap();
        let err = e.choose_discrete(0, 3, 0, 0, &mut rng()).unwrap_err();
        assert!(matches!(err, E::WrongActionKind { handles: "continuous", asked: "discrete", .. }), "{err}");
        says(&err, &[kind.name()]);
        let mut one = [1.0];
        let err = e.perturb_continuous(&mut one, &ActionSpace::Discrete { n: 3 }, 0, &mut rng()).unwrap_err();
        assert!(matches!(err, E::WrongActionKind { asked: "discrete", .. }), "{err}");
    }
}

#[test]
fn restoring_a_record_that_does_not_fit() {
    let record = AdaptiveRecord::new(3, 0.3).unwrap();
    let mut plain = ExplorationConfig::default().init(3).unwrap();
    let err = plain.restore_record(record.clone()).unwrap_err();
    says(&err, &["not adaptive"]);
    let err = continuous(4).restore_record(record.clone()).unwrap_err();
    says(&err, &["3 subtasks", "explorer 4"]);
    let mut other_tau = ExplorationConfig { tau: 0.5, ..Default::default() }.with_adaptive(true).init(3).unwrap();
    let err = other_tau.restore_record(record.clone()).unwrap_err();
    assert!(matches!(err, E::RecordMismatch { .. }));
    says(&err, &["0.3", "0.5"]);
    continuous(3).restore_record(record).unwrap();
}

#[test]
fn errors_draw_no_randomness() {
    let e = continuous(1);
    let mut used = rng();
    let space = ActionSpace::uniform_box(2, -1.0, 1.0);
    assert!(e.perturb_continuous(&mut [f32::NAN, 0.0], &space, 0, &mut used).is_err());
    assert!(discrete(1).choose_discrete(9, 3, 0, 0, &mut used).is_err());
    assert_eq!(used.random::<u64>(), rng().random::<u64>());
}
