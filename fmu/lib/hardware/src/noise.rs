//! A reproducible noise generator whose whole state is four words: xoshiro256++
//! (Blackman & Vigna, "Scrambled linear pseudorandom number generators", 2021), seeded
//! by SplitMix64. Written here rather than taken from `rand` because an FMU must save and
//! restore its generator exactly, and `rand`'s generators expose their words only through
//! serde.

/// The SplitMix64 increment (2^64 / golden ratio, odd), also the stream multiplier.
const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// One xoshiro256++ stream: 64-bit words, uniforms in [0, 1) and standard normals.
///
/// `NoiseStream::new(seed, stream)` seeds the four words with four successive outputs of
/// SplitMix64 started at `seed ^ stream * 0x9E3779B97F4A7C15` (wrapping), as the
/// xoshiro authors recommend. Distinct streams of one seed start from distinct SplitMix64
/// states (the multiplier is odd, so `stream -> stream * G` is one to one), and their
/// sequences are, with overwhelming probability, far apart on the generator's period of
/// 2^256 - 1: independent for any simulation. (Pairs whose `seed ^ stream * G` are equal
/// give the same stream, as likely as two random 64-bit seeds colliding.) SplitMix64
/// never gives four zero words, the one state xoshiro cannot leave.
///
/// Not `Copy`: a stream duplicated by accident repeats its numbers; clone it on purpose.
///
/// ```
/// use twr_hardware::NoiseStream;
/// let mut a = NoiseStream::new(42, 0);
/// let saved = a.state();
/// let x = a.normal();
/// // Restored from its words, the stream repeats itself exactly.
/// assert_eq!(NoiseStream::from_state(saved).normal().to_bits(), x.to_bits());
/// // Another stream of the same seed gives other numbers.
/// assert_ne!(NoiseStream::new(42, 1).next_u64(), NoiseStream::new(42, 0).next_u64());
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NoiseStream {
    s: [u64; 4],
}

/// One SplitMix64 output, advancing `x` (Steele, Lea & Flood 2014; Vigna's constants).
fn splitmix64(x: &mut u64) -> u64 {
    *x = x.wrapping_add(GOLDEN_GAMMA);
    let mut z = *x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl NoiseStream {
    /// Stream number `stream` of `seed` (see the type's documentation).
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut x = seed ^ stream.wrapping_mul(GOLDEN_GAMMA);
        let s = [
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
            splitmix64(&mut x),
        ];
        NoiseStream { s }
    }

    /// The stream at these four words, as [`NoiseStream::state`] gave them. Four zero
    /// words give zeros forever (xoshiro's fixed point): only restore saved words.
    pub fn from_state(s: [u64; 4]) -> Self {
        NoiseStream { s }
    }

    /// The four words: with [`NoiseStream::from_state`] they continue the stream exactly.
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    /// The next 64 uniformly distributed bits (xoshiro256++).
    pub fn next_u64(&mut self) -> u64 {
        let [s0, s1, s2, s3] = self.s;
        let result = s0.wrapping_add(s3).rotate_left(23).wrapping_add(s0);
        let t = s1 << 17;
        let s2 = s2 ^ s0;
        let s3 = s3 ^ s1;
        let s1 = s1 ^ s2;
        let s0 = s0 ^ s3;
        let s2 = s2 ^ t;
        let s3 = s3.rotate_left(45);
        self.s = [s0, s1, s2, s3];
        result
    }

    /// A uniform number in [0, 1) from the top 53 bits of [`NoiseStream::next_u64`]
    /// (the low bits of xoshiro are the weaker ones; 53 fill an f64's mantissa exactly).
    pub fn uniform(&mut self) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        (self.next_u64() >> 11) as f64 * SCALE
    }

    /// A standard normal number N(0, 1) by Box-Muller from two uniforms: the radius from
    /// ln(1 - u1), as 1 - u1 is in (0, 1] and never takes ln 0; the sine half is
    /// discarded, so the state stays the four words alone (two draws per normal).
    pub fn normal(&mut self) -> f64 {
        let u1 = self.uniform();
        let u2 = self.uniform();
        (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
