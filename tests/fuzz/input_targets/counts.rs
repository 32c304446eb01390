//! Counts for the input targets: printed at exit as
//! `twr-fuzz: N inputs (A accepted, R refused)`, the line tools/fuzz-smoke reports.

use std::ffi::c_int;
use std::sync::Once;
use std::sync::atomic::{AtomicU64, Ordering};

static ACCEPTED: AtomicU64 = AtomicU64::new(0);
static REFUSED: AtomicU64 = AtomicU64::new(0);

unsafe extern "C" {
    fn atexit(f: extern "C" fn()) -> c_int;
}

extern "C" fn print_counts() {
    let (a, r) = (
        ACCEPTED.load(Ordering::Relaxed),
        REFUSED.load(Ordering::Relaxed),
    );
    eprintln!("twr-fuzz: {} inputs ({a} accepted, {r} refused)", a + r);
}

/// Records one input's outcome.
pub fn outcome(accepted: bool) {
    static REGISTER: Once = Once::new();
    // SAFETY: registers a plain function, once.
    REGISTER.call_once(|| unsafe {
        atexit(print_counts);
    });
    let counter = if accepted { &ACCEPTED } else { &REFUSED };
    counter.fetch_add(1, Ordering::Relaxed);
}
