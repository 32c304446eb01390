//! What the twr-fmi FMUs share, declared once:
//! - variable groups with their rules and their reading into library types: the robot
//!   ([`robot`]: `preset` and M … b → [`twr_model::Params`]), the terrain ([`terrain`]:
//!   `terrain` and its parameters → [`twr_model::TerrainKind`]) and the measured inputs
//!   ([`measured`] → [`twr_control::Measurement`]);
//! - [`variables!`], which declares an FMU's table with groups spliced in (`@robot`,
//!   `@preset`, `@terrain`);
//! - [`controller::ControllerModel`], the one [`twr_fmi_core::Model`] of every controller FMU:
//!   a controller crate supplies its table, how to build its [`twr_control::Controller`]
//!   and which outputs to write;
//! - [`plant::Plant`], TwrPlant's [`twr_fmi_core::Model`] (its adapter crate only exports it).
//!
//! ```
//! use twr_fmi_core::{Interface, instance::Instance, logger::Logger};
//! use twr_interface::plant::{Plant, vr};
//! // TwrPlant's model in process, as the FMU runs it: leaning 0.1 rad with no torque.
//! let mut plant = Instance::<Plant>::new(Logger::silent(), Interface::CoSimulation);
//! plant.setup_experiment(None, 0.0, None).unwrap();
//! plant.set_real(&[vr::theta0.vr()], &[0.1]).unwrap();
//! plant.enter_initialization_mode();
//! plant.exit_initialization_mode().unwrap();
//! for k in 0..100 {
//!     plant.do_step(k as f64 * 1e-3, 1e-3).unwrap();
//! }
//! let mut theta = [0.0];
//! plant.get_real(&[vr::theta.vr()], &mut theta).unwrap();
//! assert!(theta[0] > 0.1, "statically unstable: the body falls on ({})", theta[0]);
//! ```

#![warn(missing_docs)]

pub mod controller;
pub mod hardware;
mod macros;
pub mod measured;
pub mod plant;
pub mod real_time;
pub mod robot;
pub mod terrain;

#[doc(hidden)]
pub use twr_fmi_core as __core;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
