//! Fuzzes the fmi3* functions of TwrImu (generated from the registry: see twr_fuzz::fmi3).
#![no_main]

twr_fuzz::fuzz_fmu3!(twr_imu);
