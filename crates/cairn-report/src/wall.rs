//! The wall figure (`cargo xtask wall`): final-goal test success against wall-clock minutes for labelled runs, one line each. This is
//! the figure for comparing schedules (updates per episode, batch sizes) of one cell, whose runs share a name and so
//! are one cell to `report`.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::ReportError;
use crate::figure::{Result, draw_legend, font, write_both};
use crate::runs::parse_metrics;

/// One labelled curve: (minutes, success) points.
struct Curve {
    label: String,
    points: Vec<(f64, f64)>,
}

fn read(label: &str, dir: &Path) -> std::result::Result<Curve, ReportError> {
    let path = dir.join(cairn_run_dir::METRICS);
    let text = std::fs::read_to_string(&path).map_err(|e| ReportError::io("cannot read", &path, &e))?;
    let (metrics, _) = parse_metrics(&text)
        .map_err(|e| ReportError::Metrics { path: path.display().to_string(), message: e.to_string() })?;
    let points = metrics.rows.iter().map(|r| (r.wall_seconds / 60.0, r.final_success)).collect();
    Ok(Curve { label: label.to_string(), points })
}

/// Draws final-goal success against wall-clock minutes, one line per `(label, run directory)`, as `<out>.png`
/// and `<out>.svg` (`out` is the path without an extension).
///
/// # Errors
/// An unreadable `metrics.csv`, an output path without a file name, or a figure that cannot be written.
pub fn write(runs: &[(String, &Path)], title: &str, out: &Path) -> std::result::Result<(), ReportError> {
    let curves = runs.iter().map(|(label, dir)| read(label, dir)).collect::<std::result::Result<Vec<_>, _>>()?;
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io("cannot create", dir, &e))?;
    let stem = out
        .file_name()
        .and_then(|s| s.to_str())
        .ok_or_else(|| ReportError::Argument(format!("`{}` has no file name", out.display())))?;
    let size = (760, 480);
    let png = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw(&root, title, &curves);
    let svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw(&root, title, &curves);
    write_both(dir, stem, size, png, svg)
        .map_err(|e| ReportError::Figure { path: format!("{}.png", out.display()), message: e.0 })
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
    draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 13)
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
        let (a, b) = (runs.path().join("a"), runs.path().join("b"));
        write(&[("four".into(), a.as_path()), ("ten".into(), b.as_path())], "test", &out).unwrap();
        assert_eq!(&std::fs::read(out.with_extension("png")).unwrap()[..4], b"\x89PNG");
        assert!(std::fs::read_to_string(out.with_extension("svg")).unwrap().contains("ten"));
        let missing = runs.path().join("absent");
        let error = write(&[("x".into(), missing.as_path())], "test", &out).unwrap_err();
        assert!(matches!(error, ReportError::Io { .. }) && error.to_string().contains("metrics.csv"), "{error}");
    }
}
