//! What every terrain is: a height profile z = f(x) with its derivatives ([`Terrain`],
//! [`Profile`]), where it is curved ([`Extent`]), and its validation against the wheel
//! (the tightest hollow: MODEL.md §2).

use std::fmt;

/// The shortest terrain feature \[m\] (a bump's half-width, a wavelength, a table's
/// smoothing width). Below it, or below 1e-9 of the feature's distance from x = 0 (where
/// the spacing of f64 positions would blur it), neither the validation's sampling nor
/// the third derivative resolves the feature: a bump of half-width 1e-150 would
/// silently vanish.
pub const MIN_FEATURE: f64 = 1e-6;

/// `length` [m] of a feature at `at` [m] is resolvable (see [`MIN_FEATURE`]).
pub(crate) fn resolvable(length: f64, at: f64) -> bool {
    length.is_finite() && length >= MIN_FEATURE && length >= 1e-9 * at.abs()
}

/// The terrain height and its first four derivatives at one x (the fourth is what the
/// exact Jacobian of the equations of motion needs: they contain f''').
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    /// Height f(x) \[m\].
    pub f: f64,
    /// Slope f'(x) [-].
    pub df: f64,
    /// f''(x) [1/m].
    pub d2f: f64,
    /// f'''(x) [1/m²].
    pub d3f: f64,
    /// f''''(x) [1/m³].
    pub d4f: f64,
}

impl Profile {
    /// Contact angle α = atan f' \[rad\], > 0 uphill toward +x.
    pub fn alpha(&self) -> f64 {
        self.df.atan()
    }

    /// Signed curvature κ = f''/(1 + f'²)^{3/2} [1/m], > 0 in hollows.
    pub fn curvature(&self) -> f64 {
        let s = 1.0 + self.df * self.df;
        self.d2f / (s * s.sqrt())
    }
}

/// The x interval outside which a terrain is a plane (or, for a periodic terrain, one
/// period), and the sampling step that resolves its features.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// First x of the interval \[m\].
    pub start: f64,
    /// Last x of the interval \[m\].
    pub end: f64,
    /// Sampling step small enough to see every feature \[m\].
    pub resolution: f64,
}

/// A terrain z = f(x), at least C⁴. Implementations must be cheap and allocation-free:
/// the equations of motion evaluate `profile` several times per integrator step.
pub trait Terrain {
    /// f, f', f'', f''', f'''' at `x` \[m\].
    fn profile(&self, x: f64) -> Profile;

    /// Where the terrain is curved; `None` if its curvature is zero everywhere.
    fn curved_extent(&self) -> Option<Extent>;

    /// Calls `each` with the intervals that hold all the curvature, each with a sampling
    /// step that resolves it: by default the one [`Terrain::curved_extent`]. A terrain
    /// made of separate features (a table's knots) lists each cluster, so that the
    /// validation samples every feature at its own resolution however long the terrain.
    fn curved_pieces(&self, each: &mut dyn FnMut(Extent)) {
        if let Some(extent) = self.curved_extent() {
            each(extent);
        }
    }

    /// True if the slope and the higher derivatives are the same at every x (a plane):
    /// the contact geometry is then computed once instead of at every evaluation of the
    /// equations of motion.
    fn is_plane(&self) -> bool {
        false
    }
}

impl<T: Terrain + ?Sized> Terrain for &T {
    fn profile(&self, x: f64) -> Profile {
        (**self).profile(x)
    }
    fn curved_extent(&self) -> Option<Extent> {
        (**self).curved_extent()
    }
    fn curved_pieces(&self, each: &mut dyn FnMut(Extent)) {
        (**self).curved_pieces(each)
    }
    fn is_plane(&self) -> bool {
        (**self).is_plane()
    }
}

/// A terrain the wheel cannot follow with a single contact point: somewhere a hollow is
/// tighter than the wheel (σ ≤ 0, MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HollowTooTight {
    /// Where the hollow is tightest \[m\].
    pub x: f64,
    /// Its curvature radius \[m\].
    pub radius: f64,
    /// The wheel radius it must exceed \[m\].
    pub wheel_radius: f64,
}

impl fmt::Display for HollowTooTight {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "terrain hollow at x = {} m has curvature radius {} m, not larger than the wheel radius r = {} m: the wheel would touch the ground at two points",
            short(self.x),
            short(self.radius),
            crate::Num(self.wheel_radius)
        )
    }
}

impl std::error::Error for HollowTooTight {}

/// A computed position or radius for a message: 6 significant digits.
fn short(x: f64) -> crate::Num {
    crate::Num(format!("{x:.5e}").parse().unwrap_or(x))
}

/// Samples per piece at most: a piece is one feature (a bump, one period, a cluster of
/// table knots), resolved in a few thousand samples.
const MAX_PIECE_SAMPLES: usize = 4_000_000;

/// Local maxima refined per piece: the highest few; the others are lower by more than
/// the sampling can misjudge.
const REFINED_PER_PIECE: usize = 16;

/// Maximises `g(profile(x))` over the terrain's curved pieces ([`Terrain::curved_pieces`]):
/// each is sampled at its own resolution, then the highest local maxima of the samples
/// are refined by golden-section search. Returns (x, value), or `None` for a terrain
/// without curvature.
pub fn maximize_over_extent<T: Terrain + ?Sized>(
    terrain: &T,
    g: impl Fn(&Profile) -> f64,
) -> Option<(f64, f64)> {
    let value = |x: f64| g(&terrain.profile(x));
    let mut best: Option<(f64, f64)> = None;
    let mut candidates: Vec<(f64, usize)> = Vec::new();
    terrain.curved_pieces(&mut |extent| {
        let span = extent.end - extent.start;
        let samples = ((span / extent.resolution).ceil() as usize).clamp(16, MAX_PIECE_SAMPLES);
        let step = span / samples as f64;
        let at = |i: usize| (extent.start + step * i as f64).min(extent.end);
        // Local maxima of the samples (ends included), highest first.
        candidates.clear();
        let (mut before, mut here) = (f64::NEG_INFINITY, value(at(0)));
        for i in 0..=samples {
            let after = if i < samples {
                value(at(i + 1))
            } else {
                f64::NEG_INFINITY
            };
            if here >= before && here >= after && !here.is_nan() {
                candidates.push((here, i));
            }
            (before, here) = (here, after);
        }
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
        for &(sampled, i) in candidates.iter().take(REFINED_PER_PIECE) {
            let (a, b) = (at(i.saturating_sub(1)), at(i + 1));
            let refined = golden_maximum(&value, a, b);
            let found = if refined.1 >= sampled {
                refined
            } else {
                (at(i), sampled)
            };
            if best.is_none_or(|(_, v)| found.1 > v) {
                best = Some(found);
            }
        }
    });
    best
}

/// The maximum of `value` on [a, b] by golden-section search (for a unimodal bracket).
fn golden_maximum(value: &impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - ratio * (b - a);
    let mut d = a + ratio * (b - a);
    let (mut vc, mut vd) = (value(c), value(d));
    for _ in 0..80 {
        if vc > vd {
            b = d;
            (d, vd) = (c, vc);
            c = b - ratio * (b - a);
            vc = value(c);
        } else {
            a = c;
            (c, vc) = (d, vd);
            d = a + ratio * (b - a);
            vd = value(d);
        }
    }
    let x = 0.5 * (a + b);
    (x, value(x))
}

/// The tightest hollow of the terrain: (x, curvature radius), or `None` if it has no
/// hollow (curvature ≤ 0 everywhere).
pub fn tightest_hollow<T: Terrain + ?Sized>(terrain: &T) -> Option<(f64, f64)> {
    let (x, kappa) = maximize_over_extent(terrain, Profile::curvature)?;
    (kappa > 0.0).then(|| (x, 1.0 / kappa))
}

/// Checks that a wheel of radius `r` keeps a single contact point everywhere on the
/// terrain: σ > 0, i.e. every hollow's curvature radius exceeds r (MODEL.md §2).
pub fn validate_terrain<T: Terrain + ?Sized>(terrain: &T, r: f64) -> Result<(), HollowTooTight> {
    match tightest_hollow(terrain) {
        Some((x, radius)) if radius <= r => Err(HollowTooTight {
            x,
            radius,
            wheel_radius: r,
        }),
        _ => Ok(()),
    }
}
