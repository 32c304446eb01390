//! `twr -q` / `twr -v`: how much `twr` says on stderr besides results and errors.
//! Quiet: no progress (bars, build steps, figure-by-figure lines); verbose: also what it
//! opens and how it wires a co-simulation. Warnings and errors are always printed.

use std::sync::atomic::{AtomicI8, Ordering};

static LEVEL: AtomicI8 = AtomicI8::new(0);

/// Sets the level: negative quiet, 0 normal, positive verbose.
pub fn set(level: i8) {
    LEVEL.store(level, Ordering::Relaxed);
}

/// Progress and notes are not shown.
pub fn quiet() -> bool {
    LEVEL.load(Ordering::Relaxed) < 0
}

/// Details are shown.
pub fn verbose() -> bool {
    LEVEL.load(Ordering::Relaxed) > 0
}

/// `eprintln!` unless `twr -q`.
#[macro_export]
macro_rules! progress {
    ($($arg:tt)*) => {
        if !$crate::verbosity::quiet() {
            eprintln!($($arg)*);
        }
    };
}

/// `eprintln!` only with `twr -v`.
#[macro_export]
macro_rules! detail {
    ($($arg:tt)*) => {
        if $crate::verbosity::verbose() {
            eprintln!($($arg)*);
        }
    };
}

/// `eprintln!` of `twr: warning: ...`, always.
#[macro_export]
macro_rules! warning {
    ($($arg:tt)*) => {
        eprintln!("twr: warning: {}", format_args!($($arg)*));
    };
}
