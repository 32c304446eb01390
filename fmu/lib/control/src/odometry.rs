//! The contact angle from the wheel encoder and the known terrain (thesis ch. 7.3, 7.6).

use twr_model::ContactGeometry;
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
    /// Starts at contact point `x0` [m] with wheel angle `phi0` [rad], wheel radius `r` [m].
    pub fn new(terrain: T, r: f64, x0: f64, phi0: f64) -> Self {
        WheelOdometry {
            terrain,
            r,
            x: x0,
            phi: phi0,
        }
    }

    fn dx_dphi(&self, x: f64) -> f64 {
        self.r / ContactGeometry::new(&self.terrain.profile(x), self.r).sigma
    }

    /// The contact point at wheel angle `phi` [rad] from the last update (RK4 in φ),
    /// without moving the estimate.
    pub fn x_at(&self, phi: f64) -> f64 {
        let span = phi - self.phi;
        let n = (span.abs() / MAX_SUBSTEP).ceil().max(1.0) as usize;
        let h = span / n as f64;
        let mut x = self.x;
        for _ in 0..n {
            let k1 = self.dx_dphi(x);
            let k2 = self.dx_dphi(x + 0.5 * h * k1);
            let k3 = self.dx_dphi(x + 0.5 * h * k2);
            let k4 = self.dx_dphi(x + h * k3);
            x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        x
    }

    /// Moves the estimate to wheel angle `phi` [rad] and returns the contact point x [m].
    pub fn update(&mut self, phi: f64) -> f64 {
        self.x = self.x_at(phi);
        self.phi = phi;
        self.x
    }

    /// The contact angle [rad] at wheel angle `phi` [rad].
    pub fn alpha_at(&self, phi: f64) -> f64 {
        self.terrain.profile(self.x_at(phi)).alpha()
    }

    /// The estimate (x [m], φ [rad]), for saving.
    pub fn estimate(&self) -> (f64, f64) {
        (self.x, self.phi)
    }

    /// Restores an estimate from [`WheelOdometry::estimate`].
    pub fn set_estimate(&mut self, (x, phi): (f64, f64)) {
        self.x = x;
        self.phi = phi;
    }

    /// The contact point x [m].
    pub fn x(&self) -> f64 {
        self.x
    }

    /// The contact angle α at x [rad].
    pub fn alpha(&self) -> f64 {
        self.terrain.profile(self.x).alpha()
    }
}
