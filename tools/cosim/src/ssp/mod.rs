//! SSP 1.0 (System Structure and Parameterization): the documents of a closed loop as
//! types ([`SspSystem`], [`ParameterSet`], [`MappingEntry`]), read ([`read`]: `.ssd`,
//! `.ssv`, `.ssm`, and an `.ssp` archive opened for a run, [`OpenedSsp`]) and written
//! ([`mod@write`]: the `.ssd` of a plant + controller loop and `.ssv` parameter sets; the
//! archives themselves are packed by `twr-pack`).
//!
//! The closed loops `twr pack` writes: `SystemStructure.ssd` (the system `closed_loop`
//! with the components `plant` and `controller`, their connectors and the connections:
//! every controller input that is a plant output, and the controller's outputs into the
//! plant's inputs of the same name), the two FMUs under `resources/`, and one parameter
//! set (`.ssv`) per thesis scenario run of that controller under `resources/`, named
//! after the run. The system binds the first set (the demo's flat-ground run); the
//! others are alternatives a user picks (`twr cosim X.ssp --parameter-set bump-lfbc`, or
//! fmpy's `simulate_ssp(..., parameter_set=read_ssv(...))`).
//!
//! A parameter set holds the scenario's start values as `plant.NAME` / `controller.NAME`,
//! typed by the model descriptions (Real with unit, Integer, Boolean, String, Enumeration
//! by item name), and the speed reference `controller.v_ref` when constant: the
//! controller's `v_ref` is an input no connection drives, so it keeps that start value.

pub mod read;
pub mod types;
pub mod write;

pub use read::*;
pub use types::*;
pub use write::*;
