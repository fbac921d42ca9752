//! The run directory as a writer leaves it and a reader takes it back, through the public API only: the name of
//! the directory, `metrics.csv` (written row by row, cut short, resumed) and `summary.json`.

use cairn_run_dir::{
    EpochMetrics, ExplorationColumns, FinalEvaluation, METRICS, Provenance, RunDirError, RunName, SUMMARY, Summary,
    TrainingEpisodes, metrics_header, parse_metrics, without_wall_clock,
};

const SUBGOALS: usize = 2;

fn epoch(epoch: usize, final_success: f32) -> EpochMetrics {
    EpochMetrics {
        epoch,
        episodes: 320 * epoch as u64,
        env_steps: 16_000 * epoch as u64,
        updates: 3_200 * epoch as u64,
        wall_seconds: 30.25 * epoch as f64,
        final_success,
        mean_return: -40.5,
        critic_loss: Some(0.125),
        actor_loss: None,
        q_mean: Some(-3.5),
        temperature: None,
        chained: vec![1.0, final_success],
        direct: vec![0.5, final_success],
        exploration: ExplorationColumns {
            names: ExplorationColumns::shipped_names(),
            values: vec![vec![0.2, 0.05, 1.0]; SUBGOALS],
        },
        update_ms: Some(9.5),
        training: TrainingEpisodes::default(),
    }
}

/// A `metrics.csv` as the trainer appends it: the header, then one line per epoch.
fn metrics_text(rows: &[EpochMetrics]) -> String {
    let mut text = metrics_header(SUBGOALS) + "\n";
    for row in rows {
        text.push_str(&row.to_csv());
        text.push('\n');
    }
    text
}

fn summary(name: &RunName, epochs_done: usize, finished: bool) -> Summary {
    Summary {
        name: name.to_string(),
        task: name.task.clone(),
        algo: name.algo.clone(),
        variant: name.variant.clone(),
        seed: name.seed,
        profile: "fast".into(),
        epochs_planned: 3,
        epochs_done,
        finished,
        stopped_early: false,
        final_success: 0.75,
        best_success: 0.75,
        episodes: 960,
        env_steps: 48_000,
        updates: 9_600,
        wall_seconds: 90.75,
        subgoals: vec!["open-lid".into(), "place".into()],
        final_evaluation: finished.then_some(FinalEvaluation {
            epoch: epochs_done,
            episodes: 100,
            final_success: 0.71,
            chained_success: 0.8,
        }),
        provenance: vec![
            Provenance::of_this_process("created", 0, "0.1.0", Some("0123456789abcdef"), Some(false)),
            Provenance::of_this_process("resumed", 2, "0.1.0", Some("0123456789abcdef"), Some(true)),
        ],
    }
}

#[test]
fn a_written_run_directory_reads_back_as_written() {
    let root = tempfile::tempdir().unwrap();
    let name = RunName::new("chest-pick", "ddpg", "ad", 44);
    let dir = root.path().join(name.to_string());
    std::fs::create_dir(&dir).unwrap();
    let rows = [epoch(1, 0.0), epoch(2, 0.5), epoch(3, 0.75)];
    std::fs::write(dir.join(METRICS), metrics_text(&rows)).unwrap();
    std::fs::write(dir.join(SUMMARY), summary(&name, 3, true).to_json()).unwrap();

    let read_name: RunName = dir.file_name().unwrap().to_str().unwrap().parse().unwrap();
    assert_eq!(read_name, name);
    let read = Summary::read(&dir).unwrap();
    assert_eq!(read, summary(&name, 3, true));
    assert_eq!(read.provenance[1].short_commit(), "0123456+dirty");

    let (metrics, notes) = parse_metrics(&std::fs::read_to_string(dir.join(METRICS)).unwrap()).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(metrics.subgoals, SUBGOALS);
    assert_eq!(metrics.columns.join(","), metrics_header(SUBGOALS));
    let read: Vec<(u32, f64, f64, Option<f64>)> =
        metrics.rows.iter().map(|r| (r.epoch, r.episodes, r.final_success, r.chained[1])).collect();
    assert_eq!(read, [(1, 320.0, 0.0, Some(0.0)), (2, 640.0, 0.5, Some(0.5)), (3, 960.0, 0.75, Some(0.75))]);
    assert_eq!(metrics.rows[1].wall_seconds, 60.5);
    let last = metrics.rows.last().unwrap();
    assert_eq!((last.epoch, last.episodes, last.wall_seconds), (3, 960.0, 90.75));
    assert_eq!(last.chained, [Some(1.0), Some(0.75)]);
    assert_eq!(last.direct, [Some(0.5), Some(0.75)]);
    let at = |column: &str| metrics.columns.iter().position(|c| c == column).unwrap();
    assert_eq!(last.values[at("q_mean")], -3.5);
    assert!(last.values[at("actor_loss")].is_nan(), "an empty field reads as NaN");
    assert_eq!(last.values[at("sigma_1")], 0.05, "f32 values are written in their shortest form");
}

#[test]
fn a_live_or_resumed_metrics_file_reads_as_the_run_stands() {
    // Cut mid-line by a crash: the complete rows stand, the cut one is noted.
    let full = metrics_text(&[epoch(1, 0.0), epoch(2, 0.5)]);
    let cut = &full[..full.len() - 12];
    let (metrics, notes) = parse_metrics(cut).unwrap();
    assert_eq!(metrics.rows.len(), 1);
    assert!(notes.len() == 1 && notes[0].contains("incomplete"), "{notes:?}");

    // Resumed from the checkpoint of epoch 1 after epoch 2 was written: the second epoch 2 replaces the first.
    let resumed = metrics_text(&[epoch(1, 0.0), epoch(2, 0.5), epoch(2, 0.25), epoch(3, 1.0)]);
    let (metrics, notes) = parse_metrics(&resumed).unwrap();
    let read: Vec<(u32, f64)> = metrics.rows.iter().map(|row| (row.epoch, row.final_success)).collect();
    assert_eq!(read, [(1, 0.0), (2, 0.25), (3, 1.0)]);
    assert!(notes.len() == 1 && notes[0].contains("repeats epoch 2"), "{notes:?}");
}

#[test]
fn two_runs_that_differ_only_in_wall_time_compare_equal_without_it() {
    let mut slower = epoch(1, 0.5);
    slower.wall_seconds *= 2.0;
    let a = metrics_text(&[epoch(1, 0.5)]);
    let b = metrics_text(&[slower]);
    assert_ne!(a, b);
    assert_eq!(without_wall_clock(&a), without_wall_clock(&b));
    let changed = metrics_text(&[epoch(1, 0.75)]);
    assert_ne!(without_wall_clock(&a), without_wall_clock(&changed));
}

#[test]
fn what_is_not_a_run_directory_is_named_in_the_error() {
    let root = tempfile::tempdir().unwrap();
    assert!(matches!("figures".parse::<RunName>(), Err(RunDirError::Name { name }) if name == "figures"));
    let missing = Summary::read(root.path()).unwrap_err();
    assert!(matches!(missing, RunDirError::Io { .. }) && missing.to_string().contains(SUMMARY), "{missing}");
    let error = parse_metrics("epoch,episodes,env_steps,final_success\n1,2,3,0.5\n").unwrap_err();
    assert!(matches!(error, RunDirError::MissingColumn { column: "wall_seconds" }), "{error}");
    assert_eq!(error.to_string(), "metrics.csv header has no `wall_seconds` column");
}
