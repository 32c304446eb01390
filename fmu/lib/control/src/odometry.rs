//! The contact angle from the wheel encoder and the known terrain (thesis ch. 7.3, 7.6).

use twr_model::ContactGeometry;
use twr_model::dual::Scalar;
use twr_model::terrain::Terrain;

/// Tracks the contact point x from the wheel angle φ on a known terrain, by integrating
/// dx/dφ = r/σ(x) (no slip on a curve: φ̇ = σ ẋ / r; the thesis' φ = s/r drops −α), and
/// gives the contact angle there.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelOdometry<T: Terrain> {
    terrain: T,
    r: f64,
    x: f64,
    phi: f64,
}

/// Largest wheel-angle increment of one integration substep [rad].
const MAX_SUBSTEP: f64 = 0.02;

impl<T: Terrain> WheelOdometry<T> {
    /// Starts at contact point `x0` \[m\] with wheel angle `phi0` \[rad\], wheel radius `r` \[m\].
    pub fn new(terrain: T, r: f64, x0: f64, phi0: f64) -> Self {
        WheelOdometry {
            terrain,
            r,
            x: x0,
            phi: phi0,
        }
    }

    fn dx_dphi<S: Scalar>(&self, x: S) -> S {
        let g = ContactGeometry::at(x, &self.terrain.profile(x.value()), self.r);
        S::constant(self.r) / g.sigma
    }

    /// The contact point at wheel angle `phi` \[rad\] from the last update (RK4 in φ),
    /// without moving the estimate.
    pub fn x_at(&self, phi: f64) -> f64 {
        self.x_at_of(phi)
    }

    /// [`WheelOdometry::x_at`] over any [`Scalar`]: with dual numbers, the derivative of
    /// the very RK4 map it computes (the substep count held).
    pub fn x_at_of<S: Scalar>(&self, phi: S) -> S {
        let span = phi - self.phi;
        let n = (span.value().abs() / MAX_SUBSTEP).ceil().max(1.0) as usize;
        let h = span / n as f64;
        let mut x = S::constant(self.x);
        for _ in 0..n {
            let k1 = self.dx_dphi(x);
            let k2 = self.dx_dphi(x + h * 0.5 * k1);
            let k3 = self.dx_dphi(x + h * 0.5 * k2);
            let k4 = self.dx_dphi(x + h * k3);
            x = x + h / 6.0 * (k1 + k2 * 2.0 + k3 * 2.0 + k4);
        }
        x
    }

    /// Moves the estimate to wheel angle `phi` \[rad\] and returns the contact point x \[m\].
    pub fn update(&mut self, phi: f64) -> f64 {
        self.x = self.x_at(phi);
        self.phi = phi;
        self.x
    }

    /// The contact angle \[rad\] at wheel angle `phi` \[rad\].
    pub fn alpha_at(&self, phi: f64) -> f64 {
        self.alpha_at_of(phi)
    }

    /// [`WheelOdometry::alpha_at`] over any [`Scalar`] (dα/dx = f''/(1 + f'²)).
    pub fn alpha_at_of<S: Scalar>(&self, phi: S) -> S {
        let x = self.x_at_of(phi);
        let p = self.terrain.profile(x.value());
        x.lift(p.alpha(), p.d2f / (1.0 + p.df * p.df))
    }

    /// The estimate (x \[m\], φ \[rad\]), for saving.
    pub fn estimate(&self) -> (f64, f64) {
        (self.x, self.phi)
    }

    /// Restores an estimate from [`WheelOdometry::estimate`].
    pub fn set_estimate(&mut self, (x, phi): (f64, f64)) {
        self.x = x;
        self.phi = phi;
    }

    /// The contact point x \[m\].
    pub fn x(&self) -> f64 {
        self.x
    }

    /// The contact angle α at x \[rad\].
    pub fn alpha(&self) -> f64 {
        self.terrain.profile(self.x).alpha()
    }
}
