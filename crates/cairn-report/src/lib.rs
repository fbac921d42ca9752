//! The report of Cairn's runs as a library: what `cargo xtask report` writes and `cairn_rl.report` returns.
//!
//! It reads run directories (`docs/run-directory.md`, through `cairn-run-dir`), groups them into cells (task x
//! algorithm x variant, over seeds), and computes, on any runs a user has:
//! - per cell the final success, episodes to 0.5 and 0.9, areas, per-subgoal ends, wall times ([`cells`]);
//! - interval estimates across seeds after Agarwal et al. (2021): mean and IQM with stratified-bootstrap intervals,
//!   the probability of improvement, performance profiles and the spread ratio ([`bootstrap`]);
//! - exact tests: the exact one-sided Mann-Whitney (and Gehan, for censored times) p-value and Holm's correction
//!   over a family of comparisons ([`exact`]);
//! - time to a threshold as survival: the Kaplan-Meier median with runs censored at their own budget
//!   ([`survival`]);
//! - successes as integer counts out of test episodes wherever a threshold or a tie is decided ([`counts`]);
//! - the paper's three claims, a row per task and algorithm ([`evidence`]).
//!
//! [`write_report`] writes `report.md`, `scores.json` and the figures (Fig. 3, performance profiles, per-run
//! subgoal curves); [`analyse`] returns the same numbers as data.
//!
//! ```
//! use cairn_report::{Options, analyse};
//!
//! // A runs directory with one finished run (the files the trainer writes; `docs/run-directory.md`).
//! let runs = tempfile::tempdir()?;
//! let run = runs.path().join("chest-push__ddpg__ad__11");
//! std::fs::create_dir(&run)?;
//! std::fs::write(run.join("config.toml"), "[schedule]\ntest_episodes = 30\n")?;
//! std::fs::write(
//!     run.join("metrics.csv"),
//!     "epoch,episodes,env_steps,wall_seconds,final_success\n1,320,16000,30,0.5\n2,640,32000,60,0.96666664\n",
//! )?;
//! std::fs::write(
//!     run.join("summary.json"),
//!     r#"{"name": "chest-push__ddpg__ad__11", "task": "chest-push", "algo": "ddpg", "variant": "ad", "seed": 11,
//!         "profile": "fast", "epochs_planned": 2, "epochs_done": 2, "finished": true, "final_success": 0.96666664,
//!         "best_success": 0.96666664, "episodes": 640, "env_steps": 32000, "updates": 6400, "wall_seconds": 60.0,
//!         "subgoals": ["push-in"]}"#,
//! )?;
//! let analysis = analyse(&[runs.path()], &Options::default())?;
//! assert_eq!(analysis.estimates.cells.len(), 1);
//! let score = &analysis.estimates.cells[0].cell.runs[0];
//! assert_eq!((score.successes.successes, score.successes.episodes), (44, 60)); // 15/30 and 29/30
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![warn(missing_docs)]

pub mod baseline;
pub mod bootstrap;
pub mod cell_estimates;
pub mod cells;
pub mod claims;
pub mod comparisons;
pub mod counts;
pub mod curves;
pub mod describe;
pub mod evidence;
pub mod exact;
mod figure;
pub mod horizons;
mod profiles;
pub mod runs;
pub mod scores;
mod section;
pub mod survival;
mod table;
pub mod wall;

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use cells::Matrix;
use figure::Scale;
use runs::Status;

pub use figure::{HEADER, PANEL, SUBGOAL_FIGURE};
pub use table::SECTIONS;

/// What can go wrong while reading runs or writing a report. A single bad run is never one of them: it is
/// reported as such in `report.md`.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file or directory could not be read, created or written.
    #[error("{action} `{path}`: {message}")]
    Io {
        /// What was being done (`cannot read`, `cannot write`, ...).
        action: &'static str,
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The runs directory does not exist or is not a directory.
    #[error("runs directory `{0}` does not exist or is not a directory")]
    NoRunsDirectory(String),
    /// A ceilings file that does not parse or holds a share outside (0, 1].
    #[error("ceilings file `{path}`: {message}")]
    Ceilings {
        /// The file.
        path: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A `metrics.csv` given to the wall figure that does not parse.
    #[error("`{path}`: {message}")]
    Metrics {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A figure could not be drawn.
    #[error("drawing `{path}`: {message}")]
    Figure {
        /// The figure's file.
        path: String,
        /// The drawing library's message.
        message: String,
    },
    /// A malformed argument (a wall-figure spec that is not `LABEL=RUN_DIR`, an output path without a name).
    #[error("{0}")]
    Argument(String),
    /// Some figures could not be drawn; `report.md` was written and names them.
    #[error("{0} figure(s) could not be drawn (see report.md)")]
    Figures(usize),
}

impl ReportError {
    fn io(action: &'static str, path: &Path, error: &std::io::Error) -> Self {
        Self::Io { action, path: path.display().to_string(), message: error.to_string() }
    }
}

/// The smoothing window of the report by default, in epochs: the same for every task.
pub const DEFAULT_SMOOTHING: usize = 5;

/// Success ceilings by task (e.g. DoorKey's solvable share, `docs/doorkey.md`), and the file they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Ceilings {
    /// The file, as given.
    pub path: String,
    /// `task -> share`, every share in (0, 1].
    pub shares: BTreeMap<String, f64>,
}

impl Ceilings {
    /// Reads a ceilings file: a TOML table of `task = share`, every share in (0, 1].
    ///
    /// # Errors
    /// An unreadable file, invalid TOML, a share that is not a number or lies outside (0, 1], naming the key.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let shown = path.display().to_string();
        let text = fs::read_to_string(path).map_err(|e| ReportError::io("cannot read ceilings file", path, &e))?;
        let table: toml::Table = toml::from_str(&text)
            .map_err(|e| ReportError::Ceilings { path: shown.clone(), message: format!("not valid TOML: {e}") })?;
        let mut shares = BTreeMap::new();
        for (task, value) in table {
            let share = match value {
                toml::Value::Float(share) => share,
                toml::Value::Integer(share) => share as f64,
                other => {
                    return Err(ReportError::Ceilings {
                        path: shown,
                        message: format!("`{task}` must be a number, not {}", other.type_str()),
                    });
                }
            };
            if !(share > 0.0 && share <= 1.0) {
                return Err(ReportError::Ceilings {
                    path: shown,
                    message: format!("`{task} = {share}` is outside (0, 1]"),
                });
            }
            shares.insert(task, share);
        }
        Ok(Self { path: shown, shares })
    }
}

/// How a report is computed.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Smoothing window in epochs (trailing moving average), the same for every run; 1 turns smoothing off.
    pub smoothing: usize,
    /// Success ceilings, for the relative table and figure.
    pub ceilings: Option<Ceilings>,
    /// A directory of baseline runs of the same cells ([`baseline`]): each cell found in both is compared with it.
    pub baseline: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Self { smoothing: DEFAULT_SMOOTHING, ceilings: None, baseline: None }
    }
}

/// Every number of a report, as data (what `scores.json` holds, and `cairn_rl.report` returns).
#[derive(Debug, serde::Serialize)]
pub struct Analysis {
    /// The runs read, and what was passed over.
    #[serde(skip)]
    pub discovery: runs::Discovery,
    /// The cells' statistics.
    #[serde(skip)]
    pub matrix: Matrix,
    /// The interval estimates, exact tests and claims.
    pub estimates: evidence::Estimates,
    /// The cells against [`Options::baseline`]'s (empty without one).
    pub against: Vec<baseline::Against>,
}

/// Reads every run directory under each of `dirs` and computes the report's numbers.
///
/// # Errors
/// A directory of `dirs` that is not a readable directory.
pub fn analyse(dirs: &[impl AsRef<Path>], options: &Options) -> Result<Analysis, ReportError> {
    let mut discovery = runs::Discovery::default();
    for dir in dirs {
        let found = runs::discover(dir.as_ref())?;
        discovery.runs.extend(found.runs);
        discovery.ignored.extend(found.ignored);
    }
    discovery.runs.sort_by(|a, b| runs::compare_ids(&a.id, &b.id));
    let window = options.smoothing.max(1);
    let matrix = Matrix::build(&discovery.runs, window);
    let cells = evidence::cells(&discovery.runs, window);
    let estimates = evidence::estimate(&cells, window);
    let against = match &options.baseline {
        Some(dir) => {
            let base = runs::discover(dir)?;
            baseline::against(&cells, &evidence::cells(&base.runs, window))
        }
        None => Vec::new(),
    };
    Ok(Analysis { discovery, matrix, estimates, against })
}

/// What [`write_report`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// `report.md`.
    pub report: PathBuf,
    /// Runs read.
    pub runs: usize,
    /// Cells with data.
    pub cells: usize,
    /// Runs unfinished or without data.
    pub unfinished: usize,
    /// Runs expected but absent.
    pub missing: usize,
    /// Figures written.
    pub figures: usize,
    /// Problems met while drawing (also in `report.md`).
    pub figure_errors: Vec<String>,
}

/// Writes `report.md`, `scores.json` and the figures for the runs under `runs_dir` into `out`.
///
/// `report.md` is written even when a figure cannot be drawn; the figures' problems are in [`Written`] and in the
/// report.
///
/// # Errors
/// An unreadable runs directory, an output directory or file that cannot be written.
pub fn write_report(runs_dir: &Path, out: &Path, options: &Options) -> Result<Written, ReportError> {
    let window = options.smoothing.max(1);
    let analysis = analyse(&[runs_dir], options)?;
    let (discovery, matrix) = (&analysis.discovery, &analysis.matrix);
    fs::create_dir_all(out).map_err(|e| ReportError::io("cannot create", out, &e))?;

    let mut figures = Vec::new();
    let mut subgoal_figures = Vec::new();
    let mut figure_errors = Vec::new();
    if !matrix.cells.is_empty() {
        match figure::write_fig3(out, "fig3", matrix, Scale::Absolute) {
            Ok(size) => figures.push(("fig3.png".to_string(), size)),
            Err(error) => figure_errors.push(format!("fig3: {error}")),
        }
        if let Some(ceilings) = &options.ceilings {
            match figure::write_fig3(out, "fig3-relative", matrix, Scale::Relative(&ceilings.shares)) {
                Ok(size) => figures.push(("fig3-relative.png".to_string(), size)),
                Err(error) => figure_errors.push(format!("fig3-relative: {error}")),
            }
        }
        let subgoal_dir = out.join("subgoals");
        fs::create_dir_all(&subgoal_dir).map_err(|e| ReportError::io("cannot create", &subgoal_dir, &e))?;
        for run in discovery.runs.iter().filter(|run| run.status() != Status::NoData) {
            match figure::write_subgoals(&subgoal_dir, &run.name, run, window) {
                Ok(_) => subgoal_figures.push((run.name.clone(), format!("subgoals/{}.png", run.name))),
                Err(error) => figure_errors.push(format!("subgoals of {}: {error}", run.name)),
            }
        }
    }

    let mut page = table::Page {
        runs_dir: runs_dir.display().to_string(),
        window,
        ceilings: options.ceilings.as_ref().map(|c| (&c.shares, c.path.clone())),
        figures,
        subgoal_figures,
        empty_panels: figure::empty_panels(matrix),
        figure_errors,
    };
    let estimates = &analysis.estimates;
    if !estimates.cells.is_empty() {
        match profiles::write(out, &estimates.cells) {
            Ok(size) => page.figures.push(("profiles.png".to_string(), size)),
            Err(error) => page.figure_errors.push(format!("profiles: {error}")),
        }
    }
    let horizon_points = horizons::points(&discovery.runs);
    let horizons = horizons::applies(&horizon_points);
    if horizons {
        match horizons::write(out, &horizon_points) {
            Ok(size) => page.figures.push(("horizons.png".to_string(), size)),
            Err(error) => page.figure_errors.push(format!("horizons: {error}")),
        }
    }
    let mut report = table::render(matrix, discovery, &page);
    if horizons {
        report.push('\n');
        report.push_str(&horizons::table(&horizon_points));
    }
    if !estimates.cells.is_empty() {
        report.push('\n');
        report.push_str(&section::render(estimates));
        let scores_path = out.join("scores.json");
        fs::write(&scores_path, evidence::to_json(estimates))
            .map_err(|e| ReportError::io("cannot write", &scores_path, &e))?;
    }
    if let Some(dir) = &options.baseline {
        report.push('\n');
        report.push_str(&baseline::table(&analysis.against, &dir.display().to_string()));
    }
    let report_path = out.join("report.md");
    fs::write(&report_path, report).map_err(|e| ReportError::io("cannot write", &report_path, &e))?;

    Ok(Written {
        report: report_path,
        runs: discovery.runs.len(),
        cells: matrix.cells.len(),
        unfinished: discovery.runs.iter().filter(|run| run.status() != Status::Finished).count(),
        missing: matrix.missing.iter().map(|(_, seeds)| seeds.len()).sum(),
        figures: page.figures.len() + page.subgoal_figures.len(),
        figure_errors: page.figure_errors,
    })
}
