//! End-to-end tests of `cargo xtask report` on synthetic run directories that follow `docs/run-directory.md`.

use std::collections::HashSet;
use std::fmt::Write as _;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use cairn_run_dir::{RunName, Summary};

/// The section headings `report.md` must have (kept in step with `report::table::SECTIONS`).
const SECTIONS: [&str; 7] = [
    "## Status: what is missing",
    "## Final success",
    "## Per-subgoal success at the end",
    "## Success relative to the ceiling",
    "## Which variant wins",
    "## Figures",
    "## Definitions",
];
/// Fig. 3's panel and header sizes (kept in step with `report::figure`).
const PANEL: (u32, u32) = (420, 320);
const HEADER: u32 = 60;
const SUBGOAL_FIGURE: (u32, u32) = (720, 440);

const EPISODES_PER_EPOCH: u32 = 800;

/// One synthetic run's shape.
struct Spec<'a> {
    task: &'a str,
    algo: &'a str,
    variant: &'a str,
    seed: u64,
    epochs_planned: u32,
    epochs_done: u32,
}

fn subgoals(task: &str) -> Vec<&'static str> {
    if task.starts_with("door-key") { vec!["key", "door", "goal"] } else { vec!["reach", "goal"] }
}

/// A smooth learning curve whose midpoint depends on the variant (adae learns first, vanilla last), with a small
/// seed-dependent wobble; `k` shifts it for earlier subgoals (learnt sooner).
fn success(variant: &str, seed: u64, epoch: u32, shift: f64) -> f64 {
    let midpoint = match variant {
        "adae" => 5.0,
        "ad" => 8.0,
        _ => 16.0,
    } - shift;
    let wobble = 0.03 * ((seed as f64 * 1.7 + f64::from(epoch) * 0.9).sin());
    (1.0 / (1.0 + (-(f64::from(epoch) - midpoint) / 1.5).exp()) * 0.95 + wobble).clamp(0.0, 1.0)
}

fn metrics_csv(spec: &Spec<'_>) -> String {
    let names = subgoals(spec.task);
    let mut header = "epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return,critic_loss,actor_loss,\
                      q_mean,temperature"
        .to_string();
    for k in 0..names.len() {
        write!(header, ",chained_success_{k},direct_success_{k}").unwrap();
    }
    for k in 0..names.len() {
        write!(header, ",epsilon_{k},sigma_{k},std_scale_{k}").unwrap();
    }
    let mut text = header + "\n";
    for epoch in 1..=spec.epochs_done {
        let last = names.len() - 1;
        let final_success = success(spec.variant, spec.seed, epoch, 0.0);
        let (actor, temperature) = match spec.algo {
            "dqn" => (String::new(), String::new()),
            "ddpg" => ("-3.1".to_string(), String::new()),
            _ => ("-3.1".to_string(), "0.2".to_string()),
        };
        write!(
            text,
            "{epoch},{},{},{},{:.1},{final_success:.4},-20.5,0.05,{actor},-4.2,{temperature}",
            epoch * EPISODES_PER_EPOCH,
            epoch * 40_000,
            epoch * 32_000,
            f64::from(epoch) * 61.3,
        )
        .unwrap();
        for k in 0..names.len() {
            let shift = 2.0 * (last - k) as f64;
            let chained = if k == last { final_success } else { success(spec.variant, spec.seed, epoch, shift) };
            let direct = success(spec.variant, spec.seed + 1, epoch, shift + 1.0);
            write!(text, ",{chained:.4},{direct:.4}").unwrap();
        }
        for _ in 0..names.len() {
            match spec.algo {
                "dqn" => text.push_str(",0.5,,"),
                "ddpg" => text.push_str(",0.1,0.02,"),
                _ => text.push_str(",,,0.4"),
            }
        }
        text.push('\n');
    }
    text
}

fn run_name(spec: &Spec<'_>) -> String {
    RunName::new(spec.task, spec.algo, spec.variant, spec.seed).to_string()
}

fn summary_json(spec: &Spec<'_>) -> String {
    let last = success(spec.variant, spec.seed, spec.epochs_done, 0.0);
    let summary = Summary {
        name: run_name(spec),
        task: spec.task.into(),
        algo: spec.algo.into(),
        variant: spec.variant.into(),
        seed: spec.seed,
        profile: "quick".into(),
        epochs_planned: spec.epochs_planned as usize,
        epochs_done: spec.epochs_done as usize,
        finished: spec.epochs_done == spec.epochs_planned,
        stopped_early: false,
        final_success: last as f32,
        best_success: last as f32,
        episodes: u64::from(spec.epochs_done) * u64::from(EPISODES_PER_EPOCH),
        env_steps: u64::from(spec.epochs_done) * 40_000,
        updates: u64::from(spec.epochs_done) * 32_000,
        wall_seconds: f64::from(spec.epochs_done) * 61.3,
        subgoals: subgoals(spec.task).iter().map(|s| (*s).to_string()).collect(),
        final_evaluation: None,
        provenance: Vec::new(),
    };
    summary.to_json()
}

fn write_run(root: &Path, spec: &Spec<'_>) -> PathBuf {
    let dir = root.join(run_name(spec));
    fs::create_dir_all(dir.join("checkpoints")).unwrap();
    fs::write(dir.join("config.toml"), format!("[run]\ntask = \"{}\"\n", spec.task)).unwrap();
    fs::write(dir.join("metrics.csv"), metrics_csv(spec)).unwrap();
    fs::write(dir.join("summary.json"), summary_json(spec)).unwrap();
    fs::write(dir.join("events.jsonl"), "{\"time\": 0.0, \"event\": \"start\"}\n").unwrap();
    dir
}

const PAIRS: [(&str, &str); 6] = [
    ("chest-push", "ddpg"),
    ("chest-pick", "ddpg"),
    ("chest-push", "sac"),
    ("chest-pick", "sac"),
    ("door-key-15", "dqn"),
    ("door-key-25", "dqn"),
];
const VARIANTS: [&str; 3] = ["vanilla", "ad", "adae"];
const SEEDS: [u64; 3] = [1, 2, 3];
const EPOCHS: u32 = 20;

/// The whole matrix, finished.
fn write_matrix(root: &Path) {
    for (task, algo) in PAIRS {
        for variant in VARIANTS {
            for seed in SEEDS {
                let spec = Spec { task, algo, variant, seed, epochs_planned: EPOCHS, epochs_done: EPOCHS };
                write_run(root, &spec);
            }
        }
    }
}

fn report(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xtask")).arg("report").args(args).output().unwrap()
}

fn ok(output: &Output) {
    assert!(
        output.status.success(),
        "xtask report failed: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Checks a PNG: its size, and that it is not blank (many colours, a good share of non-white pixels).
fn check_png(path: &Path, size: (u32, u32)) {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let image = image::load_from_memory_with_format(&bytes, image::ImageFormat::Png).unwrap().to_rgb8();
    assert_eq!(image.dimensions(), size, "{}", path.display());
    let colours: HashSet<[u8; 3]> = image.pixels().map(|p| p.0).collect();
    let inked = image.pixels().filter(|p| p.0 != [255, 255, 255]).count();
    let share = inked as f64 / f64::from(size.0 * size.1);
    assert!(colours.len() > 20, "{} has only {} colours", path.display(), colours.len());
    assert!(share > 0.02, "{} is nearly blank ({share:.4} inked)", path.display());
}

/// Checks an SVG loosely: the root element, its size, and that it draws lines and text.
fn check_svg(path: &Path, size: (u32, u32)) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text.find("<svg").unwrap_or_else(|| panic!("{} has no <svg", path.display()));
    assert!(text[..start].trim().is_empty() || text[..start].trim_start().starts_with("<?xml"), "{}", path.display());
    let root = &text[start..start + text[start..].find('>').unwrap()];
    assert!(root.contains(&format!("width=\"{}\"", size.0)), "{}: {root}", path.display());
    assert!(root.contains(&format!("height=\"{}\"", size.1)), "{}: {root}", path.display());
    assert!(text.matches("<polyline").count() + text.matches("<path").count() > 3, "{} draws no lines", path.display());
    assert!(text.contains("<text"), "{} has no text", path.display());
    assert!(text.trim_end().ends_with("</svg>"), "{} is cut short", path.display());
}

#[test]
fn the_full_matrix_gives_every_table_the_verdicts_and_valid_figures() {
    let runs = tempfile::tempdir().unwrap();
    let out = tempfile::tempdir().unwrap();
    write_matrix(runs.path());
    let ceilings = runs.path().join("ceilings.toml");
    fs::write(&ceilings, "door-key-15 = 0.980\ndoor-key-25 = 0.774\n").unwrap();
    let output = report(&[
        "--runs",
        runs.path().to_str().unwrap(),
        "--out",
        out.path().to_str().unwrap(),
        "--ceilings",
        ceilings.to_str().unwrap(),
    ]);
    ok(&output);

    let text = fs::read_to_string(out.path().join("report.md")).unwrap();
    for section in SECTIONS {
        assert!(text.contains(section), "report.md lacks `{section}`:\n{text}");
    }
    assert!(text.contains("Nothing is missing"), "{text}");
    // One row per cell in the final-success table and the subgoal table, and door-key rows in the ceiling table.
    let cells = PAIRS.len() * VARIANTS.len();
    let rows = |prefix: &str| text.lines().filter(|line| line.starts_with(prefix)).count();
    // The final-success, subgoal, interval and other-estimator tables give a row per variant, the improvement table
    // one per pair of variants compared (AD against vanilla, AD+AE against AD), the spread table one (AD+AE against
    // AD).
    assert_eq!(rows("| chest-push | ddpg |"), 4 * VARIANTS.len() + 2 + 1, "{text}");
    assert_eq!(rows("| door-key-15 | 0.980 | dqn |"), VARIANTS.len(), "{text}");
    // Intervals, the other estimator, improvements, spreads, and the claims: four a (task, algorithm) pair.
    let interval_rows = 2 * (cells + 1) + (2 * PAIRS.len() + 1) + (PAIRS.len() + 1) + (4 * PAIRS.len() + 1);
    let table_rows = text.lines().filter(|line| line.starts_with("| ")).count();
    assert_eq!(table_rows, 2 * (cells + 1) + 2 * 3 + 1 + interval_rows, "{text}");
    // The intervals: every cell's seeds, a mean and an IQM with their intervals, and the scores for rliable.
    assert!(text.contains("## Intervals over seeds") && text.contains("### Probability of improvement"), "{text}");
    let row = text.lines().find(|l| l.starts_with("| chest-push | ddpg | adae | 3 | last5 |")).expect("interval row");
    assert_eq!(row.matches(" [").count(), 3, "mean, IQM and the median episodes to 0.9 with intervals: {row}");
    let scores: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.path().join("scores.json")).unwrap()).unwrap();
    assert_eq!(scores["cells"].as_array().unwrap().len(), cells);
    assert_eq!(scores["improvements"].as_array().unwrap().len(), 2 * PAIRS.len());
    assert_eq!(scores["spreads"].as_array().unwrap().len(), PAIRS.len());
    assert_eq!(scores["claims"].as_array().unwrap().len(), 4 * PAIRS.len());
    assert!(text.contains("### The paper's claims, a row per task and algorithm"), "{text}");
    let claim = text.lines().find(|l| l.starts_with("| 1. AD > vanilla (final score) | chest-push | ddpg |")).unwrap();
    assert!(claim.contains("(1/20)"), "three seeds all above: the exact p-value is 1/20: {claim}");
    assert!(text.contains("### Spread across seeds: AD+AE against AD"), "{text}");
    assert!(out.path().join("profiles.png").is_file() && out.path().join("profiles.svg").is_file());
    // The verdicts are computed: adae learns first and ends highest on every task.
    for (task, algo) in PAIRS {
        assert!(text.contains(&format!("### {task}")), "{text}");
        assert!(text.contains(&format!("With {algo}, adae (")), "{text}");
    }
    assert!(text.contains("Fastest to a mean of 0.9: adae after"), "{text}");
    assert!(text.contains("vanilla not reached") || text.contains("then ad after"), "{text}");
    assert!(text.contains("not reached"), "vanilla's mean never reaches 0.9 in 20 epochs:\n{text}");
    assert!(text.contains("key: "), "{text}");
    // Wall time to a test at 0.9: the mean over seeds of each seed's first raw 0.9 (61.3 s an epoch), every seed.
    let first_epochs: Vec<u32> = SEEDS
        .iter()
        .map(|&seed| {
            (1..=EPOCHS)
                .find(|&epoch| format!("{:.4}", success("adae", seed, epoch, 0.0)).parse::<f64>().unwrap() >= 0.9)
        })
        .map(|epoch| epoch.expect("the synthetic adae curve reaches 0.9"))
        .collect();
    let mean = f64::from(first_epochs.iter().sum::<u32>()) * 61.3 / SEEDS.len() as f64;
    let whole = mean.round() as u64;
    let expected = format!("| {} min {:02} s (3 of 3 seeds) |", whole / 60, whole % 60);
    let adae_row = text.lines().find(|line| line.starts_with("| chest-push | ddpg | adae |")).unwrap();
    assert!(adae_row.ends_with(&expected), "{adae_row} should end with {expected}");

    let columns = 2;
    let fig3 = (PANEL.0 * columns, HEADER + PANEL.1 * 3);
    assert!(text.contains(&format!("`fig3.png`: {} \u{d7} {} px", fig3.0, fig3.1)), "{text}");
    check_png(&out.path().join("fig3.png"), fig3);
    check_svg(&out.path().join("fig3.svg"), fig3);
    // The relative figure's title is longer than two panels are wide: the figure widens to hold it, same height.
    let relative = image::open(out.path().join("fig3-relative.png")).unwrap().to_rgb8().dimensions();
    assert!(relative.0 > fig3.0 && relative.1 == fig3.1, "fig3-relative.png is {relative:?}");
    check_png(&out.path().join("fig3-relative.png"), relative);
    check_svg(&out.path().join("fig3-relative.svg"), relative);
    let subgoal_dir = out.path().join("subgoals");
    let pngs = fs::read_dir(&subgoal_dir).unwrap().filter(|e| e.as_ref().unwrap().path().extension().unwrap() == "png");
    assert_eq!(pngs.count(), cells * SEEDS.len());
    let one = "door-key-15__dqn__ad__2";
    check_png(&subgoal_dir.join(format!("{one}.png")), SUBGOAL_FIGURE);
    check_svg(&subgoal_dir.join(format!("{one}.svg")), SUBGOAL_FIGURE);
    // Nothing was written into the runs directory.
    assert!(!runs.path().join("report.md").exists());
}

#[test]
fn partial_results_are_reported_not_fatal() {
    let runs = tempfile::tempdir().unwrap();
    let root = runs.path();
    // Two algorithms on one task and DQN on DoorKey; one cell lacks a seed, one run is still going, one run has a
    // metrics file cut mid-line and no summary, one has no data yet, and a stray folder has run files.
    for (task, algo) in [("chest-push", "ddpg"), ("chest-push", "sac"), ("door-key-15", "dqn")] {
        for variant in ["vanilla", "ad"] {
            for seed in [1, 2] {
                if (task, algo, variant, seed) == ("chest-push", "sac", "ad", 2) {
                    continue;
                }
                let epochs_done = if (algo, variant, seed) == ("ddpg", "ad", 2) { 7 } else { 12 };
                write_run(root, &Spec { task, algo, variant, seed, epochs_planned: 12, epochs_done });
            }
        }
    }
    write_run(
        root,
        &Spec { task: "chest-pick", algo: "ddpg", variant: "vanilla", seed: 1, epochs_planned: 12, epochs_done: 12 },
    );
    let stopped = root.join("chest-push__ddpg__ad__2/events.jsonl");
    fs::write(&stopped, "{\"time\": 0.0, \"event\": \"start\"}\n{\"time\": 9.5, \"event\": \"interrupted\"}\n")
        .unwrap();
    let cut = root.join("door-key-15__dqn__ad__2");
    fs::remove_file(cut.join("summary.json")).unwrap();
    let mut metrics = fs::read_to_string(cut.join("metrics.csv")).unwrap();
    metrics.truncate(metrics.len() - 20);
    fs::write(cut.join("metrics.csv"), metrics).unwrap();
    let empty = root.join("door-key-15__dqn__vanilla__3");
    fs::create_dir_all(&empty).unwrap();
    fs::write(empty.join("config.toml"), "[run]\n").unwrap();
    fs::create_dir_all(root.join("scratch")).unwrap();
    fs::write(root.join("scratch/metrics.csv"), "epoch\n").unwrap();

    // The output goes into the runs directory by default.
    let output = report(&["--runs", root.to_str().unwrap(), "--smoothing", "3"]);
    ok(&output);
    let text = fs::read_to_string(root.join("report.md")).unwrap();
    for section in SECTIONS {
        assert!(text.contains(section), "report.md lacks `{section}`:\n{text}");
    }
    assert!(text.contains("- Missing: `chest-push` / `sac` / `ad`, seeds 2 (no run directory)."), "{text}");
    assert!(text.contains("- Unfinished (interrupted): `chest-push__ddpg__ad__2`, 7 of 12 epochs."), "{text}");
    assert!(
        text.contains(
            "- Unfinished (running or stopped; last event `start`): `door-key-15__dqn__ad__2`, 11 of ? epochs."
        ),
        "{text}"
    );
    assert!(text.contains("- No data yet: `door-key-15__dqn__vanilla__3`."), "{text}");
    assert!(text.contains("is incomplete"), "{text}");
    assert!(text.contains("scratch"), "{text}");
    // A seed is expected in every cell of the task it was seen on (DoorKey's seed 3), not on the other tasks.
    assert!(text.contains("- Missing: `door-key-15` / `dqn` / `ad`, seeds 3 (no run directory)."), "{text}");
    assert!(!text.contains("- Missing: `chest-push` / `ddpg` / `vanilla`"), "{text}");
    assert!(text.contains("are partial"), "{text}");
    assert!(text.contains("smoothed over the last 3 epochs"), "{text}");
    assert!(text.contains("No ceilings given"), "{text}");
    assert!(!root.join("fig3-relative.png").exists());
    assert!(text.contains("- Fig. 3 panel without runs: `sac` on `chest-pick`"), "{text}");
    let fig3 = (PANEL.0 * 2, HEADER + PANEL.1 * 3);
    check_png(&root.join("fig3.png"), fig3);
    check_svg(&root.join("fig3.svg"), fig3);
    assert!(root.join("subgoals/door-key-15__dqn__ad__2.png").exists());
    assert!(!root.join("subgoals/door-key-15__dqn__vanilla__3.png").exists());
}

#[test]
fn an_empty_runs_directory_gives_a_report_saying_so() {
    let runs = tempfile::tempdir().unwrap();
    let output = report(&["--runs", runs.path().to_str().unwrap()]);
    ok(&output);
    let text = fs::read_to_string(runs.path().join("report.md")).unwrap();
    assert!(text.contains("No run directories"), "{text}");
    for section in SECTIONS {
        assert!(text.contains(section), "report.md lacks `{section}`:\n{text}");
    }
    assert!(!runs.path().join("fig3.png").exists());
}

#[test]
fn bad_inputs_are_errors_that_say_what_is_wrong() {
    let runs = tempfile::tempdir().unwrap();
    let missing = runs.path().join("nowhere");
    let output = report(&["--runs", missing.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("does not exist"), "{output:?}");

    let ceilings = runs.path().join("ceilings.toml");
    fs::write(&ceilings, "door-key-15 = 1.5\n").unwrap();
    let output = report(&["--runs", runs.path().to_str().unwrap(), "--ceilings", ceilings.to_str().unwrap()]);
    assert!(!output.status.success());
    assert!(String::from_utf8_lossy(&output.stderr).contains("outside (0, 1]"), "{output:?}");

    let output = report(&["--runs", runs.path().to_str().unwrap(), "--smoothing", "0"]);
    assert!(!output.status.success());
}
