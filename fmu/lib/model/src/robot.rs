//! Equations of motion, energy, kinematics and contact forces of the robot on a terrain
//! (MODEL.md §2-§4).

use crate::dual::Scalar;
use crate::geometry::ContactGeometry;
use crate::params::{ParamError, Params};
use crate::state::{STATE_DIM, State};
use crate::terrain::{HollowTooTight, Terrain, validate_terrain};
use std::fmt;

/// Why a robot could not be built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ModelError {
    /// A parameter is outside its physical range.
    Param(ParamError),
    /// The terrain has a hollow tighter than the wheel.
    Terrain(HollowTooTight),
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::Param(e) => e.fmt(f),
            ModelError::Terrain(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for ModelError {}

impl From<ParamError> for ModelError {
    fn from(e: ParamError) -> Self {
        ModelError::Param(e)
    }
}

impl From<HollowTooTight> for ModelError {
    fn from(e: HollowTooTight) -> Self {
        ModelError::Terrain(e)
    }
}

/// Second derivatives of the generalised coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Accelerations<S = f64> {
    /// ẍ [m/s²].
    pub x_ddot: S,
    /// θ̈ [rad/s²].
    pub theta_ddot: S,
    /// ẅ: acceleration of the wheel centre along its path, d(σẋ)/dt [m/s²].
    pub w_ddot: S,
}

/// Mechanical energy (MODEL.md §3); potential energy counts heights from z = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Energy<S = f64> {
    /// Kinetic energy K \[J\].
    pub kinetic: S,
    /// Potential energy V \[J\].
    pub potential: S,
}

impl<S: Scalar> Energy<S> {
    /// E = K + V \[J\].
    pub fn total(&self) -> S {
        self.kinetic + self.potential
    }
}

/// The force the terrain exerts on the robot at the contact point, summed over wheels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForces<S = f64> {
    /// Normal force N \[N\] along n = (−sin α, cos α); ≤ 0 means the wheels lift off.
    pub normal: S,
    /// Tangential (friction) force F_t \[N\] along t = (cos α, sin α), > 0 pushing forward.
    pub tangential: S,
}

impl ContactForces {
    /// The wheels lose contact: N ≤ 0.
    pub fn lifted(&self) -> bool {
        self.normal <= 0.0
    }

    /// Coulomb friction with coefficient `mu` cannot hold: |F_t| > μ N.
    pub fn slipping(&self, mu: f64) -> bool {
        self.tangential.abs() > mu * self.normal
    }
}

/// The trigonometry and contact geometry at one configuration (x, θ): everything in the
/// equations of motion that costs a libm call or a terrain evaluation. Computing it once
/// and sharing it between the derivative, the contact forces and the energy at the same
/// state gives the same numbers as computing it in each.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// Contact point x \[m\] the geometry belongs to.
    pub x: f64,
    /// Pitch θ \[rad\] the trigonometry belongs to.
    pub theta: f64,
    /// The contact geometry at x.
    pub geometry: ContactGeometry,
    /// sin θ.
    pub sin_theta: f64,
    /// cos θ.
    pub cos_theta: f64,
}

/// Constants of the equations derived once from the parameters.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Derived {
    /// M + n_w m [kg].
    M_t: f64,
    /// M_t + n_w I / r² [kg].
    m_eff: f64,
    /// M l² + I_p [kg m²].
    J: f64,
    /// M l [kg m].
    Ml: f64,
}

/// A robot on a terrain: the nonlinear model of MODEL.md §4. Built only from valid
/// parameters and a terrain the wheel can follow.
#[derive(Clone, Debug, PartialEq)]
pub struct Robot<T: Terrain> {
    params: Params,
    terrain: T,
    derived: Derived,
    /// The contact geometry of a plane terrain (the same at every x but for z).
    plane: Option<ContactGeometry>,
}

impl<T: Terrain> Robot<T> {
    /// Validates `params` and the terrain against the wheel radius.
    pub fn new(params: Params, terrain: T) -> Result<Self, ModelError> {
        params.validate()?;
        validate_terrain(&terrain, params.r)?;
        let plane = terrain
            .is_plane()
            .then(|| ContactGeometry::new(&terrain.profile(0.0), params.r));
        Ok(Robot {
            plane,
            derived: Derived {
                M_t: params.M_t(),
                m_eff: params.m_eff(),
                J: params.J(),
                Ml: params.M * params.l,
            },
            params,
            terrain,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The terrain.
    pub fn terrain(&self) -> &T {
        &self.terrain
    }

    /// The contact geometry at x \[m\].
    #[inline]
    pub fn geometry(&self, x: f64) -> ContactGeometry {
        match &self.plane {
            // Only the height depends on x: the rest is what `new` gives at any x.
            Some(plane) => ContactGeometry {
                z: self.terrain.profile(x).f,
                ..*plane
            },
            None => ContactGeometry::new(&self.terrain.profile(x), self.params.r),
        }
    }

    /// Wheel rate φ̇ = σ ẋ / r = ṡ/r − α̇ [rad/s] (no slip on a curve; the thesis' φ̇ = ẋ/r
    /// drops −α̇).
    #[inline]
    pub fn wheel_rate(&self, s: &State) -> f64 {
        self.wheel_rate_on(&self.geometry(s.x), s)
    }

    /// [`Robot::wheel_rate`] with the geometry at the state's x already computed.
    #[inline]
    pub fn wheel_rate_on(&self, g: &ContactGeometry, s: &State) -> f64 {
        g.sigma * s.x_dot / self.params.r
    }

    /// Contact angle α at the state's contact point \[rad\].
    pub fn alpha(&self, s: &State) -> f64 {
        self.geometry(s.x).alpha()
    }

    /// α̇ = α' ẋ [rad/s].
    pub fn alpha_dot(&self, s: &State) -> f64 {
        self.alpha_dot_on(&self.geometry(s.x), s)
    }

    /// [`Robot::alpha_dot`] with the geometry at the state's x already computed.
    #[inline]
    pub fn alpha_dot_on(&self, g: &ContactGeometry, s: &State) -> f64 {
        g.dalpha_dx * s.x_dot
    }

    /// The geometry at `x` \[m\] and the sine and cosine of `theta` \[rad\].
    #[inline]
    pub fn kinematics(&self, x: f64, theta: f64) -> Kinematics {
        let (sin_theta, cos_theta) = theta.sin_cos();
        Kinematics {
            x,
            theta,
            geometry: self.geometry(x),
            sin_theta,
            cos_theta,
        }
    }

    /// Motor power P = T (φ̇ − θ̇) \[W\]: the motor turns the wheels relative to the body.
    pub fn motor_power(&self, s: &State, torque: f64) -> f64 {
        self.motor_power_on(&self.geometry(s.x), s, torque)
    }

    /// [`Robot::motor_power`] with the geometry at the state's x already computed.
    #[inline]
    pub fn motor_power_on(&self, g: &ContactGeometry, s: &State, torque: f64) -> f64 {
        torque * (self.wheel_rate_on(g, s) - s.theta_dot)
    }

    /// Power lost in the body-wheel viscous friction b (φ̇ − θ̇)² \[W\].
    pub fn friction_power(&self, s: &State) -> f64 {
        let w = self.wheel_rate(s) - s.theta_dot;
        self.params.b * w * w
    }

    /// ẍ, θ̈ (and ẅ) at state `s`, whose x and θ are those of `k` (MODEL.md §4).
    #[inline]
    pub fn accelerations_with(&self, k: &Kinematics, s: &State, torque: f64) -> Accelerations {
        self.accelerations_of(
            &k.geometry,
            k.sin_theta,
            k.cos_theta,
            s.x_dot,
            s.theta_dot,
            torque,
        )
    }

    /// The equations of motion over any [`Scalar`] (MODEL.md §4): with `f64` the model,
    /// with dual numbers also its exact directional derivative. `sin_t`, `cos_t` are
    /// those of θ; the geometry is that at x.
    #[inline]
    pub fn accelerations_of<S: Scalar>(
        &self,
        g: &ContactGeometry<S>,
        sin_t: S,
        cos_t: S,
        x_dot: S,
        theta_dot: S,
        torque: S,
    ) -> Accelerations<S> {
        let p = &self.params;
        let d = &self.derived;
        // Torque transmitted to the wheels τ = T − b (φ̇ − θ̇).
        let relative_rate = g.sigma * x_dot / p.r - theta_dot;
        let tau = torque - relative_rate * p.b;
        // cos(θ+α), sin(θ+α) without trigonometric calls on α.
        let c = cos_t * g.cos_alpha - sin_t * g.sin_alpha;
        let sn = sin_t * g.cos_alpha + cos_t * g.sin_alpha;
        let mlc = c * d.Ml;
        let r1 = tau / p.r + sn * d.Ml * theta_dot * theta_dot - g.sin_alpha * (d.M_t * p.g);
        let r2 = -tau + sin_t * (d.Ml * p.g) + sn * d.Ml * g.dalpha_dx * g.sigma * x_dot * x_dot;
        let inv_det = S::constant(1.0) / (S::constant(d.m_eff * d.J) - mlc * mlc);
        let w_ddot = (r1 * d.J - mlc * r2) * inv_det;
        let theta_ddot = (r2 * d.m_eff - mlc * r1) * inv_det;
        Accelerations {
            x_ddot: (w_ddot - g.dsigma_dx * x_dot * x_dot) / g.sigma,
            theta_ddot,
            w_ddot,
        }
    }

    /// ẍ, θ̈ (and ẅ) for motor torque `torque` [N m] (MODEL.md §4).
    #[inline]
    pub fn accelerations(&self, s: &State, torque: f64) -> Accelerations {
        self.accelerations_with(&self.kinematics(s.x, s.theta), s, torque)
    }

    /// The right-hand side of [x, ẋ, θ, θ̇, φ]' for a torque held constant.
    #[inline]
    pub fn derivative(&self, y: &[f64; STATE_DIM], torque: f64) -> [f64; STATE_DIM] {
        self.derivative_with(&self.kinematics(y[0], y[2]), y, torque)
    }

    /// [`Robot::derivative`] with the kinematics of `y` already computed.
    #[inline]
    pub fn derivative_with(
        &self,
        k: &Kinematics,
        y: &[f64; STATE_DIM],
        torque: f64,
    ) -> [f64; STATE_DIM] {
        let s = State::from_array(y);
        let g = &k.geometry;
        let a = self.accelerations_with(k, &s, torque);
        [
            s.x_dot,
            a.x_ddot,
            s.theta_dot,
            a.theta_ddot,
            g.sigma * s.x_dot / self.params.r,
        ]
    }

    /// Kinetic and potential energy (MODEL.md §3).
    pub fn energy(&self, s: &State) -> Energy {
        self.energy_with(&self.kinematics(s.x, s.theta), s)
    }

    /// [`Robot::energy`] with the kinematics of `s` already computed.
    pub fn energy_with(&self, k: &Kinematics, s: &State) -> Energy {
        self.energy_of(&k.geometry, k.sin_theta, k.cos_theta, s.x_dot, s.theta_dot)
    }

    /// [`Robot::energy`] over any [`Scalar`].
    #[inline]
    pub fn energy_of<S: Scalar>(
        &self,
        g: &ContactGeometry<S>,
        sin_t: S,
        cos_t: S,
        x_dot: S,
        theta_dot: S,
    ) -> Energy<S> {
        let p = &self.params;
        let d = &self.derived;
        let c = cos_t * g.cos_alpha - sin_t * g.sin_alpha;
        let w_dot = g.sigma * x_dot;
        Energy {
            kinetic: w_dot * (0.5 * d.m_eff) * w_dot
                + c * d.Ml * w_dot * theta_dot
                + theta_dot * (0.5 * d.J) * theta_dot,
            potential: (g.z + g.cos_alpha * p.r) * (d.M_t * p.g) + cos_t * (d.Ml * p.g),
        }
    }

    /// Wheel-centre position W = C + r n \[m\] (x, z).
    pub fn wheel_centre(&self, x: f64) -> [f64; 2] {
        self.wheel_centre_of(x, &self.geometry(x))
    }

    /// Wheel-centre position W = C + r n \[m\] (x, z) from the geometry `g` at `x`.
    pub fn wheel_centre_of<S: Scalar>(&self, x: S, g: &ContactGeometry<S>) -> [S; 2] {
        let r = self.params.r;
        [x - g.sin_alpha * r, g.z + g.cos_alpha * r]
    }

    /// Body centre-of-mass position P = W + l (sin θ, cos θ) \[m\] (x, z).
    pub fn body_centre(&self, s: &State) -> [f64; 2] {
        let w = self.wheel_centre(s.x);
        let (sin_t, cos_t) = s.theta.sin_cos();
        [w[0] + self.params.l * sin_t, w[1] + self.params.l * cos_t]
    }

    /// Total linear momentum M Ṗ + n_w m Ẇ [kg m/s] (x, z).
    pub fn momentum(&self, s: &State) -> [f64; 2] {
        let p = &self.params;
        let g = self.geometry(s.x);
        let w_dot = g.sigma * s.x_dot;
        let wheel = [w_dot * g.cos_alpha, w_dot * g.sin_alpha];
        let (sin_t, cos_t) = s.theta.sin_cos();
        let body = [
            wheel[0] + p.l * cos_t * s.theta_dot,
            wheel[1] - p.l * sin_t * s.theta_dot,
        ];
        let m_wheels = p.wheels() * p.m;
        [
            p.M * body[0] + m_wheels * wheel[0],
            p.M * body[1] + m_wheels * wheel[1],
        ]
    }

    /// Contact force of the terrain on the robot, from Newton's law for the whole robot:
    /// N n + F_t t = M P̈ + n_w m Ẅ + M_t g ẑ.
    pub fn contact_forces(&self, s: &State, torque: f64) -> ContactForces {
        self.contact_forces_with(&self.kinematics(s.x, s.theta), s, torque)
    }

    /// [`Robot::contact_forces`] with the kinematics of `s` already computed.
    pub fn contact_forces_with(&self, k: &Kinematics, s: &State, torque: f64) -> ContactForces {
        self.contact_forces_of(
            &k.geometry,
            k.sin_theta,
            k.cos_theta,
            s.x_dot,
            s.theta_dot,
            torque,
        )
    }

    /// [`Robot::contact_forces`] over any [`Scalar`].
    #[inline]
    pub fn contact_forces_of<S: Scalar>(
        &self,
        g: &ContactGeometry<S>,
        sin_t: S,
        cos_t: S,
        x_dot: S,
        theta_dot: S,
        torque: S,
    ) -> ContactForces<S> {
        let p = &self.params;
        let d = &self.derived;
        let a = self.accelerations_of(g, sin_t, cos_t, x_dot, theta_dot, torque);
        let c = cos_t * g.cos_alpha - sin_t * g.sin_alpha;
        let sn = sin_t * g.cos_alpha + cos_t * g.sin_alpha;
        let omega2 = theta_dot * theta_dot;
        // Ẅ = ẅ t + σ ẋ α̇ n; the body adds l θ̈ (cos θ, −sin θ) − l θ̇² (sin θ, cos θ).
        let centripetal = g.sigma * g.dalpha_dx * x_dot * x_dot;
        ContactForces {
            tangential: a.w_ddot * d.M_t
                + (a.theta_ddot * c - omega2 * sn) * d.Ml
                + g.sin_alpha * (d.M_t * p.g),
            normal: centripetal * d.M_t - (a.theta_ddot * sn + omega2 * c) * d.Ml
                + g.cos_alpha * (d.M_t * p.g),
        }
    }

    /// Everything the FMUs report about state `y` under motor torque `torque`, over any
    /// [`Scalar`]: with dual numbers seeded by (dy, dT), the exact directional derivative
    /// of the right-hand side and of every continuous output.
    pub fn observables<S: Scalar>(&self, y: &[S; STATE_DIM], torque: S) -> Observables<S> {
        let [x, x_dot, theta, theta_dot, _] = *y;
        let g = ContactGeometry::at(x, &self.terrain.profile(x.value()), self.params.r);
        let (sin_t, cos_t) = theta.sin_cos();
        let a = self.accelerations_of(&g, sin_t, cos_t, x_dot, theta_dot, torque);
        let wheel_rate = g.sigma * x_dot / self.params.r;
        let contact = self.contact_forces_of(&g, sin_t, cos_t, x_dot, theta_dot, torque);
        Observables {
            derivative: [x_dot, a.x_ddot, theta_dot, a.theta_ddot, wheel_rate],
            wheel_rate,
            alpha: g.alpha_of(),
            alpha_dot: g.dalpha_dx * x_dot,
            z: g.z,
            wheel_centre: self.wheel_centre_of(x, &g),
            wheel_speed: g.sigma * x_dot,
            energy: self.energy_of(&g, sin_t, cos_t, x_dot, theta_dot).total(),
            motor_power: torque * (wheel_rate - theta_dot),
            normal: contact.normal,
            tangential: contact.tangential,
        }
    }
}

/// The right-hand side and the continuous outputs at one state and torque (see
/// [`Robot::observables`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observables<S = f64> {
    /// [ẋ, ẍ, θ̇, θ̈, φ̇].
    pub derivative: [S; STATE_DIM],
    /// φ̇ = σ ẋ / r [rad/s].
    pub wheel_rate: S,
    /// α \[rad\].
    pub alpha: S,
    /// α̇ [rad/s].
    pub alpha_dot: S,
    /// f(x) \[m\].
    pub z: S,
    /// Wheel centre W = C + r n \[m\] (x, z).
    pub wheel_centre: [S; 2],
    /// Speed of the wheel centre along its path, ẇ = σ ẋ [m/s] (signed, > 0 forward).
    pub wheel_speed: S,
    /// E = K + V \[J\].
    pub energy: S,
    /// T (φ̇ − θ̇) \[W\].
    pub motor_power: S,
    /// N \[N\].
    pub normal: S,
    /// F_t \[N\].
    pub tangential: S,
}
