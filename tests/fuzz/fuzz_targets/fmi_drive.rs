//! Fuzzes the fmi2* functions of TwrDrive (generated from the registry: see twr_fuzz).
#![no_main]

twr_fuzz::fuzz_fmu!(twr_drive);
