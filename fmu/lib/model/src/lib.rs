//! Physics of a two-wheeled robot (TWR): a pendulum body on `n_w` coaxial wheels rolling
//! without slip on a planar terrain `z = f(x)`.
//!
//! Everything here follows `MODEL.md` (the corrected Lagrangian model), not the printed
//! equations of the source thesis; comments cite the thesis' equation numbers for readers
//! who know it. SI units and radians throughout.
//!
//! Conventions (MODEL.md §1):
//! - `x` is the horizontal position of the wheel-terrain contact point, `theta` the body
//!   pitch from vertical (> 0: body centre of mass ahead of the axle);
//! - `alpha = atan f'(x)` is the contact angle, > 0 where the ground rises toward +x;
//! - the input `T` is the total motor torque on the wheels (> 0 drives forward); the body
//!   receives `-T`. `m` and `I` are per wheel.
//!
//! Nothing in the step path allocates: states are fixed-size arrays and the integrators
//! are generic over the right-hand side.
//!
//! ```
//! use twr_model::dopri5::{Dopri5, Tolerance};
//! use twr_model::terrain::Bump;
//! use twr_model::{Params, Robot, State, STATE_DIM, equilibrium, linearize};
//!
//! // The Chapter 4 body stands on a 10° ramp, leaning forward and holding torque.
//! let p = Params::chapter_4();
//! let eq = equilibrium(&p, 10f64.to_radians()).unwrap();
//! assert!(eq.theta_e > 0.0 && eq.torque_e > 0.0);
//! // The Table 2-1 robot cannot: its limit is 6.23°.
//! assert!(equilibrium(&Params::table_2_1(), 10f64.to_radians()).is_err());
//!
//! // Linearization about rolling at 1 m/s on that ramp: X' = A X + B u.
//! let lin = linearize(&p, 10f64.to_radians(), 1.0).unwrap();
//! assert!(lin.A[(3, 2)] > 0.0); // the upright body is unstable
//!
//! // Roll onto the thesis' bump for 0.5 s with no torque.
//! let robot = Robot::new(p, Bump::thesis()).unwrap();
//! let start = State { x: 0.5, x_dot: 1.0, ..State::default() };
//! let mut f = |_t: f64, y: &[f64; STATE_DIM]| robot.derivative(y, 0.0);
//! let mut solver = Dopri5::new(Tolerance { rtol: 1e-9, atol: 1e-12 }).unwrap();
//! let end = State::from_array(&solver.integrate(&mut f, 0.0, &start.to_array(), 0.5).unwrap());
//! let (e0, e1) = (robot.energy(&start).total(), robot.energy(&end).total());
//! assert!((e1 - e0).abs() < 1e-6 * e0.abs()); // no torque, no friction: E conserved
//! ```

#![warn(missing_docs)]

pub mod dopri5;
pub mod dual;
pub mod equilibrium;
pub mod geometry;
pub mod interval;
pub mod linearize;
pub mod num;
pub mod params;
pub mod rk4;
pub mod robot;
pub mod state;
pub mod stepper;
pub mod terrain;

pub use equilibrium::{Equilibrium, NoEquilibrium, equilibrium, slope_limit};
pub use geometry::ContactGeometry;
pub use linearize::{Linearization, OperatingPoint, horizontal_closed_form, linearize};
pub use num::{NanMax, Num};
pub use params::{ParamError, Params, Preset};
pub use robot::{Accelerations, ContactForces, Energy, Kinematics, ModelError, Observables, Robot};
pub use state::{STATE_DIM, State};
pub use stepper::fall_margin;
pub use terrain::{Terrain, TerrainKind};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
