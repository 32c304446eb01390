//! Terrain profiles z = f(x) and their validation against the wheel (MODEL.md §2, §7).

mod bump;
mod flat;
mod incline;
mod spec;
mod table;
mod wavy;

pub use bump::Bump;
pub use flat::Flat;
pub use incline::Incline;
pub use spec::{TerrainSpec, parse_points};
pub use table::Table;
pub use wavy::Wavy;

use std::fmt;

/// The terrain height and its first three derivatives at one x.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Profile {
    /// Height f(x) [m].
    pub f: f64,
    /// Slope f'(x) [-].
    pub df: f64,
    /// f''(x) [1/m].
    pub d2f: f64,
    /// f'''(x) [1/m²].
    pub d3f: f64,
}

impl Profile {
    /// Contact angle α = atan f' [rad], > 0 uphill toward +x.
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
    /// First x of the interval [m].
    pub start: f64,
    /// Last x of the interval [m].
    pub end: f64,
    /// Sampling step small enough to see every feature [m].
    pub resolution: f64,
}

/// A terrain z = f(x), at least C³. Implementations must be cheap and allocation-free:
/// the equations of motion evaluate `profile` several times per integrator step.
pub trait Terrain {
    /// f, f', f'', f''' at `x` [m].
    fn profile(&self, x: f64) -> Profile;

    /// Where the terrain is curved; `None` if its curvature is zero everywhere.
    fn curved_extent(&self) -> Option<Extent>;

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
    fn is_plane(&self) -> bool {
        (**self).is_plane()
    }
}

/// Declares the built-in terrains once: [`TerrainKind`] (a terrain of any kind, chosen at
/// run time), [`Kind`] (the kinds by name, for FMU enumerations, scenario files and the
/// CLI) and the dispatch of [`Terrain`]. Adding a terrain is one line here, its file, and
/// its parameters in [`TerrainSpec`].
macro_rules! terrain_kinds {
    ($($variant:ident($ty:ty) = $name:literal: $description:literal),+ $(,)?) => {
        /// Any of the built-in terrains, chosen at run time (e.g. by an FMU parameter).
        #[derive(Clone, Debug, PartialEq)]
        pub enum TerrainKind {
            $(#[doc = $description] $variant($ty)),+
        }

        /// The kind of a built-in terrain, without its parameters.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Kind {
            $(#[doc = $description] $variant),+
        }

        impl Kind {
            /// Every kind, in a stable order (the FMUs' `terrain` enumeration lists them so).
            pub const ALL: [Kind; [$($name),+].len()] = [$(Kind::$variant),+];

            /// The kind's name: flat, incline, bump, ...
            pub const fn name(self) -> &'static str {
                match self {
                    $(Kind::$variant => $name),+
                }
            }

            /// One line saying what the terrain is and which parameters shape it.
            pub const fn description(self) -> &'static str {
                match self {
                    $(Kind::$variant => $description),+
                }
            }
        }

        impl TerrainKind {
            /// The terrain's kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $(TerrainKind::$variant(_) => Kind::$variant),+
                }
            }
        }

        impl Terrain for TerrainKind {
            #[inline]
            fn profile(&self, x: f64) -> Profile {
                match self {
                    $(TerrainKind::$variant(t) => t.profile(x)),+
                }
            }

            fn curved_extent(&self) -> Option<Extent> {
                match self {
                    $(TerrainKind::$variant(t) => t.curved_extent()),+
                }
            }

            fn is_plane(&self) -> bool {
                match self {
                    $(TerrainKind::$variant(t) => t.is_plane()),+
                }
            }
        }
    };
}

terrain_kinds! {
    Flat(Flat) = "flat": "Horizontal ground z = 0",
    Incline(Incline) = "incline": "Plane of slope `slope` through the origin",
    Bump(Bump) = "bump": "Corrected (6.1) bump: bump_height, bump_center, bump_half_width",
    Wavy(Wavy) = "wavy": "Footpath z = wave_height/2 (1 - cos(2 pi x / wavelength))",
    Table(Table) = "table": "Points `table_points` smoothed by a Gaussian of width table_smoothing",
}

impl Default for TerrainKind {
    fn default() -> Self {
        TerrainKind::Flat(Flat)
    }
}

impl TerrainKind {
    /// The kind's name as in the FMU enumeration: flat, incline, bump, wavy, table.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A terrain kind name that is none of [`Kind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownKind(pub String);

impl fmt::Display for UnknownKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<_> = Kind::ALL.iter().map(|k| k.name()).collect();
        write!(
            f,
            "unknown terrain kind `{}` (known: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownKind {}

impl std::str::FromStr for Kind {
    type Err = UnknownKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownKind(s.to_owned()))
    }
}

/// A terrain the wheel cannot follow with a single contact point: somewhere a hollow is
/// tighter than the wheel (σ ≤ 0, MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HollowTooTight {
    /// Where the hollow is tightest [m].
    pub x: f64,
    /// Its curvature radius [m].
    pub radius: f64,
    /// The wheel radius it must exceed [m].
    pub wheel_radius: f64,
}

impl fmt::Display for HollowTooTight {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "terrain hollow at x = {:.6} m has curvature radius {:.6} m, not larger than the wheel radius r = {} m: the wheel would touch the ground at two points",
            self.x, self.radius, self.wheel_radius
        )
    }
}

impl std::error::Error for HollowTooTight {}

/// Maximises `g(profile(x))` over the terrain's curved extent: dense sampling at the
/// extent's resolution, then golden-section refinement around the best sample.
/// Returns (x, value), or `None` for a terrain without curvature.
pub fn maximize_over_extent<T: Terrain + ?Sized>(
    terrain: &T,
    g: impl Fn(&Profile) -> f64,
) -> Option<(f64, f64)> {
    let extent = terrain.curved_extent()?;
    let span = extent.end - extent.start;
    let samples = ((span / extent.resolution).ceil() as usize).clamp(16, 4_000_000);
    let step = span / samples as f64;
    let value = |x: f64| g(&terrain.profile(x));
    let (mut best_i, mut best) = (0, f64::NEG_INFINITY);
    for i in 0..=samples {
        let v = value(extent.start + step * i as f64);
        if v > best {
            (best_i, best) = (i, v);
        }
    }
    let mut a = extent.start + step * best_i.saturating_sub(1) as f64;
    let mut b = (extent.start + step * (best_i + 1) as f64).min(extent.end);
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
    let v = value(x);
    Some(if v >= best {
        (x, v)
    } else {
        (extent.start + step * best_i as f64, best)
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_bump_is_valid_for_table_2_1_wheels_and_a_sharp_one_is_not() {
        let r = crate::Params::table_2_1().r;
        validate_terrain(&Bump::thesis(), r).unwrap();
        let sharp = Bump::new(0.184, 2.0, 0.3).unwrap();
        let e = validate_terrain(&sharp, r).unwrap_err();
        assert!(e.radius < r && (e.x - 2.0).abs() < 0.3, "{e}");
        assert!(e.to_string().contains("curvature radius"));
    }

    #[test]
    fn wavy_hollow_radius_is_closed_form() {
        let w = Wavy::new(0.05, 2.0).unwrap();
        let (x, radius) = tightest_hollow(&w).unwrap();
        let k = std::f64::consts::TAU / 2.0;
        approx::assert_relative_eq!(radius, 2.0 / (0.05 * k * k), max_relative = 1e-9);
        assert!(x.abs() < 1e-6 || (x - 2.0).abs() < 1e-6);
    }

    #[test]
    fn planes_have_no_hollow() {
        assert_eq!(tightest_hollow(&Flat), None);
        assert_eq!(tightest_hollow(&Incline::new(0.2).unwrap()), None);
        assert!(Incline::new(2.0).is_err());
    }
}
