//! Closed intervals of reals with outward rounding, as a [`Scalar`]: the model's equations
//! (written once over `Scalar`) evaluated on a box give a box that contains the value at
//! every point of it. The ground for proofs by interval arithmetic (the certified basins
//! as proofs, issue 31); nothing in the FMUs uses it.
//!
//! Rounding: each operation is done in round-to-nearest and its bounds are then moved
//! outward (one ulp for `+ − × ÷` and √, whose round-to-nearest results are within half an
//! ulp; four ulps for sin, cos, ln and atan2, taken from the platform's library). So an
//! enclosure holds as long as those functions are within four ulps of the exact value,
//! which glibc's are on x86-64 (its manual lists at most 1-2 ulp); a correctly rounded
//! library would remove even that assumption. We wrote this rather than take the
//! `inari` crate: inari 2.0 needs `-Ctarget-cpu=haswell` for the whole build (a
//! `compile_error!` otherwise; our FMUs are built portable) and GMP and MPFR compiled from
//! C (m4 and minutes of build).
//!
//! An interval that cannot be bounded (a division by an interval holding 0, a NaN) is the
//! whole line, [`Interval::ENTIRE`]: never a wrong enclosure, at worst a useless one.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::dual::Scalar;

/// The closed interval [lo, hi] (lo ≤ hi; infinite bounds allowed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

fn down(x: f64, ulps: u32) -> f64 {
    (0..ulps).fold(x, |x, _| x.next_down())
}

fn up(x: f64, ulps: u32) -> f64 {
    (0..ulps).fold(x, |x, _| x.next_up())
}

/// The ulps by which a bound of a library function (sin, cos, ln, atan2) is moved out.
const LIBRARY_ULPS: u32 = 4;

impl Interval {
    /// The whole real line.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// [lo, hi]; `None` unless lo ≤ hi (a NaN bound included).
    pub fn new(lo: f64, hi: f64) -> Option<Interval> {
        (lo <= hi).then_some(Interval { lo, hi })
    }

    /// The interval [x, x] (a NaN gives [`Interval::ENTIRE`]).
    pub fn point(x: f64) -> Interval {
        Interval::new(x, x).unwrap_or(Interval::ENTIRE)
    }

    /// [lo, hi] moved outward by `ulps`; the whole line if a bound is NaN.
    fn outward(lo: f64, hi: f64, ulps: u32) -> Interval {
        Interval::new(down(lo, ulps), up(hi, ulps)).unwrap_or(Interval::ENTIRE)
    }

    /// Lower bound.
    pub fn lo(self) -> f64 {
        self.lo
    }

    /// Upper bound.
    pub fn hi(self) -> f64 {
        self.hi
    }

    /// hi − lo (rounded up).
    pub fn width(self) -> f64 {
        up(self.hi - self.lo, 1)
    }

    /// Whether `x` is in it.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether every point of `other` is in it.
    pub fn encloses(self, other: Interval) -> bool {
        self.lo <= other.lo && other.hi <= self.hi
    }

    /// The smallest interval holding both.
    pub fn hull(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The midpoint (finite bounds), else a finite point of it (0 for the whole line).
    pub fn mid(self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => self.lo + (self.hi - self.lo) * 0.5,
            (true, false) => self.lo.max(0.0),
            (false, true) => self.hi.min(0.0),
            (false, false) => 0.0,
        }
    }

    /// The hull of the four corner results of × or ÷, moved out by one ulp; the whole
    /// line if one is NaN (0 × ∞, ∞ / ∞: no bound is known).
    fn of_corners(c: [f64; 4]) -> Interval {
        if c.iter().any(|x| x.is_nan()) {
            return Interval::ENTIRE;
        }
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::outward(lo, hi, 1)
    }

    /// The range of a function over the interval from its values at the ends and whether
    /// a maximum (+1) or minimum (−1) of the unit-amplitude wave lies inside.
    fn wave(self, f: fn(f64) -> f64, max_at: f64) -> Interval {
        use std::f64::consts::{PI, TAU};
        if !(self.lo.is_finite() && self.hi.is_finite()) || self.hi - self.lo >= TAU {
            return Interval { lo: -1.0, hi: 1.0 };
        }
        let (a, b) = (f(self.lo), f(self.hi));
        let mut out = Interval::outward(a.min(b), a.max(b), LIBRARY_ULPS);
        // Is there a point max_at + 2kπ (or its minimum, + π) in [lo, hi]? Decided on a
        // slightly widened interval: including one that is not there only widens.
        let slack = 1e-12 * self.lo.abs().max(self.hi.abs()).max(1.0);
        let holds = |phase: f64| {
            let k = ((self.lo - slack - phase) / TAU).ceil();
            phase + k * TAU <= self.hi + slack
        };
        if holds(max_at) {
            out.hi = 1.0;
        }
        if holds(max_at + PI) {
            out.lo = -1.0;
        }
        Interval {
            lo: out.lo.max(-1.0),
            hi: out.hi.min(1.0),
        }
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval::outward(self.lo + o.lo, self.hi + o.hi, 1)
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval::outward(self.lo - o.hi, self.hi - o.lo, 1)
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        Interval::of_corners([
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ])
    }
}

impl Div for Interval {
    type Output = Interval;
    fn div(self, o: Interval) -> Interval {
        if o.contains(0.0) {
            return Interval::ENTIRE;
        }
        Interval::of_corners([
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ])
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Add<f64> for Interval {
    type Output = Interval;
    fn add(self, c: f64) -> Interval {
        self + Interval::point(c)
    }
}

impl Sub<f64> for Interval {
    type Output = Interval;
    fn sub(self, c: f64) -> Interval {
        self - Interval::point(c)
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    fn mul(self, c: f64) -> Interval {
        self * Interval::point(c)
    }
}

impl Div<f64> for Interval {
    type Output = Interval;
    fn div(self, c: f64) -> Interval {
        self / Interval::point(c)
    }
}

impl Scalar for Interval {
    fn constant(c: f64) -> Self {
        Interval::point(c)
    }

    /// The midpoint.
    fn value(self) -> f64 {
        self.mid()
    }

    /// A function known by its value and slope at one point bounds nothing over an
    /// interval of positive width: the whole line (a terrain must be bounded over the box
    /// by its caller, e.g. `ContactGeometry::of_derivatives` with ranges of f … f''').
    fn lift(self, f: f64, _df: f64) -> Self {
        if self.lo == self.hi {
            Interval::point(f)
        } else {
            Interval::ENTIRE
        }
    }

    fn sqrt(self) -> Self {
        if self.hi < 0.0 || self.hi.is_nan() {
            return Interval::ENTIRE;
        }
        let lo = self.lo.max(0.0).sqrt();
        Interval {
            lo: down(lo, 1).max(0.0),
            hi: up(self.hi.sqrt(), 1),
        }
    }

    fn sin_cos(self) -> (Self, Self) {
        use std::f64::consts::FRAC_PI_2;
        (self.wave(f64::sin, FRAC_PI_2), self.wave(f64::cos, 0.0))
    }

    /// atan2(self, x): exact corner bounds where x > 0 (atan2 is monotone in each
    /// argument there), else [−π, π].
    fn atan2(self, x: Self) -> Self {
        let pi = Interval::outward(-std::f64::consts::PI, std::f64::consts::PI, 1);
        if x.lo <= 0.0 || !(self.lo.is_finite() && self.hi.is_finite() && x.hi.is_finite()) {
            return pi;
        }
        let corners = [
            self.lo.atan2(x.lo),
            self.lo.atan2(x.hi),
            self.hi.atan2(x.lo),
            self.hi.atan2(x.hi),
        ];
        let lo = corners.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = corners.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::outward(lo, hi, LIBRARY_ULPS)
    }

    fn ln(self) -> Self {
        if self.hi <= 0.0 || self.hi.is_nan() {
            return Interval::ENTIRE;
        }
        let lo = if self.lo <= 0.0 {
            f64::NEG_INFINITY
        } else {
            down(self.lo.ln(), LIBRARY_ULPS)
        };
        Interval {
            lo,
            hi: up(self.hi.ln(), LIBRARY_ULPS),
        }
    }

    /// Whether it is a single point.
    fn is_constant(self) -> bool {
        self.lo == self.hi
    }
}

/// An interval value and an interval derivative along one direction: evaluated on a
/// box, the equations give a box for the value and one for the exact directional
/// derivative at every point of it (forward-mode differentiation over intervals). What a
/// validated enclosure of the variational equation, and so of a Jacobian over a box, needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntervalDual {
    /// The value.
    pub v: Interval,
    /// The derivative along the seed.
    pub d: Interval,
}

impl IntervalDual {
    /// A variable: value box `v`, derivative seed `d`.
    pub fn new(v: Interval, d: Interval) -> IntervalDual {
        IntervalDual { v, d }
    }
}

impl Add for IntervalDual {
    type Output = IntervalDual;
    fn add(self, o: IntervalDual) -> IntervalDual {
        IntervalDual::new(self.v + o.v, self.d + o.d)
    }
}

impl Sub for IntervalDual {
    type Output = IntervalDual;
    fn sub(self, o: IntervalDual) -> IntervalDual {
        IntervalDual::new(self.v - o.v, self.d - o.d)
    }
}

impl Mul for IntervalDual {
    type Output = IntervalDual;
    fn mul(self, o: IntervalDual) -> IntervalDual {
        IntervalDual::new(self.v * o.v, self.v * o.d + self.d * o.v)
    }
}

impl Div for IntervalDual {
    type Output = IntervalDual;
    /// (a/b)' = (a' − (a/b) b') / b: at each point a/b lies in the value box.
    fn div(self, o: IntervalDual) -> IntervalDual {
        let v = self.v / o.v;
        IntervalDual::new(v, (self.d - v * o.d) / o.v)
    }
}

impl Neg for IntervalDual {
    type Output = IntervalDual;
    fn neg(self) -> IntervalDual {
        IntervalDual::new(-self.v, -self.d)
    }
}

impl Add<f64> for IntervalDual {
    type Output = IntervalDual;
    fn add(self, c: f64) -> IntervalDual {
        IntervalDual::new(self.v + c, self.d)
    }
}

impl Sub<f64> for IntervalDual {
    type Output = IntervalDual;
    fn sub(self, c: f64) -> IntervalDual {
        IntervalDual::new(self.v - c, self.d)
    }
}

impl Mul<f64> for IntervalDual {
    type Output = IntervalDual;
    fn mul(self, c: f64) -> IntervalDual {
        IntervalDual::new(self.v * c, self.d * c)
    }
}

impl Div<f64> for IntervalDual {
    type Output = IntervalDual;
    fn div(self, c: f64) -> IntervalDual {
        IntervalDual::new(self.v / c, self.d / c)
    }
}

impl Scalar for IntervalDual {
    fn constant(c: f64) -> Self {
        IntervalDual::new(Interval::point(c), Interval::point(0.0))
    }

    fn value(self) -> f64 {
        self.v.mid()
    }

    /// Known by its value and slope at one point: exact for a point value box, the whole
    /// line otherwise (as [`Interval`]'s).
    fn lift(self, f: f64, df: f64) -> Self {
        if self.v.lo == self.v.hi {
            IntervalDual::new(Interval::point(f), self.d * df)
        } else {
            IntervalDual::new(Interval::ENTIRE, Interval::ENTIRE)
        }
    }

    fn sqrt(self) -> Self {
        let v = self.v.sqrt();
        IntervalDual::new(v, self.d / (v * 2.0))
    }

    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.v.sin_cos();
        (
            IntervalDual::new(s, c * self.d),
            IntervalDual::new(c, -(s * self.d)),
        )
    }

    fn atan2(self, x: Self) -> Self {
        let v = self.v.atan2(x.v);
        let d = (x.v * self.d - self.v * x.d) / (x.v * x.v + self.v * self.v);
        IntervalDual::new(v, d)
    }

    fn ln(self) -> Self {
        IntervalDual::new(self.v.ln(), self.d / self.v)
    }

    fn is_constant(self) -> bool {
        self.d == Interval::point(0.0)
    }
}

/// A validated enclosure of one step of the flow of ẏ = f(y) from the box `y0` over
/// [0, h]: `Some((during, end))` with every solution from `y0` inside `during` for all of
/// [0, h] and inside `end` at h, or `None` if no enclosure was found (the step too long
/// for the box, or f unbounded on it).
///
/// The a-priori enclosure of the Picard-Lindelöf argument: a box B with
/// y0 + [0, h] f(B) ⊆ B holds every solution over the step (it cannot leave B without
/// first leaving y0 + [0, t] f(B) ⊆ B). B is searched by inflating the first guess
/// y0 + [0, h] f(y0). At h, each component satisfies y_i(h) = y0_i + h f_i(y(τ_i)) for
/// some τ_i in [0, h] (the mean value theorem), so `end` = y0 + h f(during), intersected
/// with `during`.
pub fn picard_step<const N: usize>(
    f: impl Fn(&[Interval; N]) -> [Interval; N],
    y0: &[Interval; N],
    h: f64,
) -> Option<([Interval; N], [Interval; N])> {
    let span = Interval { lo: 0.0, hi: h };
    let image = |b: &[Interval; N]| {
        let d = f(b);
        std::array::from_fn(|i| y0[i] + span * d[i])
    };
    let mut guess = image(y0);
    for _ in 0..20 {
        // Inflate: 10 % of the width and a little more (relative, and an absolute floor
        // for components near 0 that the others' widths feed), so that a fixed point is
        // inside.
        let inflated: [Interval; N] = std::array::from_fn(|i| {
            let g = guess[i];
            let pad = 0.1 * g.width() + 1e-12 * g.lo.abs().max(g.hi.abs()) + 1e-14;
            Interval::outward(g.lo - pad, g.hi + pad, 1)
        });
        let next = image(&inflated);
        if next.iter().any(|i| !(i.lo.is_finite() && i.hi.is_finite())) {
            return None;
        }
        if (0..N).all(|i| inflated[i].encloses(next[i])) {
            let during = next;
            let d = f(&during);
            let end = std::array::from_fn(|i| {
                let e = y0[i] + d[i] * h;
                Interval {
                    lo: e.lo.max(during[i].lo),
                    hi: e.hi.min(during[i].hi),
                }
            });
            return Some((during, end));
        }
        guess = std::array::from_fn(|i| inflated[i].hull(next[i]));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_cannot_be_bounded_is_the_whole_line() {
        let one = Interval::point(1.0);
        let around_zero = Interval::new(-1.0, 1.0).unwrap();
        assert_eq!(one / around_zero, Interval::ENTIRE);
        assert_eq!(Interval::point(0.0) * Interval::ENTIRE, Interval::ENTIRE);
        assert_eq!(Interval::point(f64::NAN), Interval::ENTIRE);
        assert_eq!(Interval::new(2.0, 1.0), None);
        assert_eq!(Interval::point(-1.0).sqrt(), Interval::ENTIRE);
        assert_eq!(around_zero.lift(3.0, 1.0), Interval::ENTIRE);
        assert_eq!(Interval::point(2.0).lift(3.0, 1.0), Interval::point(3.0));
    }

    #[test]
    fn the_waves_reach_their_extremes_inside() {
        use std::f64::consts::PI;
        let (s, c) = Interval::new(1.0, 2.0).unwrap().sin_cos();
        assert_eq!(s.hi(), 1.0, "sin peaks at pi/2 in [1, 2]");
        assert!(s.lo() <= 1f64.sin() && s.lo() > 0.84);
        assert!(c.lo() <= 2f64.cos() && c.hi() >= 1f64.cos() && c.hi() < 0.55);
        let (s, c) = Interval::new(3.0 * PI - 0.1, 3.0 * PI + 0.1)
            .unwrap()
            .sin_cos();
        assert_eq!(c.lo(), -1.0);
        assert!(s.hi() < 0.11 && s.lo() > -0.11);
        assert_eq!(
            Interval::new(0.0, 7.0).unwrap().sin_cos().0,
            Interval::new(-1.0, 1.0).unwrap()
        );
    }
}
