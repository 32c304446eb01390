//! Fuzzes the fmi2* functions of the twr_pd rlib (see twr_fuzz for the call language).
#![no_main]

// Links the FMU: its #[no_mangle] fmi2* symbols are the ones the driver declares.
use twr_pd as _;

libfuzzer_sys::fuzz_target!(|data: &[u8]| twr_fuzz::run(data));
