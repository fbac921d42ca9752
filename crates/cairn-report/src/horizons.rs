//! How far each variant goes as the stack grows: every BlockStack run's final success against its number of
//! blocks, one line per algorithm and variant through the seeds' mean (`horizons.png` / `.svg`) and the same as a
//! table in `report.md`. Written when the runs hold BlockStack of two sizes or more.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figure::{HEADER, PANEL, Result, draw_legend, font, variant_colour, write_both};
use crate::runs::Run;

/// One run's place in the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Point {
    /// The algorithm.
    pub algo: String,
    /// The variant.
    pub variant: String,
    /// Blocks in the stack.
    pub blocks: usize,
    /// The seed.
    pub seed: u64,
    /// The final evaluation's direct success, or, for a run without one, its last epoch's test.
    pub success: f64,
    /// Whether `success` is a final evaluation.
    pub evaluated: bool,
}

/// The blocks of a BlockStack task's name (`block-stack` has 2, `block-stack-N` has N), else `None`.
#[must_use]
pub fn blocks_of(task: &str) -> Option<usize> {
    match task.strip_prefix("block-stack") {
        Some("") => Some(2),
        Some(rest) => rest.strip_prefix('-')?.parse().ok(),
        None => None,
    }
}

/// The BlockStack runs with data.
#[must_use]
pub fn points(runs: &[Run]) -> Vec<Point> {
    let mut points: Vec<Point> = runs
        .iter()
        .filter_map(|run| {
            let blocks = blocks_of(&run.id.task)?;
            let evaluation = run.summary.as_ref().and_then(|s| s.final_evaluation.as_ref());
            let (success, evaluated) = match evaluation {
                Some(e) => (f64::from(e.final_success), true),
                None => (run.metrics.as_ref()?.rows.last()?.final_success, false),
            };
            let (algo, variant) = (run.id.algo.clone(), run.id.variant.clone());
            Some(Point { algo, variant, blocks, seed: run.id.seed, success, evaluated })
        })
        .collect();
    points.sort_by(|a, b| (&a.algo, &a.variant, a.blocks, a.seed).cmp(&(&b.algo, &b.variant, b.blocks, b.seed)));
    points
}

/// Whether the runs hold BlockStack of two sizes or more (the picture has a line to draw).
#[must_use]
pub fn applies(points: &[Point]) -> bool {
    points.iter().map(|p| p.blocks).collect::<BTreeSet<_>>().len() >= 2
}

/// `(algo, variant)` -> blocks -> the seeds' successes.
fn lines(points: &[Point]) -> BTreeMap<(String, String), BTreeMap<usize, Vec<f64>>> {
    let mut lines: BTreeMap<(String, String), BTreeMap<usize, Vec<f64>>> = BTreeMap::new();
    for p in points {
        lines.entry((p.algo.clone(), p.variant.clone())).or_default().entry(p.blocks).or_default().push(p.success);
    }
    lines
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len().max(1) as f64
}

/// The section of `report.md`: per algorithm and variant, the mean final success over seeds at each size.
#[must_use]
pub fn table(points: &[Point]) -> String {
    let sizes: BTreeSet<usize> = points.iter().map(|p| p.blocks).collect();
    let mut out = String::from("## How far each goes: final success against the blocks stacked\n\n");
    out.push_str(
        "The final evaluation's direct success (the last epoch's test where a run has none, marked `*`), the mean \
         over seeds with their number; `horizons.png` draws it.\n\n| algo | variant |",
    );
    for n in &sizes {
        out.push_str(&format!(" {n} blocks |"));
    }
    out.push_str("\n|---|---|");
    out.push_str(&"---|".repeat(sizes.len()));
    out.push('\n');
    for ((algo, variant), by_size) in lines(points) {
        out.push_str(&format!("| {algo} | {variant} |"));
        for n in &sizes {
            let cell = match by_size.get(n) {
                Some(values) => {
                    let unevaluated =
                        points.iter().any(|p| p.algo == algo && p.variant == variant && p.blocks == *n && !p.evaluated);
                    let mark = if unevaluated { "*" } else { "" };
                    format!(
                        " {:.2}{mark} ({} seed{}) |",
                        mean(values),
                        values.len(),
                        if values.len() == 1 { "" } else { "s" }
                    )
                }
                None => " |".to_string(),
            };
            out.push_str(&cell);
        }
        out.push('\n');
    }
    out
}

/// Writes `horizons.png` and `horizons.svg` under `dir`; returns the size in pixels.
pub fn write(dir: &Path, points: &[Point]) -> Result<(u32, u32)> {
    let size = (PANEL.0, HEADER + PANEL.1);
    let draw_png = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw(&root, points);
    let draw_svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw(&root, points);
    write_both(dir, "horizons", size, draw_png, draw_svg)?;
    Ok(size)
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, points: &[Point]) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (header, body) = root.split_vertically(HEADER);
    header.draw_text(
        "BlockStack: final success against blocks (dots: seeds; lines: their mean)",
        &font(15),
        (12, 8),
    )?;
    let lines = lines(points);
    let variants: Vec<String> = lines.keys().map(|(_, v)| v.clone()).collect::<BTreeSet<_>>().into_iter().collect();
    let (low, high) = points.iter().fold((usize::MAX, 0), |(l, h), p| (l.min(p.blocks), h.max(p.blocks)));
    let mut chart = ChartBuilder::on(&body)
        .margin(8)
        .margin_right(22)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(low as f64 - 0.3..high as f64 + 0.3, -0.03..1.03)?;
    chart
        .configure_mesh()
        .x_desc("blocks")
        .y_desc("final success")
        .label_style(font(12))
        .axis_desc_style(font(13))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(high - low + 1)
        .x_label_formatter(&|x: &f64| if x.fract().abs() < 1e-9 { format!("{x:.0}") } else { String::new() })
        .y_labels(6)
        .draw()?;
    for ((algo, variant), by_size) in &lines {
        let colour = variant_colour(&variants, variant);
        let dashed = algo == "ddpg";
        let line: Vec<(f64, f64)> = by_size.iter().map(|(&n, values)| (n as f64, mean(values))).collect();
        let style = colour.stroke_width(if dashed { 2 } else { 3 });
        chart
            .draw_series(LineSeries::new(line.clone(), style))?
            .label(format!("{} {variant}", algo.to_uppercase()))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        for (&n, values) in by_size {
            chart.draw_series(values.iter().map(|&s| Circle::new((n as f64, s), 3, colour.filled())))?;
        }
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 12)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(variant: &str, blocks: usize, seed: u64, success: f64, evaluated: bool) -> Point {
        Point { algo: "sac".into(), variant: variant.into(), blocks, seed, success, evaluated }
    }

    #[test]
    fn block_counts_come_from_the_task_names() {
        assert_eq!(blocks_of("block-stack"), Some(2));
        assert_eq!(blocks_of("block-stack-6"), Some(6));
        assert_eq!(blocks_of("block-stacker"), None);
        assert_eq!(blocks_of("chest-push"), None);
    }

    #[test]
    fn the_table_has_a_column_per_size_and_marks_runs_without_a_final_evaluation() {
        let points = [
            point("ad", 2, 11, 0.9, true),
            point("ad", 2, 22, 1.0, true),
            point("ad", 3, 11, 0.1, false),
            point("admo", 3, 11, 0.8, true),
        ];
        assert!(applies(&points) && !applies(&points[..2]));
        let table = table(&points);
        assert!(table.contains("| algo | variant | 2 blocks | 3 blocks |"), "{table}");
        assert!(table.contains("| sac | ad | 0.95 (2 seeds) | 0.10* (1 seed) |"), "{table}");
        assert!(table.contains("| sac | admo | | 0.80 (1 seed) |"), "{table}");
    }
}
