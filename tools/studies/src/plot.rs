//! Thesis-style figures of co-simulation runs: stacked panels sharing the time axis, one
//! line per run, a legend naming the runs, axis labels with units and a title, written
//! as PNG and SVG.
//!
//! Text goes through plotters' `ab_glyph` backend with DejaVu Sans embedded in the binary
//! (from the `dejavu` crate), so no system font, fontconfig or freetype is needed.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use anyhow::{Context, Result, anyhow, bail};
use plotters::coord::Shift;
use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};
use twr_common::output::AtomicPath;

/// One run's time series (all the same length as `time`).
#[derive(Debug, Clone)]
pub struct RunSeries<'a> {
    /// Name of the run, shown in the legend.
    pub label: &'a str,
    /// Sample times \[s\], non-decreasing.
    pub time: &'a [f64],
    /// `(signal name, values)`; each `values` has `time.len()` entries.
    pub signals: Vec<(&'a str, &'a [f64])>,
}

impl<'a> RunSeries<'a> {
    /// The values of `signal`, if this run recorded it.
    pub fn signal(&self, signal: &str) -> Option<&'a [f64]> {
        self.signals
            .iter()
            .find(|(name, _)| *name == signal)
            .map(|(_, v)| *v)
    }
}

/// One panel: which signal, its axis label (with the unit drawn), and the factor from the
/// signal's SI unit to it, e.g. ("plant.theta", "pitch θ \[deg\]", 180/π).
#[derive(Debug, Clone, Copy)]
pub struct Panel<'a> {
    /// Signal name looked up in every run's `signals`.
    pub signal: &'a str,
    /// Y-axis label, with unit.
    pub label: &'a str,
    /// Drawn value = signal value × scale (1 for the signal's own unit).
    pub scale: f64,
}

/// [`Panel::scale`] from rad (rad/s) to deg (deg/s).
pub const DEGREES: f64 = 180.0 / std::f64::consts::PI;

/// Figure width \[px\].
pub const WIDTH: u32 = 1200;
/// Height of one panel \[px\] (the bottom one is taller by the time axis labels).
pub const PANEL_HEIGHT: u32 = 300;
/// Most points drawn per line; longer runs are reduced to per-bucket min/max.
pub const MAX_POINTS_PER_LINE: usize = 4000;

const FONT: &str = "sans-serif";
const TITLE_HEIGHT: u32 = 44;
const LEGEND_ROW_HEIGHT: u32 = 26;
const LEGEND_PAD: u32 = 6;
const Y_LABEL_AREA: u32 = 100;
const X_TICK_AREA: u32 = 10;
const X_LABEL_AREA: u32 = 58;
const MARGIN_RIGHT: u32 = 28;
const MARGIN_LEFT: u32 = 10;
const TITLE_FONT: f64 = 24.0;
const DESC_FONT: f64 = 19.0;
const TICK_FONT: f64 = 15.0;
const LEGEND_FONT: f64 = 17.0;
const LEGEND_SAMPLE: i32 = 30;
const LEGEND_GAP: i32 = 7;
const LEGEND_SPACING: i32 = 28;
const LINE_WIDTH: u32 = 2;
const X_TICKS: usize = 12;
const Y_TICKS: usize = 7;

/// matplotlib's "tab10" cycle, the colours a control thesis reader expects.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x1f, 0x77, 0xb4),
    RGBColor(0xff, 0x7f, 0x0e),
    RGBColor(0x2c, 0xa0, 0x2c),
    RGBColor(0xd6, 0x27, 0x28),
    RGBColor(0x94, 0x67, 0xbd),
    RGBColor(0x8c, 0x56, 0x4b),
    RGBColor(0xe3, 0x77, 0xc2),
    RGBColor(0x7f, 0x7f, 0x7f),
    RGBColor(0xbc, 0xbd, 0x22),
    RGBColor(0x17, 0xbe, 0xcf),
];

/// Dash pattern per run, (dash, gap) [px] or solid: beside the colour, so that runs whose
/// curves coincide (baseline and gain-scheduled on flat ground) stay distinguishable and
/// the figure reads in grey scale. A length of 4 against the palette's 10 makes the
/// (colour, dash) pairs of 20 runs distinct.
const DASHES: [Option<(u32, u32)>; 4] = [None, Some((14, 7)), Some((4, 5)), Some((22, 6))];

/// Writes `<stem>.png` (1200 px wide, ~300 px per panel) and `<stem>.svg` with one panel per
/// entry of `panels`, every run drawn in every panel (skipping a run that lacks the signal).
/// Returns the two paths.
///
/// Non-finite samples are left out (the line breaks there); a constant signal gets a y-range
/// of some height; lines longer than [`MAX_POINTS_PER_LINE`] are reduced to the min and max
/// of each bucket so peaks stay visible. Errors when there is no run or no panel, a run has
/// no samples or a signal of the wrong length, or no run records a panel's signal.
pub fn plot_runs(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    runs: &[RunSeries],
) -> Result<(PathBuf, PathBuf)> {
    plot_runs_against(stem, title, "time t [s]", panels, runs)
}

/// [`plot_runs`] with another abscissa: each run's `time` holds its values (a position
/// on the bump, say), `x_label` names them.
pub fn plot_runs_against(
    stem: &Path,
    title: &str,
    x_label: &str,
    panels: &[Panel],
    runs: &[RunSeries],
) -> Result<(PathBuf, PathBuf)> {
    let mut figure = Figure::prepare(title, panels, runs)?;
    figure.x_label = x_label;
    register_embedded_font()?;
    let layout = Layout::new(&figure)?;

    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let png = with_extension(stem, "png");
    let svg = with_extension(stem, "svg");
    let size = (WIDTH, layout.height);

    // Drawn to temporary files beside the figures, moved into place when complete.
    let (png_out, svg_out) = (AtomicPath::new(&png), AtomicPath::new(&svg));
    let root = BitMapBackend::new(png_out.temp(), size).into_drawing_area();
    draw(&root, &figure, &layout, false)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", png.display()))?;
    drop(root);

    let root = SVGBackend::new(svg_out.temp(), size).into_drawing_area();
    draw(&root, &figure, &layout, true)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", svg.display()))?;
    drop(root);
    png_out.commit()?;
    svg_out.commit()?;
    Ok((png, svg))
}

/// `<stem>.<ext>` without replacing a dot already in the stem's file name.
fn with_extension(stem: &Path, ext: &str) -> PathBuf {
    let mut s = stem.as_os_str().to_os_string();
    s.push(".");
    s.push(ext);
    s.into()
}

/// Registers DejaVu Sans as plotters' `sans-serif` once per process.
pub(crate) fn register_embedded_font() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    if ok {
        Ok(())
    } else {
        bail!("the embedded DejaVu Sans font could not be parsed")
    }
}

/// Everything to draw, checked and reduced once for both backends.
struct Figure<'a> {
    title: &'a str,
    x_label: &'a str,
    run_labels: Vec<&'a str>,
    time: Range<f64>,
    panels: Vec<PanelData<'a>>,
}

struct PanelData<'a> {
    label: &'a str,
    y: Range<f64>,
    lines: Vec<Line>,
}

/// One run's line in one panel.
struct Line {
    /// Index into the runs (colour, legend entry).
    run: usize,
    /// Runs of finite samples, each already reduced for drawing.
    segments: Vec<Vec<(f64, f64)>>,
}

impl<'a> Figure<'a> {
    fn prepare(title: &'a str, panels: &[Panel<'a>], runs: &[RunSeries<'a>]) -> Result<Self> {
        if runs.is_empty() {
            bail!("plot `{title}`: no runs to plot");
        }
        if panels.is_empty() {
            bail!("plot `{title}`: no panels");
        }
        for run in runs {
            if run.time.is_empty() {
                bail!("plot `{title}`: run `{}` has no samples", run.label);
            }
            for (name, values) in &run.signals {
                if values.len() != run.time.len() {
                    bail!(
                        "plot `{title}`: run `{}` signal `{name}` has {} samples, time has {}",
                        run.label,
                        values.len(),
                        run.time.len()
                    );
                }
            }
        }
        let (t_lo, t_hi) = finite_bounds(runs.iter().flat_map(|r| r.time.iter().copied()))
            .ok_or_else(|| anyhow!("plot `{title}`: no run has a finite time value"))?;

        let mut panel_data = Vec::with_capacity(panels.len());
        for panel in panels {
            let mut lines = Vec::new();
            let mut bounds: Option<(f64, f64)> = None;
            for (i, run) in runs.iter().enumerate() {
                let Some(values) = run.signal(panel.signal) else {
                    continue;
                };
                let mut segments = finite_segments(run.time, values);
                if panel.scale != 1.0 {
                    for p in segments.iter_mut().flatten() {
                        p.1 *= panel.scale;
                    }
                }
                let total: usize = segments.iter().map(|s| s.len()).sum();
                let mut reduced = Vec::with_capacity(segments.len());
                for seg in segments {
                    if let Some((lo, hi)) = finite_bounds(seg.iter().map(|p| p.1)) {
                        bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
                    }
                    // Each segment gets its share of the line's point budget.
                    let budget = (MAX_POINTS_PER_LINE * seg.len()).div_ceil(total).max(2);
                    reduced.push(min_max_decimate(&seg, budget));
                }
                lines.push(Line {
                    run: i,
                    segments: reduced,
                });
            }
            if lines.is_empty() {
                bail!("plot `{title}`: no run records signal `{}`", panel.signal);
            }
            let (lo, hi) = bounds.unwrap_or((-1.0, 1.0));
            panel_data.push(PanelData {
                label: panel.label,
                y: padded_range(lo, hi),
                lines,
            });
        }
        Ok(Self {
            title,
            x_label: "time t [s]",
            run_labels: runs.iter().map(|r| r.label).collect(),
            time: padded_range_tight(t_lo, t_hi),
            panels: panel_data,
        })
    }
}

/// Min and max of the finite values, if any.
fn finite_bounds(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Splits `(time, values)` into runs of consecutive samples where both are finite.
fn finite_segments(time: &[f64], values: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut segments = Vec::new();
    let mut current = Vec::new();
    for (&t, &v) in time.iter().zip(values) {
        if t.is_finite() && v.is_finite() {
            current.push((t, v));
        } else if !current.is_empty() {
            segments.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        segments.push(current);
    }
    segments
}

/// Reduces `points` to at most about `max_points` by keeping, per bucket of consecutive
/// samples, the minimum and the maximum (in sample order), plus the first and last point.
fn min_max_decimate(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    let n = points.len();
    if n <= max_points {
        return points.to_vec();
    }
    let buckets = (max_points / 2).max(1);
    let mut out = Vec::with_capacity(2 * buckets + 2);
    out.push(points[0]);
    for b in 0..buckets {
        let (lo, hi) = (b * n / buckets, (b + 1) * n / buckets);
        let bucket = &points[lo..hi];
        let (mut imin, mut imax) = (0, 0);
        for (i, p) in bucket.iter().enumerate() {
            if p.1 < bucket[imin].1 {
                imin = i;
            }
            if p.1 > bucket[imax].1 {
                imax = i;
            }
        }
        let (first, second) = (imin.min(imax) + lo, imin.max(imax) + lo);
        for i in [first, second] {
            if out.last() != Some(&points[i]) {
                out.push(points[i]);
            }
        }
    }
    if out.last() != Some(&points[n - 1]) {
        out.push(points[n - 1]);
    }
    out
}

/// Y-range with a 5 % margin; a (nearly) constant signal gets a band around its value.
fn padded_range(lo: f64, hi: f64) -> Range<f64> {
    let (lo, hi) = widen_if_flat(lo, hi);
    let pad = 0.05 * (hi - lo);
    if pad.is_finite() {
        lo - pad..hi + pad
    } else {
        lo..hi
    }
}

/// Time range without margin (the lines start and end at the axes), widened if flat.
fn padded_range_tight(lo: f64, hi: f64) -> Range<f64> {
    let (lo, hi) = widen_if_flat(lo, hi);
    lo..hi
}

/// Gives a span too small to label (relative 1e-9, or zero) some height.
fn widen_if_flat(lo: f64, hi: f64) -> (f64, f64) {
    let scale = lo.abs().max(hi.abs());
    if hi - lo > 1e-9 * scale && hi > lo {
        return (lo, hi);
    }
    let mid = 0.5 * (lo + hi);
    let half = if mid.abs() > 0.0 {
        0.1 * mid.abs()
    } else {
        1.0
    };
    (mid - half, mid + half)
}

/// Decimals that show plotters' tick step on `range` exactly (`None`: use exponents).
fn tick_decimals(range: &Range<f64>, max_ticks: usize) -> Option<usize> {
    let ticks = RangedCoordf64::from(range.clone()).key_points(max_ticks);
    let step = match ticks.as_slice() {
        [a, b, ..] => (b - a).abs(),
        _ => range.end - range.start,
    };
    let magnitude = range.start.abs().max(range.end.abs());
    if step.is_nan() || step < 1e-4 || magnitude >= 1e6 {
        return None;
    }
    (0..=6).find(|&d| {
        let scaled = step * 10f64.powi(d as i32);
        (scaled - scaled.round()).abs() < 1e-6 * scaled
    })
}

/// A tick label with a fixed number of decimals, never "-0.00".
fn format_tick(v: f64, decimals: Option<usize>) -> String {
    let s = match decimals {
        Some(d) => format!("{v:.d$}"),
        None => format!("{v:.2e}"),
    };
    match s.strip_prefix('-') {
        Some(rest) if rest.bytes().all(|b| matches!(b, b'0' | b'.')) => rest.to_string(),
        _ => s,
    }
}

/// Pixel layout shared by the PNG and the SVG.
struct Layout {
    /// Legend entries per row, as `(run index, label width [px])`.
    legend_rows: Vec<Vec<(usize, i32)>>,
    legend_height: u32,
    height: u32,
}

impl Layout {
    fn new(figure: &Figure) -> Result<Self> {
        let font = (FONT, LEGEND_FONT).into_font();
        let usable = (WIDTH - 2 * MARGIN_RIGHT) as i32;
        let mut rows: Vec<Vec<(usize, i32)>> = vec![Vec::new()];
        let mut row_width = 0;
        for (i, label) in figure.run_labels.iter().enumerate() {
            let (w, _) = font
                .box_size(label)
                .map_err(|e| anyhow!("measuring legend label `{label}`: {e:?}"))?;
            let entry = LEGEND_SAMPLE + LEGEND_GAP + w as i32;
            let row = rows.last_mut().expect("at least one row");
            if !row.is_empty() && row_width + LEGEND_SPACING + entry > usable {
                rows.push(vec![(i, w as i32)]);
                row_width = entry;
            } else {
                row_width += if row.is_empty() { 0 } else { LEGEND_SPACING } + entry;
                rows.last_mut()
                    .expect("at least one row")
                    .push((i, w as i32));
            }
        }
        let legend_height = rows.len() as u32 * LEGEND_ROW_HEIGHT + LEGEND_PAD;
        let n = figure.panels.len() as u32;
        let height = TITLE_HEIGHT + legend_height + n * PANEL_HEIGHT + X_LABEL_AREA - X_TICK_AREA;
        Ok(Self {
            legend_rows: rows,
            legend_height,
            height,
        })
    }
}

/// Draws the figure; `joined` draws each line as one path (right for SVG, whose viewer
/// joins strokes itself), otherwise as separate two-point strokes (for the bitmap).
fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
    layout: &Layout,
    joined: bool,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;

    // Title, legend strip, then the panels; the bottom panel is taller by the time labels.
    let mut breaks = vec![
        TITLE_HEIGHT as i32,
        (TITLE_HEIGHT + layout.legend_height) as i32,
    ];
    for k in 1..figure.panels.len() as u32 {
        breaks.push((TITLE_HEIGHT + layout.legend_height + k * PANEL_HEIGHT) as i32);
    }
    let no_x_breaks: [i32; 0] = [];
    let areas = root.split_by_breakpoints(no_x_breaks, breaks);
    let (title_area, legend_area, panel_areas) = (&areas[0], &areas[1], &areas[2..]);

    title_area.draw(&Text::new(
        figure.title,
        ((WIDTH / 2) as i32, (TITLE_HEIGHT / 2 + 4) as i32),
        (FONT, TITLE_FONT)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center)),
    ))?;
    draw_legend(legend_area, figure, layout)?;

    let grid = RGBColor(0xb0, 0xb0, 0xb0).mix(0.6);
    let blank = |_: &f64| String::new();
    let t_decimals = tick_decimals(&figure.time, X_TICKS);
    let t_fmt = move |v: &f64| format_tick(*v, t_decimals);
    let last = figure.panels.len() - 1;
    for (k, (panel, area)) in figure.panels.iter().zip(panel_areas).enumerate() {
        let is_last = k == last;
        let mut chart = ChartBuilder::on(area)
            .margin_top(10)
            .margin_left(MARGIN_LEFT)
            .margin_right(MARGIN_RIGHT)
            .x_label_area_size(if is_last { X_LABEL_AREA } else { X_TICK_AREA })
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(figure.time.clone(), panel.y.clone())?;

        let y_decimals = tick_decimals(&panel.y, Y_TICKS);
        let y_fmt = move |v: &f64| format_tick(*v, y_decimals);
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.label)
            .axis_desc_style((FONT, DESC_FONT).into_font().color(&BLACK))
            .label_style((FONT, TICK_FONT).into_font().color(&BLACK))
            .bold_line_style(grid)
            .light_line_style(TRANSPARENT)
            .axis_style(BLACK.stroke_width(1))
            .x_labels(X_TICKS)
            .y_labels(Y_TICKS)
            .y_label_formatter(&y_fmt);
        if is_last {
            mesh.x_desc(figure.x_label).x_label_formatter(&t_fmt);
        } else {
            mesh.x_label_formatter(&blank);
        }
        mesh.draw()?;

        // Box around the plot area, as in matplotlib.
        let (x, y) = (&figure.time, &panel.y);
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x.end, y.start), (x.end, y.end), (x.start, y.end)],
            BLACK.stroke_width(1),
        )))?;

        for line in &panel.lines {
            let color = PALETTE[line.run % PALETTE.len()];
            let style = color.stroke_width(LINE_WIDTH);
            let dash = DASHES[line.run % DASHES.len()];
            for seg in &line.segments {
                if seg.len() == 1 {
                    // An isolated sample would be an invisible line: mark it.
                    chart.draw_series(std::iter::once(Circle::new(seg[0], 3, color.filled())))?;
                } else if let Some((on, off)) = dash {
                    // Dashed lines need no join care: every dash is a short stroke.
                    chart.draw_series(std::iter::once(DashedPathElement::new(
                        seg.iter().copied(),
                        on,
                        off,
                        style,
                    )))?;
                } else if joined {
                    chart.draw_series(LineSeries::new(seg.iter().copied(), style))?;
                } else {
                    // plotters' bitmap backend turns a wide polyline into one polygon whose
                    // inner join at a sharp spike reaches far past the data (even into the
                    // next panel): break the line at such turns.
                    let px: Vec<_> = seg.iter().map(|p| chart.backend_coord(p)).collect();
                    chart.draw_series(
                        split_at_sharp_turns(&px)
                            .into_iter()
                            .map(|r| PathElement::new(seg[r].to_vec(), style)),
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Index ranges covering a pixel path, split (sharing the vertex) where it turns by more
/// than 120°, so that no join of a wide stroke has a long inner miter.
fn split_at_sharp_turns(px: &[(i32, i32)]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let (mut start, mut last) = (0, 0);
    let mut incoming: Option<(f64, f64)> = None;
    for i in 1..px.len() {
        if px[i] == px[last] {
            continue;
        }
        let d = (
            f64::from(px[i].0 - px[last].0),
            f64::from(px[i].1 - px[last].1),
        );
        if let Some(a) = incoming {
            let cos = (a.0 * d.0 + a.1 * d.1) / (a.0.hypot(a.1) * d.0.hypot(d.1));
            if cos < -0.5 {
                out.push(start..last + 1);
                start = last;
            }
        }
        incoming = Some(d);
        last = i;
    }
    out.push(start..px.len());
    out
}

/// One centred row per legend row: a line sample in the run's colour, then its label.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &Figure,
    layout: &Layout,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = (FONT, LEGEND_FONT)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (r, row) in layout.legend_rows.iter().enumerate() {
        let width: i32 = row
            .iter()
            .map(|(_, w)| LEGEND_SAMPLE + LEGEND_GAP + w)
            .sum::<i32>()
            + LEGEND_SPACING * (row.len() as i32 - 1);
        let y = (r as u32 * LEGEND_ROW_HEIGHT + LEGEND_ROW_HEIGHT / 2) as i32;
        let mut x = (WIDTH as i32 - width) / 2;
        for &(run, w) in row {
            let color = PALETTE[run % PALETTE.len()];
            let sample = vec![(x, y), (x + LEGEND_SAMPLE, y)];
            match DASHES[run % DASHES.len()] {
                Some((on, off)) => area.draw(&DashedPathElement::new(
                    sample,
                    on.min(11),
                    off.min(5),
                    color.stroke_width(3),
                ))?,
                None => area.draw(&PathElement::new(sample, color.stroke_width(3)))?,
            }
            area.draw(&Text::new(
                figure.run_labels[run],
                (x + LEGEND_SAMPLE + LEGEND_GAP, y),
                font.clone(),
            ))?;
            x += LEGEND_SAMPLE + LEGEND_GAP + w + LEGEND_SPACING;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panel_draws_its_signal_times_its_scale() {
        let time = [0.0, 1.0, 2.0];
        let theta = [0.0, 0.5, -0.25];
        let runs = [RunSeries {
            label: "run",
            time: &time,
            signals: vec![("theta", &theta)],
        }];
        let panel = |scale| Panel {
            signal: "theta",
            label: "pitch",
            scale,
        };
        let fig = Figure::prepare("t", &[panel(1.0), panel(DEGREES)], &runs).unwrap();
        let peak = |k: usize| {
            fig.panels[k].lines[0]
                .segments
                .iter()
                .flatten()
                .fold(f64::MIN, |m, p| m.max(p.1))
        };
        assert_eq!(peak(0), 0.5);
        assert_eq!(peak(1), 0.5 * DEGREES);
        assert!(fig.panels[1].y.end > 0.5 * DEGREES && fig.panels[1].y.start < -0.25 * DEGREES);
    }

    #[test]
    fn decimation_keeps_peaks_and_bounds_the_count() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| (i as f64, if i == 54_321 { 10.0 } else { 0.0 }))
            .collect();
        let out = min_max_decimate(&pts, MAX_POINTS_PER_LINE);
        assert!(out.len() <= MAX_POINTS_PER_LINE + 2, "{}", out.len());
        assert!(out.contains(&(54_321.0, 10.0)));
        assert_eq!(out.first(), pts.first());
        assert_eq!(out.last(), pts.last());
    }

    #[test]
    fn wide_lines_break_at_spikes_only() {
        // Up 100 px and straight back down: split at the apex, sharing it.
        let spike = [(0, 100), (1, 100), (2, 0), (3, 100), (4, 100)];
        assert_eq!(split_at_sharp_turns(&spike), vec![0..3, 2..5]);
        // A right angle and repeated pixels do not split.
        let corner = [(0, 0), (5, 0), (5, 0), (5, 5)];
        assert_eq!(split_at_sharp_turns(&corner), vec![0..4]);
    }

    #[test]
    fn segments_break_at_nan() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY];
        assert_eq!(
            finite_segments(&t, &v),
            vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]
        );
    }

    #[test]
    fn tick_labels_have_uniform_decimals() {
        let d = tick_decimals(&(-0.1..0.16), Y_TICKS);
        assert_eq!(d, Some(2));
        assert_eq!(format_tick(-1e-17, d), "0.00");
        assert_eq!(format_tick(0.1, d), "0.10");
        assert_eq!(tick_decimals(&(0.0..10.0), X_TICKS), Some(0));
        assert_eq!(format_tick(0.0, None), "0.00e0");
    }

    #[test]
    fn flat_ranges_get_height() {
        let r = padded_range(0.0, 0.0);
        assert!(r.start < 0.0 && r.end > 0.0);
        let r = padded_range(5.0, 5.0);
        assert!(r.start < 5.0 && r.end > 5.0);
        let r = padded_range(0.0, 1.0);
        assert!((r.start + 0.05).abs() < 1e-12 && (r.end - 1.05).abs() < 1e-12);
    }
}
