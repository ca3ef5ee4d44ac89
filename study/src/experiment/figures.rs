//! PNG figures drawn with plotters. Text uses the DejaVu Sans font compiled into the binary (no
//! system font is looked up). The functions take plain data (curves, grids, outlines), so they can
//! be tested on synthetic data and know nothing of FMUs.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

/// Font family name under which the embedded font is registered.
const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct FigureError {
    pub path: String,
    pub message: String,
}

type Result<T> = std::result::Result<T, FigureError>;

fn register_font() {
    REGISTER.call_once(|| {
        // The font is compiled in; if it were invalid every text draw would report it.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

fn err<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Colours of the coordinators and of the vehicle / target in every figure.
pub const BLUE: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE: RGBColor = RGBColor(255, 127, 14);
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
pub const RED: RGBColor = RGBColor(214, 39, 40);
pub const GREY: RGBColor = RGBColor(127, 127, 127);

/// One curve of a panel.
#[derive(Clone, Debug)]
pub struct Curve {
    pub label: String,
    pub color: RGBColor,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    /// Half-width of a shaded band around the curve (e.g. one standard deviation), per point.
    pub band: Option<Vec<f64>>,
    /// Draw a marker at every point (for sparse curves such as per-block indexes).
    pub markers: bool,
    /// Markers only, the band as a whisker at each point, no line between points (for values
    /// of a parameter: nothing is measured between them).
    pub points_only: bool,
}

impl Curve {
    #[must_use]
    pub fn new(label: impl Into<String>, color: RGBColor, x: Vec<f64>, y: Vec<f64>) -> Self {
        Curve {
            label: label.into(),
            color,
            x,
            y,
            band: None,
            markers: false,
            points_only: false,
        }
    }
    #[must_use]
    pub fn points_only(mut self) -> Self {
        self.points_only = true;
        self.markers = true;
        self
    }
    #[must_use]
    pub fn with_band(mut self, band: Vec<f64>) -> Self {
        self.band = Some(band);
        self
    }
    #[must_use]
    pub fn with_markers(mut self) -> Self {
        self.markers = true;
        self
    }
}

/// The plan view's legend entry of the target's whole loop (dashed), told apart from the
/// tracks of the window ("target's track").
pub const LOOP_LABEL: &str = "target's whole loop (dashed)";

/// Right margin of a panel in pixels: room for half of the last x tick label, which plotters
/// centres on the axis's end (a fixed 12 px clipped "100000" to "10000").
#[must_use]
pub fn right_margin(x_end: f64, decimals: usize) -> u32 {
    let chars = format_tick(x_end, decimals).chars().count() as f64;
    // about 0.6 em per digit at the 15 px tick font, half of it beyond the end, and 8 px more
    ((chars * 0.6 * 15.0 / 2.0).ceil() as u32 + 8).max(12)
}

/// One chart with axes.
#[derive(Clone, Debug)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<Curve>,
    /// Fixed y range (both ends exact, e.g. 0 to 100 % for a share); computed from the data when
    /// `None`.
    pub y_range: Option<(f64, f64)>,
    /// When set (and `y_range` is not), the lower end of the y axis is exactly this value (e.g. 0
    /// for a count); data below it are clipped.
    pub y_min: Option<f64>,
    /// When set (and `y_range` is not), the upper end of the y axis is exactly this value (e.g. 0
    /// for a reward that is never positive); data above it are clipped.
    pub y_max: Option<f64>,
    /// Fixed x range; the range of the data when `None`.
    pub x_range: Option<(f64, f64)>,
    /// Draw y increasing downwards (depth).
    pub y_down: bool,
    /// Intervals of x shaded in the background, with their legend label.
    pub shade: Option<(String, Vec<(f64, f64)>)>,
}

impl Panel {
    #[must_use]
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            curves: Vec::new(),
            y_range: None,
            y_min: None,
            y_max: None,
            x_range: None,
            y_down: false,
            shade: None,
        }
    }
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo <= hi).then_some((lo, hi))
}

fn padded((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span <= 0.0 {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.1 };
        (lo - d, hi + d)
    } else {
        (lo - frac * span, hi + frac * span)
    }
}

/// Contiguous runs of finite points.
fn segments(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for (a, b) in x.iter().zip(y) {
        if a.is_finite() && b.is_finite() {
            cur.push((*a, *b));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// A corner of the plotting area, for the legend.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

impl Corner {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
        }
    }
}

/// The axes of a panel as drawn: x and y ranges in data units (`y.0 < y.1`; on a depth axis
/// `y.0` is drawn at the top) and where the legend goes (`None`: no legend).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub legend: Option<Corner>,
}

/// Share of the y span added beside the data for the legend, on an end of the axis that is not
/// fixed.
const LEGEND_ROOM: f64 = 0.3;

/// Where the data of `panel` (curves and bands) lie, as (x, y) points.
fn data_points(panel: &Panel) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for c in &panel.curves {
        for (i, (x, y)) in c.x.iter().zip(&c.y).enumerate() {
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            out.push((*x, *y));
            if let Some(b) = c
                .band
                .as_ref()
                .and_then(|b| b.get(i))
                .filter(|b| b.is_finite())
            {
                out.push((*x, y - b.max(0.0)));
                out.push((*x, y + b.max(0.0)));
            }
        }
    }
    out
}

/// Computes the axes of `panel`: the x range of the data; the y range of the data padded by 5 %,
/// with the ends fixed by `y_range`, `y_min` or `y_max` kept exactly, and room for the legend added
/// on an end that is not fixed (the deep end of a depth axis, else the top). When both ends are
/// fixed, the legend goes into the corner with the fewest data points.
#[must_use]
pub fn layout(panel: &Panel) -> Layout {
    let points = data_points(panel);
    let x = panel
        .x_range
        .filter(|(a, b)| a < b)
        .or_else(|| {
            finite_range(panel.curves.iter().flat_map(|c| c.x.iter().copied()))
                .map(|r| padded(r, 0.0))
        })
        .unwrap_or((0.0, 1.0));
    let data = finite_range(points.iter().map(|p| p.1));
    let (mut lo, mut hi, lo_fixed, hi_fixed) = match panel.y_range {
        Some((a, b)) => (a, b, true, true),
        None => {
            let (mut lo, mut hi) = data.map_or((0.0, 1.0), |r| padded(r, 0.05));
            if let Some(m) = panel.y_min {
                lo = m;
                if hi <= m {
                    hi = m + data.map_or(1.0, |(a, b)| (b - a).max(0.0)).max(1.0);
                }
            }
            if let Some(m) = panel.y_max {
                hi = m;
                if lo >= m {
                    lo = m - data.map_or(1.0, |(a, b)| (b - a).max(0.0)).max(1.0);
                }
            }
            (lo, hi, panel.y_min.is_some(), panel.y_max.is_some())
        }
    };
    if hi <= lo {
        hi = lo + 1e-9;
    }
    let has_legend = panel.curves.iter().any(|c| !c.label.is_empty()) || panel.shade.is_some();
    if !has_legend {
        return Layout {
            x,
            y: (lo, hi),
            legend: None,
        };
    }
    // The data's high end is the top of a normal axis and the bottom (deep end) of a depth axis,
    // so that a depth axis does not reach above the water surface.
    let room = LEGEND_ROOM * (hi - lo);
    let at_high = |screen_top: bool| {
        if screen_top {
            Corner::UpperRight
        } else {
            Corner::LowerRight
        }
    };
    let preferred = if !hi_fixed {
        hi += room;
        Some(at_high(!panel.y_down))
    } else if !lo_fixed {
        lo -= room;
        Some(at_high(panel.y_down))
    } else {
        None
    };
    // Count the data points under each corner's legend box (about 45 % of the width and 28 % of
    // the height of the plot).
    let count = |corner: Corner| {
        points
            .iter()
            .filter(|(px, py)| {
                let u = (px - x.0) / (x.1 - x.0);
                let mut v = (py - lo) / (hi - lo);
                if panel.y_down {
                    v = 1.0 - v;
                }
                let right = u > 0.55;
                let left = u < 0.45;
                let top = v > 0.72;
                let bottom = v < 0.28;
                match corner {
                    Corner::UpperRight => right && top,
                    Corner::UpperLeft => left && top,
                    Corner::LowerRight => right && bottom,
                    Corner::LowerLeft => left && bottom,
                }
            })
            .count()
    };
    let candidates: Vec<Corner> = match preferred {
        Some(Corner::UpperRight) => vec![Corner::UpperRight, Corner::UpperLeft],
        Some(_) => vec![Corner::LowerRight, Corner::LowerLeft],
        None => vec![
            Corner::UpperRight,
            Corner::LowerRight,
            Corner::UpperLeft,
            Corner::LowerLeft,
        ],
    };
    // The first of the candidates with the fewest points (min_by_key keeps the first minimum).
    let legend = candidates.into_iter().min_by_key(|c| count(*c));
    Layout {
        x,
        y: (lo, hi),
        legend,
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    path: &Path,
) -> Result<()> {
    let e = err(path);
    let sign = if panel.y_down { -1.0 } else { 1.0 };
    let lay = layout(panel);
    let (x0, x1) = lay.x;
    let (lo, hi) = lay.y;
    let (ya, yb) = if panel.y_down { (-hi, -lo) } else { (lo, hi) };
    // Keeps a value inside the y axis (a band of counts must not reach below 0).
    let clip = |v: f64| if v.is_finite() { v.clamp(lo, hi) } else { v };
    let (xd, yd) = (tick_decimals(x1 - x0), tick_decimals(yb - ya));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 22))
        .margin(12)
        .margin_right(right_margin(x1, xd))
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, ya..yb)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .y_label_formatter(&|v| format_tick(sign * v, yd))
        .x_label_formatter(&|v| format_tick(*v, xd))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(&e)?;
    if let Some((label, intervals)) = &panel.shade {
        let fill = GREEN.mix(0.15).filled();
        let series = chart
            .draw_series(
                intervals
                    .iter()
                    .map(|(a, b)| Rectangle::new([(*a, ya), (*b, yb)], fill)),
            )
            .map_err(&e)?;
        series
            .label(label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill));
    }
    for c in &panel.curves {
        if c.points_only {
            let color = c.color;
            let mut labelled = c.label.is_empty();
            for (i, (x, y)) in c.x.iter().zip(&c.y).enumerate() {
                if !(x.is_finite() && y.is_finite()) {
                    continue;
                }
                if let Some(b) = c
                    .band
                    .as_ref()
                    .and_then(|b| b.get(i))
                    .filter(|b| b.is_finite())
                {
                    let (a, z) = (sign * clip(y - b), sign * clip(y + b));
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(*x, a), (*x, z)],
                            color.stroke_width(2),
                        )))
                        .map_err(&e)?;
                }
                let s = chart
                    .draw_series(std::iter::once(Circle::new(
                        (*x, sign * clip(*y)),
                        5,
                        color.filled(),
                    )))
                    .map_err(&e)?;
                if !labelled {
                    s.label(c.label.clone())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 5, color.filled()));
                    labelled = true;
                }
            }
            continue;
        }
        if let Some(band) = &c.band {
            let up: Vec<f64> =
                c.y.iter()
                    .zip(band)
                    .map(|(y, b)| sign * clip(y + b))
                    .collect();
            let down: Vec<f64> =
                c.y.iter()
                    .zip(band)
                    .map(|(y, b)| sign * clip(y - b))
                    .collect();
            for (su, sd) in segments(&c.x, &up).into_iter().zip(segments(&c.x, &down)) {
                let mut poly = su.clone();
                poly.extend(sd.iter().rev());
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        c.color.mix(0.18).filled(),
                    )))
                    .map_err(&e)?;
            }
        }
        let ys: Vec<f64> = c.y.iter().map(|y| sign * clip(*y)).collect();
        let style = c.color.stroke_width(2);
        let color = c.color;
        let legend = move |(x, y): (i32, i32)| {
            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
        };
        let segs = segments(&c.x, &ys);
        if segs.is_empty() && !c.label.is_empty() {
            // A curve without a single value still names itself in the legend.
            chart
                .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
                .map_err(&e)?
                .label(c.label.clone())
                .legend(legend);
        }
        let mut first = true;
        for seg in segs {
            let series = chart
                .draw_series(LineSeries::new(seg.clone(), style))
                .map_err(&e)?;
            if first && !c.label.is_empty() {
                series.label(c.label.clone()).legend(legend);
                first = false;
            }
            if c.markers {
                chart
                    .draw_series(seg.iter().map(|p| Circle::new(*p, 4, c.color.filled())))
                    .map_err(&e)?;
            }
        }
    }
    if let Some(corner) = lay.legend {
        chart
            .configure_series_labels()
            .position(corner.position())
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .label_font((FONT, 15))
            .draw()
            .map_err(&e)?;
    }
    Ok(())
}

/// Decimals for tick labels of an axis spanning `span` (about eight ticks).
fn tick_decimals(span: f64) -> usize {
    if span.is_nan() || span <= 0.0 || span.is_infinite() {
        return 0;
    }
    (-(span / 8.0).log10()).ceil().clamp(0.0, 6.0) as usize
}

fn format_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        "0".to_string()
    } else {
        s
    }
}

/// Draws `panels` in a grid of `rows` × `cols` with an overall title, into a PNG of `size` pixels.
pub fn panels(
    path: &Path,
    title: &str,
    panels: &[Panel],
    rows: usize,
    cols: usize,
    size: (u32, u32),
) -> Result<()> {
    render_panels(
        BitMapBackend::new(path, size).into_drawing_area(),
        path,
        title,
        panels,
        rows,
        cols,
    )
}

fn render_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    path: &Path,
    title: &str,
    panels: &[Panel],
    rows: usize,
    cols: usize,
) -> Result<()> {
    register_font();
    let e = err(path);
    root.fill(&WHITE).map_err(&e)?;
    let root = root.titled(title, (FONT, 26)).map_err(&e)?;
    for (area, panel) in root.split_evenly((rows, cols)).iter().zip(panels) {
        draw_panel(area, panel, path)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// A scalar field over a regular 2-D state grid, for a heat map. Horizontal axis: `h`, vertical:
/// `v`; `values[iv * h_bins + ih]`, `None` drawn as a hatched "no data" cell.
#[derive(Clone, Debug)]
pub struct Grid {
    pub h_label: String,
    pub v_label: String,
    pub h_range: (f64, f64),
    pub v_range: (f64, f64),
    pub h_bins: usize,
    pub v_bins: usize,
    pub values: Vec<Option<f64>>,
    pub value_label: String,
    pub title: String,
}

/// The viridis colour map, sampled at nine points and interpolated linearly; `t` in [0, 1].
#[must_use]
pub fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (STOPS.len() - 1) as f64;
    let i = (f.floor() as usize).min(STOPS.len() - 2);
    let w = f - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + w * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

fn draw_grid(area: &DrawingArea<BitMapBackend<'_>, Shift>, g: &Grid, path: &Path) -> Result<()> {
    let e = err(path);
    let (bar, main) = {
        let (w, _) = area.dim_in_pixel();
        let (m, b) = area.split_horizontally(w.saturating_sub(110));
        (b, m)
    };
    let (lo, hi) = finite_range(g.values.iter().flatten().copied()).unwrap_or((0.0, 1.0));
    let (lo, hi) = if hi > lo {
        (lo, hi)
    } else {
        padded((lo, hi), 0.0)
    };
    let norm = |v: f64| (v - lo) / (hi - lo);
    let mut chart = ChartBuilder::on(&main)
        .caption(&g.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(g.h_range.0..g.h_range.1, g.v_range.0..g.v_range.1)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&g.h_label)
        .y_desc(&g.v_label)
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .draw()
        .map_err(&e)?;
    let dh = (g.h_range.1 - g.h_range.0) / g.h_bins as f64;
    let dv = (g.v_range.1 - g.v_range.0) / g.v_bins as f64;
    for iv in 0..g.v_bins {
        for ih in 0..g.h_bins {
            let (h0, v0) = (g.h_range.0 + ih as f64 * dh, g.v_range.0 + iv as f64 * dv);
            let cell = [(h0, v0), (h0 + dh, v0 + dv)];
            match g.values.get(iv * g.h_bins + ih).copied().flatten() {
                Some(v) => {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            cell,
                            viridis(norm(v)).filled(),
                        )))
                        .map_err(&e)?;
                }
                None => {
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            cell,
                            RGBColor(225, 225, 225).filled(),
                        )))
                        .map_err(&e)?;
                    let cross = [(h0, v0), (h0 + dh, v0 + dv)];
                    chart
                        .draw_series(std::iter::once(PathElement::new(cross.to_vec(), GREY)))
                        .map_err(&e)?;
                }
            }
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    cell,
                    WHITE.mix(0.6).stroke_width(1),
                )))
                .map_err(&e)?;
        }
    }
    // The vehicle at the origin of its body frame.
    chart
        .draw_series(std::iter::once(TriangleMarker::new(
            (0.0, 0.0),
            9,
            RED.filled(),
        )))
        .map_err(&e)?;
    // Colour bar.
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(45)
        .margin_bottom(57)
        .margin_right(8)
        .y_label_area_size(0)
        .right_y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, lo..hi)
        .map_err(&e)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&g.value_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .y_label_formatter(&|v| format_tick(*v, tick_decimals(hi - lo)))
        .draw()
        .map_err(&e)?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            viridis(k as f64 / (steps - 1) as f64).filled(),
        )
    }))
    .map_err(&e)?;
    Ok(())
}

/// Heat maps of one or more grids side by side, under an overall title.
pub fn heat_maps(path: &Path, title: &str, grids: &[Grid], size: (u32, u32)) -> Result<()> {
    register_font();
    let e = err(path);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let root = root.titled(title, (FONT, 24)).map_err(&e)?;
    for (area, g) in root.split_evenly((1, grids.len().max(1))).iter().zip(grids) {
        draw_grid(area, g, path)?;
    }
    root.present().map_err(&e)?;
    Ok(())
}

/// What a plan view draws besides the paths: the pool and the obstacles, in world x (north) and
/// y (east), m.
#[derive(Clone, Debug, Default)]
pub struct PlanScene {
    /// Pool outline: (x_min, x_max, y_min, y_max).
    pub pool: (f64, f64, f64, f64),
    /// Boxes seen from above: (x_min, x_max, y_min, y_max, label). A label with the obstacle's
    /// depth range in the form `z 6.0 to 8.0 m` (see [`label_z_range`]) lets the plan view tell
    /// whether the tracks pass over or under it.
    pub boxes: Vec<(f64, f64, f64, f64, String)>,
    /// Vertical cylinders: (x, y, radius, label), the label as for boxes.
    pub cylinders: Vec<(f64, f64, f64, String)>,
    /// The target's closed path, (x, y) points, drawn thin.
    pub loop_path: Vec<(f64, f64)>,
}

/// A path in the plan view: world (x, y) points, and the depths z (m, down) of the same points
/// (empty when unknown), from which the plan view tells which obstacles lie below the tracks.
#[derive(Clone, Debug)]
pub struct Track {
    pub label: String,
    pub color: RGBColor,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

/// The depth range `(z_min, z_max)` written in an obstacle's label as `z <min> to <max> m`
/// (e.g. `box, z 6.0 to 8.0 m`); `None` when the label has none.
#[must_use]
pub fn label_z_range(label: &str) -> Option<(f64, f64)> {
    let rest = &label[label.rfind("z ")? + 2..];
    let mut words = rest.split_whitespace();
    let num = |w: Option<&str>| w?.trim_end_matches([',', ';', ')']).parse::<f64>().ok();
    let a = num(words.next())?;
    (words.next()? == "to").then_some(())?;
    let b = num(words.next())?;
    (a.is_finite() && b.is_finite()).then_some((a.min(b), a.max(b)))
}

/// The shallowest and deepest z (m, down) of the drawn tracks; `None` when no track has depths.
#[must_use]
pub fn track_depths(tracks: &[Track]) -> Option<(f64, f64)> {
    finite_range(tracks.iter().flat_map(|t| t.z.iter().copied()))
}

/// Where an obstacle lies relative to the depths of the drawn tracks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObstacleDepth {
    /// Its z range overlaps the tracks' z range: the tracks must go round it.
    AtTrackDepth,
    /// Its top (min z, z down) is deeper than the deepest point of the tracks: they pass over it.
    BelowTrack,
    /// Its bottom is shallower than the shallowest point of the tracks: they pass under it.
    AboveTrack,
    /// The obstacle's or the tracks' depths are not known.
    Unknown,
}

/// How an obstacle labelled `label` lies relative to tracks spanning `tracks` = (z_min, z_max),
/// and its legend text (the label, followed by "below the track" or "above the track" with the
/// tracks' deepest or shallowest z when the tracks do not reach its depth).
#[must_use]
pub fn obstacle_depth(label: &str, tracks: Option<(f64, f64)>) -> (ObstacleDepth, String) {
    let name = if label.is_empty() { "obstacle" } else { label };
    match (label_z_range(label), tracks) {
        (Some((top, _)), Some((_, deepest))) if top > deepest => (
            ObstacleDepth::BelowTrack,
            format!("{name}: below the track (track z ≤ {deepest:.1} m)"),
        ),
        (Some((_, bottom)), Some((shallowest, _))) if bottom < shallowest => (
            ObstacleDepth::AboveTrack,
            format!("{name}: above the track (track z ≥ {shallowest:.1} m)"),
        ),
        (Some(_), Some(_)) => (ObstacleDepth::AtTrackDepth, name.to_string()),
        _ => (ObstacleDepth::Unknown, name.to_string()),
    }
}

/// Plan view (seen from above, north up, east to the right) of the pool, the obstacles and tracks.
/// The image height follows from `width` and the pool's aspect ratio. Obstacles at the depth of
/// the tracks are filled dark; those entirely below (or above) every drawn track are drawn light
/// with a dashed outline, marked "below the track" ("above the track") on the map and in the
/// legend.
pub fn plan_view(
    path: &Path,
    title: &str,
    scene: &PlanScene,
    tracks: &[Track],
    width: u32,
) -> Result<()> {
    register_font();
    let e = err(path);
    let (x0, x1, y0, y1) = scene.pool;
    // 1 m around the pool, and room for the legend at the north end.
    let margin = 1.0;
    let (h0, h1, v0, v1) = (
        y0 - margin,
        y1 + margin,
        x0 - margin,
        x1 + margin + 0.2 * (x1 - x0),
    );
    let plot_w = width.saturating_sub(110).max(100) as f64;
    let height = ((plot_w * (v1 - v0) / (h1 - h0)) as u32 + 120).clamp(200, 3000);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(&e)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT, 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(h0..h1, v0..v1)
        .map_err(&e)?;
    chart
        .configure_mesh()
        .x_desc("y, east (m)")
        .y_desc("x, north (m)")
        .label_style((FONT, 15))
        .axis_desc_style((FONT, 17))
        .light_line_style(RGBColor(240, 240, 240))
        .draw()
        .map_err(&e)?;
    let outline = vec![(y0, x0), (y1, x0), (y1, x1), (y0, x1), (y0, x0)];
    chart
        .draw_series(std::iter::once(PathElement::new(
            outline,
            BLACK.stroke_width(3),
        )))
        .map_err(&e)?
        .label("pool wall")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(3)));
    // Obstacles as (outline in plot coordinates, label, text anchor), boxes first.
    type Shape<'a> = (Vec<(f64, f64)>, &'a str, (f64, f64));
    let mut shapes: Vec<Shape> = Vec::new();
    for (bx0, bx1, by0, by1, label) in &scene.boxes {
        let pts = vec![(*by0, *bx0), (*by1, *bx0), (*by1, *bx1), (*by0, *bx1)];
        shapes.push((pts, label, ((by0 + by1) / 2.0, (bx0 + bx1) / 2.0)));
    }
    for (cx, cy, r, label) in &scene.cylinders {
        let pts: Vec<(f64, f64)> = (0..48)
            .map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                (cy + r * a.sin(), cx + r * a.cos())
            })
            .collect();
        shapes.push((pts, label, (*cy, cx - r - 0.6)));
    }
    let depths = track_depths(tracks);
    let dark = RGBColor(110, 110, 110);
    let mut legends: Vec<String> = Vec::new();
    for (pts, label, anchor) in &shapes {
        let (kind, legend) = obstacle_depth(label, depths);
        let passed = matches!(kind, ObstacleDepth::BelowTrack | ObstacleDepth::AboveTrack);
        let fill = if passed {
            dark.mix(0.15).filled()
        } else {
            dark.mix(0.55).filled()
        };
        let s = chart
            .draw_series(std::iter::once(Polygon::new(pts.clone(), fill)))
            .map_err(&e)?;
        // One legend entry per distinct text (e.g. two identical pillars share one).
        if !legends.contains(&legend) {
            // The swatch of an obstacle the tracks pass is outlined like the obstacle.
            let edge = if passed { dark.stroke_width(1) } else { fill };
            s.label(legend.clone()).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + Rectangle::new([(0, -6), (20, 6)], fill)
                    + Rectangle::new([(0, -6), (20, 6)], edge)
            });
            legends.push(legend);
        }
        if passed {
            let mut ring = pts.clone();
            ring.push(pts[0]);
            chart
                .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                    ring,
                    6,
                    4,
                    dark.stroke_width(2),
                )))
                .map_err(&e)?;
            let text = if kind == ObstacleDepth::BelowTrack {
                "below the track"
            } else {
                "above the track"
            };
            let style = TextStyle::from((FONT, 14).into_font()).color(&BLACK).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ),
            );
            chart
                .draw_series(std::iter::once(Text::new(text, *anchor, style)))
                .map_err(&e)?;
        }
    }
    if !scene.loop_path.is_empty() {
        let mut pts: Vec<(f64, f64)> = scene.loop_path.iter().map(|(x, y)| (*y, *x)).collect();
        pts.push(pts[0]);
        let c = RED.mix(0.45);
        chart
            .draw_series(std::iter::once(plotters::element::DashedPathElement::new(
                pts,
                5,
                5,
                c.stroke_width(1),
            )))
            .map_err(&e)?
            .label(LOOP_LABEL)
            .legend(move |(x, y)| {
                plotters::element::DashedPathElement::new(
                    vec![(x, y), (x + 20, y)],
                    5,
                    5,
                    c.stroke_width(1),
                )
            });
    }
    // The first track (the vehicle) is drawn last and widest: it follows the target closely,
    // and drawn first it was hidden under the target's.
    for (k, t) in tracks.iter().enumerate().rev() {
        let pts: Vec<(f64, f64)> = t.y.iter().zip(&t.x).map(|(y, x)| (*y, *x)).collect();
        let color = t.color;
        let width = if k == 0 { 3 } else { 2 };
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(width)))
            .map_err(&e)?
            .label(t.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
            });
        if let (Some(first), Some(last)) = (pts.first(), pts.last()) {
            chart
                .draw_series(std::iter::once(Circle::new(*first, 5, color.filled())))
                .map_err(&e)?;
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    *last,
                    8,
                    color.filled(),
                )))
                .map_err(&e)?;
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .label_font((FONT, 15))
        .draw()
        .map_err(&e)?;
    root.present().map_err(&e)?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn crc32(data: &[u8]) -> u32 {
        let mut crc = 0xffff_ffffu32;
        for b in data {
            crc ^= u32::from(*b);
            for _ in 0..8 {
                crc = if crc & 1 != 0 {
                    (crc >> 1) ^ 0xedb8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }

    /// Checks that `bytes` is a well-formed PNG (signature, IHDR first, every chunk's CRC, image
    /// data present, IEND last) and returns its width and height.
    pub(crate) fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
        let mut at = 8;
        let mut kinds = Vec::new();
        while at + 12 <= bytes.len() {
            let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
            let body = &bytes[at + 4..at + 8 + len];
            let crc = u32::from_be_bytes(bytes[at + 8 + len..at + 12 + len].try_into().unwrap());
            assert_eq!(
                crc32(body),
                crc,
                "CRC of chunk {:?}",
                String::from_utf8_lossy(&body[..4])
            );
            kinds.push(body[..4].to_vec());
            at += 12 + len;
        }
        assert_eq!(at, bytes.len(), "no trailing bytes");
        assert_eq!(kinds.first().map(Vec::as_slice), Some(&b"IHDR"[..]));
        assert_eq!(kinds.last().map(Vec::as_slice), Some(&b"IEND"[..]));
        assert!(kinds.iter().any(|k| k == b"IDAT"), "image data");
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        (w, h)
    }

    #[test]
    fn a_panel_figure_from_synthetic_data_is_a_png_of_the_requested_size() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fig.png");
        let x: Vec<f64> = (0..200).map(|i| i as f64 * 0.5).collect();
        let y: Vec<f64> = x.iter().map(|t| -3.0 * (-t / 30.0).exp()).collect();
        let mut y2 = y.iter().map(|v| v * 1.5).collect::<Vec<_>>();
        y2[50] = f64::NAN; // a gap is skipped, not drawn to infinity
        let mut p = Panel::new("OA horizontal", "iteration (×1000)", "average reward");
        p.curves
            .push(Curve::new("hybrid", BLUE, x.clone(), y.clone()).with_band(vec![0.2; 200]));
        p.curves
            .push(Curve::new("competitive", ORANGE, x.clone(), y2));
        let mut q = Panel::new("depth", "time (s)", "z (m)");
        q.y_down = true;
        q.curves.push(
            Curve::new(
                "vehicle",
                BLUE,
                x.clone(),
                x.iter().map(|t| 2.0 + t / 50.0).collect(),
            )
            .with_markers(),
        );
        let all = [p, q];
        panels(&path, "Synthetic", &all, 2, 1, (800, 700)).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(png_size(&bytes), (800, 700));
        // The same drawing into memory is a plot, not a blank page: text from the embedded font,
        // axes and both colours are there.
        let mut buf = vec![0u8; 800 * 700 * 3];
        let root = BitMapBackend::with_buffer(&mut buf, (800, 700)).into_drawing_area();
        render_panels(root, &path, "Synthetic", &all, 2, 1).unwrap();
        let px: Vec<[u8; 3]> = buf.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let ink = px.iter().filter(|p| **p != [255, 255, 255]).count();
        assert!(ink > 10_000, "only {ink} non-white pixels");
        assert!(
            px.contains(&[BLUE.0, BLUE.1, BLUE.2]) && px.contains(&[ORANGE.0, ORANGE.1, ORANGE.2])
        );
        // The title row (top 30 px) holds anti-aliased glyphs: grey levels between black and white.
        let title_ink = px[..800 * 30]
            .iter()
            .filter(|p| p[0] == p[1] && p[1] == p[2] && p[0] > 0 && p[0] < 255)
            .count();
        assert!(title_ink > 50, "title text drawn: {title_ink} grey pixels");
    }

    #[test]
    fn heat_map_and_plan_view_render() {
        let dir = tempfile::tempdir().unwrap();
        let g = Grid {
            h_label: "Y (m)".into(),
            v_label: "X (m)".into(),
            h_range: (-5.0, 5.0),
            v_range: (-6.0, 6.0),
            h_bins: 11,
            v_bins: 13,
            values: (0..143)
                .map(|i| {
                    if i % 7 == 0 {
                        None
                    } else {
                        Some(-(i as f64) / 50.0)
                    }
                })
                .collect(),
            value_label: "max Q".into(),
            title: "grid".into(),
        };
        let path = dir.path().join("heat.png");
        heat_maps(&path, "Heat", &[g.clone(), g], (1000, 520)).unwrap();
        assert_eq!(png_size(&std::fs::read(&path).unwrap()), (1000, 520));
        let scene = PlanScene {
            pool: (0.0, 30.0, 0.0, 20.0),
            boxes: vec![
                (10.0, 12.0, 4.0, 7.0, "block".into()),
                (22.0, 25.0, 4.0, 7.0, "box, z 6.0 to 8.0 m".into()),
            ],
            cylinders: vec![(20.0, 14.0, 0.5, "pillar, z 0.0 to 8.0 m".into())],
            loop_path: vec![(5.0, 5.0), (25.0, 5.0), (25.0, 15.0), (5.0, 15.0)],
        };
        let t: Vec<f64> = (0..100).map(|i| i as f64 / 10.0).collect();
        let track = Track {
            label: "vehicle".into(),
            color: BLUE,
            x: t.iter().map(|a| 15.0 + 5.0 * a.cos()).collect(),
            y: t.iter().map(|a| 10.0 + 5.0 * a.sin()).collect(),
            z: t.iter().map(|a| 3.5 + 1.5 * a.sin()).collect(),
        };
        let path = dir.path().join("plan.png");
        plan_view(&path, "Plan", &scene, &[track], 700).unwrap();
        let (w, h) = png_size(&std::fs::read(&path).unwrap());
        assert_eq!(w, 700);
        assert!(
            h > w,
            "a 30 m (north) × 20 m (east) pool is drawn taller than wide: {w}×{h}"
        );
    }

    fn panel_with(y: Vec<f64>, band: Option<Vec<f64>>) -> Panel {
        let x: Vec<f64> = (0..y.len()).map(|i| i as f64).collect();
        let mut p = Panel::new("t", "x", "y");
        let mut c = Curve::new("curve", BLUE, x, y);
        c.band = band;
        p.curves.push(c);
        p
    }

    #[test]
    fn a_reward_axis_ends_exactly_at_0_with_the_legend_below_the_data() {
        // Rewards rising from -4 towards -0.5; the band would reach above 0.
        let y: Vec<f64> = (0..50).map(|i| -4.0 + 3.5 * i as f64 / 49.0).collect();
        let mut p = panel_with(y, Some(vec![0.8; 50]));
        p.y_max = Some(0.0);
        let l = layout(&p);
        assert_eq!(l.y.1, 0.0, "the upper end is exactly 0");
        assert!(
            l.y.0 < -4.8,
            "the lower end below the data and its band: {:?}",
            l.y
        );
        assert!(matches!(
            l.legend,
            Some(Corner::LowerRight | Corner::LowerLeft)
        ));
        // All rewards 0 (nothing learned yet): the axis still ends at 0, below it.
        let mut p = panel_with(vec![0.0; 5], None);
        p.y_max = Some(0.0);
        let l = layout(&p);
        assert_eq!(l.y.1, 0.0);
        assert!(l.y.0 < 0.0);
    }

    #[test]
    fn a_share_axis_spans_exactly_0_to_100_and_a_count_axis_starts_at_0() {
        // A share high everywhere: the legend room is not added above 100 %, and the legend goes
        // into a lower corner, away from the data.
        let mut p = panel_with(vec![80.0, 90.0, 95.0, 92.0, 97.0], None);
        p.y_range = Some((0.0, 100.0));
        let l = layout(&p);
        assert_eq!(l.y, (0.0, 100.0));
        assert!(matches!(
            l.legend,
            Some(Corner::LowerRight | Corner::LowerLeft)
        ));
        // Collisions with a ± sd band reaching below 0: the axis starts at 0, the legend room
        // goes on top.
        let mut p = panel_with(vec![3.0, 1.0, 0.5, 0.0], Some(vec![2.0, 1.5, 1.0, 0.5]));
        p.y_min = Some(0.0);
        let l = layout(&p);
        assert_eq!(l.y.0, 0.0);
        assert!(l.y.1 > 5.0);
        assert_eq!(l.legend, Some(Corner::UpperRight));
        // No anchor: padded on both sides as before (and a depth axis keeps its legend at the
        // deep end).
        let mut p = panel_with(vec![2.0, 5.0], None);
        p.y_down = true;
        let l = layout(&p);
        assert!(l.y.0 < 2.0 && l.y.0 > 1.0 && l.y.1 > 5.5);
        // The deep end is drawn at the bottom; the curve ends deep on the right, so the legend
        // goes to the lower left.
        assert_eq!(l.legend, Some(Corner::LowerLeft));
    }

    #[test]
    fn obstacles_below_the_tracks_are_told_apart() {
        assert_eq!(label_z_range("box, z 6.0 to 8.0 m"), Some((6.0, 8.0)));
        assert_eq!(label_z_range("pillar, z 0.0 to 8.0 m"), Some((0.0, 8.0)));
        assert_eq!(label_z_range("block"), None);
        let t = |z: Vec<f64>| Track {
            label: "vehicle".into(),
            color: BLUE,
            x: vec![0.0; z.len()],
            y: vec![0.0; z.len()],
            z,
        };
        let tracks = [t(vec![2.0, 4.0, 5.0]), t(vec![3.0, f64::NAN])];
        let depths = track_depths(&tracks);
        assert_eq!(depths, Some((2.0, 5.0)));
        // The box on the bottom (z 6 to 8 m) lies below a track at 2 to 5 m depth.
        let (kind, legend) = obstacle_depth("box, z 6.0 to 8.0 m", depths);
        assert_eq!(kind, ObstacleDepth::BelowTrack);
        assert!(legend.contains("below the track"), "{legend}");
        assert!(legend.starts_with("box, z 6.0 to 8.0 m"), "{legend}");
        assert!(
            legend.contains("5.0 m"),
            "names the deepest track point: {legend}"
        );
        // A pillar from the surface to the bottom is at the track's depth.
        let (kind, legend) = obstacle_depth("pillar, z 0.0 to 8.0 m", depths);
        assert_eq!(kind, ObstacleDepth::AtTrackDepth);
        assert_eq!(legend, "pillar, z 0.0 to 8.0 m");
        // A box whose top (4.5 m) is above the deepest point (5 m) is not passed over.
        let (kind, _) = obstacle_depth("box, z 4.5 to 8.0 m", depths);
        assert_eq!(kind, ObstacleDepth::AtTrackDepth);
        let (kind, legend) = obstacle_depth("raft, z 0.0 to 1.0 m", depths);
        assert_eq!(kind, ObstacleDepth::AboveTrack);
        assert!(legend.contains("above the track"));
        // Without depths (of the obstacle or of the tracks) nothing is claimed.
        assert_eq!(obstacle_depth("block", depths).0, ObstacleDepth::Unknown);
        assert_eq!(
            obstacle_depth("box, z 6.0 to 8.0 m", track_depths(&[t(Vec::new())])).0,
            ObstacleDepth::Unknown
        );
    }

    #[test]
    fn a_curve_without_values_and_a_gap_at_the_start_render() {
        let mut p = Panel::new("rewards", "iteration", "reward");
        p.y_max = Some(0.0);
        let x: Vec<f64> = (0..20).map(f64::from).collect();
        let y: Vec<f64> = (0..20)
            .map(|i| if i < 8 { f64::NAN } else { -1.0 })
            .collect();
        p.curves.push(Curve::new("late", BLUE, x.clone(), y));
        p.curves
            .push(Curve::new("never active", ORANGE, x, vec![f64::NAN; 20]));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gap.png");
        panels(&path, "Gap", &[p], 1, 1, (600, 400)).unwrap();
        assert_eq!(png_size(&std::fs::read(&path).unwrap()), (600, 400));
    }

    #[test]
    fn the_last_x_tick_label_fits_in_the_right_margin() {
        // depth_time.png: time 99,400 to 100,000 s, ticks without decimals
        let d = tick_decimals(600.0);
        assert_eq!(format_tick(100_000.0, d), "100000");
        // half of six digits at 0.6 em of 15 px is 27 px: more than the old 12
        assert!(right_margin(100_000.0, d) >= 27 + 8);
        assert_eq!(right_margin(1.0, 0), 13);
        assert!(right_margin(100.0, 1) > right_margin(100.0, 0));
    }

    #[test]
    fn tick_labels_follow_the_axis_span() {
        assert_eq!(tick_decimals(30.0), 0);
        assert_eq!(tick_decimals(1.2), 1);
        assert_eq!(tick_decimals(0.35), 2);
        assert_eq!(format_tick(-0.0001, 2), "0");
        assert_eq!(format_tick(-0.25, 2), "-0.25");
        assert_eq!(format_tick(25000.0, 0), "25000");
    }

    #[test]
    fn viridis_ends_and_clamps() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(2.0), viridis(1.0));
        assert_eq!(viridis(f64::NAN), viridis(0.0));
    }
}
