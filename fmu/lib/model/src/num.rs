//! Numbers in messages, and the largest of numbers that may hold a NaN.

use std::fmt;

/// The largest of an iterator's numbers (at least 0), NaN if one of them is NaN.
/// `f64::max` drops a NaN, so `fold(0.0, f64::max)` judges a NaN residual as 0: every
/// worst-case measure that decides something uses this instead.
pub trait NanMax: Iterator<Item = f64> + Sized {
    /// See the trait.
    fn nan_max(self) -> f64 {
        self.fold(0.0, |m, v| {
            if m.is_nan() || v.is_nan() {
                f64::NAN
            } else {
                m.max(v)
            }
        })
    }
}

impl<I: Iterator<Item = f64>> NanMax for I {}

/// A number for a message: the shortest text that reads back to exactly it, in exponent
/// form outside 1e-4 ≤ |x| < 1e6 (so a rejected 1e300 reads "1e300", not 301 digits).
/// (`twr-fmi2`, which does not depend on the model, has the same rule for its messages.)
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e6).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{NanMax, Num};

    #[test]
    fn a_nan_is_never_dropped_from_a_maximum() {
        assert_eq!([1.0, 3.0, 2.0].into_iter().nan_max(), 3.0);
        assert_eq!(std::iter::empty().nan_max(), 0.0);
        for at in 0..3 {
            let mut v = [1.0, 2.0, 3.0];
            v[at] = f64::NAN;
            assert!(v.into_iter().nan_max().is_nan(), "NaN at {at}");
        }
    }

    #[test]
    fn short_and_exact() {
        let cases = [
            (1e300, "1e300"),
            (-1.5e-150, "-1.5e-150"),
            (0.024, "0.024"),
            (43.0, "43"),
            (1e6, "1e6"),
            (f64::NAN, "NaN"),
            (f64::NEG_INFINITY, "-inf"),
            (0.1 + 0.2, "0.30000000000000004"),
        ];
        for (x, text) in cases {
            assert_eq!(Num(x).to_string(), text);
            if x.is_finite() {
                assert_eq!(text.parse::<f64>().unwrap(), x);
            }
        }
    }
}
