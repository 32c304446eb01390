//! A user terrain given as points, smoothed into a C^∞ profile.

use super::profile::{Extent, Profile, Terrain, resolvable};
use crate::ParamError;
use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Beyond this many smoothing widths a knot's Gaussian is below 1e-17 of its peak.
const CUTOFF: f64 = 9.0;

/// The most points a table may have: enough for any surveyed path, and its validation
/// (about 150 evaluations per point) stays well under a second.
const MAX_POINTS: usize = 100_000;

/// A terrain through user points (x_i, z_i), built as the polyline through the points
/// (held flat before the first and after the last) convolved with a Gaussian of standard
/// deviation `w` (the smoothing width).
///
/// Why this construction: it is C^∞ (so f''' exists and is continuous, as σ' needs), it
/// never overshoots between points (no spline ringing), and it has a closed form: each
/// slope change Δ_i at knot x_i contributes Δ_i R(x − x_i) with
/// R(u) = u Φ(u/w) + w φ(u/w), R' = Φ, R'' = φ/w, R''' = −u φ/w³
/// (φ, Φ the standard normal density and distribution). It follows the polyline to within
/// 0.4 w |Δ_i| near knot i (exactly far from knots), so pick `w` small against the point
/// spacing but large enough that the hollows stay wider than the wheel: the tightest
/// hollow radius is about w √(2π) / Δ_i.
///
/// Evaluation is O(log n) plus the knots within 9 w of x (prefix sums carry the rest).
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Knot positions x_i, strictly increasing.
    knots: Vec<f64>,
    /// Slope changes Δ_i at each knot (they sum to zero).
    kinks: Vec<f64>,
    /// prefix_kink[k] = Σ_{i<k} Δ_i.
    prefix_kink: Vec<f64>,
    /// prefix_moment[k] = Σ_{i<k} Δ_i x_i.
    prefix_moment: Vec<f64>,
    z0: f64,
    width: f64,
}

impl Table {
    /// A terrain through `points` (x \[m\], z \[m\]), x strictly increasing, at least two
    /// points, smoothed with width `smoothing` \[m\] > 0.
    pub fn new(points: &[(f64, f64)], smoothing: f64) -> Result<Self, ParamError> {
        if points.len() < 2 {
            return Err(ParamError {
                name: "table_points",
                value: points.len() as f64,
                requirement: "at least 2 points",
            });
        }
        if points.len() > MAX_POINTS {
            return Err(ParamError {
                name: "table_points",
                value: points.len() as f64,
                requirement: "at most 100000 points",
            });
        }
        for (i, &(x, z)) in points.iter().enumerate() {
            if !(x.is_finite() && z.is_finite()) {
                return Err(ParamError {
                    name: "table_points",
                    value: if x.is_finite() { z } else { x },
                    requirement: "finite coordinates",
                });
            }
            if i > 0 && x <= points[i - 1].0 {
                return Err(ParamError {
                    name: "table_points",
                    value: x,
                    requirement: "strictly increasing x",
                });
            }
        }
        let farthest = points.iter().fold(0.0f64, |m, p| m.max(p.0.abs()));
        if !resolvable(smoothing, farthest) {
            return Err(ParamError {
                name: "table_smoothing",
                value: smoothing,
                requirement: "finite, >= 1e-6 m and >= 1e-9 max |x_i|",
            });
        }
        let slope = |i: usize| {
            let (x0, z0) = points[i];
            let (x1, z1) = points[i + 1];
            (z1 - z0) / (x1 - x0)
        };
        let n = points.len();
        let kinks: Vec<f64> = (0..n)
            .map(|i| {
                let after = if i + 1 < n { slope(i) } else { 0.0 };
                let before = if i > 0 { slope(i - 1) } else { 0.0 };
                after - before
            })
            .collect();
        let knots: Vec<f64> = points.iter().map(|p| p.0).collect();
        let mut prefix_kink = Vec::with_capacity(n + 1);
        let mut prefix_moment = Vec::with_capacity(n + 1);
        let (mut sk, mut sm) = (0.0, 0.0);
        prefix_kink.push(sk);
        prefix_moment.push(sm);
        for (&d, &x) in kinks.iter().zip(&knots) {
            sk += d;
            sm += d * x;
            prefix_kink.push(sk);
            prefix_moment.push(sm);
        }
        Ok(Table {
            knots,
            kinks,
            prefix_kink,
            prefix_moment,
            z0: points[0].1,
            width: smoothing,
        })
    }

    /// The smoothing width w \[m\].
    pub fn smoothing(&self) -> f64 {
        self.width
    }

    /// The knot positions x_i \[m\].
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }
}

impl Terrain for Table {
    fn profile(&self, x: f64) -> Profile {
        let w = self.width;
        let reach = CUTOFF * w;
        // Knots [0, lo) lie far left of x: their ramps are straight lines there.
        let lo = self.knots.partition_point(|&k| k < x - reach);
        let hi = self.knots.partition_point(|&k| k <= x + reach);
        let mut out = Profile {
            f: self.z0 + x * self.prefix_kink[lo] - self.prefix_moment[lo],
            df: self.prefix_kink[lo],
            d2f: 0.0,
            d3f: 0.0,
            d4f: 0.0,
        };
        let norm = 1.0 / (2.0 * PI).sqrt();
        for (&knot, &kink) in self.knots[lo..hi].iter().zip(&self.kinks[lo..hi]) {
            let u = x - knot;
            let v = u / w;
            let density = norm * (-0.5 * v * v).exp();
            let cumulative = 0.5 * libm::erfc(-v * FRAC_1_SQRT_2);
            out.f += kink * (u * cumulative + w * density);
            out.df += kink * cumulative;
            out.d2f += kink * density / w;
            out.d3f -= kink * v * density / (w * w);
            out.d4f += kink * (v * v - 1.0) * density / (w * w * w);
        }
        out
    }

    fn curved_extent(&self) -> Option<Extent> {
        let reach = CUTOFF * self.width;
        Some(Extent {
            start: self.knots[0] - reach,
            end: self.knots[self.knots.len() - 1] + reach,
            resolution: self.width / 8.0,
        })
    }

    /// The curvature lies within 9 w of the knots that bend (Δ_i ≠ 0): one piece per
    /// cluster of overlapping neighbourhoods, each sampled at w/8. However long the
    /// table, the validation then costs about 150 knot evaluations per knot.
    fn curved_pieces(&self, each: &mut dyn FnMut(Extent)) {
        let reach = CUTOFF * self.width;
        let resolution = self.width / 8.0;
        let mut piece: Option<(f64, f64)> = None;
        for (&knot, &kink) in self.knots.iter().zip(&self.kinks) {
            if kink == 0.0 {
                continue;
            }
            let (start, end) = (knot - reach, knot + reach);
            piece = match piece {
                Some((s, e)) if start <= e => Some((s, end)),
                Some((s, e)) => {
                    each(Extent {
                        start: s,
                        end: e,
                        resolution,
                    });
                    Some((start, end))
                }
                None => Some((start, end)),
            };
        }
        if let Some((start, end)) = piece {
            each(Extent {
                start,
                end,
                resolution,
            });
        }
    }
}
