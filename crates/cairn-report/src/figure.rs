//! The figures: the paper's Fig. 3 layout and per-run per-subgoal curves, each as PNG and SVG.
//!
//! Text is drawn with an embedded font (DejaVu Sans, subset; `crates/cairn-report/assets/`) through plotters' `ab_glyph`
//! feature, so no system font library is needed. PNGs are rendered into a buffer and encoded with `image`.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::cells::{CellStats, Matrix};
use crate::curves::smooth;
use crate::runs::{ALGO_ORDER, Run, TASK_ORDER, compare_names};

/// The embedded font (DejaVu Sans, Bitstream Vera licence; see `crates/cairn-report/assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans-subset.ttf");
/// The family name the font is registered under.
const FAMILY: &str = "sans-serif";

/// Size of one Fig. 3 panel, in pixels.
pub const PANEL: (u32, u32) = (420, 320);
/// Height of Fig. 3's title and legend strip, in pixels.
pub const HEADER: u32 = 60;
/// Size of a per-run subgoal figure, in pixels.
pub const SUBGOAL_FIGURE: (u32, u32) = (720, 440);

/// A figure that could not be drawn or written, in words.
#[derive(Debug, Clone, PartialEq)]
pub struct DrawError(pub String);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(error: DrawingAreaErrorKind<E>) -> Self {
        Self(error.to_string())
    }
}

/// The drawing code's result.
pub(crate) type Result<T> = std::result::Result<T, DrawError>;

/// Registers the embedded font with plotters (once per process).
fn register_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(DrawError("the embedded font could not be loaded".into())) }
}

/// Colours for variants: the paper's blue (vanilla) and green (AD), then a fixed palette.
pub(crate) fn variant_colour(variants: &[String], variant: &str) -> RGBColor {
    const KNOWN: [(&str, RGBColor); 6] = [
        ("vanilla", RGBColor(31, 119, 180)),
        ("ad", RGBColor(44, 160, 44)),
        ("adae", RGBColor(214, 39, 40)),
        ("ae", RGBColor(255, 127, 14)),
        ("mo", RGBColor(148, 103, 189)),
        ("admo", RGBColor(23, 190, 207)),
    ];
    const OTHERS: [RGBColor; 4] =
        [RGBColor(140, 86, 75), RGBColor(227, 119, 194), RGBColor(127, 127, 127), RGBColor(188, 189, 34)];
    if let Some((_, colour)) = KNOWN.iter().find(|(name, _)| name.eq_ignore_ascii_case(variant)) {
        return *colour;
    }
    let unknown: Vec<&String> =
        variants.iter().filter(|v| !KNOWN.iter().any(|(name, _)| name.eq_ignore_ascii_case(v))).collect();
    let index = unknown.iter().position(|v| v.as_str() == variant).unwrap_or(0);
    OTHERS[index % OTHERS.len()]
}

/// Colours for subgoals, in order.
const SUBGOAL_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Fig. 3's grid: one row per algorithm; the columns of a row are the tasks of its group (algorithms that share a
/// task share columns, so DDPG and SAC line up on the manipulation tasks and DQN gets the DoorKey sizes).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Layout {
    /// `(algorithm, tasks of its columns)`, top to bottom.
    pub rows: Vec<(String, Vec<String>)>,
    /// The widest row's column count.
    pub columns: usize,
}

impl Layout {
    /// The layout of the cells of `matrix`.
    pub fn of(matrix: &Matrix) -> Self {
        let mut tasks_of: BTreeMap<&str, Vec<String>> = BTreeMap::new();
        for cell in &matrix.cells {
            let tasks = tasks_of.entry(&cell.key.algo).or_default();
            if !tasks.contains(&cell.key.task) {
                tasks.push(cell.key.task.clone());
            }
        }
        let mut algos: Vec<&str> = tasks_of.keys().copied().collect();
        algos.sort_by(|a, b| compare_names(&ALGO_ORDER, a, b));
        // Groups of algorithms linked by shared tasks, in the order of their first algorithm.
        let mut groups: Vec<(Vec<&str>, Vec<String>)> = Vec::new();
        for algo in algos {
            let tasks = &tasks_of[algo];
            let linked: Vec<usize> =
                (0..groups.len()).filter(|&g| groups[g].1.iter().any(|t| tasks.contains(t))).collect();
            let mut merged = (vec![algo], tasks.clone());
            for &g in linked.iter().rev() {
                let (members, group_tasks) = groups.remove(g);
                merged.0.splice(0..0, members);
                merged.1.extend(group_tasks);
            }
            let at = linked.first().copied().unwrap_or(groups.len());
            groups.insert(at, merged);
        }
        let mut rows = Vec::new();
        for (mut members, mut tasks) in groups {
            tasks.sort_by(|a, b| compare_names(&TASK_ORDER, a, b));
            tasks.dedup();
            members.sort_by(|a, b| compare_names(&ALGO_ORDER, a, b));
            rows.extend(members.into_iter().map(|algo| (algo.to_string(), tasks.clone())));
        }
        let columns = rows.iter().map(|(_, tasks)| tasks.len()).max().unwrap_or(0);
        Self { rows, columns }
    }

    /// The figure's size in pixels.
    /// The figure's size: its panels, and at least wide enough for `title` (at 17 px; DejaVu Sans averages under
    /// 10 px a character at that size) with a margin on each side.
    pub fn size(&self, title: &str) -> (u32, u32) {
        let count = |n: usize| u32::try_from(n.max(1)).unwrap_or(u32::MAX);
        let title_width = 24 + 10 * count(title.chars().count());
        ((PANEL.0 * count(self.columns)).max(title_width), HEADER + PANEL.1 * count(self.rows.len()))
    }
}

/// The Fig. 3 panels that have no run with data: `(algorithm, task)`.
pub fn empty_panels(matrix: &Matrix) -> Vec<(String, String)> {
    Layout::of(matrix)
        .rows
        .into_iter()
        .flat_map(|(algo, tasks)| tasks.into_iter().map(move |task| (algo.clone(), task)))
        .filter(|(algo, task)| matrix.cells_of(task, algo).is_empty())
        .collect()
}

/// What the y axis of Fig. 3 shows.
#[derive(Debug, Clone, Copy)]
pub enum Scale<'a> {
    /// Success rate.
    Absolute,
    /// Success rate divided by the task's ceiling (tasks without one are shown absolute, and say so).
    Relative(&'a BTreeMap<String, f64>),
}

/// Writes Fig. 3 as `<stem>.png` and `<stem>.svg` under `dir`; returns the size in pixels.
pub fn write_fig3(dir: &Path, stem: &str, matrix: &Matrix, scale: Scale<'_>) -> Result<(u32, u32)> {
    let layout = Layout::of(matrix);
    let size = layout.size(&fig3_title(matrix, scale));
    let draw = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw_fig3(&root, &layout, matrix, scale);
    let draw_svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw_fig3(&root, &layout, matrix, scale);
    write_both(dir, stem, size, draw, draw_svg)?;
    Ok(size)
}

/// Writes the per-subgoal curves of `run` as `<stem>.png` and `<stem>.svg` under `dir`.
pub fn write_subgoals(dir: &Path, stem: &str, run: &Run, window: usize) -> Result<(u32, u32)> {
    let draw = |root: DrawingArea<BitMapBackend<'_>, Shift>| draw_subgoals(&root, run, window);
    let draw_svg = |root: DrawingArea<SVGBackend<'_>, Shift>| draw_subgoals(&root, run, window);
    write_both(dir, stem, SUBGOAL_FIGURE, draw, draw_svg)?;
    Ok(SUBGOAL_FIGURE)
}

pub(crate) fn write_both(
    dir: &Path,
    stem: &str,
    (width, height): (u32, u32),
    draw_png: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>,
    draw_svg: impl FnOnce(DrawingArea<SVGBackend<'_>, Shift>) -> Result<()>,
) -> Result<()> {
    register_font()?;
    let png_path = dir.join(format!("{stem}.png"));
    let svg_path = dir.join(format!("{stem}.svg"));

    let mut pixels = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw_png(root.clone()).map_err(|e| DrawError(format!("drawing `{}`: {e}", png_path.display())))?;
        root.present()?;
    }
    image::save_buffer_with_format(
        &png_path,
        &pixels,
        width,
        height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| DrawError(format!("writing `{}`: {e}", png_path.display())))?;

    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw_svg(root.clone()).map_err(|e| DrawError(format!("drawing `{}`: {e}", svg_path.display())))?;
        root.present()?;
    }
    fs::write(&svg_path, svg).map_err(|e| DrawError(format!("writing `{}`: {e}", svg_path.display())))?;
    Ok(())
}

/// Episode axis labels: `12k` for thousands.
fn episodes_label(x: &f64) -> String {
    if *x >= 1000.0 { format!("{:.0}k", x / 1000.0) } else { format!("{x:.0}") }
}

/// Epoch axis labels: whole numbers only (a fractional tick gets no label).
fn epoch_label(x: &f64) -> String {
    if x.fract().abs() < 1e-9 { format!("{x:.0}") } else { String::new() }
}

/// A chart over two `f64` axes, as every figure here draws.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The series' legend in `position`, its labels in `size`, on a light box (every figure's).
pub(crate) fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
    size: u32,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(font(size))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(200, 200, 200))
        .draw()?;
    Ok(())
}

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Fig. 3's title line: what a curve is (a mean with its band over seeds, a single seed, or seeds drawn one by one
/// in a cell whose seeds split by [`SPLIT`] or more) and the smoothing, the same for every panel.
fn fig3_title(matrix: &Matrix, scale: Scale<'_>) -> String {
    let what = match scale {
        Scale::Absolute => "Final-goal success",
        Scale::Relative(_) => "Final-goal success relative to the task's ceiling",
    };
    let window = matrix.cells.first().map_or(1, |cell| cell.window);
    let smoothing = if window > 1 { format!("smoothed {window} epochs") } else { "not smoothed".to_string() };
    let most_seeds = matrix.cells.iter().map(|cell| cell.seeds.len()).max().unwrap_or(0);
    // Kept short: a title wider than the panels widens the figure.
    let curves = if most_seeds <= 1 {
        "one seed a cell"
    } else if matrix.cells.iter().any(CellStats::split) {
        "mean, 95 % CI; split cells seed by seed"
    } else {
        "mean over seeds, 95 % CI band"
    };
    format!("{what}: {curves}; {smoothing}")
}

fn draw_fig3<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    layout: &Layout,
    matrix: &Matrix,
    scale: Scale<'_>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (header, body) = root.split_vertically(HEADER);
    header.draw_text(&fig3_title(matrix, scale), &font(17), (12, 8))?;
    let mut x = 12;
    for variant in &matrix.variants {
        let colour = variant_colour(&matrix.variants, variant);
        header.draw(&PathElement::new(vec![(x, 42), (x + 28, 42)], colour.stroke_width(3)))?;
        header.draw_text(variant, &font(15), (x + 34, 35))?;
        let width = header.estimate_text_size(variant, &font(15)).map_or(60, |(w, _)| w);
        x += 34 + i32::try_from(width).unwrap_or(60) + 24;
    }
    if layout.rows.is_empty() {
        body.draw_text("no runs with data", &font(18), (20, 20))?;
        return Ok(());
    }
    let rows = layout.rows.len();
    let panels = body.split_evenly((rows, layout.columns.max(1)));
    for (r, (algo, tasks)) in layout.rows.iter().enumerate() {
        for (c, task) in tasks.iter().enumerate() {
            let panel = &panels[r * layout.columns.max(1) + c];
            let cells: Vec<&CellStats> = matrix.cells_of(task, algo);
            draw_panel(panel, algo, task, &cells, &matrix.variants, scale)?;
        }
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    panel: &DrawingArea<DB, Shift>,
    algo: &str,
    task: &str,
    cells: &[&CellStats],
    variants: &[String],
    scale: Scale<'_>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let ceiling = match scale {
        Scale::Absolute => None,
        Scale::Relative(ceilings) => ceilings.get(task).copied(),
    };
    let divide = ceiling.unwrap_or(1.0);
    let mut caption = format!("{} \u{00b7} {task}", algo.to_uppercase());
    if let Scale::Relative(_) = scale {
        match ceiling {
            Some(ceiling) => caption.push_str(&format!(" (ceiling {ceiling:.3})")),
            None => caption.push_str(" (no ceiling: absolute)"),
        }
    }
    if cells.is_empty() {
        let inner = panel.margin(8, 8, 8, 22).titled(&caption, font(15))?;
        let (width, height) = inner.dim_in_pixel();
        inner.draw(&Rectangle::new([(44, 0), (width as i32 - 1, height as i32 - 37)], RGBColor(200, 200, 200)))?;
        let centre = font(16).pos(Pos::new(HPos::Center, VPos::Center));
        inner.draw_text("no runs", &centre, ((width as i32 + 44) / 2, (height as i32 - 37) / 2))?;
        return Ok(());
    }
    // The x axis is training episodes, so panels compare with each other and with the paper's episode counts.
    let last_episodes = cells
        .iter()
        .flat_map(|cell| {
            let planned = cell.band.last().and_then(|point| {
                let per_epoch = point.episodes / f64::from(point.epoch.max(1));
                cell.epochs_planned.map(|epochs| per_epoch * f64::from(epochs))
            });
            cell.band.last().map(|point| point.episodes).into_iter().chain(planned)
        })
        .fold(1.0_f64, f64::max);
    let top =
        cells.iter().flat_map(|cell| cell.band.iter().map(|point| point.max / divide)).fold(1.0_f64, f64::max).min(2.0);
    let y_top = if top > 1.0 { top * 1.05 } else { 1.03 };
    let seeds: Vec<String> = cells.iter().map(|cell| format!("{} {}", cell.key.variant, cell.seeds.len())).collect();
    let caption = format!("{caption} (seeds: {})", seeds.join(", "));

    let mut chart = ChartBuilder::on(panel)
        .caption(caption, font(13))
        .margin(8)
        .margin_right(22)
        .x_label_area_size(36)
        .y_label_area_size(44)
        // Below zero, so that a curve at 0 (vanilla, often) is drawn above the axis, not hidden under it.
        .build_cartesian_2d(0.0..last_episodes, -0.04..y_top)?;
    chart
        .configure_mesh()
        .x_desc("training episodes")
        .y_desc(if ceiling.is_some() { "success / ceiling" } else { "success" })
        .label_style(font(12))
        .axis_desc_style(font(13))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_labels(5)
        .y_labels(6)
        .x_label_formatter(&episodes_label)
        .draw()?;
    if y_top > 1.03 {
        let at_ceiling = vec![(0.0, 1.0), (last_episodes, 1.0)];
        chart.draw_series(DashedLineSeries::new(at_ceiling, 6, 4, RGBColor(120, 120, 120).stroke_width(1)))?;
    }
    for cell in cells {
        let colour = variant_colour(variants, &cell.key.variant);
        if cell.split() {
            // A two-way outcome: each seed's curve, no mean that no seed ever had.
            for curve in &cell.curves {
                let line: Vec<(f64, f64)> =
                    curve.iter().map(|&(_, episodes, value)| (episodes, value / divide)).collect();
                chart.draw_series(LineSeries::new(line, colour.stroke_width(1)))?;
            }
            continue;
        }
        let upper = cell.band.iter().map(|point| (point.episodes, point.high / divide));
        let lower = cell.band.iter().rev().map(|point| (point.episodes, point.low / divide));
        let outline: Vec<(f64, f64)> = upper.chain(lower).collect();
        if cell.band.len() > 1 && cell.seeds.len() > 1 {
            chart.draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.18).filled())))?;
        }
        let mean: Vec<(f64, f64)> = cell.band.iter().map(|point| (point.episodes, point.mean / divide)).collect();
        chart.draw_series(LineSeries::new(mean.clone(), colour.stroke_width(2)))?;
        if mean.len() == 1 {
            chart.draw_series(mean.iter().map(|&point| Circle::new(point, 3, colour.filled())))?;
        }
    }
    Ok(())
}

fn draw_subgoals<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, run: &Run, window: usize) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let rows = run.rows();
    let names = run.subgoal_names();
    let last_epoch = rows.last().map_or(1, |row| row.epoch).max(run.epochs_planned().unwrap_or(1)).max(2);
    let smoothing = if window > 1 { format!(", smoothed over {window} epochs") } else { String::new() };
    let mut chart = ChartBuilder::on(root)
        .caption(format!("{}: success per subgoal{smoothing}", run.name), font(16))
        .margin(10)
        .margin_right(24)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(1.0..f64::from(last_epoch), 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("epoch")
        .y_desc("test success")
        .label_style(font(12))
        .axis_desc_style(font(13))
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215))
        .x_label_formatter(&epoch_label)
        .draw()?;
    for (k, name) in names.iter().enumerate() {
        let colour = SUBGOAL_COLOURS[k % SUBGOAL_COLOURS.len()];
        let series = |pick: &dyn Fn(&crate::runs::Row) -> Option<f64>| -> Vec<(f64, f64)> {
            let points: Vec<(u32, f64)> =
                rows.iter().filter_map(|row| pick(row).map(|value| (row.epoch, value))).collect();
            let values: Vec<f64> = points.iter().map(|point| point.1).collect();
            points.iter().zip(smooth(&values, window)).map(|(point, value)| (f64::from(point.0), value)).collect()
        };
        let chained = series(&|row| row.chained.get(k).copied().flatten());
        let direct = series(&|row| row.direct.get(k).copied().flatten());
        if !chained.is_empty() {
            chart
                .draw_series(LineSeries::new(chained, colour.stroke_width(2)))?
                .label(format!("{name} (chained)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        }
        if !direct.is_empty() {
            chart
                .draw_series(DashedLineSeries::new(direct, 6, 4, colour.stroke_width(1)))?
                .label(format!("{name} (direct)"))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 8, y), (x + 12, y), (x + 20, y)], colour));
        }
    }
    if names.is_empty() {
        let centre = font(16).pos(Pos::new(HPos::Center, VPos::Center));
        chart.plotting_area().draw(&Text::new("no subgoal columns", (f64::from(last_epoch + 1) / 2.0, 0.5), centre))?;
    } else {
        draw_legend(&mut chart, SeriesLabelPosition::LowerRight, 12)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cells::CellKey;
    use crate::describe::Spread;

    fn cell(task: &str, algo: &str) -> CellStats {
        let spread = Spread { n: 1, mean: 0.5, std: None, min: 0.5, max: 0.5 };
        CellStats {
            key: CellKey { task: task.into(), algo: algo.into(), variant: "ad".into() },
            seeds: vec![1],
            finished: 1,
            seeds_without_data: vec![],
            epochs_planned: Some(3),
            epochs_done: spread,
            window: 1,
            band: vec![],
            curves: vec![],
            final_success: spread,
            reach: [None, None],
            area: spread,
            subgoals: vec![],
            wall_seconds: spread,
            wall_to_target: None,
        }
    }

    #[test]
    fn algorithms_sharing_tasks_share_columns() {
        let matrix = Matrix {
            cells: vec![
                cell("chest-push", "ddpg"),
                cell("chest-pick", "sac"),
                cell("chest-push", "sac"),
                cell("door-key-15", "dqn"),
                cell("door-key-25", "dqn"),
            ],
            ..Matrix::default()
        };
        let layout = Layout::of(&matrix);
        let rows: Vec<(&str, Vec<&str>)> =
            layout.rows.iter().map(|(a, t)| (a.as_str(), t.iter().map(String::as_str).collect())).collect();
        assert_eq!(
            rows,
            vec![
                ("ddpg", vec!["chest-push", "chest-pick"]),
                ("sac", vec!["chest-push", "chest-pick"]),
                ("dqn", vec!["door-key-15", "door-key-25"]),
            ]
        );
        assert_eq!(layout.columns, 2);
        assert_eq!(layout.size("short"), (2 * PANEL.0, HEADER + 3 * PANEL.1));
        // One panel is narrower than the title: the figure widens to hold it.
        let title = fig3_title(&matrix, Scale::Absolute);
        let one = Layout::of(&Matrix { cells: vec![cell("chest-push", "ddpg")], ..Matrix::default() });
        let (width, _) = one.size(&title);
        assert!(width > PANEL.0 && width >= 10 * title.chars().count() as u32, "{width} for {title:?}");
    }

    #[test]
    fn the_title_says_what_its_curves_are_and_one_smoothing() {
        let one = Matrix { cells: vec![cell("chest-push", "ddpg")], ..Matrix::default() };
        assert_eq!(fig3_title(&one, Scale::Absolute), "Final-goal success: one seed a cell; not smoothed");
        let mut two = cell("chest-push", "ddpg");
        (two.seeds, two.window) = (vec![1, 2], 3);
        let banded = Matrix { cells: vec![two.clone()], ..Matrix::default() };
        assert_eq!(
            fig3_title(&banded, Scale::Absolute),
            "Final-goal success: mean over seeds, 95 % CI band; smoothed 3 epochs"
        );
        two.final_success = Spread { n: 2, mean: 0.5, std: Some(0.7), min: 0.0, max: 1.0 };
        let split = Matrix { cells: vec![two], ..Matrix::default() };
        assert!(fig3_title(&split, Scale::Absolute).contains("split cells seed by seed"));
    }

    #[test]
    fn variants_get_the_papers_colours_and_distinct_others() {
        let variants: Vec<String> = ["vanilla", "ad", "x", "y"].map(String::from).to_vec();
        assert_eq!(variant_colour(&variants, "vanilla"), RGBColor(31, 119, 180));
        assert_ne!(variant_colour(&variants, "x"), variant_colour(&variants, "y"));
    }
}
