//! `cargo xtask wall`: final-goal test success against wall-clock minutes for labelled runs (`cairn_report::wall`).

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};

/// Options of `cargo xtask wall`.
#[derive(Debug, clap::Args)]
pub struct WallArgs {
    /// `LABEL=RUN_DIR`, one per line of the figure (a run directory holding `metrics.csv`).
    #[arg(long = "run", value_name = "LABEL=RUN_DIR", required = true)]
    pub runs: Vec<String>,
    /// The figure's title.
    #[arg(long, default_value = "Final-goal test success against wall time")]
    pub title: String,
    /// Where to write `<stem>.png` and `<stem>.svg` (the path without an extension).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `cargo xtask wall`.
pub fn run(args: &WallArgs) -> Result<()> {
    let mut runs = Vec::new();
    for spec in &args.runs {
        let Some((label, dir)) = spec.split_once('=') else { bail!("--run `{spec}` is not LABEL=RUN_DIR") };
        runs.push((label.to_string(), Path::new(dir)));
    }
    cairn_report::wall::write(&runs, &args.title, &args.out)?;
    println!("wrote {}.png and {}.svg", args.out.display(), args.out.display());
    Ok(())
}
