//! The configuration as users write it (TOML) and as run directories store it.

use cairn_explore::{ExplorationConfig, Strategy};

#[test]
fn an_empty_table_gives_the_reference_defaults() {
    let c: ExplorationConfig = toml::from_str("").unwrap();
    assert_eq!(c, ExplorationConfig::default());
}

#[test]
fn a_full_table_parses() {
    let c: ExplorationConfig = toml::from_str(
        r#"
        strategy = "epsilon_greedy"
        epsilon = 0.1
        sigma = 0.2
        greedy_epsilon_start = 0.9
        greedy_epsilon_end = 0.01
        greedy_decay_steps = 100000
        adaptive = true
        tau = 0.5
        "#,
    )
    .unwrap();
    assert_eq!(c.strategy, Strategy::EpsilonGreedy);
    assert_eq!(c.greedy_decay_steps, 1e5, "an integer is accepted for the decay");
    assert!(c.adaptive);
    let e = c.init(2).unwrap();
    assert_eq!(e.record().unwrap().tau(), 0.5);
    assert!((e.parameters(0, 0).unwrap().epsilon - 0.9).abs() < 1e-6);
}

#[test]
fn unknown_keys_and_strategies_are_errors_naming_them() {
    let err = toml::from_str::<ExplorationConfig>("epsilonn = 0.3").unwrap_err().to_string();
    assert!(err.contains("epsilonn"), "{err}");
    let err = toml::from_str::<ExplorationConfig>(r#"strategy = "boltzmann""#).unwrap_err().to_string();
    assert!(err.contains("boltzmann"), "{err}");
    // Out-of-range values parse, and are refused when the explorer is built.
    let c: ExplorationConfig = toml::from_str("sigma = -1.0").unwrap();
    assert!(c.init(1).unwrap_err().to_string().contains("`sigma` = -1"));
}

#[test]
fn round_trips_through_toml_and_json() {
    for strategy in [Strategy::Gaussian, Strategy::EpsilonGaussian, Strategy::EpsilonGreedy, Strategy::PolicyStd] {
        let c = ExplorationConfig { tau: 0.25, ..ExplorationConfig::new(strategy).with_adaptive(true) };
        let text = toml::to_string(&c).unwrap();
        assert!(text.contains(&format!("strategy = \"{strategy}\"")), "{text}");
        assert_eq!(toml::from_str::<ExplorationConfig>(&text).unwrap(), c);
        let json = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<ExplorationConfig>(&json).unwrap(), c);
    }
}
