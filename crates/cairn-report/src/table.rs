//! `report.md`: the tables, the computed paragraphs on which variant wins, and what is missing.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::cells::{CellStats, Matrix, THRESHOLDS};
use crate::describe::Spread;
use crate::runs::{Discovery, Status};

/// What the report's text needs besides the matrix.
#[derive(Debug)]
pub struct Page<'a> {
    /// The runs directory as given.
    pub runs_dir: String,
    /// Smoothing window, in epochs.
    pub window: usize,
    /// Ceilings by task, and the file they came from.
    pub ceilings: Option<(&'a BTreeMap<String, f64>, String)>,
    /// The figures written: `(path relative to the report, (width, height))`.
    pub figures: Vec<(String, (u32, u32))>,
    /// Per-run subgoal figures: `(run name, path relative to the report)`.
    pub subgoal_figures: Vec<(String, String)>,
    /// Fig. 3 panels without data: `(algorithm, task)`.
    pub empty_panels: Vec<(String, String)>,
    /// Problems met while drawing (the report still gets written).
    pub figure_errors: Vec<String>,
}

/// The headings of `report.md`'s sections, in order (tests check they are all there).
pub const SECTIONS: [&str; 7] = [
    "## Status: what is missing",
    "## Final success",
    "## Per-subgoal success at the end",
    "## Success relative to the ceiling",
    "## Which variant wins",
    "## Figures",
    "## Definitions",
];

/// Formats a success rate.
fn rate(value: f64) -> String {
    format!("{value:.3}")
}

fn std_text(spread: &Spread) -> String {
    spread.std.map_or("\u{2013}".to_string(), |std| format!("{std:.3}"))
}

fn range_text(spread: &Spread) -> String {
    format!("{:.3}\u{2013}{:.3}", spread.min, spread.max)
}

/// Formats a count of episodes, e.g. `12,800`.
pub fn episodes_text(episodes: f64) -> String {
    // Episode counts are whole and far below 2^53.
    let whole = episodes.round().max(0.0) as u64;
    let digits = whole.to_string();
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(c);
    }
    out
}

fn reach_text(reach: Option<(u32, f64)>) -> String {
    reach.map_or("not reached".to_string(), |(epoch, episodes)| format!("{} (epoch {epoch})", episodes_text(episodes)))
}

/// Formats seconds as `45 s`, `13 min 32 s` or `2 h 05 min`.
pub fn duration_text(seconds: f64) -> String {
    let whole = seconds.round().max(0.0) as u64;
    match whole {
        0..60 => format!("{whole} s"),
        60..3600 => format!("{} min {:02} s", whole / 60, whole % 60),
        _ => format!("{} h {:02} min", whole / 3600, whole % 3600 / 60),
    }
}

fn seeds_text(cell: &CellStats) -> String {
    let mut text = format!("{}", cell.seeds.len());
    if cell.finished < cell.seeds.len() {
        write!(text, " ({} done)", cell.finished).unwrap();
    }
    if !cell.seeds_without_data.is_empty() {
        write!(text, " +{} without data", cell.seeds_without_data.len()).unwrap();
    }
    text
}

fn epochs_text(cell: &CellStats) -> String {
    let done = if cell.epochs_done.min == cell.epochs_done.max {
        format!("{}", cell.epochs_done.max)
    } else {
        format!("{}\u{2013}{}", cell.epochs_done.min, cell.epochs_done.max)
    };
    match cell.epochs_planned {
        Some(planned) => format!("{done} / {planned}"),
        None => done,
    }
}

/// Writes `report.md`'s text.
pub fn render(matrix: &Matrix, discovery: &Discovery, page: &Page<'_>) -> String {
    let mut out = String::new();
    let runs = &discovery.runs;
    let count = |status: Status| runs.iter().filter(|run| run.status() == status).count();
    writeln!(out, "# Cairn report\n").unwrap();
    writeln!(
        out,
        "Written by `cargo xtask report` from `{}`: {} runs ({} finished, {} unfinished, {} without data) in {} \
         cells with data; tasks {}; algorithms {}; variants {}; seeds {}; profile {}.\n",
        page.runs_dir,
        runs.len(),
        count(Status::Finished),
        count(Status::Unfinished),
        count(Status::NoData),
        matrix.cells.len(),
        list(&matrix.tasks),
        list(&matrix.algos),
        list(&matrix.variants),
        list(&matrix.seeds.iter().map(u64::to_string).collect::<Vec<_>>()),
        list(&profiles(discovery)),
    )
    .unwrap();
    status_section(&mut out, matrix, discovery, page);
    final_table(&mut out, matrix, page);
    subgoal_table(&mut out, matrix);
    ceiling_table(&mut out, matrix, page);
    winners_section(&mut out, matrix, page);
    figures_section(&mut out, page);
    definitions_section(&mut out, page);
    out
}

/// The profiles named by the runs' summaries, in order.
fn profiles(discovery: &Discovery) -> Vec<String> {
    let profiles: std::collections::BTreeSet<String> =
        discovery.runs.iter().filter_map(|run| run.summary.as_ref().map(|summary| summary.profile.clone())).collect();
    profiles.into_iter().collect()
}

fn list(names: &[String]) -> String {
    if names.is_empty() {
        "none".to_string()
    } else {
        names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
    }
}

fn status_section(out: &mut String, matrix: &Matrix, discovery: &Discovery, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[0]).unwrap();
    let mut lines = Vec::new();
    if discovery.runs.is_empty() {
        lines.push(format!("- No run directories (`task__algo__variant__seed`) found under `{}`.", page.runs_dir));
    }
    for (key, seeds) in &matrix.missing {
        let seeds = seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
        lines.push(format!(
            "- Missing: `{}` / `{}` / `{}`, seeds {seeds} (no run directory).",
            key.task, key.algo, key.variant
        ));
    }
    for run in &discovery.runs {
        match run.status() {
            Status::Finished => {}
            Status::Unfinished => {
                let done = run.rows().last().map_or(0, |row| row.epoch);
                let planned = run.epochs_planned().map_or("?".to_string(), |planned| planned.to_string());
                let state = match run.last_event.as_deref() {
                    Some("error") => "stopped with an error".to_string(),
                    Some("interrupted") => "interrupted".to_string(),
                    Some(event) => format!("running or stopped; last event `{event}`"),
                    None => "running or stopped".to_string(),
                };
                lines.push(format!("- Unfinished ({state}): `{}`, {done} of {planned} epochs.", run.name));
            }
            Status::NoData => lines.push(format!("- No data yet: `{}`.", run.name)),
        }
    }
    for run in &discovery.runs {
        let notes: Vec<&String> = run
            .notes
            .iter()
            .filter(|note| !(run.status() == Status::Unfinished && note.as_str() == "no summary.json yet"))
            .collect();
        if !notes.is_empty() {
            let notes = notes.iter().map(|note| note.as_str()).collect::<Vec<_>>().join("; ");
            lines.push(format!("- Note on `{}`: {notes}.", run.name));
        }
    }
    let profiles = profiles(discovery);
    if profiles.len() > 1 {
        lines.push(format!("- Mixed profiles: {}; runs of different profiles are not comparable.", list(&profiles)));
    }
    for (path, why) in &discovery.ignored {
        lines.push(format!("- Ignored `{}`: {why}.", path.display()));
    }
    for (algo, task) in &page.empty_panels {
        lines.push(format!(
            "- Fig. 3 panel without runs: `{algo}` on `{task}` (other algorithms of its row group have runs there)."
        ));
    }
    for error in &page.figure_errors {
        lines.push(format!("- Figure problem: {error}."));
    }
    if lines.is_empty() {
        writeln!(
            out,
            "Nothing is missing: every expected run is there and finished ({} runs).\n",
            discovery.runs.len()
        )
        .unwrap();
    } else {
        writeln!(
            out,
            "Expected runs: every (task, algorithm) pair seen, crossed with every variant seen and every seed seen \
             on that task. \
             Statistics below use the epochs each run has done, so unfinished cells can still change.\n"
        )
        .unwrap();
        for line in lines {
            writeln!(out, "{line}").unwrap();
        }
        writeln!(out).unwrap();
    }
    stopped_early(out, discovery);
}

/// The runs that ended before their planned epochs, having held their goal for the tests their schedule asked.
fn stopped_early(out: &mut String, discovery: &Discovery) {
    let stopped: Vec<String> = discovery
        .runs
        .iter()
        .filter_map(|run| {
            let summary = run.summary.as_ref().filter(|summary| summary.finished && summary.stopped_early)?;
            Some(format!("`{}` after {} of {} epochs", run.name, summary.epochs_done, summary.epochs_planned))
        })
        .collect();
    if stopped.is_empty() {
        return;
    }
    writeln!(
        out,
        "Stopped early (their final-goal test held the schedule's `early_stop_success` for `early_stop_tests` tests \
         running; their final evaluation is of the epoch they stopped at, and a curve's band after it leaves them \
         out): {}.\n",
        stopped.join(", ")
    )
    .unwrap();
}

fn final_table(out: &mut String, matrix: &Matrix, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[1]).unwrap();
    writeln!(
        out,
        "Final-goal test success over seeds (each seed's final evaluation where it has one, else its smoothed last test, \
         smoothed over the last {} epochs, or a tenth of a shorter run); episodes until the mean \
         curve first reaches 0.5 and 0.9; area under the success curve (mean success over the run); training wall \
         time per seed, and until each seed's first test at 0.9.\n",
        page.window
    )
    .unwrap();
    if matrix.cells.is_empty() {
        writeln!(out, "No cell has data yet.\n").unwrap();
        return;
    }
    writeln!(
        out,
        "| task | algorithm | variant | seeds | epochs | final success | std | min\u{2013}max | episodes to {} | \
         episodes to {} | area | wall time per seed | wall time to a test at {} |",
        THRESHOLDS[0], THRESHOLDS[1], THRESHOLDS[1]
    )
    .unwrap();
    writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|---|").unwrap();
    for cell in &matrix.cells {
        writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell.key.task,
            cell.key.algo,
            cell.key.variant,
            seeds_text(cell),
            epochs_text(cell),
            rate(cell.final_success.mean),
            std_text(&cell.final_success),
            range_text(&cell.final_success),
            reach_text(cell.reach[0]),
            reach_text(cell.reach[1]),
            area_text(&cell.area),
            duration_text(cell.wall_seconds.mean),
            wall_to_target_text(cell),
        )
        .unwrap();
    }
    writeln!(out).unwrap();
}

/// `"3 min 12 s (2 of 3 seeds)"`: the mean over the seeds that reached the target, and how many did.
fn wall_to_target_text(cell: &CellStats) -> String {
    match &cell.wall_to_target {
        None => "not reached".to_string(),
        Some(spread) if cell.seeds.len() == 1 => duration_text(spread.mean),
        Some(spread) => format!("{} ({} of {} seeds)", duration_text(spread.mean), spread.n, cell.seeds.len()),
    }
}

fn area_text(area: &Spread) -> String {
    match area.std {
        Some(std) => format!("{:.3} \u{b1} {std:.3}", area.mean),
        None => rate(area.mean),
    }
}

fn subgoal_table(out: &mut String, matrix: &Matrix) {
    writeln!(out, "{}\n", SECTIONS[2]).unwrap();
    writeln!(
        out,
        "Test success per subgoal at each seed's last epoch (smoothed like the final success), mean over seeds: \
         chained (subgoals given in order from the reset state) / direct (the subgoal given from the reset state). \
         The last subgoal is the final goal.\n"
    )
    .unwrap();
    if matrix.cells.is_empty() {
        writeln!(out, "No cell has data yet.\n").unwrap();
        return;
    }
    writeln!(out, "| task | algorithm | variant | per subgoal: chained / direct |").unwrap();
    writeln!(out, "|---|---|---|---|").unwrap();
    let maybe = |value: Option<f64>| value.map_or("\u{2013}".to_string(), rate);
    for cell in &matrix.cells {
        let subgoals = if cell.subgoals.is_empty() {
            "no subgoal columns".to_string()
        } else {
            cell.subgoals
                .iter()
                .map(|s| format!("{}: {} / {}", s.name, maybe(s.chained), maybe(s.direct)))
                .collect::<Vec<_>>()
                .join("; ")
        };
        writeln!(out, "| {} | {} | {} | {subgoals} |", cell.key.task, cell.key.algo, cell.key.variant).unwrap();
    }
    writeln!(out).unwrap();
}

fn ceiling_table(out: &mut String, matrix: &Matrix, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[3]).unwrap();
    let Some((ceilings, file)) = &page.ceilings else {
        writeln!(
            out,
            "No ceilings given. `--ceilings FILE` takes a TOML map `task = share`: the share of episodes any agent \
             can solve, e.g. for DoorKey the layouts solvable within the step limit (`docs/doorkey.md`: \
             `door-key-15 = 0.980`, `door-key-25 = 0.774`, `door-key-35 = 0.769`). Such a file could live at \
             `docs/ceilings.toml`; an example ships as `crates/cairn-report/assets/ceilings.example.toml`.\n"
        )
        .unwrap();
        return;
    };
    writeln!(out, "Final success and area divided by the task's ceiling, from `{file}`.\n").unwrap();
    let with: Vec<&CellStats> = matrix.cells.iter().filter(|cell| ceilings.contains_key(&cell.key.task)).collect();
    if with.is_empty() {
        writeln!(out, "No task with data has a ceiling in that file.\n").unwrap();
    } else {
        writeln!(
            out,
            "| task | ceiling | algorithm | variant | final success | relative | std | min\u{2013}max | relative area |"
        )
        .unwrap();
        writeln!(out, "|---|---|---|---|---|---|---|---|---|").unwrap();
        for cell in with {
            let ceiling = ceilings[&cell.key.task];
            let spread = &cell.final_success;
            writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} | {} | {:.3}\u{2013}{:.3} | {} |",
                cell.key.task,
                rate(ceiling),
                cell.key.algo,
                cell.key.variant,
                rate(spread.mean),
                rate(spread.mean / ceiling),
                spread.std.map_or("\u{2013}".to_string(), |std| format!("{:.3}", std / ceiling)),
                spread.min / ceiling,
                spread.max / ceiling,
                rate(cell.area.mean / ceiling),
            )
            .unwrap();
        }
        writeln!(out).unwrap();
    }
    let without: Vec<String> = matrix.tasks.iter().filter(|task| !ceilings.contains_key(*task)).cloned().collect();
    if !without.is_empty() {
        writeln!(out, "No ceiling for: {}.\n", list(&without)).unwrap();
    }
}

/// The computed paragraph on one task: per algorithm, which variant has the highest final success, which are tied
/// with it (within one standard deviation, the larger of the two), and which is fastest to 0.9.
pub fn verdict(task: &str, cells_by_algo: &[(String, Vec<&CellStats>)]) -> String {
    let mut sentences = Vec::new();
    for (algo, cells) in cells_by_algo {
        if cells.is_empty() {
            continue;
        }
        let partial = cells.iter().any(|cell| !cell.complete());
        let describe = |cell: &CellStats| {
            let spread = &cell.final_success;
            let seeds = if spread.n == 1 { "1 seed".to_string() } else { format!("{} seeds", spread.n) };
            match spread.std {
                Some(std) => format!("{} ({} \u{b1} {std:.3}, {seeds})", cell.key.variant, rate(spread.mean)),
                None => format!("{} ({}, {seeds})", cell.key.variant, rate(spread.mean)),
            }
        };
        if cells.len() == 1 {
            sentences.push(format!(
                "With {algo}, only {} has results, so there is nothing to compare{}.",
                describe(cells[0]),
                if partial { " (partial)" } else { "" }
            ));
            continue;
        }
        let mut ranked: Vec<&CellStats> = cells.clone();
        ranked.sort_by(|a, b| b.final_success.mean.total_cmp(&a.final_success.mean));
        let best = ranked[0];
        let tied: Vec<&CellStats> = ranked[1..]
            .iter()
            .copied()
            .filter(|cell| {
                let margin = best.final_success.std.unwrap_or(0.0).max(cell.final_success.std.unwrap_or(0.0));
                best.final_success.mean - cell.final_success.mean <= margin
            })
            .collect();
        let behind: Vec<&CellStats> =
            ranked[1..].iter().copied().filter(|cell| !tied.iter().any(|t| t.key == cell.key)).collect();
        let mut sentence = format!("With {algo}, {} has the highest final success", describe(best));
        if tied.is_empty() {
            sentence.push_str(" and wins by more than one standard deviation");
        } else {
            let names: Vec<String> = tied.iter().map(|cell| describe(cell)).collect();
            write!(
                sentence,
                ", but {} {} within one standard deviation of it, so {} tied",
                join_and(&names),
                if tied.len() == 1 { "is" } else { "are" },
                if tied.len() == 1 { "the two are" } else { "they are" }
            )
            .unwrap();
        }
        if !behind.is_empty() {
            let names: Vec<String> = behind.iter().map(|cell| describe(cell)).collect();
            write!(sentence, "; behind: {}", join_and(&names)).unwrap();
        }
        sentence.push('.');
        sentences.push(sentence);

        let mut reached: Vec<(&CellStats, (u32, f64))> =
            cells.iter().filter_map(|cell| cell.reach[1].map(|reach| (*cell, reach))).collect();
        reached.sort_by(|a, b| a.1.1.total_cmp(&b.1.1));
        let never: Vec<String> =
            cells.iter().filter(|cell| cell.reach[1].is_none()).map(|cell| cell.key.variant.clone()).collect();
        let threshold = THRESHOLDS[1];
        match reached.first() {
            None => sentences.push(format!("No {algo} variant's mean reaches {threshold} on {task}.")),
            Some((fastest, (epoch, episodes))) => {
                let mut sentence = format!(
                    "Fastest to a mean of {threshold}: {} after {} episodes (epoch {epoch})",
                    fastest.key.variant,
                    episodes_text(*episodes)
                );
                let others: Vec<String> = reached[1..]
                    .iter()
                    .map(|(cell, (_, episodes))| format!("{} after {}", cell.key.variant, episodes_text(*episodes)))
                    .collect();
                if !others.is_empty() {
                    write!(sentence, ", then {}", join_and(&others)).unwrap();
                }
                if !never.is_empty() {
                    write!(sentence, "; {} not reached", join_and(&never)).unwrap();
                }
                sentence.push('.');
                sentences.push(sentence);
            }
        }
        if partial {
            sentences
                .push(format!("(The {algo} results on {task} are partial: some seeds are unfinished or missing.)"));
        }
    }
    sentences.join(" ")
}

fn join_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [one] => one.clone(),
        [init @ .., last] => format!("{} and {last}", init.join(", ")),
    }
}

fn winners_section(out: &mut String, matrix: &Matrix, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[4]).unwrap();
    writeln!(
        out,
        "Computed from the table above: per task and algorithm, the variant with the highest mean final success; \
         another variant is tied with it when the gap is at most one sample standard deviation (the larger of the \
         two; a single seed has none).\n"
    )
    .unwrap();
    if matrix.cells.is_empty() {
        writeln!(out, "No cell has data yet.\n").unwrap();
        return;
    }
    for task in &matrix.tasks {
        let by_algo: Vec<(String, Vec<&CellStats>)> =
            matrix.algos.iter().map(|algo| (algo.clone(), matrix.cells_of(task, algo))).collect();
        if by_algo.iter().all(|(_, cells)| cells.is_empty()) {
            continue;
        }
        writeln!(out, "### {task}\n\n{}\n", verdict(task, &by_algo)).unwrap();
        if let Some((ceilings, _)) = &page.ceilings
            && let Some(ceiling) = ceilings.get(task)
        {
            writeln!(out, "The ceiling of {task} is {}: success rates are to be read against it.\n", rate(*ceiling))
                .unwrap();
        }
    }
}

fn figures_section(out: &mut String, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[5]).unwrap();
    writeln!(
        out,
        "Fig. 3 layout: one row per algorithm, one column per task (algorithms sharing tasks share columns); x = \
         training episodes, y = final-goal test success (from -0.04, so a curve at 0 shows); per variant the mean over \
         seeds with its 95 % bootstrap band, each seed's curve smoothed over {} epochs; a cell whose seeds end {:.1} or \
         more apart is drawn seed by seed; each panel's title gives its seed counts. `profiles.png`: performance \
         profiles of the final scores (section \"Intervals over seeds\"). Each PNG has an SVG beside it.\n",
        page.window,
        crate::cells::SPLIT
    )
    .unwrap();
    if page.figures.is_empty() {
        writeln!(out, "No figure was drawn.\n").unwrap();
    }
    for (path, (width, height)) in &page.figures {
        writeln!(out, "![{path}]({path})\n\n`{path}`: {width} \u{d7} {height} px.\n").unwrap();
    }
    if !page.subgoal_figures.is_empty() {
        writeln!(out, "Per-run success per subgoal (chained: solid, direct: dashed):\n").unwrap();
        for (name, path) in &page.subgoal_figures {
            writeln!(out, "- [{name}]({path})").unwrap();
        }
        writeln!(out).unwrap();
    }
}

fn definitions_section(out: &mut String, page: &Page<'_>) {
    writeln!(out, "{}\n", SECTIONS[6]).unwrap();
    let window = page.window;
    writeln!(
        out,
        "- Smoothing: a trailing moving average over the last {window} epochs (fewer at the start), per seed, so no \
         smoothed value uses a later test, and never over more than a tenth of a cell's epochs (rounded up: a \
         10-epoch run is not smoothed), so a short run is not smoothed into another verdict than its tests give; the \
         figures and the final and per-subgoal success use it.\n\
         - Final success: each seed's final evaluation (`summary.json`'s `final_evaluation`, \
         `schedule.final_test_episodes` episodes of the last policy) where it has one, else its smoothed final-goal \
         test success at its last epoch (the mean of its last {window} tests); mean, std and min\u{2013}max over \
         seeds.\n\
         - Std: the sample standard deviation over seeds (divisor n \u{2212} 1); \u{2013} for a single seed.\n\
         - Episodes to 0.5 / 0.9: the training episodes (`episodes` column, mean over seeds) at the first epoch at \
         which the mean over seeds of the smoothed curves is at or above the threshold; at each epoch the mean is over \
         the seeds that have done it.\n\
         - Area: the trapezoid rule on each seed's raw (epoch, final success) curve, divided by its epoch range, i.e. \
         the mean success over the run in [0, 1]; mean \u{b1} std over seeds.\n\
         - Wall time: the `wall_seconds` of each seed's last row (training time, excluding time not running), mean \
         over seeds.\n\
         - Wall time to a test at 0.9: the `wall_seconds` of each seed's first epoch whose raw (unsmoothed) final-goal \
         test is at or above 0.9, mean over the seeds that reach it; how many of the seeds did is given when there are \
         several.\n"
    )
    .unwrap();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::CellKey;

    fn cell(variant: &str, finals: &[f64], reach: Option<f64>) -> CellStats {
        let spread = Spread::of(finals).unwrap();
        CellStats {
            key: CellKey { task: "t".into(), algo: "dqn".into(), variant: variant.into() },
            seeds: (0..finals.len() as u64).collect(),
            finished: finals.len(),
            seeds_without_data: vec![],
            epochs_planned: Some(10),
            epochs_done: Spread::of(&[10.0]).unwrap(),
            window: 1,
            band: vec![],
            curves: vec![],
            final_success: spread,
            reach: [None, reach.map(|episodes| (5, episodes))],
            area: spread,
            subgoals: vec![],
            wall_seconds: spread,
            wall_to_target: reach.map(|_| spread),
        }
    }

    #[test]
    fn the_verdict_names_the_winner_ties_and_the_fastest() {
        let vanilla = cell("vanilla", &[0.1, 0.2, 0.3], None);
        let ad = cell("ad", &[0.9, 0.92, 0.94], Some(4000.0));
        let adae = cell("adae", &[0.88, 0.9, 0.92], Some(3200.0));
        let text = verdict("t", &[("dqn".into(), vec![&vanilla, &ad, &adae])]);
        assert!(text.starts_with("With dqn, ad (0.920 \u{b1} 0.020, 3 seeds) has the highest final success"), "{text}");
        assert!(text.contains("but adae (0.900 \u{b1} 0.020, 3 seeds) is within one standard deviation"), "{text}");
        assert!(text.contains("behind: vanilla"), "{text}");
        assert!(text.contains("Fastest to a mean of 0.9: adae after 3,200 episodes (epoch 5), then ad after 4,000; vanilla not reached."), "{text}");

        let far = cell("ad", &[0.9, 0.91, 0.92], None);
        let text = verdict("t", &[("dqn".into(), vec![&vanilla, &far])]);
        assert!(text.contains("wins by more than one standard deviation"), "{text}");
        assert!(text.contains("No dqn variant's mean reaches 0.9 on t."), "{text}");
    }

    #[test]
    fn numbers_are_formatted_for_reading() {
        assert_eq!(episodes_text(12800.0), "12,800");
        assert_eq!(episodes_text(800.0), "800");
        assert_eq!(episodes_text(1_234_567.0), "1,234,567");
        assert_eq!(duration_text(45.2), "45 s");
        assert_eq!(duration_text(812.4), "13 min 32 s");
        assert_eq!(duration_text(7500.0), "2 h 05 min");
    }
}
