//! The report's pictures, drawn with plotters into PNG files: velocity curves with an ensemble band,
//! histograms, box plots and labelled field maps with a colour bar. The text font (DejaVu Sans) is
//! embedded, since a fresh machine has no system fonts. Takes numbers, not results files: choosing what
//! to draw is `report`'s job.

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (Bitstream Vera licence, assets/fonts/LICENSE-DejaVu.txt).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Colours of the field types, in their order in the report (cycled past six).
pub const SERIES: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// A perceptually ordered map from 0 (dark blue) through purple and orange to 1 (light yellow),
/// close to matplotlib's "inferno" at five anchors.
pub fn colour(value: f64) -> [u8; 3] {
    const ANCHORS: [[f64; 3]; 5] =
        [[0.0, 0.0, 4.0], [87.0, 16.0, 110.0], [188.0, 55.0, 84.0], [249.0, 142.0, 9.0], [252.0, 255.0, 164.0]];
    let t = value.clamp(0.0, 1.0) * (ANCHORS.len() - 1) as f64;
    let k = (t.floor() as usize).min(ANCHORS.len() - 2);
    let f = t - k as f64;
    [0, 1, 2].map(|c| (ANCHORS[k][c] + f * (ANCHORS[k + 1][c] - ANCHORS[k][c])).round() as u8)
}

pub fn series_colour(k: usize) -> RGBColor {
    SERIES[k % SERIES.len()]
}

/// Writes the picture `draw` makes into `path`, atomically, creating its directory first.
pub fn write_picture(path: &Path, draw: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| anyhow!("cannot create {}: {e}", parent.display()))?;
    }
    crate::store::atomic::write_atomically_with(path, draw)
}

/// Registers the embedded font as "sans-serif" (once per process).
fn font() -> Result<()> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the embedded DejaVu Sans font does not parse".to_string())
        })
        .clone()
        .map_err(|e| anyhow!(e))
}

/// The drawing area of a new PNG of `size` pixels, white, with the font registered.
fn canvas(path: &Path, size: (u32, u32)) -> Result<DrawingArea<BitMapBackend<'_>, Shift>> {
    font()?;
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(root)
}

fn drawing<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
    anyhow!("drawing failed: {e}")
}

/// A tick label with as many decimals as an axis spanning `span` needs to tell its ticks apart
/// (about five of them): "0.0075", "484.0", "12", never "7.500e-3".
pub fn tick(v: f64, span: f64) -> String {
    let decimals =
        if span > 0.0 && span.is_finite() { (1.0 - span.log10().floor()).clamp(0.0, 8.0) as usize } else { 2 };
    let text = format!("{v:.decimals$}");
    // "-0.00" is a zero.
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

/// "1 job", "5 jobs".
fn jobs(n: usize) -> String {
    if n == 1 { "1 job".into() } else { format!("{n} jobs") }
}

/// (low, high) of finite values, widened to `pad` either side when they are all equal.
pub fn range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * lo.abs().max(hi.abs()).max(1e-300) { (lo - pad, hi + pad) } else { (lo, hi) }
}

/// One group of curves: its name, every member's (x, y) points, and the band to draw over them:
/// x, mean, low and high quantiles.
pub struct CurveGroup {
    pub name: String,
    pub curves: Vec<Vec<(f64, f64)>>,
    pub band: Vec<(f64, f64, f64, f64)>,
}

/// Curves per group, one panel per group side by side on shared axes: every member thin and grey,
/// the band shaded and the mean bold in the group's colour.
pub fn curve_panels(
    path: &Path,
    size: (u32, u32),
    title: &str,
    axes: (&str, &str),
    groups: &[CurveGroup],
) -> Result<()> {
    let root = canvas(path, size)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22)).map_err(drawing)?;
    let points = || groups.iter().flat_map(|g| g.curves.iter().flatten());
    let (x0, x1) = range(points().map(|p| p.0), 1.0);
    let (y0, y1) =
        range(points().map(|p| p.1).chain(groups.iter().flat_map(|g| g.band.iter().flat_map(|b| [b.2, b.3]))), 1.0);
    let pad = 0.05 * (y1 - y0);
    for (k, (group, area)) in groups.iter().zip(body.split_evenly((1, groups.len().max(1)))).enumerate() {
        let colour = series_colour(k);
        let mut chart = ChartBuilder::on(&area)
            .caption(format!("{} ({})", group.name, jobs(group.curves.len())), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, (y0 - pad)..(y1 + pad))
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            .x_desc(axes.0)
            .y_desc(axes.1)
            // A tick label every 80 px or more, so that narrow panels' labels do not run together.
            .x_labels((area.dim_in_pixel().0 / 80).max(2) as usize)
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| tick(*v, y1 - y0))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        for curve in &group.curves {
            chart
                .draw_series(LineSeries::new(curve.iter().copied(), RGBColor(150, 150, 150).stroke_width(1)))
                .map_err(drawing)?;
        }
        let outline: Vec<(f64, f64)> =
            group.band.iter().map(|b| (b.0, b.3)).chain(group.band.iter().rev().map(|b| (b.0, b.2))).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(outline, colour.mix(0.25).filled())))
            .map_err(drawing)?
            .label("5-95 % band")
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], colour.mix(0.25).filled()));
        chart
            .draw_series(LineSeries::new(group.band.iter().map(|b| (b.0, b.1)), colour.stroke_width(3)))
            .map_err(drawing)?
            .label("mean")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
    }
    root.present().map_err(drawing)
}

/// A named set of values (a field type's jobs).
pub type Group = (String, Vec<f64>);

/// Histograms of one quantity per group on a shared axis and shared bins, one panel per group, with
/// each value marked below its bar.
pub fn histogram_panels(
    path: &Path,
    size: (u32, u32),
    title: &str,
    x_desc: &str,
    groups: &[Group],
    bins: usize,
) -> Result<()> {
    let root = canvas(path, size)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22)).map_err(drawing)?;
    let bins = bins.max(1);
    let (lo, hi) = range(groups.iter().flat_map(|g| g.1.iter().copied()), 0.5);
    let width = (hi - lo) / bins as f64;
    let bin_of = |v: f64| (((v - lo) / width) as usize).min(bins - 1);
    let counts: Vec<Vec<usize>> = groups
        .iter()
        .map(|(_, values)| {
            let mut c = vec![0; bins];
            values.iter().filter(|v| v.is_finite()).for_each(|&v| c[bin_of(v)] += 1);
            c
        })
        .collect();
    let top_count = counts.iter().flatten().copied().max().unwrap_or(1).max(1) as f64;
    let margin = 0.05 * (hi - lo);
    for (k, ((name, values), area)) in groups.iter().zip(body.split_evenly((1, groups.len().max(1)))).enumerate() {
        let colour = series_colour(k);
        let mut chart = ChartBuilder::on(&area)
            .caption(format!("{name} ({})", jobs(values.len())), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d((lo - margin)..(hi + margin), -0.08 * top_count..1.1 * top_count)
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .light_line_style(TRANSPARENT)
            // Counts are whole: no grid lines at the fractional ticks the axis would draw.
            .disable_y_mesh()
            .x_desc(x_desc)
            .y_desc("jobs")
            .x_labels(5)
            .x_label_formatter(&|v| tick(*v, hi - lo))
            .y_label_formatter(&|v| if *v >= 0.0 && v.fract() == 0.0 { format!("{v:.0}") } else { String::new() })
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        chart
            .draw_series(counts[k].iter().enumerate().filter(|(_, c)| **c > 0).map(|(b, &c)| {
                let x = lo + b as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, c as f64)], colour.mix(0.7).filled())
            }))
            .map_err(drawing)?;
        chart
            .draw_series(values.iter().filter(|v| v.is_finite()).map(|&v| {
                PathElement::new(vec![(v, -0.07 * top_count), (v, -0.01 * top_count)], BLACK.stroke_width(2))
            }))
            .map_err(drawing)?;
    }
    root.present().map_err(drawing)
}

/// Box plots, one panel per quantity stacked top to bottom (so that each group's name has room), one
/// box per group: the box spans the quartiles (type 7), the bar is the median, the whiskers reach the
/// smallest and largest value, and every value is a dot.
pub fn box_panels(path: &Path, size: (u32, u32), title: &str, panels: &[(&str, Vec<Group>)]) -> Result<()> {
    let root = canvas(path, size)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22)).map_err(drawing)?;
    for ((y_desc, groups), area) in panels.iter().zip(body.split_evenly((panels.len().max(1), 1))) {
        let (lo, hi) = range(groups.iter().flat_map(|g| g.1.iter().copied()), 0.5);
        let pad = 0.08 * (hi - lo);
        let names: Vec<String> = groups.iter().map(|g| g.0.clone()).collect();
        let label = move |x: &f64| {
            let k = x.round();
            if (x - k).abs() < 1e-6 && k >= 0.0 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        };
        let mut chart = ChartBuilder::on(&area)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(-0.5..(groups.len() as f64 - 0.5), (lo - pad)..(hi + pad))
            .map_err(drawing)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(TRANSPARENT)
            .x_labels(2 * groups.len() + 1)
            .x_label_formatter(&label)
            .x_desc("field type and grid point")
            .y_desc(*y_desc)
            .y_label_formatter(&|v| tick(*v, hi - lo))
            .label_style(("sans-serif", 14))
            .draw()
            .map_err(drawing)?;
        for (k, (_, values)) in groups.iter().enumerate() {
            let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
            if sorted.is_empty() {
                continue;
            }
            sorted.sort_by(f64::total_cmp);
            let q = |p| crate::stats::quantile(&sorted, p);
            let (x, colour) = (k as f64, series_colour(k));
            let stroke = colour.stroke_width(2);
            let (q1, q2, q3) = (q(0.25), q(0.5), q(0.75));
            let (lo, hi) = (sorted[0], sorted[sorted.len() - 1]);
            chart
                .draw_series([
                    Rectangle::new([(x - 0.25, q1), (x + 0.25, q3)], colour.mix(0.25).filled()),
                    Rectangle::new([(x - 0.25, q1), (x + 0.25, q3)], stroke),
                ])
                .map_err(drawing)?;
            chart
                .draw_series([
                    PathElement::new(vec![(x - 0.25, q2), (x + 0.25, q2)], colour.stroke_width(3)),
                    PathElement::new(vec![(x, q3), (x, hi)], stroke),
                    PathElement::new(vec![(x, q1), (x, lo)], stroke),
                    PathElement::new(vec![(x - 0.1, hi), (x + 0.1, hi)], stroke),
                    PathElement::new(vec![(x - 0.1, lo), (x + 0.1, lo)], stroke),
                ])
                .map_err(drawing)?;
            chart.draw_series(sorted.iter().map(|&v| Circle::new((x + 0.3, v), 3, BLACK.filled()))).map_err(drawing)?;
        }
    }
    root.present().map_err(drawing)
}

/// One map panel: a caption and a grid of cells `counts` = (columns, rows) of edge `cell` (mm) from
/// `origin` (mm), with `value(col, row)` in [0, 1] of the colour range, row 0 at the bottom.
pub struct MapPanel<'a> {
    pub caption: String,
    pub axes: (&'a str, &'a str),
    pub origin: (f64, f64),
    pub cell: f64,
    pub counts: (usize, usize),
    pub value: Box<dyn Fn(usize, usize) -> f64 + 'a>,
}

/// Rows of map panels, each row under its own title, with a colour bar of `range` labelled `bar` on
/// the right.
pub fn map_rows(
    path: &Path,
    size: (u32, u32),
    title: &str,
    rows: &[(String, Vec<MapPanel>)],
    range: (f64, f64),
    bar: &str,
) -> Result<()> {
    let root = canvas(path, size)?;
    let (top, body) = root.split_vertically(40);
    top.titled(title, ("sans-serif", 22)).map_err(drawing)?;
    let (maps, bar_area) = body.split_horizontally(size.0 as i32 - 160);
    // Each row as tall as its panels need at their share of the width (a 450 x 50 mm section is a
    // strip, a face a square), scaled to the height there is.
    let (width, height) = maps.dim_in_pixel();
    let natural: Vec<f64> = rows
        .iter()
        .map(|(_, panels)| {
            let plot_width = width as f64 / panels.len().max(1) as f64 - PANEL_SIDES;
            let aspect = panels.iter().map(|p| p.counts.1 as f64 / p.counts.0.max(1) as f64).fold(0.0, f64::max);
            ROW_HEADING + PANEL_TOPS + plot_width * aspect
        })
        .collect();
    let scale = height as f64 / natural.iter().sum::<f64>().max(1.0);
    let breaks: Vec<i32> = natural
        .iter()
        .scan(0.0, |y, h| {
            *y += h * scale;
            Some(y.round() as i32)
        })
        .take(rows.len().saturating_sub(1))
        .collect();
    for ((row_title, panels), row_area) in rows.iter().zip(maps.split_by_breakpoints::<i32, i32, _, _>([], breaks)) {
        let (heading, row_area) = row_area.split_vertically(26);
        heading.draw_text(row_title, &("sans-serif", 17).into_text_style(&heading), (60, 6)).map_err(drawing)?;
        for (panel, area) in panels.iter().zip(row_area.split_evenly((1, panels.len().max(1)))) {
            map_panel(&area, panel)?;
        }
    }
    colour_bar(&bar_area, range, bar)?;
    root.present().map_err(drawing)
}

/// A row's heading and a map panel's caption, margins and axis labels (pixels): what a panel needs
/// beside its plot.
const ROW_HEADING: f64 = 26.0;
const PANEL_TOPS: f64 = 8.0 + 8.0 + 22.0 + 38.0;
const PANEL_SIDES: f64 = 8.0 + 8.0 + 52.0;

fn map_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, panel: &MapPanel) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (nx, ny) = panel.counts;
    let (x0, y0) = panel.origin;
    let (x1, y1) = (x0 + nx as f64 * panel.cell, y0 + ny as f64 * panel.cell);
    // Millimetres the same length on both axes: the plot shrinks to the map's aspect, centred.
    let (w, h) = area.dim_in_pixel();
    let (plot_w, plot_h) = ((w as f64 - PANEL_SIDES).max(1.0), (h as f64 - PANEL_TOPS).max(1.0));
    let aspect = (y1 - y0) / (x1 - x0);
    let (side, tops) = if plot_h > plot_w * aspect {
        (0.0, 0.5 * (plot_h - plot_w * aspect))
    } else {
        (0.5 * (plot_w - plot_h / aspect), 0.0)
    };
    let area = area.margin(tops as i32, tops as i32, side as i32, side as i32);
    let mut chart = ChartBuilder::on(&area)
        .caption(&panel.caption, ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(38)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| anyhow!("map: {e}"))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(panel.axes.0)
        .y_desc(panel.axes.1)
        .x_labels(5)
        .y_labels(5)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| anyhow!("map: {e}"))?;
    let cells = (0..ny).flat_map(|row| (0..nx).map(move |col| (col, row)));
    chart
        .draw_series(cells.map(|(col, row)| {
            let (x, y) = (x0 + col as f64 * panel.cell, y0 + row as f64 * panel.cell);
            let [r, g, b] = colour((panel.value)(col, row));
            Rectangle::new([(x, y), (x + panel.cell, y + panel.cell)], RGBColor(r, g, b).filled())
        }))
        .map_err(|e| anyhow!("map: {e}"))?;
    Ok(())
}

/// A vertical colour bar of `range` (the field_map colour scale), labelled `desc`.
fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, (lo, hi): (f64, f64), desc: &str) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let steps = 200;
    let span = hi - lo;
    let mut chart = ChartBuilder::on(area)
        .margin_top(60)
        .margin_bottom(60)
        .margin_left(10)
        .margin_right(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(|e| anyhow!("colour bar: {e}"))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .set_all_tick_mark_size(6)
        .y_desc(desc)
        .y_labels(6)
        .y_label_formatter(&|v| tick(*v, span))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| anyhow!("colour bar: {e}"))?;
    chart
        .draw_series((0..steps).map(|k| {
            let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
            let [r, g, bl] = colour(a);
            Rectangle::new([(0.0, lo + a * span), (1.0, lo + b * span)], RGBColor(r, g, bl).filled())
        }))
        .map_err(|e| anyhow!("colour bar: {e}"))?;
    Ok(())
}

/// How an x-y series is drawn.
#[derive(Clone, Copy, Debug)]
pub enum Mark {
    /// Filled circles of this radius (pixels).
    Dots(u32),
    /// Filled squares of this half-width (pixels).
    Squares(i32),
    /// A line of this width (pixels).
    Line(u32),
}

/// One named series of points.
pub struct XySeries {
    pub label: String,
    pub colour: RGBColor,
    pub mark: Mark,
    pub points: Vec<(f64, f64)>,
}

/// Several series on one pair of axes with a legend; the axes start at zero (velocities).
pub fn xy_chart(path: &Path, size: (u32, u32), title: &str, axes: (&str, &str), series: &[XySeries]) -> Result<()> {
    let root = canvas(path, size)?;
    let points = || series.iter().flat_map(|s| s.points.iter());
    let x1 = range(points().map(|p| p.0), 1.0).1 * 1.05;
    let y1 = range(points().map(|p| p.1), 1.0).1 * 1.08;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x1, 0.0..y1)
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .x_desc(axes.0)
        .y_desc(axes.1)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(drawing)?;
    for s in series {
        let colour = s.colour;
        let pts = s.points.iter().copied();
        match s.mark {
            Mark::Dots(r) => chart
                .draw_series(pts.map(|p| Circle::new(p, r, colour.filled())))
                .map_err(drawing)?
                .label(&s.label)
                .legend(move |(x, y)| Circle::new((x + 10, y), r, colour.filled())),
            Mark::Squares(h) => chart
                .draw_series(pts.map(|p| EmptyElement::at(p) + Rectangle::new([(-h, -h), (h, h)], colour.filled())))
                .map_err(drawing)?
                .label(&s.label)
                .legend(move |(x, y)| Rectangle::new([(x + 10 - h, y - h), (x + 10 + h, y + h)], colour.filled())),
            Mark::Line(w) => chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(w)))
                .map_err(drawing)?
                .label(&s.label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(w))),
        };
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(drawing)?;
    root.present().map_err(drawing)
}

/// One named series of points, each with its own label drawn beside it.
pub struct LabelledSeries {
    pub label: String,
    pub colour: RGBColor,
    pub points: Vec<(f64, f64, String)>,
}

/// Labelled points on logarithmic axes (costs against errors spanning decades), with a legend and a
/// dashed horizontal line at `threshold` (value, legend text).
pub fn log_log_chart(
    path: &Path,
    size: (u32, u32),
    title: &str,
    axes: (&str, &str),
    series: &[LabelledSeries],
    threshold: (f64, &str),
) -> Result<()> {
    let root = canvas(path, size)?;
    let positive = |f: fn(&(f64, f64, String)) -> f64| {
        range(series.iter().flat_map(|s| s.points.iter().map(f)).filter(|v| *v > 0.0), 0.0)
    };
    // Half a decade of room either side, so that no point sits on an axis and the labels fit.
    let (x0, x1) = positive(|p| p.0);
    let (y0, y1) = positive(|p| p.1);
    let (y0, y1) = (y0.min(threshold.0), y1.max(threshold.0));
    let widen = |(lo, hi): (f64, f64)| (lo / 3.0, hi * 3.0);
    let ((x0, x1), (y0, y1)) = (widen((x0, x1)), widen((y0, y1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(drawing)?;
    chart
        .configure_mesh()
        .x_desc(axes.0)
        .y_desc(axes.1)
        .x_label_formatter(&|v| trimmed(*v))
        .y_label_formatter(&|v| trimmed(*v))
        .label_style(("sans-serif", 15))
        .draw()
        .map_err(drawing)?;
    for s in series {
        let colour = s.colour;
        let inside = || s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0);
        chart
            .draw_series(inside().map(|p| Circle::new((p.0, p.1), 6, colour.filled())))
            .map_err(drawing)?
            .label(&s.label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 6, colour.filled()));
        chart
            .draw_series(inside().map(|p| {
                EmptyElement::at((p.0, p.1))
                    + Text::new(p.2.clone(), (9, -6), ("sans-serif", 13).into_font().color(&colour))
            }))
            .map_err(drawing)?;
    }
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(DashedLineSeries::new([(x0, threshold.0), (x1, threshold.0)], 8, 5, grey.stroke_width(2)))
        .map_err(drawing)?
        .label(threshold.1)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], grey.stroke_width(2)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()
        .map_err(drawing)?;
    root.present().map_err(drawing)
}

/// A tick value with at most three decimals and no trailing zeros (log axes tick at 0.3, 1, 3000).
fn trimmed(v: f64) -> String {
    let text = format!("{v:.3}");
    text.trim_end_matches('0').trim_end_matches('.').to_string()
}
