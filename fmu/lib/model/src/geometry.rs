//! Contact geometry of a wheel rolling without slip on a curve (MODEL.md §2).

use crate::dual::Scalar;
use crate::terrain::Profile;

/// Everything the equations of motion need from the terrain at the contact point x, for
/// a wheel of radius r. Computed once per evaluation; no trigonometric calls. Over
/// [`Dual`](crate::dual::Dual) numbers it carries the derivatives along x as well.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry<S = f64> {
    /// Terrain height f(x) \[m\].
    pub z: S,
    /// cos α, with α = atan f'(x) the contact angle [-].
    pub cos_alpha: S,
    /// sin α [-].
    pub sin_alpha: S,
    /// α' = dα/dx = f''/(1 + f'²) [1/m].
    pub dalpha_dx: S,
    /// Arc-length rate ds/dx = √(1 + f'²) [-].
    pub arc_rate: S,
    /// σ = √(1 + f'²) − r f''/(1 + f'²) = (1 − r κ)/cos α [-]: the wheel centre moves
    /// along the offset curve at speed σ ẋ. Positive on a valid terrain.
    pub sigma: S,
    /// σ' = dσ/dx [1/m].
    pub dsigma_dx: S,
}

impl ContactGeometry {
    /// The geometry of `profile` for a wheel of radius `r` \[m\].
    #[inline]
    pub fn new(profile: &Profile, r: f64) -> Self {
        let Profile {
            f, df, d2f, d3f, ..
        } = *profile;
        Self::of_derivatives(f, df, d2f, d3f, r)
    }

    /// The contact angle α \[rad\].
    pub fn alpha(&self) -> f64 {
        self.sin_alpha.atan2(self.cos_alpha)
    }

    /// The same geometry as constants of any [`Scalar`].
    pub fn lifted<S: Scalar>(&self) -> ContactGeometry<S> {
        ContactGeometry {
            z: S::constant(self.z),
            cos_alpha: S::constant(self.cos_alpha),
            sin_alpha: S::constant(self.sin_alpha),
            dalpha_dx: S::constant(self.dalpha_dx),
            arc_rate: S::constant(self.arc_rate),
            sigma: S::constant(self.sigma),
            dsigma_dx: S::constant(self.dsigma_dx),
        }
    }
}

impl<S: Scalar> ContactGeometry<S> {
    /// The geometry at the contact point `x` of `profile` (taken at `x`'s value): over
    /// dual numbers, every field also moves with x.
    #[inline]
    pub fn at(x: S, profile: &Profile, r: f64) -> Self {
        let p = profile;
        Self::of_derivatives(
            x.lift(p.f, p.df),
            x.lift(p.df, p.d2f),
            x.lift(p.d2f, p.d3f),
            x.lift(p.d3f, p.d4f),
            r,
        )
    }

    /// The geometry from f, f', f'', f''' at the contact point.
    #[inline]
    pub fn of_derivatives(f: S, df: S, d2f: S, d3f: S, r: f64) -> Self {
        let s = df * df + 1.0;
        let arc_rate = s.sqrt();
        let inv_s = S::constant(1.0) / s;
        let dalpha_dx = d2f * inv_s;
        // d/dx (f''/(1+f'²)) = f'''/(1+f'²) − 2 f' f''²/(1+f'²)²
        let d2alpha_dx2 = d3f * inv_s - df * 2.0 * d2f * d2f * inv_s * inv_s;
        ContactGeometry {
            z: f,
            cos_alpha: S::constant(1.0) / arc_rate,
            sin_alpha: df / arc_rate,
            dalpha_dx,
            arc_rate,
            sigma: arc_rate - dalpha_dx * r,
            dsigma_dx: df * d2f / arc_rate - d2alpha_dx2 * r,
        }
    }

    /// The contact angle α \[rad\].
    #[inline]
    pub fn alpha_of(&self) -> S {
        self.sin_alpha.atan2(self.cos_alpha)
    }
}
