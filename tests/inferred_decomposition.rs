//! A user's own env given only its recorded episodes: the episodes of a scripted policy (the user's, written here)
//! go to a file in `cairn-decompose`'s format, come back, and the decomposition inferred from them binds to the
//! env and trains abstract demonstrations ahead of vanilla HER, as the hand-written one does (`own_goal_env.rs`).

use std::path::Path;

use cairn_decompose::{Episodes, RecordedEpisode, decompose};
use cairn_demo::{Decomposition, Task};
use cairn_env::GoalEnv;
use cairn_tests::button_room::{ButtonRoom, scripted};
use cairn_tests::room_runs::{EPOCHS, train};
use cairn_train::Variant;

/// Episodes of the scripted policy from reset seeds `seeds`, as a user records them.
fn recorded(seeds: std::ops::Range<u64>) -> Episodes {
    let mut env = ButtonRoom::new();
    let mut episodes = Episodes::for_spec(env.spec());
    for seed in seeds {
        let mut obs = env.reset(seed);
        let mut episode = RecordedEpisode::default();
        loop {
            episode.observations.push(obs.observation.clone());
            episode.achieved_goals.push(obs.achieved_goal.clone());
            episode.desired_goals.push(obs.desired_goal.clone());
            let step = env.step(&scripted(&obs, (seed + episode.len() as u64 / 2).is_multiple_of(2))).unwrap();
            obs = step.observation;
            if step.terminated || step.truncated {
                episode.observations.push(obs.observation.clone());
                episode.achieved_goals.push(obs.achieved_goal.clone());
                episode.desired_goals.push(obs.desired_goal.clone());
                break;
            }
        }
        episodes.episodes.push(episode);
    }
    episodes
}

/// The decomposition inferred from three recorded episodes, through a file.
fn inferred(dir: &Path) -> (Decomposition, String) {
    let file = dir.join("button-room.jsonl");
    recorded(0..3).write_file(&file).unwrap();
    let episodes = Episodes::read_file(&file).unwrap();
    assert_eq!(episodes.episodes.len(), 3);
    let (inferred, text) = decompose(&episodes).unwrap();
    (inferred.decomposition, text)
}

#[test]
fn the_inferred_decomposition_reads_the_button_from_the_observation_and_binds() {
    let dir = tempfile::tempdir().unwrap();
    let (decomposition, text) = inferred(dir.path());
    let env = ButtonRoom::new();
    let spec = env.spec();
    let parsed = Decomposition::from_toml_str(&text).unwrap();
    assert_eq!(parsed, decomposition);
    parsed.bind(&spec.goal_layout, &spec.observation_layout).unwrap();
    // As the hand-written file: stand on the button (its cell from the observation) and press it; then the task.
    assert_eq!(decomposition.subgoals.len(), 2, "{text}");
    let first = &decomposition.subgoals[0];
    assert_eq!(first.goal["agent"].to_string(), "{ observation = \"button\" }", "{text}");
    assert_eq!(first.goal["pressed"].to_string(), "\"final\"", "{text}");
    assert!(decomposition.subgoals.last().unwrap().goal.iter().all(|(c, s)| s.is_final_of_itself(c)));
    assert!(text.contains("in 3 of 3 episodes"), "{text}");
}

#[test]
fn the_inferred_decomposition_trains_abstract_demonstrations_ahead_of_vanilla() {
    let dir = tempfile::tempdir().unwrap();
    let (decomposition, _) = inferred(dir.path());
    let task = || Task::new("button-room", || Box::new(ButtonRoom::new()), decomposition.clone());
    let ad = train(task(), Variant::Ad, &dir.path().join("ad"));
    let vanilla = train(task(), Variant::Vanilla, &dir.path().join("vanilla"));
    eprintln!("final-goal success by epoch, inferred decomposition: AD {ad:?}, vanilla {vanilla:?}");
    let best = |curve: &[f64]| curve.iter().copied().fold(0.0, f64::max);
    let mean = |curve: &[f64]| curve.iter().sum::<f64>() / curve.len() as f64;
    assert!(best(&ad) >= 0.5, "AD with the inferred file learns the room in {EPOCHS} epochs: {ad:?}");
    assert!(mean(&ad) >= mean(&vanilla) + 0.15, "AD leads over the run: AD {ad:?}, vanilla {vanilla:?}");

    // The trained policy records episodes of its own (`cairn record --run DIR`), closed loop, and a decomposition
    // inferred from them binds too: demonstrations need no scripted solver once a policy succeeds.
    let run =
        std::fs::read_dir(dir.path().join("ad")).unwrap().flatten().find(|e| e.path().join("config.toml").is_file());
    let run = run.unwrap().path();
    let mut trainer = cairn_train::Trainer::open_policy(task(), &run).unwrap();
    let options = cairn_decompose::RecordOptions { episodes: 2, first_seed: 1000, ..Default::default() };
    let mut policy = |_: u64, _: usize, observation: &cairn_env::GoalObservation| trainer.act(observation).ok();
    let own = cairn_decompose::record_acting(&task(), &options, &mut policy).unwrap();
    assert_eq!(own.episodes.len(), 2);
    let (from_policy, text) = decompose(&own).unwrap();
    let spec = ButtonRoom::new().spec().clone();
    from_policy.decomposition.bind(&spec.goal_layout, &spec.observation_layout).unwrap();
    assert!(text.contains("in 2 of 2 episodes"), "{text}");
}
