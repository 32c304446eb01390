//! The FMI export core of twr-fmi, written once under both standards (as the Reference
//! FMUs keep one model and co-simulation core under fmi1/2/3Functions.c). It knows
//! nothing about robots and nothing about either standard's C types:
//!
//! - a model declares its variables once ([`declare_variables!`], [`variable`],
//!   [`values`]) and implements [`Model`] (initialize, step, the Model Exchange
//!   functions, save/restore);
//! - [`instance::Instance`] runs it: the calling-sequence state ([`state`]), values
//!   checked against the table, errors worded once ([`errors`]), the FMU-state byte format
//!   ([`instance::Instance::serialize`]), debug-log categories ([`logger`]);
//! - [`component`] is the C side both skins share: the busy-flagged component an
//!   importer's pointer points to, the guarded call (`catch_unwind`, pointer checks, the
//!   calling-sequence check, the message), slices from (pointer, length), the FMU states
//!   handed out;
//! - [`docs`] and the shared parts of `modelDescription.xml` ([`xml`]), the identities
//!   ([`mod@identity`]).
//!
//! A skin (`twr-fmi2`, `twr-fmi3`) adds its C signatures and types, its calling-sequence
//! table and its XML; an FMU crate adds one `export_fmi2!`/`export_fmi3!` line.
//!
//! # Example
//!
//! A first-order lag `dy/dt = (u - y)/tau`, declared once and run through an
//! [`instance::Instance`] as either skin runs it (one more line, `export_fmi2!(Lag);`
//! with `twr-fmi2`, makes it an FMU):
//!
//! ```
//! use twr_fmi_core::bytes::{ByteReader, ByteWriter};
//! use twr_fmi_core::instance::Instance;
//! use twr_fmi_core::logger::Logger;
//! use twr_fmi_core::{
//!     DefaultExperiment, Experiment, Interface, Model, ModelInfo, StepOutcome, Values,
//!     Variable,
//! };
//!
//! mod lag {
//!     use twr_fmi_core::{Variable, declare_variables};
//!     declare_variables! {
//!         u: f64 => Variable::real_input(1.0, "1", "Input"),
//!         y: f64 => Variable::real_output("1", "Output, lagging the input"),
//!         tau: f64 => Variable::real_parameter(0.5, "s", "Time constant").with_min(1e-6),
//!     }
//! }
//! use lag::{VARIABLES, Vars, vr};
//!
//! struct Lag {
//!     y: f64,
//! }
//!
//! impl Model for Lag {
//!     const INFO: ModelInfo = ModelInfo {
//!         model_identifier: "Lag",
//!         description: "A first-order lag",
//!         documentation: "dy/dt = (u - y)/tau, integrated exactly over each step.",
//!         version: "1.0",
//!         default_experiment: DefaultExperiment {
//!             start_time: 0.0,
//!             stop_time: 5.0,
//!             tolerance: 1e-6,
//!             step_size: 0.01,
//!         },
//!     };
//!     fn variables() -> &'static [Variable] {
//!         &VARIABLES
//!     }
//!     fn initialize(_: &Values, _: &Experiment) -> Result<Self, String> {
//!         Ok(Lag { y: 0.0 })
//!     }
//!     fn update_outputs(&self, values: &mut Values) {
//!         values.set(vr::y, self.y);
//!     }
//!     fn do_step(&mut self, v: &Values, _t: f64, h: f64) -> Result<StepOutcome, String> {
//!         self.y = v.u() + (self.y - v.u()) * (-h / v.tau()).exp();
//!         Ok(StepOutcome::Complete)
//!     }
//!     fn save(&self, out: &mut ByteWriter) {
//!         out.f64(self.y);
//!     }
//!     fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
//!         self.y = input.f64().map_err(|_| "truncated state".to_owned())?;
//!         Ok(())
//!     }
//! }
//!
//! let mut lag = Instance::<Lag>::new(Logger::silent(), Interface::CoSimulation);
//! lag.setup_experiment(None, 0.0, None).unwrap();
//! lag.enter_initialization_mode();
//! lag.exit_initialization_mode().unwrap();
//! for k in 0..100 {
//!     lag.do_step(k as f64 * 0.01, 0.01).unwrap();
//! }
//! let mut y = [0.0];
//! lag.get_real(&[vr::y.vr()], &mut y).unwrap();
//! assert!((y[0] - (1.0 - (-2.0f64).exp())).abs() < 1e-12);
//! // Checked against the table: a NaN input is refused with a message, nothing changes.
//! let refused = lag.set_real(&[vr::u.vr()], &[f64::NAN]).unwrap_err();
//! assert!(refused.contains("variable `u`"), "{refused}");
//! ```

#![warn(missing_docs, clippy::undocumented_unsafe_blocks)]

pub mod bytes;
pub mod categories;
pub mod component;
pub mod conformance;
pub mod docs;
pub mod errors;
pub mod identity;
pub mod instance;
pub mod logger;
pub mod model;
pub mod state;
pub mod status;
pub mod units;
pub mod values;
pub mod variable;
pub mod xml;

pub use docs::documentation_html;
pub use identity::{FmuArtifacts, cached_uuid, identity, uuid_of};
pub use model::{
    DefaultExperiment, EventUpdate, Experiment, Model, ModelInfo, ParameterRule, StepOutcome,
};
pub use state::Interface;
pub use status::Status;
pub use values::{Key, ValueType, Values};
pub use variable::{Enumeration, Variable};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
