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

pub mod dopri5;
pub mod equilibrium;
pub mod geometry;
pub mod linearize;
pub mod params;
pub mod rk4;
pub mod robot;
pub mod state;
pub mod terrain;

pub use equilibrium::{Equilibrium, NoEquilibrium, equilibrium, slope_limit};
pub use geometry::ContactGeometry;
pub use linearize::{Linearization, OperatingPoint, horizontal_closed_form, linearize};
pub use params::{ParamError, Params, Preset};
pub use robot::{Accelerations, ContactForces, Energy, ModelError, Robot};
pub use state::{STATE_DIM, State};
pub use terrain::{Terrain, TerrainKind};
