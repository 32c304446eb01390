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

#![warn(missing_docs)]

pub mod controller;
mod macros;
pub mod measured;
pub mod plant;
pub mod robot;
pub mod terrain;

#[doc(hidden)]
pub use twr_fmi_core as __core;
