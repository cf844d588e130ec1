//! PNG charts: multi-panel line charts and integer heatmaps, the one chart toolkit of the
//! front ends (the analyses' figures, [`analyses`]; the sweeps' maps, `crate::sweep`).
//!
//! Everything is rendered in memory with `plotters`' bitmap backend, using the TTF fonts that
//! egui ships (`epaint_default_fonts`, a font crate without egui itself), so no system fonts
//! are needed at run time. The PNG is encoded with the `image` crate and returned as bytes;
//! whoever asked for it writes it (atomically, [`crate::files`]).

pub mod analyses;

use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

/// Why a chart cannot be drawn, in one line.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct PlotError(pub String);

type Result<T> = std::result::Result<T, PlotError>;

/// Returns a [`PlotError`] with a formatted message.
macro_rules! bail {
    ($($arg:tt)*) => {
        return Err(PlotError(format!($($arg)*)))
    };
}

/// One line (optionally with point markers) of a line chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Name shown in the legend (the legend appears when a panel has more than one named series).
    pub name: String,
    /// Data points `(x, y)`, drawn joined in the given order; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Line colour as `(r, g, b)`.
    pub color: (u8, u8, u8),
    /// Whether to draw a small filled circle at every point as well as the line.
    pub markers: bool,
}

/// A labelled point marker drawn on top (e.g. a fixed point).
#[derive(Debug, Clone, PartialEq)]
pub struct Marker {
    /// Marker x coordinate (non-finite markers are skipped).
    pub x: f64,
    /// Marker y coordinate.
    pub y: f64,
    /// Text written next to the marker (may be empty).
    pub label: String,
}

/// A line chart with one or more panels side by side (each panel its own axes).
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Panel title, drawn above its axes.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// The lines of this panel; together with the markers they must hold at least one finite point.
    pub series: Vec<Series>,
    /// Labelled markers drawn on top of the lines.
    pub markers: Vec<Marker>,
}

/// A heatmap of small non-negative integers (e.g. steps walked before falling, 0..=max) over a grid.
/// `cells[row][col]`: row index runs along y (row 0 = y_range.0, bottom), col index along x (col 0 = x_range.0).
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Chart title, drawn above everything.
    pub title: String,
    /// Label of the horizontal axis.
    pub x_label: String,
    /// Label of the vertical axis.
    pub y_label: String,
    /// x of the centres of the first and last columns (increasing; may be equal for one column).
    pub x_range: (f64, f64),
    /// y of the centres of the first (bottom) and last (top) rows (increasing; may be equal for one row).
    pub y_range: (f64, f64),
    /// The values, `cells[row][col]`; every row must have the same, non-zero length.
    pub cells: Vec<Vec<u32>>,
    /// Largest value of the colour scale; larger cell values are drawn in the top colour.
    pub max_value: u32,
    /// Label of the colour bar (e.g. "steps before fall").
    pub colorbar_label: String,
    /// Optional `(x, y)` drawn as a black-and-white ring, listed as "nominal point" under the colour bar.
    pub highlight: Option<(f64, f64)>,
    /// Labelled points (a paper's disturbances, say), drawn as small rings with their label in
    /// white on a dark outline; those outside the ranges are left out.
    pub marks: Vec<Marker>,
}

/// Renders `panels` side by side into one `width` x `height` PNG.
///
/// Each panel gets its own title, axes, numeric ticks and, when it has more than one named
/// series, a legend placed in the emptiest corner. Non-finite points are skipped. Errors (no
/// panels, a panel without finite data, an image too small or too large) are returned with a
/// one-line message.
pub fn line_charts_png(panels: &[Panel], width: u32, height: u32) -> Result<Vec<u8>> {
    if panels.is_empty() {
        bail!("line chart: no panels to draw");
    }
    check_size(width, height, 220 * panels.len() as u32, 160)?;
    let mut bounds = Vec::with_capacity(panels.len());
    for (i, panel) in panels.iter().enumerate() {
        bounds.push(panel_bounds(panel).ok_or_else(|| {
            PlotError(format!(
                "line chart: panel {} ({:?}) has no finite data points",
                i + 1,
                panel.title
            ))
        })?);
    }
    ensure_fonts()?;
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let areas = root.split_evenly((1, panels.len()));
        for ((panel, b), area) in panels.iter().zip(&bounds).zip(&areas) {
            draw_panel(area, panel, *b)?;
        }
        root.present().map_err(draw_err)?;
    }
    encode_png(&buf, width, height)
}

/// Renders `heatmap` into a `width` x `height` PNG.
///
/// Cells are filled rectangles centred on the grid points, exactly covering the plotting area,
/// coloured with a viridis colour map; a discrete colour bar with integer ticks sits on the right.
/// Errors (empty or ragged grid, non-finite or decreasing ranges, non-finite highlight, max_value
/// above 10000, an image too small or too large) are returned with a one-line message.
pub fn heatmap_png(heatmap: &Heatmap, width: u32, height: u32) -> Result<Vec<u8>> {
    heatmaps_png(std::slice::from_ref(heatmap), 1, width, height)
}

/// Renders `heatmaps` as a page of panels, `cols` to a row (each with its own colour bar),
/// into one `width` x `height` PNG: a comparison side by side. Errors as [`heatmap_png`], for
/// each panel, and for no panels or `cols` 0.
pub fn heatmaps_png(heatmaps: &[Heatmap], cols: usize, width: u32, height: u32) -> Result<Vec<u8>> {
    if heatmaps.is_empty() || cols == 0 {
        bail!("heatmap page: no panels to draw");
    }
    let cols = cols.min(heatmaps.len());
    let rows = heatmaps.len().div_ceil(cols);
    check_size(width, height, 320 * cols as u32, 200 * rows as u32)?;
    let grids = heatmaps
        .iter()
        .map(check_heatmap)
        .collect::<Result<Vec<_>>>()?;
    ensure_fonts()?;
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let areas = root.split_evenly((rows, cols));
        for ((hm, (x, y)), area) in heatmaps.iter().zip(grids).zip(&areas) {
            draw_heatmap(area, hm, x, y)?;
        }
        root.present().map_err(draw_err)?;
    }
    encode_png(&buf, width, height)
}

type CellAxis = (f64, f64, f64);

/// Checks one heatmap and returns its two cell axes.
fn check_heatmap(heatmap: &Heatmap) -> Result<(CellAxis, CellAxis)> {
    let rows = heatmap.cells.len();
    if rows == 0 {
        bail!("heatmap: the grid has no rows");
    }
    let cols = heatmap.cells[0].len();
    if cols == 0 {
        bail!("heatmap: the grid has no columns");
    }
    if let Some(r) = heatmap.cells.iter().position(|row| row.len() != cols) {
        bail!(
            "heatmap: row {r} has {} cells but row 0 has {cols}",
            heatmap.cells[r].len()
        );
    }
    if heatmap.max_value > 10_000 {
        bail!(
            "heatmap: max_value {} is too large for a discrete colour bar (at most 10000)",
            heatmap.max_value
        );
    }
    let x = cell_axis("x_range", heatmap.x_range, cols)?;
    let y = cell_axis("y_range", heatmap.y_range, rows)?;
    if let Some((hx, hy)) = heatmap.highlight
        && !(hx.is_finite() && hy.is_finite())
    {
        bail!("heatmap: highlight ({hx}, {hy}) is not finite");
    }
    Ok((x, y))
}

// ---------------------------------------------------------------------------------------------
// Shared helpers

const FONT: &str = "sans-serif";
const AXIS_GREY: RGBColor = RGBColor(90, 90, 90);
const GRID_GREY: RGBColor = RGBColor(225, 225, 225);

/// Registers egui's Ubuntu-Light as plotters' "sans-serif" (once per process).
fn ensure_fonts() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT).is_ok()
    });
    if ok {
        Ok(())
    } else {
        bail!("chart: the embedded Ubuntu-Light font could not be loaded")
    }
}

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("chart: drawing failed: {e:?}"))
}

fn check_size(width: u32, height: u32, min_w: u32, min_h: u32) -> Result<()> {
    const MAX: u32 = 16_384;
    if width < min_w || height < min_h {
        bail!("chart: image size {width}x{height} is too small (need at least {min_w}x{min_h})");
    }
    if width > MAX || height > MAX {
        bail!("chart: image size {width}x{height} is too large (at most {MAX}x{MAX})");
    }
    Ok(())
}

/// Font scale relative to a 600 x 450 panel.
fn scale_for(w: u32, h: u32) -> f64 {
    (f64::from(w) / 600.0)
        .min(f64::from(h) / 450.0)
        .clamp(0.75, 3.0)
}

fn px(base: f64, scale: f64) -> u32 {
    (base * scale).round().max(1.0) as u32
}

fn rgb((r, g, b): (u8, u8, u8)) -> RGBColor {
    RGBColor(r, g, b)
}

/// The tick values plotters will label on a `lo..hi` axis asked for `n` labels.
fn tick_values(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    use plotters::coord::ranged1d::Ranged;
    plotters::coord::types::RangedCoordf64::from(lo..hi).key_points(n)
}

/// The fewest decimals (at most 8) that print every tick exactly.
fn tick_decimals(ticks: &[f64]) -> usize {
    let mag = ticks.iter().fold(0f64, |m, t| m.max(t.abs())).max(1e-300);
    (0..=8)
        .find(|&d| {
            let f = 10f64.powi(d as i32);
            ticks
                .iter()
                .all(|t| ((t * f).round() / f - t).abs() <= mag * 1e-9)
        })
        .unwrap_or(8)
}

/// Formats a tick value with `decimals` decimals and a typographic minus sign.
fn fmt_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        // Avoid "-0" / "-0.00".
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        Some(rest) => format!("\u{2212}{rest}"),
        None => s,
    }
}

/// Approximate step between `n` nice ticks over `span` (1, 2, 5 x 10^k).
fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n.max(1) as f64;
    if !(raw > 0.0 && raw.is_finite()) {
        return 1.0;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let f = raw / mag;
    let nice = if f < 1.5 {
        1.0
    } else if f < 3.5 {
        2.0
    } else if f < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * mag
}

fn encode_png(rgb: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| PlotError(format!("chart: PNG encoding failed: {e}")))?;
    Ok(png)
}

// ---------------------------------------------------------------------------------------------
// Line charts

/// Data bounds (x_lo, x_hi, y_lo, y_hi) of a panel, padded; `None` if nothing finite.
fn panel_bounds(panel: &Panel) -> Option<(f64, f64, f64, f64)> {
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(panel.markers.iter().map(|m| (m.x, m.y)))
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let mut b: Option<(f64, f64, f64, f64)> = None;
    for (x, y) in pts {
        b = Some(match b {
            None => (x, x, y, y),
            Some((a, bb, c, d)) => (a.min(x), bb.max(x), c.min(y), d.max(y)),
        });
    }
    let (x0, x1, y0, y1) = b?;
    let pad = |lo: f64, hi: f64, frac: f64| {
        let span = hi - lo;
        if span > 0.0 && span.is_finite() {
            (lo - span * frac, hi + span * frac)
        } else {
            let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
            (lo - d, hi + d)
        }
    };
    let (x0, x1) = pad(x0, x1, 0.03);
    let (y0, y1) = pad(y0, y1, 0.08);
    Some((x0, x1, y0, y1))
}

/// Picks the legend corner that covers the fewest data points.
fn legend_corner(panel: &Panel, (x0, x1, y0, y1): (f64, f64, f64, f64)) -> SeriesLabelPosition {
    // Corners in order of preference: upper right, upper left, lower right, lower left.
    let mut counts = [0usize; 4];
    for (x, y) in panel.series.iter().flat_map(|s| s.points.iter().copied()) {
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        let u = (x - x0) / (x1 - x0);
        let v = (y - y0) / (y1 - y0);
        let (right, left) = (u > 0.55, u < 0.45);
        let (top, bottom) = (v > 0.6, v < 0.4);
        counts[0] += usize::from(right && top);
        counts[1] += usize::from(left && top);
        counts[2] += usize::from(right && bottom);
        counts[3] += usize::from(left && bottom);
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    bounds: (f64, f64, f64, f64),
) -> Result<()> {
    let (w, h) = area.dim_in_pixel();
    let s = scale_for(w, h);
    let (x0, x1, y0, y1) = bounds;
    let (n_x, n_y) = (
        ((f64::from(w) / (90.0 * s)) as usize).clamp(3, 10),
        ((f64::from(h) / (60.0 * s)) as usize).clamp(3, 10),
    );
    let x_dec = tick_decimals(&tick_values(x0, x1, n_x));
    let y_dec = tick_decimals(&tick_values(y0, y1, n_y));

    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, px(21.0, s)).into_font().color(&BLACK))
        .margin_top(px(8.0, s))
        .margin_right(px(18.0, s))
        .margin_left(px(6.0, s))
        .margin_bottom(px(6.0, s))
        .x_label_area_size(px(52.0, s))
        .y_label_area_size(px(70.0, s))
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;

    let x_fmt = |v: &f64| fmt_tick(*v, x_dec);
    let y_fmt = |v: &f64| fmt_tick(*v, y_dec);
    chart
        .configure_mesh()
        .x_labels(n_x)
        .y_labels(n_y)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(panel.x_label.as_str())
        .y_desc(panel.y_label.as_str())
        .label_style((FONT, px(15.0, s)).into_font().color(&BLACK))
        .axis_desc_style((FONT, px(17.0, s)).into_font().color(&BLACK))
        .axis_style(AXIS_GREY.stroke_width(1))
        .bold_line_style(GRID_GREY.stroke_width(1))
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(draw_err)?;

    let line_w = px(2.0, s);
    let dot = px(3.0, s);
    for series in &panel.series {
        let color = rgb(series.color);
        let pts: Vec<(f64, f64)> = series
            .points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        let drawn = chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(line_w)))
            .map_err(draw_err)?;
        if !series.name.is_empty() {
            let markers = series.markers;
            let lw = line_w as i32;
            let leg = px(24.0, s) as i32;
            drawn.label(series.name.as_str()).legend(move |(x, y)| {
                let line =
                    PathElement::new(vec![(x, y), (x + leg, y)], color.stroke_width(lw as u32));
                let dot_r = if markers { dot as i32 } else { 0 };
                EmptyElement::at((0, 0))
                    + line
                    + Circle::new((x + leg / 2, y), dot_r, color.filled())
            });
        }
        if series.markers {
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, dot, color.filled())))
                .map_err(draw_err)?;
        }
    }

    let r = px(6.0, s) as i32;
    let label_font = (FONT, px(16.0, s)).into_font().color(&BLACK);
    let base = area.get_base_pixel();
    for m in panel
        .markers
        .iter()
        .filter(|m| m.x.is_finite() && m.y.is_finite())
    {
        let (bx, by) = chart.backend_coord(&(m.x, m.y));
        let (cx, cy) = (bx - base.0, by - base.1);
        area.draw(&Circle::new((cx, cy), r + 2, BLACK.filled()))
            .map_err(draw_err)?;
        area.draw(&Circle::new((cx, cy), r, WHITE.filled()))
            .map_err(draw_err)?;
        area.draw(&Circle::new((cx, cy), r / 2, BLACK.filled()))
            .map_err(draw_err)?;
        if m.label.is_empty() {
            continue;
        }
        let (tw, th) = area
            .estimate_text_size(&m.label, &label_font)
            .map_err(draw_err)?;
        let (tw, th) = (tw as i32, th as i32);
        let pad = px(3.0, s) as i32;
        // Up and to the right of the marker, unless that would leave the panel.
        let (aw, _) = area.dim_in_pixel();
        let mut tx = cx + r + 2 * pad;
        if tx + tw + pad > aw as i32 {
            tx = cx - r - 2 * pad - tw;
        }
        let ty = (cy - r - pad - th).max(pad);
        area.draw(&Rectangle::new(
            [(tx - pad, ty - pad), (tx + tw + pad, ty + th + pad)],
            WHITE.mix(0.85).filled(),
        ))
        .map_err(draw_err)?;
        area.draw(&Text::new(m.label.clone(), (tx, ty), label_font.clone()))
            .map_err(draw_err)?;
    }

    let named = panel.series.iter().filter(|s| !s.name.is_empty()).count();
    if panel.series.len() > 1 && named > 0 {
        chart
            .configure_series_labels()
            .position(legend_corner(panel, bounds))
            .margin(px(10.0, s))
            .legend_area_size(px(30.0, s))
            .label_font((FONT, px(15.0, s)).into_font().color(&BLACK))
            .background_style(WHITE.mix(0.85))
            .border_style(AXIS_GREY.stroke_width(1))
            .draw()
            .map_err(draw_err)?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Heatmaps

/// Plot-area bounds and cell size along one axis: cells are centred on the grid points.
fn cell_axis(name: &str, (a, b): (f64, f64), n: usize) -> Result<(f64, f64, f64)> {
    if !(a.is_finite() && b.is_finite()) {
        bail!("heatmap: {name} ({a}, {b}) is not finite");
    }
    let d = if n > 1 {
        if b <= a {
            bail!("heatmap: {name} ({a}, {b}) must be increasing for {n} cells");
        }
        (b - a) / (n - 1) as f64
    } else if b > a {
        b - a
    } else if b == a {
        if a == 0.0 { 1.0 } else { a.abs() * 0.2 }
    } else {
        bail!("heatmap: {name} ({a}, {b}) must not be decreasing");
    };
    let (lo, hi) = (a - d / 2.0, a + d * (n as f64 - 0.5));
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        bail!("heatmap: {name} ({a}, {b}) is too large to draw");
    }
    Ok((lo, hi, d))
}

/// Viridis, sampled at ten evenly spaced stops and interpolated linearly; `t` in 0..=1.
/// The viridis colormap at `t` in [0, 1] (NaN maps to 0), shared with the window's basin view.
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 10] = [
        (68, 1, 84),
        (72, 40, 120),
        (62, 74, 137),
        (49, 104, 142),
        (38, 130, 142),
        (31, 158, 137),
        (53, 183, 121),
        (110, 206, 88),
        (181, 222, 43),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn value_color(v: u32, max: u32) -> RGBColor {
    if max == 0 {
        viridis(0.0)
    } else {
        viridis(f64::from(v.min(max)) / f64::from(max))
    }
}

/// Draws a white ring with black edges centred at pixel `c` (`r` = ring radius, `w` = width).
fn draw_ring<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    c: (i32, i32),
    r: i32,
    w: u32,
) -> Result<()> {
    area.draw(&Circle::new(c, r, BLACK.stroke_width(3 * w)))
        .map_err(draw_err)?;
    area.draw(&Circle::new(c, r, WHITE.stroke_width(w)))
        .map_err(draw_err)?;
    area.draw(&Circle::new(c, 2, BLACK.filled()))
        .map_err(draw_err)
}

fn draw_heatmap<DB: DrawingBackend>(
    full: &DrawingArea<DB, Shift>,
    hm: &Heatmap,
    (x_lo, x_hi, dx): (f64, f64, f64),
    (y_lo, y_hi, dy): (f64, f64, f64),
) -> Result<()> {
    let (w, h) = full.dim_in_pixel();
    let s = scale_for(w, h);
    let root = full
        .titled(&hm.title, (FONT, px(22.0, s)).into_font().color(&BLACK))
        .map_err(draw_err)?;
    let cb_w = px(130.0, s).min(w / 3);
    let (main, bar) = root.split_horizontally(w - cb_w);

    let top = px(10.0, s);
    let x_area = px(52.0, s);
    let (cw, ch) = main.dim_in_pixel();
    let n_x = ((f64::from(cw) / (90.0 * s)) as usize).clamp(3, 10);
    let n_y = ((f64::from(ch) / (60.0 * s)) as usize).clamp(3, 10);
    let x_dec = tick_decimals(&tick_values(x_lo, x_hi, n_x));
    let y_dec = tick_decimals(&tick_values(y_lo, y_hi, n_y));

    let mut chart = ChartBuilder::on(&main)
        .margin_top(top)
        .margin_left(px(6.0, s))
        .margin_right(px(12.0, s))
        .x_label_area_size(x_area)
        .y_label_area_size(px(74.0, s))
        .build_cartesian_2d(x_lo..x_hi, y_lo..y_hi)
        .map_err(draw_err)?;
    let x_fmt = |v: &f64| fmt_tick(*v, x_dec);
    let y_fmt = |v: &f64| fmt_tick(*v, y_dec);
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(n_x)
        .y_labels(n_y)
        .x_label_formatter(&x_fmt)
        .y_label_formatter(&y_fmt)
        .x_desc(hm.x_label.as_str())
        .y_desc(hm.y_label.as_str())
        .label_style((FONT, px(15.0, s)).into_font().color(&BLACK))
        .axis_desc_style((FONT, px(17.0, s)).into_font().color(&BLACK))
        .axis_style(AXIS_GREY.stroke_width(1))
        .draw()
        .map_err(draw_err)?;

    let (x0, y0) = (hm.x_range.0, hm.y_range.0);
    chart
        .draw_series(hm.cells.iter().enumerate().flat_map(|(r, row)| {
            row.iter().enumerate().map(move |(c, &v)| {
                let (cx, cy) = (x0 + dx * c as f64, y0 + dy * r as f64);
                Rectangle::new(
                    [
                        (cx - dx / 2.0, cy - dy / 2.0),
                        (cx + dx / 2.0, cy + dy / 2.0),
                    ],
                    value_color(v, hm.max_value).filled(),
                )
            })
        }))
        .map_err(draw_err)?;
    // Frame the plotting area.
    chart
        .draw_series(std::iter::once(Rectangle::new(
            [(x_lo, y_lo), (x_hi, y_hi)],
            AXIS_GREY.stroke_width(1),
        )))
        .map_err(draw_err)?;

    let ring_r = px(7.0, s) as i32;
    let ring_w = px(2.0, s);
    // `backend_coord` is in the whole image; `full` (a panel of a page) draws from its corner.
    let base = full.get_base_pixel();
    let local = |(x, y): (i32, i32)| (x - base.0, y - base.1);
    if let Some((hx, hy)) = hm.highlight
        && (x_lo..=x_hi).contains(&hx)
        && (y_lo..=y_hi).contains(&hy)
    {
        draw_ring(full, local(chart.backend_coord(&(hx, hy))), ring_r, ring_w)?;
    }
    let mark_font = (FONT, px(14.0, s)).into_font();
    let line = px(18.0, s) as i32;
    // Labels sit beside their ring, moved a line at a time until they overlap no other label
    // and no ring.
    let rr = px(5.0, s) as i32;
    let shown: Vec<(&Marker, (i32, i32))> = hm
        .marks
        .iter()
        .filter(|m| (x_lo..=x_hi).contains(&m.x) && (y_lo..=y_hi).contains(&m.y))
        .map(|m| (m, local(chart.backend_coord(&(m.x, m.y)))))
        .collect();
    let mut placed: Vec<(i32, i32, i32, i32)> = shown
        .iter()
        .map(|(_, (x, y))| (x - 2 * rr, y - 2 * rr, x + 2 * rr, y + 2 * rr))
        .collect();
    for &(m, (mx, my)) in &shown {
        draw_ring(full, (mx, my), rr, ring_w)?;
        // Left of the ring when it sits in the right half, so the label stays inside.
        let right_half = m.x > 0.5 * (x_lo + x_hi);
        let width = full
            .estimate_text_size(&m.label, &mark_font.clone().into_text_style(full))
            .map_or(200, |(w, _)| w as i32);
        let gap = px(10.0, s) as i32;
        let x0 = if right_half {
            mx - gap - width
        } else {
            mx + gap
        };
        // Above the ring when it sits in the lower half.
        let up = m.y < 0.5 * (y_lo + y_hi);
        let mut y = my;
        let overlaps = |y: i32, placed: &[(i32, i32, i32, i32)]| {
            placed.iter().any(|&(a, b, c, d)| {
                x0 < c && x0 + width > a && y - line / 2 < d && y + line / 2 > b
            })
        };
        while overlaps(y, &placed) && (y - my).abs() < 20 * line {
            y += if up { -line } else { line };
        }
        placed.push((x0, y - line / 2, x0 + width, y + line / 2));
        let pos = Pos::new(HPos::Left, VPos::Center);
        for (dx, dy, color) in [
            (1, 1, BLACK),
            (-1, -1, BLACK),
            (1, -1, BLACK),
            (-1, 1, BLACK),
        ]
        .into_iter()
        .chain(std::iter::once((0, 0, WHITE)))
        {
            full.draw(&Text::new(
                m.label.clone(),
                (x0 + dx, y + dy),
                mark_font.clone().color(&color).pos(pos),
            ))
            .map_err(draw_err)?;
        }
    }

    // Discrete colour bar, its rows aligned with the heatmap's plotting area.
    let max = hm.max_value;
    let tick_every = if max <= 20 {
        1
    } else {
        nice_step(f64::from(max), 10).max(1.0) as u32
    };
    let ticks: Vec<f64> = (0..=max)
        .filter(|v| v % tick_every == 0)
        .map(f64::from)
        .collect();
    let bar_w = px(22.0, s);
    let label_w = px(70.0, s);
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(top)
        .margin_bottom(x_area)
        .margin_left(px(4.0, s))
        .margin_right(cb_w.saturating_sub(bar_w + px(4.0, s) + label_w))
        .right_y_label_area_size(label_w)
        .build_cartesian_2d(0f64..1f64, -0.5f64..f64::from(max) + 0.5)
        .map_err(draw_err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .x_labels(0)
        .y_labels(0)
        .y_desc(hm.colorbar_label.as_str())
        .axis_desc_style((FONT, px(17.0, s)).into_font().color(&BLACK))
        .axis_style(AXIS_GREY.stroke_width(1))
        .draw()
        .map_err(draw_err)?;
    // Integer ticks, drawn by hand so that they sit exactly at the bin centres.
    let tick_font = (FONT, px(15.0, s))
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let tick_len = px(5.0, s) as i32;
    for t in &ticks {
        let (bx, by) = local(cb.backend_coord(&(1.0, *t)));
        full.draw(&PathElement::new(
            vec![(bx, by), (bx + tick_len, by)],
            AXIS_GREY.stroke_width(1),
        ))
        .map_err(draw_err)?;
        full.draw(&Text::new(
            format!("{t:.0}"),
            (bx + tick_len + px(4.0, s) as i32, by),
            tick_font.clone(),
        ))
        .map_err(draw_err)?;
    }
    cb.draw_series((0..=max).map(|v| {
        let v_f = f64::from(v);
        Rectangle::new(
            [(0.0, v_f - 0.5), (1.0, v_f + 0.5)],
            value_color(v, max).filled(),
        )
    }))
    .map_err(draw_err)?;
    cb.draw_series(std::iter::once(Rectangle::new(
        [(0.0, -0.5), (1.0, f64::from(max) + 0.5)],
        AXIS_GREY.stroke_width(1),
    )))
    .map_err(draw_err)?;

    if hm.highlight.is_some() {
        // Key for the ring, below the colour bar.
        let (_, bh) = bar.dim_in_pixel();
        let y = bh as i32 - (x_area as i32) / 2;
        let x = px(4.0, s) as i32 + ring_r + ring_w as i32 + 1;
        draw_ring(&bar, (x, y), ring_r, ring_w)?;
        bar.draw(&Text::new(
            "nominal point",
            (x + ring_r + px(8.0, s) as i32, y - px(8.0, s) as i32),
            (FONT, px(15.0, s)).into_font().color(&BLACK),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_png(png: &[u8], w: u32, h: u32) {
        let img = image::load_from_memory(png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (w, h));
        let first = *img.get_pixel(0, 0);
        assert!(
            img.pixels().any(|p| *p != first),
            "image is a single colour"
        );
    }

    fn sample_panels() -> Vec<Panel> {
        let a: Vec<(f64, f64)> = (0..=50)
            .map(|i| {
                let t = f64::from(i) / 50.0 * 3.0;
                (t, (t * 2.0).sin())
            })
            .chain([(f64::NAN, 1.0), (1.0, f64::INFINITY)])
            .collect();
        let b: Vec<(f64, f64)> = (0..=20)
            .map(|i| (f64::from(i) * 0.15, f64::from(i) * 0.05 - 0.5))
            .collect();
        vec![
            Panel {
                title: "two series".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![
                    Series {
                        name: "sin".into(),
                        points: a,
                        color: (31, 119, 180),
                        markers: false,
                    },
                    Series {
                        name: "lin".into(),
                        points: b,
                        color: (214, 39, 40),
                        markers: true,
                    },
                ],
                markers: vec![],
            },
            Panel {
                title: "one series with a marker".into(),
                x_label: "z".into(),
                y_label: "rho(z)".into(),
                series: vec![Series {
                    name: "rho".into(),
                    points: vec![(0.0, 0.1), (1.0, 0.6), (2.0, 1.9)],
                    color: (0, 0, 0),
                    markers: false,
                }],
                markers: vec![Marker {
                    x: 1.0,
                    y: 0.6,
                    label: "z*".into(),
                }],
            },
        ]
    }

    fn sample_heatmap() -> Heatmap {
        let n = 21;
        let cells = (0..n)
            .map(|r| {
                (0..n)
                    .map(|c| {
                        let (x, y) = (c as f64 - 10.0, r as f64 - 10.0);
                        (6.0 - (x * x + y * y).sqrt() * 0.6).clamp(0.0, 6.0) as u32
                    })
                    .collect()
            })
            .collect();
        Heatmap {
            title: "test heatmap".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            x_range: (-1.0, 1.0),
            y_range: (-2.0, 2.0),
            cells,
            max_value: 6,
            colorbar_label: "steps".into(),
            highlight: Some((0.0, 0.0)),
            marks: Vec::new(),
        }
    }

    #[test]
    fn renders_line_charts() {
        check_png(
            &line_charts_png(&sample_panels(), 1200, 450).unwrap(),
            1200,
            450,
        );
        check_png(
            &line_charts_png(&sample_panels()[..1], 640, 480).unwrap(),
            640,
            480,
        );
    }

    #[test]
    fn renders_heatmap() {
        check_png(&heatmap_png(&sample_heatmap(), 800, 600).unwrap(), 800, 600);
        // Single cell, degenerate ranges, values above max, zero max, no highlight.
        let one = Heatmap {
            x_range: (0.5, 0.5),
            y_range: (0.0, 0.0),
            cells: vec![vec![9]],
            max_value: 0,
            highlight: None,
            marks: Vec::new(),
            ..sample_heatmap()
        };
        check_png(&heatmap_png(&one, 400, 300).unwrap(), 400, 300);
    }

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }

    #[test]
    fn line_chart_errors() {
        let err = |r: Result<Vec<u8>>| r.unwrap_err().to_string();
        assert!(err(line_charts_png(&[], 800, 600)).contains("no panels"));
        let mut empty = sample_panels();
        empty[1].series[0].points = vec![(f64::NAN, 0.0)];
        empty[1].markers.clear();
        assert!(err(line_charts_png(&empty, 800, 600)).contains("no finite"));
        let e = err(line_charts_png(&sample_panels(), 10, 10));
        assert!(e.contains("too small") && !e.contains('\n'), "{e}");
        assert!(err(line_charts_png(&sample_panels(), 20_000, 400)).contains("too large"));
    }

    #[test]
    fn heatmap_errors() {
        let err = |h: &Heatmap| heatmap_png(h, 800, 600).unwrap_err().to_string();
        let base = sample_heatmap();
        assert!(
            err(&Heatmap {
                cells: vec![],
                ..base.clone()
            })
            .contains("no rows")
        );
        assert!(
            err(&Heatmap {
                cells: vec![vec![]],
                ..base.clone()
            })
            .contains("no columns")
        );
        let mut ragged = base.clone();
        ragged.cells[3].pop();
        assert!(err(&ragged).contains("row 3"));
        assert!(
            err(&Heatmap {
                x_range: (f64::NAN, 1.0),
                ..base.clone()
            })
            .contains("not finite")
        );
        assert!(
            err(&Heatmap {
                y_range: (0.0, f64::INFINITY),
                ..base.clone()
            })
            .contains("not finite")
        );
        assert!(
            err(&Heatmap {
                x_range: (1.0, -1.0),
                ..base.clone()
            })
            .contains("increasing")
        );
        assert!(
            err(&Heatmap {
                highlight: Some((f64::NAN, 0.0)),
                ..base.clone()
            })
            .contains("highlight")
        );
        assert!(
            err(&Heatmap {
                max_value: u32::MAX,
                ..base.clone()
            })
            .contains("max_value")
        );
        assert!(heatmap_png(&base, 100, 100).is_err());
    }
}
