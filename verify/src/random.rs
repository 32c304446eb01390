//! The values a case sets ([`Setting`]), where their random values come from ([`Range`]),
//! and the generator that draws them ([`Rng`]: SplitMix64, one word of state, so a case is
//! a pure function of (seed, case number)).

/// SplitMix64: a stream of 64-bit numbers from a seed, no state beyond one word.
#[derive(Clone, Debug)]
pub struct Rng(u64);

/// One SplitMix64 output of `z`.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rng {
    /// The stream of case `index` under `seed`.
    pub fn for_case(seed: u64, index: usize) -> Rng {
        Rng(mix(seed ^ mix(index as u64 + 1)))
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix(self.0)
    }

    /// Uniform in [0, 1) (53 random bits, exactly representable).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi].
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo + (hi - lo) * self.unit()).clamp(lo.min(hi), hi.max(lo))
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// A value set into the FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Setting {
    /// Real / Float64.
    Real(f64),
    /// Integer or enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
}

impl Setting {
    /// As a number (booleans 0/1).
    pub fn as_f64(self) -> f64 {
        match self {
            Setting::Real(v) => v,
            Setting::Integer(v) => f64::from(v),
            Setting::Boolean(b) => f64::from(u8::from(b)),
        }
    }

    /// The value of the same type as `self` nearest to `v`.
    pub fn like(self, v: f64) -> Setting {
        match self {
            Setting::Real(_) => Setting::Real(v),
            Setting::Integer(_) => {
                Setting::Integer(v.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32)
            }
            Setting::Boolean(_) => Setting::Boolean(v != 0.0),
        }
    }
}

/// Where random values of a parameter or input come from.
#[derive(Clone, Debug, PartialEq)]
pub enum Range {
    /// Uniform in [lo, hi].
    Real(f64, f64),
    /// Uniform integers in lo..=hi.
    Integer(i32, i32),
    /// One of these (enumeration items).
    Items(Vec<i32>),
    /// true or false.
    Boolean,
}

impl Range {
    /// A random value.
    pub fn draw(&self, rng: &mut Rng) -> Setting {
        match self {
            Range::Real(lo, hi) => Setting::Real(rng.uniform(*lo, *hi)),
            Range::Integer(lo, hi) => {
                let span = (i64::from(*hi) - i64::from(*lo) + 1).max(1) as usize;
                Setting::Integer((i64::from(*lo) + rng.below(span) as i64) as i32)
            }
            Range::Items(items) => Setting::Integer(items[rng.below(items.len())]),
            Range::Boolean => Setting::Boolean(rng.chance(0.5)),
        }
    }
}
