//! Properties of the adaptive record's Polyak update.

use cairn_explore::{AdaptiveRecord, ExplorationConfig, Strategy as Kind};
use proptest::prelude::*;

fn unit_vec(n: usize) -> impl Strategy<Value = Vec<f32>> {
    proptest::collection::vec(0.0f32..=1.0, n)
}

/// A record of `n` subtasks whose successes are `old` (reached with one tau-1 update).
fn record_at(old: &[f32], tau: f32) -> AdaptiveRecord {
    let mut r = AdaptiveRecord::new(old.len(), 1.0).unwrap();
    r.update(old).unwrap();
    let json = serde_json::json!({ "tau": tau, "successes": r.successes() });
    serde_json::from_value(json).unwrap()
}

proptest! {
    #[test]
    fn tau_zero_changes_nothing((old, new) in (1usize..6).prop_flat_map(|n| (unit_vec(n), unit_vec(n)))) {
        let mut r = record_at(&old, 0.0);
        r.update(&new).unwrap();
        prop_assert_eq!(r.successes(), &old[..]);
    }

    #[test]
    fn tau_one_copies((old, new) in (1usize..6).prop_flat_map(|n| (unit_vec(n), unit_vec(n)))) {
        let mut r = record_at(&old, 1.0);
        r.update(&new).unwrap();
        prop_assert_eq!(r.successes(), &new[..]);
    }

    #[test]
    fn result_lies_between_old_and_new(
        (old, new) in (1usize..6).prop_flat_map(|n| (unit_vec(n), unit_vec(n))),
        tau in 0.0f32..=1.0,
    ) {
        let mut r = record_at(&old, tau);
        r.update(&new).unwrap();
        for ((&s, &o), &x) in r.successes().iter().zip(&old).zip(&new) {
            prop_assert!(o.min(x) <= s && s <= o.max(x), "old {o} new {x} tau {tau} gave {s}");
            let expected = (1.0 - tau) * o + tau * x;
            prop_assert!((s - expected).abs() <= 1e-6, "old {o} new {x} tau {tau}: {s} vs {expected}");
        }
    }

    #[test]
    fn converges_to_a_constant_success(
        (old, target) in (1usize..6).prop_flat_map(|n| (unit_vec(n), unit_vec(n))),
        tau in 0.05f32..=1.0,
    ) {
        let mut r = record_at(&old, tau);
        let mut gap = 1.0f32;
        for _ in 0..400 {
            r.update(&target).unwrap();
            let now = r.successes().iter().zip(&target).map(|(s, t)| (s - t).abs()).fold(0.0, f32::max);
            prop_assert!(now <= gap + 1e-7, "the gap to the target grew: {gap} -> {now}");
            gap = now;
        }
        // (1 - 0.05)^400 is about 1e-9.
        prop_assert!(gap <= 1e-5, "still {gap} away from {target:?}");
    }
}

#[test]
fn the_explorer_updates_its_record_and_restores_it() {
    let config = ExplorationConfig::new(Kind::EpsilonGaussian).with_adaptive(true);
    let mut trained = config.init(3).unwrap();
    trained.update(&[1.0, 0.5, 0.0]).unwrap();
    trained.update(&[1.0, 1.0, 0.0]).unwrap();
    let saved = serde_json::to_string(trained.record().unwrap()).unwrap();

    let mut resumed = config.init(3).unwrap();
    assert_eq!(resumed.record().unwrap().successes(), &[0.0; 3]);
    resumed.restore_record(serde_json::from_str(&saved).unwrap()).unwrap();
    assert_eq!(resumed, trained);
    assert_eq!(resumed.parameters(1, 0).unwrap(), trained.parameters(1, 0).unwrap());
}

#[test]
fn without_the_record_updates_are_checked_and_ignored() {
    let mut e = ExplorationConfig::default().init(2).unwrap();
    assert!(e.record().is_none());
    e.update(&[1.0, 1.0]).unwrap();
    let p = e.parameters(0, 0).unwrap();
    assert_eq!((p.epsilon, p.sigma), (0.2, 0.05));
    assert!(e.update(&[1.0]).is_err());
    assert!(e.update(&[1.0, -0.5]).is_err());
}
