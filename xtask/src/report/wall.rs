//! `cargo xtask wall`: final-goal test success against wall-clock minutes for labelled runs, one line each. This is
//! the figure for comparing schedules (updates per episode, batch sizes) of one cell, whose runs share a name and so
//! are one cell to `report`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use plotters::coord::Shift;
use plotters::prelude::*;

use super::figure::{font, write_both};
use super::runs::parse_metrics;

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

/// One labelled curve: (minutes, success) points.
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
}

fn read(spec: &str) -> Result<Curve> {
    let Some((label, dir)) = spec.split_once('=') else { bail!("--run `{spec}` is not LABEL=RUN_DIR") };
    let path = Path::new(dir).join("metrics.csv");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let (metrics, _) = parse_metrics(&text).with_context(|| format!("parsing {}", path.display()))?;
    let points = metrics.rows.iter().map(|r| (r.wall_seconds / 60.0, r.final_success)).collect();
    Ok(Curve { label: label.to_string(), points })
}

/// Runs `cargo xtask wall`.
///
/// # Errors
/// A malformed `--run`, an unreadable `metrics.csv`, or a figure that cannot be written.
pub fn run(args: &WallArgs) -> Result<()> {
    let curves = args.runs.iter().map(|spec| read(spec)).collect::<Result<Vec<_>>>()?;
    let dir = args.out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let stem = args.out.file_name().and_then(|s| s.to_str()).context("--out needs a file name")?;
    let size = (760, 480);
    let png = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw(&root, &args.title, &curves);
    let svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw(&root, &args.title, &curves);
    write_both(dir, stem, size, png, svg)?;
    println!("wrote {}.png and {}.svg", args.out.display(), args.out.display());
    Ok(())
}

/// The palette of the lines, in order.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, title: &str, curves: &[Curve]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let right = curves.iter().flat_map(|c| c.points.iter().map(|p| p.0)).fold(1.0_f64, f64::max);
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(17))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(40)
        .y_label_area_size(48)
        .build_cartesian_2d(0.0..right, 0.0..1.02)?;
    chart
        .configure_mesh()
        .x_desc("wall-clock minutes (one core)")
        .y_desc("final-goal success")
        .label_style(font(12))
        .axis_desc_style(font(13))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()?;
    for (i, curve) in curves.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(curve.points.clone(), colour.stroke_width(2)))?
            .label(curve.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .label_font(font(13))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(200, 200, 200))
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_labelled_curves_from_run_directories() {
        let runs = tempfile::tempdir().unwrap();
        let header = "epoch,episodes,env_steps,updates,wall_seconds,final_success,mean_return,critic_loss,actor_loss,\
                      q_mean,temperature,chained_success_0,direct_success_0,epsilon_0,sigma_0,std_scale_0";
        for (name, rows) in
            [("a", ["1,16,800,0,30,0.1", "2,32,1600,0,60,0.5"]), ("b", ["1,16,800,0,90,0.7", "2,32,1600,0,180,0.9"])]
        {
            let dir = runs.path().join(name);
            std::fs::create_dir_all(&dir).unwrap();
            let body: String = rows.iter().map(|r| format!("{r},-50,,,,,1,1,0.2,0.05,1\n")).collect();
            std::fs::write(dir.join("metrics.csv"), format!("{header}\n{body}")).unwrap();
        }
        let out = runs.path().join("figs/wall");
        let args = WallArgs {
            runs: vec![
                format!("four={}", runs.path().join("a").display()),
                format!("ten={}", runs.path().join("b").display()),
            ],
            title: "test".into(),
            out: out.clone(),
        };
        run(&args).unwrap();
        assert_eq!(&std::fs::read(out.with_extension("png")).unwrap()[..4], b"\x89PNG");
        assert!(std::fs::read_to_string(out.with_extension("svg")).unwrap().contains("ten"));
        let bad = WallArgs { runs: vec!["no-equals".into()], title: String::new(), out };
        assert!(run(&bad).unwrap_err().to_string().contains("LABEL=RUN_DIR"));
    }
}
