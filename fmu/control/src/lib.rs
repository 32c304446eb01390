//! Controllers of the two-wheeled robot, as pure functions of parameters and measurements:
//! the CARE/LQR design, the baseline LQR with integral of the speed error, the
//! gain-scheduled LQR over the contact angle, the corrected control-Lyapunov-function
//! controller (LFBC, MODEL.md §8) and a PD on pitch. Torques in N m, SI units.

pub mod care;
pub mod lfbc;
pub mod measurement;

pub use lfbc::{Lfbc, LfbcDesign, LfbcError, LfbcGains, LfbcOutput, LfbcRegion};
pub use measurement::{Measurement, saturate};
pub mod lqr;

pub use lqr::{DesignError, GainSchedule, LqrDesign, Weights, design, pd, state_feedback};
pub mod odometry;

pub use odometry::WheelOdometry;
