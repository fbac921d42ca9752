//! Performance profiles (Agarwal et al. 2021): for each task and algorithm, the share of runs whose final score
//! is above `tau`, against `tau`, one line per variant with its 95 % bootstrap band, as `profiles.png` / `.svg`.

use std::path::Path;

use crate::figure::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::evidence::{CellEstimates, PROFILE_REPLICATES};
use crate::figure::{HEADER, PANEL, font, variant_colour, write_both};

/// The panels: `(task, algo)` in the cells' order.
fn panels(cells: &[CellEstimates]) -> Vec<(String, String)> {
    let mut panels: Vec<(String, String)> = cells.iter().map(|c| (c.cell.task.clone(), c.cell.algo.clone())).collect();
    panels.dedup();
    panels
}

/// Writes `profiles.png` and `profiles.svg` under `dir`; returns the size in pixels.
pub fn write(dir: &Path, cells: &[CellEstimates]) -> Result<(u32, u32)> {
    let panels = panels(cells);
    let columns = panels.len().clamp(1, 3) as u32;
    let rows = (panels.len() as u32).div_ceil(columns).max(1);
    let size = (PANEL.0 * columns, HEADER + PANEL.1 * rows);
    let draw_png = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw(&root, cells, &panels, columns as usize);
    let draw_svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw(&root, cells, &panels, columns as usize);
    write_both(dir, "profiles", size, draw_png, draw_svg)?;
    Ok(size)
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    cells: &[CellEstimates],
    panels: &[(String, String)],
    columns: usize,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (header, body) = root.split_vertically(HEADER);
    let title = format!(
        "Performance profiles: share of runs with final score > tau, 95 % bootstrap bands ({PROFILE_REPLICATES} replicates)"
    );
    header.draw_text(&title, &font(15), (12, 8))?;
    let mut variants: Vec<String> = cells.iter().map(|c| c.cell.variant.clone()).collect();
    variants.sort_by(|a, b| crate::runs::compare_names(&crate::runs::VARIANT_ORDER, a, b));
    variants.dedup();
    let mut x = 12;
    for variant in &variants {
        let colour = variant_colour(&variants, variant);
        header.draw(&PathElement::new(vec![(x, 42), (x + 28, 42)], colour.stroke_width(3)))?;
        header.draw_text(variant, &font(15), (x + 34, 35))?;
        x += 34 + 90;
    }
    let rows = panels.len().div_ceil(columns).max(1);
    let areas = body.split_evenly((rows, columns));
    for ((task, algo), area) in panels.iter().zip(&areas) {
        let in_panel: Vec<&CellEstimates> =
            cells.iter().filter(|c| &c.cell.task == task && &c.cell.algo == algo).collect();
        let seeds: Vec<String> = in_panel.iter().map(|c| format!("{} {}", c.cell.variant, c.cell.runs.len())).collect();
        let caption = format!("{} \u{00b7} {task} (seeds: {})", algo.to_uppercase(), seeds.join(", "));
        let mut chart = ChartBuilder::on(area)
            .caption(caption, font(13))
            .margin(8)
            .margin_right(22)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(-0.01..1.01, -0.03..1.03)?;
        chart
            .configure_mesh()
            .x_desc("tau (final score)")
            .y_desc("share of runs > tau")
            .label_style(font(12))
            .axis_desc_style(font(13))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .x_labels(6)
            .y_labels(6)
            .draw()?;
        for cell in in_panel {
            let colour = variant_colour(&variants, &cell.cell.variant);
            let profile = &cell.profile;
            let upper = profile.iter().map(|p| (p.tau, p.share.high));
            let lower = profile.iter().rev().map(|p| (p.tau, p.share.low));
            chart.draw_series(std::iter::once(Polygon::new(
                upper.chain(lower).collect::<Vec<_>>(),
                colour.mix(0.15).filled(),
            )))?;
            let line: Vec<(f64, f64)> = profile.iter().map(|p| (p.tau, p.share.point)).collect();
            chart.draw_series(LineSeries::new(line, colour.stroke_width(2)))?;
        }
    }
    Ok(())
}
