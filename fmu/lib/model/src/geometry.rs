//! Contact geometry of a wheel rolling without slip on a curve (MODEL.md §2).

use crate::terrain::Profile;

/// Everything the equations of motion need from the terrain at the contact point x, for
/// a wheel of radius r. Computed once per evaluation; no trigonometric calls.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Terrain height f(x) [m].
    pub z: f64,
    /// cos α, with α = atan f'(x) the contact angle [-].
    pub cos_alpha: f64,
    /// sin α [-].
    pub sin_alpha: f64,
    /// α' = dα/dx = f''/(1 + f'²) [1/m].
    pub dalpha_dx: f64,
    /// Arc-length rate ds/dx = √(1 + f'²) [-].
    pub arc_rate: f64,
    /// σ = √(1 + f'²) − r f''/(1 + f'²) = (1 − r κ)/cos α [-]: the wheel centre moves
    /// along the offset curve at speed σ ẋ. Positive on a valid terrain.
    pub sigma: f64,
    /// σ' = dσ/dx [1/m].
    pub dsigma_dx: f64,
}

impl ContactGeometry {
    /// The geometry of `profile` for a wheel of radius `r` [m].
    #[inline]
    pub fn new(profile: &Profile, r: f64) -> Self {
        let Profile { f, df, d2f, d3f } = *profile;
        let s = 1.0 + df * df;
        let arc_rate = s.sqrt();
        let inv_s = 1.0 / s;
        let dalpha_dx = d2f * inv_s;
        // d/dx (f''/(1+f'²)) = f'''/(1+f'²) − 2 f' f''²/(1+f'²)²
        let d2alpha_dx2 = d3f * inv_s - 2.0 * df * d2f * d2f * inv_s * inv_s;
        ContactGeometry {
            z: f,
            cos_alpha: 1.0 / arc_rate,
            sin_alpha: df / arc_rate,
            dalpha_dx,
            arc_rate,
            sigma: arc_rate - r * dalpha_dx,
            dsigma_dx: df * d2f / arc_rate - r * d2alpha_dx2,
        }
    }

    /// The contact angle α [rad].
    pub fn alpha(&self) -> f64 {
        self.sin_alpha.atan2(self.cos_alpha)
    }
}
