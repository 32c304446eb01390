//! TwrPlant: the two-wheeled robot on flat, inclined or uneven terrain as an FMI 2.0 and
//! 3.0 FMU (Co-Simulation and Model Exchange). The model is the library type
//! [`twr_interface::plant::Plant`]; this crate only exports it, so that a crate that needs
//! the model (a test's variant of the plant) can link it without these C symbols.

use twr_fmi2::export_fmi2;
pub use twr_interface::plant::{Plant, vr};

export_fmi2!(Plant, model_exchange);
twr_fmi3::export_fmi3!(Plant);
