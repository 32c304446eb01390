//! Exact first derivatives by forward-mode automatic differentiation: the equations of
//! motion are written once over a [`Scalar`]; evaluated with `f64` they are the model,
//! with [`Dual`] they also give the directional derivative along a seed, exact to
//! rounding (no step size, no truncation error). This is what
//! `fmi2GetDirectionalDerivative` and the Jacobian at any state use.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A real number the equations of motion can be evaluated in: `f64`, or [`Dual`].
/// Mixed operations with `f64` constants keep the `f64` evaluation bit-identical to
/// code written on `f64` alone.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivative).
    fn constant(c: f64) -> Self;
    /// The value (dropping the derivative).
    fn value(self) -> f64;
    /// f(self) for a function known only by its value `f` and slope `df` at `self`'s
    /// value (a terrain profile): the chain rule without evaluating f in `Self`.
    fn lift(self, f: f64, df: f64) -> Self;
    /// √self.
    fn sqrt(self) -> Self;
    /// (sin self, cos self).
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x).
    fn atan2(self, x: Self) -> Self;
    /// ln(self).
    fn ln(self) -> Self;
    /// Whether the derivative part is zero (always for `f64`).
    fn is_constant(self) -> bool;
}

impl Scalar for f64 {
    #[inline]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn lift(self, f: f64, _df: f64) -> Self {
        f
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline]
    fn is_constant(self) -> bool {
        true
    }
}

/// A value and its derivative along one direction: v + d ε with ε² = 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: f64,
    /// The derivative along the seed direction.
    pub d: f64,
}

impl Dual {
    /// A variable with value `v` moving at rate `d` along the seed.
    pub const fn new(v: f64, d: f64) -> Self {
        Dual { v, d }
    }
}

impl Scalar for Dual {
    #[inline]
    fn constant(c: f64) -> Self {
        Dual { v: c, d: 0.0 }
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    #[inline]
    fn lift(self, f: f64, df: f64) -> Self {
        Dual {
            v: f,
            d: df * self.d,
        }
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        Dual {
            v: s,
            d: self.d / (2.0 * s),
        }
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (
            Dual {
                v: s,
                d: c * self.d,
            },
            Dual {
                v: c,
                d: -s * self.d,
            },
        )
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let r2 = x.v * x.v + self.v * self.v;
        Dual {
            v: self.v.atan2(x.v),
            d: (x.v * self.d - self.v * x.d) / r2,
        }
    }
    #[inline]
    fn ln(self) -> Self {
        Dual {
            v: self.v.ln(),
            d: self.d / self.v,
        }
    }
    #[inline]
    fn is_constant(self) -> bool {
        self.d == 0.0
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual::new(self.v + o.v, self.d + o.d)
    }
}
impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual::new(self.v - o.v, self.d - o.d)
    }
}
impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual::new(self.v * o.v, self.d * o.v + self.v * o.d)
    }
}
impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.v / o.v;
        Dual::new(q, (self.d - q * o.d) / o.v)
    }
}
impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual::new(-self.v, -self.d)
    }
}
impl Add<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, c: f64) -> Dual {
        Dual::new(self.v + c, self.d)
    }
}
impl Sub<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, c: f64) -> Dual {
        Dual::new(self.v - c, self.d)
    }
}
impl Mul<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, c: f64) -> Dual {
        Dual::new(self.v * c, self.d * c)
    }
}
impl Div<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, c: f64) -> Dual {
        Dual::new(self.v / c, self.d / c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_the_elementary_functions() {
        let x = Dual::new(0.7, 1.0);
        let (s, c) = x.sin_cos();
        assert_eq!((s.d, c.d), (0.7f64.cos(), -0.7f64.sin()));
        assert!((x.sqrt().d - 0.5 / 0.7f64.sqrt()).abs() < 1e-15);
        let q = Dual::constant(1.0) / x;
        assert!((q.d + 1.0 / 0.49).abs() < 1e-14);
        let a = x.atan2(Dual::constant(2.0));
        assert!((a.d - 2.0 / (4.0 + 0.49)).abs() < 1e-15);
        assert_eq!(x.lift(5.0, 3.0), Dual::new(5.0, 3.0));
        assert!((x.ln().d - 1.0 / 0.7).abs() < 1e-15);
        assert!(!x.is_constant() && Dual::constant(2.0).is_constant());
    }
}
