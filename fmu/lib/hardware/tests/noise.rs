//! NoiseStream against an independent xoshiro256++ and SplitMix64 (rand_xoshiro), and the
//! statistics of its normals.

use proptest::prelude::*;
use rand_core::{RngCore, SeedableRng};
use rand_xoshiro::{SplitMix64, Xoshiro256PlusPlus};
use twr_hardware::NoiseStream;

/// The four words as the little-endian seed bytes rand_xoshiro reads them from.
fn seed_bytes(words: [u64; 4]) -> [u8; 32] {
    let mut bytes = [0u8; 32];
    for (chunk, w) in bytes.chunks_exact_mut(8).zip(words) {
        chunk.copy_from_slice(&w.to_le_bytes());
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The stream is xoshiro256++ over its four words, bit for bit, for 1000 draws.
    #[test]
    fn next_u64_is_xoshiro256_plus_plus(seed: u64, stream: u64) {
        let mut ours = NoiseStream::new(seed, stream);
        let mut theirs = Xoshiro256PlusPlus::from_seed(seed_bytes(ours.state()));
        for _ in 0..1000 {
            prop_assert_eq!(ours.next_u64(), theirs.next_u64());
        }
    }

    /// The four words are four successive SplitMix64 outputs from
    /// seed ^ stream * 0x9E3779B97F4A7C15.
    #[test]
    fn the_words_are_splitmix64_of_seed_and_stream(seed: u64, stream: u64) {
        let start = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut sm = SplitMix64::from_seed(start.to_le_bytes());
        let expected = [sm.next_u64(), sm.next_u64(), sm.next_u64(), sm.next_u64()];
        prop_assert_eq!(NoiseStream::new(seed, stream).state(), expected);
    }

    /// Restored from its words mid-run, a stream continues exactly; other streams of the
    /// same seed differ from it.
    #[test]
    fn state_and_from_state_continue_the_stream(seed: u64, stream: u64, skip in 0usize..100) {
        let mut a = NoiseStream::new(seed, stream);
        for _ in 0..skip {
            a.normal();
        }
        let mut b = NoiseStream::from_state(a.state());
        for _ in 0..100 {
            prop_assert_eq!(a.next_u64(), b.next_u64());
            prop_assert_eq!(a.uniform().to_bits(), b.uniform().to_bits());
            prop_assert_eq!(a.normal().to_bits(), b.normal().to_bits());
        }
        let mut other = NoiseStream::new(seed, stream.wrapping_add(1));
        let mut fresh = NoiseStream::new(seed, stream);
        let same = (0..4).filter(|_| other.next_u64() == fresh.next_u64()).count();
        prop_assert!(same < 4);
    }

    /// uniform() is the top 53 bits of next_u64() over 2^53: in [0, 1).
    #[test]
    fn uniform_is_the_top_53_bits(seed: u64) {
        let mut a = NoiseStream::new(seed, 0);
        let mut b = a.clone();
        for _ in 0..1000 {
            let u = a.uniform();
            prop_assert!((0.0..1.0).contains(&u));
            prop_assert_eq!(u, (b.next_u64() >> 11) as f64 / 9_007_199_254_740_992.0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4))]

    /// Over 10^5 draws the normals' mean is within 5 sigma of 0 (sigma = 1/sqrt(n)) and
    /// their variance within 5 sigma of 1 (sigma = sqrt(2/n)); all finite.
    #[test]
    fn normal_has_mean_0_and_variance_1(seed: u64, stream in 0u64..4) {
        let n = 100_000;
        let mut noise = NoiseStream::new(seed, stream);
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for _ in 0..n {
            let z = noise.normal();
            prop_assert!(z.is_finite());
            sum += z;
            sum_sq += z * z;
        }
        let n = n as f64;
        let mean = sum / n;
        let variance = sum_sq / n - mean * mean;
        prop_assert!(mean.abs() < 5.0 / n.sqrt(), "mean {}", mean);
        prop_assert!((variance - 1.0).abs() < 5.0 * (2.0 / n).sqrt(), "variance {}", variance);
    }
}
