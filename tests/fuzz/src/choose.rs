//! What both drivers (FMI 2.0 in the crate root, FMI 3.0 in [`crate::fmi3`]) draw from a
//! fuzz input, independent of the standard: bytes, bounded indices, values with their
//! special cases, C strings, call counts; the FMU-state pointers and serialized states
//! remembered to be passed back (mutated, truncated, resealed with a valid checksum); the
//! call statistics printed at exit; the loop that runs one input.

use libfuzzer_sys::arbitrary::{Arbitrary, Unstructured};
use std::ffi::{CString, c_void};
use std::sync::atomic::{AtomicU64, Ordering};
use twr_fmi_core::bytes::{FNV_OFFSET, fnv1a};

/// Instances alive at once.
pub const SLOTS: usize = 3;
/// Calls decoded from one input at most.
pub const MAX_OPS: usize = 400;
/// FMU states remembered (live, freed or foreign: all may be passed back).
const MAX_STATES: usize = 16;
/// Serialized states remembered.
const MAX_BLOBS: usize = 8;

/// Reals that break arithmetic: zeros of both signs, tiny, huge, subnormal, NaN, ±Inf.
pub const SPECIAL_REALS: [f64; 22] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e-3,
    1e-2,
    0.1,
    10.0,
    1e3,
    1e300,
    -1e300,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    f64::EPSILON,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::PI,
];

/// Integers at and around the enumerations' items and the limits.
pub const SPECIAL_INTS: [i32; 10] = [0, 1, -1, 2, 3, 4, 5, 6, i32::MAX, i32::MIN];

/// Strings: terrain profiles (valid and not), format specifiers, category names, invalid
/// UTF-8.
pub const SAMPLE_STRINGS: [&[u8]; 12] = [
    b"",
    b"0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0",
    b"0 0; 1 0.5",
    b"0 0",
    b"1 0; 0 0",
    b"0 0; 1 nan; 2 inf",
    b"0 0;; ;1",
    b"%s%n%d%%",
    b"logEvents",
    b"logStatusError",
    b"\xff\xfe\xc3(",
    b"\xe2\x82",
];

/// The fuzz input as choices; an exhausted input gives zeros (the common case).
pub struct Choices<'a>(Unstructured<'a>);

impl<'a> Choices<'a> {
    /// Choices from one fuzz input.
    pub fn new(data: &'a [u8]) -> Self {
        Choices(Unstructured::new(data))
    }

    /// Whether the input is used up.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Any value of `T` (its default when the input is used up).
    pub fn any<T: Arbitrary<'a> + Default>(&mut self) -> T {
        self.0.arbitrary().unwrap_or_default()
    }

    /// A byte.
    pub fn byte(&mut self) -> u8 {
        self.any()
    }

    /// An index below `n` (0 for `n` ≤ 1).
    pub fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        self.0.int_in_range(0..=n - 1).unwrap_or(0)
    }

    /// True with about `percent` % probability.
    pub fn chance(&mut self, percent: u8) -> bool {
        (self.byte() % 100) < percent
    }

    /// A real: a special one, any bit pattern, or a small one.
    pub fn real(&mut self) -> f64 {
        match self.byte() % 8 {
            0..=2 => SPECIAL_REALS[self.below(SPECIAL_REALS.len())],
            3 => f64::from_bits(self.any()),
            4 => f64::from(self.any::<i8>()),
            _ => f64::from(self.any::<i16>()) / 1000.0,
        }
    }

    /// An Integer: mostly a special one.
    pub fn int32(&mut self) -> i32 {
        if self.chance(70) {
            SPECIAL_INTS[self.below(SPECIAL_INTS.len())]
        } else {
            self.any()
        }
    }

    /// A C string (no NUL): samples or random bytes (often invalid UTF-8).
    pub fn string(&mut self) -> CString {
        let bytes: Vec<u8> = if self.chance(50) {
            SAMPLE_STRINGS[self.below(SAMPLE_STRINGS.len())].to_vec()
        } else {
            let n = self.below(40);
            (0..n).map(|_| self.byte()).collect()
        };
        CString::new(bytes.into_iter().filter(|&b| b != 0).collect::<Vec<u8>>()).unwrap()
    }

    /// How many value references a get/set call passes.
    pub fn count(&mut self) -> usize {
        match self.byte() % 8 {
            0 => 0,
            1..=5 => 1 + self.below(3),
            _ => self.below(12),
        }
    }

    /// A slot index.
    pub fn slot(&mut self) -> usize {
        self.below(SLOTS)
    }
}

/// FMU-state pointers handed out (or junk), to pass back: live, freed or another
/// instance's, which the FMU must tell apart from its own.
#[derive(Default)]
pub struct States(Vec<*mut c_void>);

impl States {
    /// Remembers a non-NULL state (forgetting the oldest beyond the limit).
    pub fn remember(&mut self, s: *mut c_void) {
        if s.is_null() || self.0.contains(&s) {
            return;
        }
        if self.0.len() >= MAX_STATES {
            self.0.remove(0);
        }
        self.0.push(s);
    }

    /// A state pointer to pass: a remembered one (maybe freed or foreign), NULL, or junk.
    pub fn pick(&self, u: &mut Choices) -> *mut c_void {
        match u.byte() % 16 {
            0 => std::ptr::null_mut(),
            1 => 0x10 as *mut c_void,
            _ if self.0.is_empty() => std::ptr::null_mut(),
            _ => self.0[u.below(self.0.len())],
        }
    }
}

/// Serialized FMU states, to deserialize again after mutation.
#[derive(Default)]
pub struct Blobs(Vec<Vec<u8>>);

impl Blobs {
    /// Remembers bytes an FMU serialized.
    pub fn remember(&mut self, b: Vec<u8>) {
        if self.0.len() >= MAX_BLOBS {
            self.0.remove(0);
        }
        self.0.push(b);
    }

    /// Bytes to deserialize: a remembered blob as it is, with bits flipped, truncated, or
    /// with its payload mutated and sealed again with a valid checksum (to get past the
    /// envelope); or random bytes.
    pub fn pick(&self, u: &mut Choices) -> Vec<u8> {
        let base = if self.0.is_empty() || u.chance(10) {
            let n = u.below(200);
            (0..n).map(|_| u.byte()).collect()
        } else {
            self.0[u.below(self.0.len())].clone()
        };
        match u.byte() % 6 {
            0 => base,
            1 => {
                let mut b = base;
                for _ in 0..=u.below(4) {
                    if !b.is_empty() {
                        let k = u.below(b.len());
                        b[k] ^= 1 << (u.byte() % 8);
                    }
                }
                b
            }
            2 => {
                let mut b = base;
                b.truncate(u.below(b.len() + 1));
                b
            }
            _ => reseal(u, base),
        }
    }
}

/// Splits serialized state bytes (magic 8, format u32, guid string, payload bytes,
/// checksum u64), mutates the payload (bytes, length, a huge count, a special real, the
/// calling-sequence state byte) and writes a valid envelope around it. Bytes too short to
/// split come back unchanged.
fn reseal(u: &mut Choices, b: Vec<u8>) -> Vec<u8> {
    let le = |s: &[u8]| u64::from_le_bytes(s.try_into().unwrap()) as usize;
    let head = 8 + 4;
    if b.len() < head + 8 {
        return b;
    }
    let pstart = head + 8 + le(&b[head..head + 8]).min(b.len());
    if b.len() < pstart + 8 {
        return b;
    }
    let plen = le(&b[pstart..pstart + 8]).min(b.len() - pstart - 8);
    let (prefix, mut payload) = (
        b[..pstart].to_vec(),
        b[pstart + 8..pstart + 8 + plen].to_vec(),
    );
    for _ in 0..=u.below(4) {
        match u.byte() % 6 {
            0 if !payload.is_empty() => {
                let k = u.below(payload.len());
                payload[k] = u.byte();
            }
            1 => payload.truncate(u.below(payload.len() + 1)),
            2 => {
                let k = u.below(payload.len() + 1);
                payload.insert(k, u.byte());
            }
            3 if payload.len() >= 8 => {
                // A huge count or length.
                let k = u.below(payload.len() - 7);
                let v: u64 = if u.chance(50) {
                    u64::MAX - u.below(4) as u64
                } else {
                    1 << (20 + u.below(40))
                };
                payload[k..k + 8].copy_from_slice(&v.to_le_bytes());
            }
            4 if payload.len() >= 8 => {
                let k = u.below(payload.len() - 7);
                let x = SPECIAL_REALS[u.below(SPECIAL_REALS.len())];
                payload[k..k + 8].copy_from_slice(&x.to_le_bytes());
            }
            // The calling-sequence state byte (after the interface byte).
            5 if payload.len() >= 2 => payload[1] = u.below(12) as u8,
            _ => {}
        }
    }
    let mut out = prefix;
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&payload);
    out.extend_from_slice(&fnv1a(FNV_OFFSET, &payload).to_le_bytes());
    out
}

/// A driver's call statistics, printed at exit.
#[derive(Default)]
pub struct Stats {
    /// Calls made.
    pub calls: AtomicU64,
    /// Inputs run.
    pub inputs: AtomicU64,
    /// Logger calls received.
    pub log_messages: AtomicU64,
    /// Returned statuses, OK to Fatal.
    pub statuses: [AtomicU64; 5],
}

impl Stats {
    /// No calls yet (for a static).
    #[allow(clippy::new_without_default)]
    pub const fn new() -> Self {
        Stats {
            calls: AtomicU64::new(0),
            inputs: AtomicU64::new(0),
            log_messages: AtomicU64::new(0),
            statuses: [const { AtomicU64::new(0) }; 5],
        }
    }

    /// Counts `n` calls.
    pub fn call(&self, n: u64) {
        self.calls.fetch_add(n, Ordering::Relaxed);
    }

    /// Counts a returned status (0..=4).
    pub fn status(&self, raw: usize) {
        self.statuses[raw].fetch_add(1, Ordering::Relaxed);
    }

    /// `twr-fuzz: N <standard> calls in M inputs (...)`.
    pub fn print(&self, standard: &str) {
        let s: Vec<u64> = self
            .statuses
            .iter()
            .map(|c| c.load(Ordering::Relaxed))
            .collect();
        eprintln!(
            "twr-fuzz: {} {standard} calls in {} inputs ({} log messages; statuses ok {} warning {} discard {} error {} fatal {})",
            self.calls.load(Ordering::Relaxed),
            self.inputs.load(Ordering::Relaxed),
            self.log_messages.load(Ordering::Relaxed),
            s[0],
            s[1],
            s[2],
            s[3],
            s[4]
        );
    }
}

/// A driver of one standard's calls.
pub trait Ops<'a> {
    /// Its choices.
    fn choices(&mut self) -> &mut Choices<'a>;
    /// Instantiates into a free slot, if any.
    fn instantiate(&mut self);
    /// Decodes and makes one call (or a short good sequence).
    fn op(&mut self);
    /// Frees the instance of slot `i`, if any.
    fn free(&mut self, i: usize);
}

/// Runs one input: mostly a working instance first, then up to [`MAX_OPS`] calls, then
/// every instance freed.
pub fn drive<'a>(d: &mut impl Ops<'a>) {
    if d.choices().chance(80) {
        d.instantiate();
    }
    for _ in 0..MAX_OPS {
        if d.choices().is_empty() {
            break;
        }
        d.op();
    }
    for i in 0..SLOTS {
        d.free(i);
    }
}
