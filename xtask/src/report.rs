//! `cargo xtask report`: a thin call of `cairn-report`, which reads the run directories and writes `report.md`,
//! `scores.json` and the figures.

use std::path::PathBuf;

use anyhow::{Result, bail};

/// Options of `cargo xtask report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The directory holding the run directories (`task__algo__variant__seed`; nested folders are searched too).
    #[arg(long, default_value = "ablation")]
    pub runs: PathBuf,
    /// Where to write `report.md` and the figures [default: the runs directory].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Smoothing window in epochs (trailing), the same for every task; it also decides the episodes to 0.9 (the
    /// first epoch whose last N tests pooled reach it); 1 turns smoothing off.
    #[arg(long, default_value_t = cairn_report::DEFAULT_SMOOTHING as u32, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub smoothing: u32,
    /// A TOML map `task = share` of success ceilings (e.g. DoorKey's solvable share, `docs/doorkey.md`): adds a
    /// relative table and `fig3-relative.png` / `.svg`.
    #[arg(long, visible_alias = "relative-to", value_name = "FILE")]
    pub ceilings: Option<PathBuf>,
    /// A directory of baseline runs of the same cells (the hand-written decomposition's, today's defaults'): adds
    /// a section comparing each cell found in both, P(here > baseline) and the episodes to 0.9 of each.
    #[arg(long, value_name = "DIR")]
    pub baseline: Option<PathBuf>,
}

/// Runs `cargo xtask report`.
pub fn run(args: &ReportArgs) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| args.runs.clone());
    let ceilings = args.ceilings.as_deref().map(cairn_report::Ceilings::read).transpose()?;
    let options =
        cairn_report::Options { smoothing: args.smoothing as usize, ceilings, baseline: args.baseline.clone() };
    let written = cairn_report::write_report(&args.runs, &out, &options)?;
    eprintln!(
        "report: {} runs in {} cells ({} unfinished or without data, {} missing); wrote {} and {} figures",
        written.runs,
        written.cells,
        written.unfinished,
        written.missing,
        written.report.display(),
        written.figures,
    );
    for error in &written.figure_errors {
        eprintln!("report: figure problem: {error}");
    }
    if !written.figure_errors.is_empty() {
        bail!(cairn_report::ReportError::Figures(written.figure_errors.len()));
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
        for section in cairn_report::SECTIONS {
            assert!(tests.contains(&format!("\"{section}\"")), "tests/report.rs lacks `{section}`");
        }
        let (panel, header, subgoal) = (cairn_report::PANEL, cairn_report::HEADER, cairn_report::SUBGOAL_FIGURE);
        assert!(tests.contains(&format!("const PANEL: (u32, u32) = ({}, {});", panel.0, panel.1)));
        assert!(tests.contains(&format!("const HEADER: u32 = {header};")));
        assert!(tests.contains(&format!("const SUBGOAL_FIGURE: (u32, u32) = ({}, {});", subgoal.0, subgoal.1)));
    }
}
