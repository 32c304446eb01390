//! Test-only crate: see `tests/fmi_crate.rs`. TwrPlant.fmu imported with the independent
//! `fmi` crate must give the same trajectory as our own loader (`twr_cosim::simulate`);
//! `tests/cosim_fmi_crate.rs` runs the plant + baseline loop through it against
//! `twr cosim`; `tests/fmi3_crate.rs` imports the FMI 3.0 archives with the crate's FMI 3.0
//! API and checks them bit for bit against its FMI 2.0 API on the 2.0 archives.
