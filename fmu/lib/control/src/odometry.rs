//! The contact angle from the wheel encoder and the known terrain (thesis ch. 7.3, 7.6).

use twr_model::dual::Scalar;
use twr_model::terrain::{Terrain, validate_terrain};
use twr_model::{ContactGeometry, TerrainKind};

use crate::controller::Controller;
use crate::error::ControlError;
use crate::gain_scheduled::AlphaSource;
use crate::measurement::Measurement;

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

/// Most substeps of one update: 80 rad of wheel angle (16 m on 0.196 m wheels) at
/// [`MAX_SUBSTEP`], far beyond any one step of a rolling robot; a larger jump (hostile
/// input) takes longer substeps instead of hanging the caller.
const MAX_SUBSTEPS: f64 = 4096.0;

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
        let steps = (span.value().abs() / MAX_SUBSTEP).ceil();
        // A NaN angle takes one substep, which carries the NaN into x.
        let n = if steps.is_nan() {
            1
        } else {
            steps.clamp(1.0, MAX_SUBSTEPS) as usize
        };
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

/// A controller that takes the contact angle from the wheel angle on the known terrain
/// instead of its `alpha` input (as the thesis' experiments did, ch. 7.3 and 7.6), with
/// [`AlphaSource::WheelAngle`]; with [`AlphaSource::Input`] it is the controller itself.
/// The odometry's estimate is part of the state (after the controller's own).
#[derive(Clone, Debug, PartialEq)]
pub struct AlphaFromWheel<C> {
    inner: C,
    odometry: Option<WheelOdometry<TerrainKind>>,
}

impl<C: Controller> AlphaFromWheel<C> {
    /// `inner` reading α from `source`, on wheels of radius `r` \[m\]; the error names a
    /// terrain that cannot be driven.
    pub fn new(inner: C, source: &AlphaSource, r: f64) -> Result<Self, ControlError> {
        let odometry = match source {
            AlphaSource::Input => None,
            AlphaSource::WheelAngle { terrain, x0, phi0 } => {
                validate_terrain(terrain, r).map_err(ControlError::Terrain)?;
                Some(WheelOdometry::new(terrain.clone(), r, *x0, *phi0))
            }
        };
        Ok(AlphaFromWheel { inner, odometry })
    }

    /// The controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// `m` with the contact angle the controller uses, over any [`Scalar`] (with dual
    /// numbers, through the odometry's RK4 map).
    pub fn measurement_of<S: Scalar>(&self, m: &Measurement<S>) -> Measurement<S> {
        match &self.odometry {
            Some(odometry) => Measurement {
                alpha: odometry.alpha_at_of(m.phi),
                ..*m
            },
            None => *m,
        }
    }
}

impl<C: Controller> Controller for AlphaFromWheel<C> {
    type Output = C::Output;
    /// The controller's, then the odometry's contact point and wheel angle (0, 0 without).
    const STATE_LEN: usize = C::STATE_LEN + 2;

    fn output(&self, m: &Measurement) -> C::Output {
        self.inner.output(&self.measurement_of(m))
    }

    fn advance(&mut self, m: &Measurement, h: f64) {
        let seen = self.measurement_of(m);
        self.inner.advance(&seen, h);
        if let Some(odometry) = &mut self.odometry {
            odometry.update(m.phi);
        }
    }

    fn save(&self, out: &mut [f64]) {
        let (own, estimate) = out.split_at_mut(C::STATE_LEN);
        self.inner.save(own);
        let (x, phi) = self.odometry.as_ref().map_or((0.0, 0.0), |o| o.estimate());
        estimate.copy_from_slice(&[x, phi]);
    }

    fn restore(&mut self, saved: &[f64]) {
        let (own, estimate) = saved.split_at(C::STATE_LEN);
        self.inner.restore(own);
        if let Some(odometry) = &mut self.odometry {
            odometry.set_estimate((estimate[0], estimate[1]));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use twr_model::terrain::Incline;

    /// On a straight slope dx/dφ = r cos α is constant, so every substep size gives the
    /// exact contact point: a jump past the substep cap (hostile input that would loop
    /// 5e10 times uncapped) still lands on x0 + r cos α Δφ, and a NaN angle propagates.
    #[test]
    fn a_huge_jump_is_capped_and_exact_on_a_slope() {
        let slope = 0.1;
        let r = 0.196;
        let odometry = WheelOdometry::new(
            TerrainKind::Incline(Incline::new(slope).unwrap()),
            r,
            1.0,
            0.0,
        );
        for phi in [0.5, -3.0, 1e9] {
            let expected = 1.0 + r * slope.cos() * phi;
            let x = odometry.x_at(phi);
            assert!(
                (x - expected).abs() <= 1e-12 * expected.abs(),
                "{phi}: {x} {expected}"
            );
        }
        assert!(odometry.x_at(f64::NAN).is_nan());
    }
}
