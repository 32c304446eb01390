//! The map of a region CSV: one cell per point, the legend, the LFBC guaranteed set.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;
use twr_control::GuaranteedSet;

use super::axis::{Axis, Var};
use super::criterion::{Kind, Verdict};
use super::csv::{RegionCsv, RegionHeader};
use twr_common::output::AtomicPath;

/// Segments of the zero level of `f` sampled on a grid (`f[j][i]` at `(xs[i], ys[j])`),
/// by marching squares.
fn contour(xs: &[f64], ys: &[f64], f: &[Vec<f64>]) -> Vec<[(f64, f64); 2]> {
    let mut segments = Vec::new();
    for j in 0..ys.len().saturating_sub(1) {
        for i in 0..xs.len().saturating_sub(1) {
            // Corners counter-clockwise, and the edges between them.
            let corners = [
                (xs[i], ys[j], f[j][i]),
                (xs[i + 1], ys[j], f[j][i + 1]),
                (xs[i + 1], ys[j + 1], f[j + 1][i + 1]),
                (xs[i], ys[j + 1], f[j + 1][i]),
            ];
            let mut crossings = [(0.0, 0.0); 4];
            let mut n = 0;
            for e in 0..4 {
                let (a, b) = (corners[e], corners[(e + 1) % 4]);
                if (a.2 < 0.0) != (b.2 < 0.0) {
                    let s = a.2 / (a.2 - b.2);
                    crossings[n] = (a.0 + s * (b.0 - a.0), a.1 + s * (b.1 - a.1));
                    n += 1;
                }
            }
            if n >= 2 {
                segments.push([crossings[0], crossings[1]]);
            }
            if n == 4 {
                segments.push([crossings[2], crossings[3]]);
            }
        }
    }
    segments
}

/// The zero level of `field(x_si, y_si)` over the map, in axis units.
fn outline(header: &RegionHeader, field: impl Fn(f64, f64) -> f64) -> Vec<[(f64, f64); 2]> {
    const N: usize = 300;
    let (x, y) = (&header.x, &header.y);
    let span = |a: &Axis| {
        let half = a.cell() / 2.0;
        let (lo, hi) = (a.min - half, a.max + half);
        (0..N)
            .map(|k| lo + (hi - lo) * k as f64 / (N - 1) as f64)
            .collect::<Vec<f64>>()
    };
    let (xs, ys) = (span(x), span(y));
    let f: Vec<Vec<f64>> = ys
        .iter()
        .map(|&yv| {
            xs.iter()
                .map(|&xv| field(x.si_of(xv), y.si_of(yv)))
                .collect()
        })
        .collect();
    contour(&xs, &ys, &f)
}

/// The LFBC guaranteed set's outline in axis units.
fn guaranteed_outline(header: &RegionHeader, set: &GuaranteedSet) -> Vec<[(f64, f64); 2]> {
    let theta_first = header.x.var == Var::Theta0;
    outline(header, |a, b| {
        let (theta, rate) = if theta_first { (a, b) } else { (b, a) };
        set.field(theta, rate)
    })
}

/// The certified set's slice through the run's start state (integral 0), when both axes
/// are initial states.
fn certified_outline(header: &RegionHeader) -> Vec<[(f64, f64); 2]> {
    let Some(slice) = &header.certificate else {
        return Vec::new();
    };
    let slot = |v: Var| match v {
        Var::XDot0 => Some(0),
        Var::Theta0 => Some(1),
        Var::ThetaDot0 => Some(2),
        _ => None,
    };
    let (Some(i), Some(j)) = (slot(header.x.var), slot(header.y.var)) else {
        return Vec::new();
    };
    let c = &slice.certificate;
    outline(header, |a, b| {
        let mut s = slice.start;
        s[i] = a;
        s[j] = b;
        let x = if c.dim == 4 {
            vec![0.0, s[0], s[1], s[2]]
        } else {
            s.to_vec()
        };
        c.value(&x) - c.level
    })
}

/// Draws the map: one cell per point, the legend, the LFBC guaranteed set and the
/// certified set if any.
fn draw_map<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    csv: &RegionCsv,
    outline: &[[(f64, f64); 2]],
    certified: &[[(f64, f64); 2]],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let h = &csv.header;
    root.fill(&WHITE)?;
    let (map, legend) = root.split_horizontally(root.dim_in_pixel().0 as i32 - 260);
    let (cx, cy) = (h.x.cell(), h.y.cell());
    let xr = (h.x.min - cx / 2.0)..(h.x.max + cx / 2.0);
    let yr = (h.y.min - cy / 2.0)..(h.y.max + cy / 2.0);
    // What the axes sweep, not only the run's name: a run named for a 10° incline whose
    // slope is an axis is not a map at 10°.
    let swept_slope = [h.x.var, h.y.var].contains(&Var::Slope);
    let title = format!(
        "{}: {} × {} (run {}{})",
        h.controller,
        h.x.var.name(),
        h.y.var.name(),
        h.run,
        if swept_slope { ", slope swept" } else { "" }
    );
    let mut chart = ChartBuilder::on(&map)
        .caption(title, ("sans-serif", 24))
        .margin(12)
        .x_label_area_size(56)
        .y_label_area_size(80)
        .build_cartesian_2d(xr, yr)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(h.x.label())
        .y_desc(h.y.label())
        .axis_desc_style(("sans-serif", 19))
        .label_style(("sans-serif", 15))
        .draw()?;
    for p in &csv.points {
        let (x0, y0) = (p.x - cx / 2.0, p.y - cy / 2.0);
        let (x1, y1) = (p.x + cx / 2.0, p.y + cy / 2.0);
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, y0), (x1, y1)],
            p.verdict.color().filled(),
        )))?;
        if p.verdict == Verdict::Infeasible {
            // Hatched: one diagonal per cell.
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x0, y0), (x1, y1)],
                RGBColor(170, 170, 170),
            )))?;
        }
    }
    let lfbc = BLUE.stroke_width(3);
    for s in outline {
        chart.draw_series(std::iter::once(PathElement::new(s.to_vec(), lfbc)))?;
    }
    let proven = RGBColor(255, 215, 0).stroke_width(3);
    for s in certified {
        chart.draw_series(std::iter::once(PathElement::new(s.to_vec(), proven)))?;
    }

    // Legend panel.
    let font = ("sans-serif", 17).into_font();
    let mut row = 70;
    for v in Verdict::ALL {
        let n = csv.points.iter().filter(|p| p.verdict == v).count();
        legend.draw(&Rectangle::new(
            [(10, row - 9), (34, row + 9)],
            v.color().filled(),
        ))?;
        legend.draw(&Rectangle::new([(10, row - 9), (34, row + 9)], BLACK))?;
        legend.draw(&Text::new(
            format!("{} ({n})", v.as_str()),
            (44, row - 9),
            font.clone(),
        ))?;
        row += 30;
    }
    if !outline.is_empty() {
        legend.draw(&PathElement::new(vec![(10, row), (34, row)], lfbc))?;
        legend.draw(&Text::new(
            "LFBC V1 set (limits)",
            (44, row - 9),
            font.clone(),
        ))?;
        row += 30;
    }
    if !certified.is_empty() {
        legend.draw(&PathElement::new(vec![(10, row), (34, row)], proven))?;
        let how = match h.certificate.as_ref().map(|c| c.certificate.method) {
            Some(twr_control::Method::Proven { .. }) => "certified set (proven)",
            _ => "certified set (sampled estimate)",
        };
        legend.draw(&Text::new(how, (44, row - 9), font.clone()))?;
        row += 30;
    }
    let small = ("sans-serif", 13).into_font();
    let c = &h.criterion;
    let mut lines = vec![format!("criterion {}:", c.kind.as_str())];
    if c.kind == Kind::Certified {
        lines.push(format!("entered the certified set within {} s", c.horizon));
    } else {
        lines.push(format!(
            "|θ−θe| < {:.3}°, |θ̇| < {} rad/s",
            c.tol_theta.to_degrees(),
            c.tol_rate
        ));
        if c.kind == Kind::Full {
            lines.push(format!("|ẋ − v_ref| < {} m/s", c.tol_speed));
        }
        lines.push(if c.hold > 0.0 {
            format!("held {} s within {} s", c.hold, c.horizon)
        } else {
            format!("at the end of {} s", c.horizon)
        });
        if c.certified_stop {
            lines.push("or entered the certified set".to_owned());
        }
    }
    lines.push("never fell, lifted or slipped".to_owned());
    for line in lines {
        legend.draw(&Text::new(line, (10, row), small.clone()))?;
        row += 18;
    }
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg` of the map.
pub fn plot_map(stem: &Path, csv: &RegionCsv) -> Result<(PathBuf, PathBuf)> {
    crate::plot::register_embedded_font()?;
    let outline = csv
        .header
        .guaranteed_set_controller()
        .map(|(lfbc, setup)| {
            guaranteed_outline(
                &csv.header,
                &lfbc
                    .guaranteed_set_with_limits(setup.x_dot, setup.v_ref, setup.mu)
                    .0,
            )
        })
        .unwrap_or_default();
    let certified = certified_outline(&csv.header);
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    if let Some(dir) = stem.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    let size = (1160, 860);
    // Drawn to temporary files beside the figures, moved into place when complete.
    let (png_out, svg_out) = (AtomicPath::new(&png), AtomicPath::new(&svg));
    let root = BitMapBackend::new(png_out.temp(), size).into_drawing_area();
    draw_map(&root, csv, &outline, &certified)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", png.display()))?;
    drop(root);
    let root = SVGBackend::new(svg_out.temp(), size).into_drawing_area();
    draw_map(&root, csv, &outline, &certified)
        .and_then(|()| root.present())
        .map_err(|e| anyhow!("drawing {}: {e}", svg.display()))?;
    drop(root);
    png_out.commit()?;
    svg_out.commit()?;
    Ok((png, svg))
}
