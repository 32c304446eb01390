//! Controllers of the two-wheeled robot, each a type shaped like
//! `twr_model::stepper::Stepper` ([`Controller`]): built from its parameters (an error
//! names the parameter at fault), evaluated on a [`Measurement`], advanced over a step,
//! saved and restored. The baseline LQR with integral of the speed error ([`Baseline`]),
//! the gain-scheduled LQR over the contact angle ([`GainScheduled`]), the corrected
//! control-Lyapunov-function controller ([`Lfbc`], MODEL.md §8) and a PD on pitch
//! ([`Pd`]); below them the CARE/LQR design and the wheel odometry. Torques in N m, SI
//! units.
//!
//! ```
//! use twr_control::{Baseline, BaselineParams, Controller, Measurement};
//! // The baseline LQR of the thesis' robot, designed from its default parameters.
//! let lqr = Baseline::new(&BaselineParams::DEFAULT)?;
//! let leaning = Measurement { x_dot: 0.0, theta: 0.1, theta_dot: 0.0, alpha: 0.0, phi: 0.0, v_ref: 0.0 };
//! // Leaning forward, it drives the wheels forward to bring them under the body.
//! assert!(lqr.torque(&leaning) > 0.0);
//! # Ok::<(), twr_control::ControlError>(())
//! ```

#![warn(missing_docs)]

pub mod baseline;
pub mod care;
pub mod certificate;
pub mod controller;
pub mod crossing;
pub mod error;
pub mod gain_scheduled;
pub mod lfbc;
pub mod lqr;
pub mod measurement;
pub mod odometry;
pub mod pd;
pub mod proof;

pub use baseline::{Baseline, BaselineParams};
pub use certificate::{
    CONDITIONS, Certificate, CertificateError, LoopController, Method, SampledLoop, Sampling,
};
pub use controller::{ControlOutput, Controller, DEFAULT_TORQUE_LIMIT};
pub use crossing::{Crossing, CrossingRun, CrossingSet};
pub use error::ControlError;
pub use gain_scheduled::{AlphaSource, GainScheduled, GainScheduledParams, ScheduledOutput};
pub use lfbc::{
    GuaranteedSet, Lfbc, LfbcDesign, LfbcGains, LfbcLaw, LfbcOutput, LfbcParams, LfbcRegion,
    LfbcTerms, LimitedLevel,
};
pub use lqr::{DesignError, GainSchedule, LqrDesign, Weights, design, state_feedback};
pub use measurement::{Measurement, saturate};
pub use odometry::{AlphaFromWheel, WheelOdometry};
pub use pd::{Pd, PdParams};
pub use proof::{Proof, ProofBudget, ProofError, ProvableLaw};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
