//! Test-only crate: see `tests/fmi_crate.rs`. TwrPlant.fmu imported with the independent
//! `fmi` crate must give the same trajectory as our own loader (`twr_tools::simulate`).
