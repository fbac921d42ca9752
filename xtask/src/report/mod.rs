//! `cargo xtask report`: reads run directories (`docs/run-directory.md`) and writes `report.md` (the tables and
//! computed verdicts), the paper's Fig. 3 (`fig3.png`, `fig3.svg`, and with `--ceilings` `fig3-relative.*`) and
//! per-run per-subgoal curves (`subgoals/<run>.png`, `.svg`). Partial results (missing cells, runs still going,
//! half-written files) are reported as such, not as errors.

mod cells;
mod evidence;
mod figure;
mod intervals;
mod profiles;
mod runs;
mod stats;
mod table;
pub mod wall;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use cells::Matrix;
use figure::Scale;
use runs::Status;

/// Options of `cargo xtask report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The directory holding the run directories (`task__algo__variant__seed`; nested folders are searched too).
    #[arg(long, default_value = "ablation")]
    pub runs: PathBuf,
    /// Where to write `report.md` and the figures [default: the runs directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Smoothing window in epochs (trailing moving average); 1 turns smoothing off.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub smoothing: u32,
    /// A TOML map `task = share` of success ceilings (e.g. DoorKey's solvable share, `docs/doorkey.md`): adds a
    /// relative table and `fig3-relative.png` / `.svg`.
    #[arg(long, visible_alias = "relative-to", value_name = "FILE")]
    pub ceilings: Option<PathBuf>,
}

/// Reads a ceilings file: a TOML table of `task = share`, every share in (0, 1].
fn read_ceilings(path: &Path) -> Result<BTreeMap<String, f64>> {
    let text = fs::read_to_string(path).with_context(|| format!("cannot read ceilings file `{}`", path.display()))?;
    let table: toml::Table =
        toml::from_str(&text).with_context(|| format!("ceilings file `{}` is not valid TOML", path.display()))?;
    let mut ceilings = BTreeMap::new();
    for (task, value) in table {
        let share = match value {
            toml::Value::Float(share) => share,
            toml::Value::Integer(share) => share as f64,
            other => bail!("ceilings file `{}`: `{task}` must be a number, not {}", path.display(), other.type_str()),
        };
        if !(share > 0.0 && share <= 1.0) {
            bail!("ceilings file `{}`: `{task} = {share}` is outside (0, 1]", path.display());
        }
        ceilings.insert(task, share);
    }
    Ok(ceilings)
}

/// Runs `cargo xtask report`.
pub fn run(args: &ReportArgs) -> Result<()> {
    let window = args.smoothing as usize;
    let out = args.out.clone().unwrap_or_else(|| args.runs.clone());
    let ceilings = args.ceilings.as_deref().map(read_ceilings).transpose()?;
    let discovery = runs::discover(&args.runs)?;
    let matrix = Matrix::build(&discovery.runs, window);
    fs::create_dir_all(&out).with_context(|| format!("cannot create `{}`", out.display()))?;

    let mut figures = Vec::new();
    let mut subgoal_figures = Vec::new();
    let mut figure_errors = Vec::new();
    if !matrix.cells.is_empty() {
        match figure::write_fig3(&out, "fig3", &matrix, Scale::Absolute) {
            Ok(size) => figures.push(("fig3.png".to_string(), size)),
            Err(error) => figure_errors.push(format!("fig3: {error:#}")),
        }
        if let Some(ceilings) = &ceilings {
            match figure::write_fig3(&out, "fig3-relative", &matrix, Scale::Relative(ceilings)) {
                Ok(size) => figures.push(("fig3-relative.png".to_string(), size)),
                Err(error) => figure_errors.push(format!("fig3-relative: {error:#}")),
            }
        }
        let subgoal_dir = out.join("subgoals");
        fs::create_dir_all(&subgoal_dir).with_context(|| format!("cannot create `{}`", subgoal_dir.display()))?;
        for run in discovery.runs.iter().filter(|run| run.status() != Status::NoData) {
            match figure::write_subgoals(&subgoal_dir, &run.name, run, window) {
                Ok(_) => subgoal_figures.push((run.name.clone(), format!("subgoals/{}.png", run.name))),
                Err(error) => figure_errors.push(format!("subgoals of {}: {error:#}", run.name)),
            }
        }
    }

    let mut page = table::Page {
        runs_dir: args.runs.display().to_string(),
        window,
        ceilings: ceilings.as_ref().zip(args.ceilings.as_ref().map(|path| path.display().to_string())),
        figures,
        subgoal_figures,
        empty_panels: figure::empty_panels(&matrix),
        figure_errors,
    };
    let evidence = evidence::cells(&discovery.runs, window);
    if !evidence.is_empty() {
        match profiles::write(&out, &evidence) {
            Ok(size) => page.figures.push(("profiles.png".to_string(), size)),
            Err(error) => page.figure_errors.push(format!("profiles: {error:#}")),
        }
    }
    let mut report = table::render(&matrix, &discovery, &page);
    if !evidence.is_empty() {
        report.push('\n');
        let estimates = evidence::estimate(&evidence);
        report.push_str(&evidence::render(&estimates));
        let scores_path = out.join("scores.json");
        fs::write(&scores_path, evidence::to_json(&estimates))
            .with_context(|| format!("cannot write `{}`", scores_path.display()))?;
    }
    let report_path = out.join("report.md");
    fs::write(&report_path, report).with_context(|| format!("cannot write `{}`", report_path.display()))?;

    let unfinished = discovery.runs.iter().filter(|run| run.status() != Status::Finished).count();
    let missing: usize = matrix.missing.iter().map(|(_, seeds)| seeds.len()).sum();
    eprintln!(
        "report: {} runs in {} cells ({unfinished} unfinished or without data, {missing} missing); wrote {} and {} figures",
        discovery.runs.len(),
        matrix.cells.len(),
        report_path.display(),
        page.figures.len() + page.subgoal_figures.len(),
    );
    for error in &page.figure_errors {
        eprintln!("report: figure problem: {error}");
    }
    if !page.figure_errors.is_empty() {
        bail!("{} figure(s) could not be drawn (see report.md)", page.figure_errors.len());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    /// The end-to-end tests repeat the section headings and figure sizes (they run the binary and cannot import
    /// them): keep the two in step.
    #[test]
    fn the_end_to_end_tests_use_the_same_headings_and_sizes() {
        let tests = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/report.rs")).unwrap();
        for section in super::table::SECTIONS {
            assert!(tests.contains(&format!("\"{section}\"")), "tests/report.rs lacks `{section}`");
        }
        let (panel, header, subgoal) = (super::figure::PANEL, super::figure::HEADER, super::figure::SUBGOAL_FIGURE);
        assert!(tests.contains(&format!("const PANEL: (u32, u32) = ({}, {});", panel.0, panel.1)));
        assert!(tests.contains(&format!("const HEADER: u32 = {header};")));
        assert!(tests.contains(&format!("const SUBGOAL_FIGURE: (u32, u32) = ({}, {});", subgoal.0, subgoal.1)));
    }
}
