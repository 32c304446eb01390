//! A smooth compact bump: (6.1), corrected (MODEL.md §7).

use super::profile::{Extent, Profile, Terrain, resolvable};
use crate::ParamError;
use std::f64::consts::E;

/// z = k exp(−1/(1 − u²)) with u = (x − c)/h for |u| < 1, else 0; k = e · height, so that
/// the crest at x = c is `height` high. C^∞ everywhere. The thesis prints exp(+1/…),
/// which is infinite at the ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bump {
    height: f64,
    center: f64,
    half_width: f64,
}

impl Bump {
    /// A bump of crest `height` \[m\] centred at `center` \[m\], zero outside
    /// `center ± half_width` \[m\].
    pub fn new(height: f64, center: f64, half_width: f64) -> Result<Self, ParamError> {
        if !height.is_finite() {
            return Err(ParamError {
                name: "bump_height",
                value: height,
                requirement: "finite",
            });
        }
        if !center.is_finite() {
            return Err(ParamError {
                name: "bump_center",
                value: center,
                requirement: "finite",
            });
        }
        if !resolvable(half_width, center) {
            return Err(ParamError {
                name: "bump_half_width",
                value: half_width,
                requirement: "finite, >= 1e-6 m and >= 1e-9 |bump_center|",
            });
        }
        Ok(Bump {
            height,
            center,
            half_width,
        })
    }

    /// The thesis' Chapter 6 bump: 0.184 m high, centred at 2 m, half-width 1 m.
    pub const THESIS: Bump = Bump {
        height: 0.184,
        center: 2.0,
        half_width: 1.0,
    };

    /// [`Bump::THESIS`].
    pub const fn thesis() -> Self {
        Self::THESIS
    }

    /// Crest height \[m\].
    pub const fn height(&self) -> f64 {
        self.height
    }

    /// Centre \[m\].
    pub const fn center(&self) -> f64 {
        self.center
    }

    /// Half-width \[m\].
    pub const fn half_width(&self) -> f64 {
        self.half_width
    }
}

impl Terrain for Bump {
    fn profile(&self, x: f64) -> Profile {
        let h = self.half_width;
        let u = (x - self.center) / h;
        let p = 1.0 - u * u;
        if p <= 0.0 {
            return Profile::default();
        }
        let q = 1.0 / p;
        let g = -q;
        // exp underflows long before the powers of q overflow; stop there to avoid 0·∞.
        if g < -700.0 {
            return Profile::default();
        }
        let f = E * self.height * g.exp();
        // Derivatives of g(u) = −1/(1 − u²).
        let q2 = q * q;
        let q3 = q2 * q;
        let g1 = -2.0 * u * q2;
        let g2 = -2.0 * q2 - 8.0 * u * u * q3;
        let g3 = -24.0 * u * q3 - 48.0 * u * u * u * q3 * q;
        let u2 = u * u;
        let g4 = -24.0 * q3 - 288.0 * u2 * q3 * q - 384.0 * u2 * u2 * q3 * q2;
        Profile {
            f,
            df: f * g1 / h,
            d2f: f * (g2 + g1 * g1) / (h * h),
            d3f: f * (g3 + 3.0 * g1 * g2 + g1 * g1 * g1) / (h * h * h),
            // Faà di Bruno for exp(g): g⁗ + 4 g' g‴ + 3 g''² + 6 g'² g'' + g'⁴.
            d4f: f * (g4 + 4.0 * g1 * g3 + 3.0 * g2 * g2 + 6.0 * g1 * g1 * g2 + g1 * g1 * g1 * g1)
                / (h * h * h * h),
        }
    }

    fn curved_extent(&self) -> Option<Extent> {
        Some(Extent {
            start: self.center - self.half_width,
            end: self.center + self.half_width,
            resolution: self.half_width / 2000.0,
        })
    }
}
