//! The law interval arithmetic rests on: evaluated on intervals, every operation and the
//! model's equations of motion contain the f64 result at every point of the inputs.
//! Random intervals (widths from 1e-12 to 10, bounds up to ±1e3) and random points in them.

use proptest::prelude::*;
use twr_model::dual::Scalar;
use twr_model::interval::Interval;
use twr_model::terrain::Incline;
use twr_model::{Params, Robot};

/// An interval and a point inside it.
fn interval_and_point(scale: f64) -> impl Strategy<Value = (Interval, f64)> {
    (-scale..scale, -12.0f64..1.0, 0.0f64..=1.0).prop_map(|(lo, log_width, t)| {
        let hi = lo + 10f64.powf(log_width);
        let x = (lo + t * (hi - lo)).clamp(lo, hi);
        (Interval::new(lo, hi).unwrap(), x)
    })
}

fn encloses(i: Interval, x: f64) -> bool {
    x.is_nan() || i.contains(x)
}

/// Whether the real number `value + error` (exactly, as the error-free transformations
/// give it) is in `i`: a test of the outward rounding itself, which an f64 evaluation at
/// the same point cannot see (it is rounded the same way).
fn holds_exactly(i: Interval, value: f64, error: f64) -> bool {
    let above_lo = i.lo() < value || (i.lo() == value && error >= 0.0);
    let below_hi = value < i.hi() || (value == i.hi() && error <= 0.0);
    above_lo && below_hi
}

/// x + y = s + e exactly (Knuth's TwoSum).
fn two_sum(x: f64, y: f64) -> (f64, f64) {
    let s = x + y;
    let z = s - x;
    (s, (x - (s - z)) + (y - z))
}

proptest! {
    #[test]
    fn arithmetic_encloses_every_point((a, x) in interval_and_point(1e3), (b, y) in interval_and_point(1e3)) {
        prop_assert!(encloses(a + b, x + y));
        prop_assert!(encloses(a - b, x - y));
        prop_assert!(encloses(a * b, x * y));
        prop_assert!(encloses(a / b, x / y), "{a:?} / {b:?} at {x} / {y}");
        prop_assert!(encloses(-a, -x));
        prop_assert!(encloses(a * 3.7 + 1.1, x * 3.7 + 1.1));
    }

    /// The exact sum, difference, product and quotient at the corners and at a point
    /// inside (error-free transformations: TwoSum; the product's and the quotient's
    /// remainders by fused multiply-add).
    #[test]
    fn arithmetic_encloses_the_exact_results((a, x) in interval_and_point(1e3), (b, y) in interval_and_point(1e3)) {
        for (u, v) in [(a.lo(), b.lo()), (a.lo(), b.hi()), (a.hi(), b.lo()), (a.hi(), b.hi()), (x, y)] {
            let (s, e) = two_sum(u, v);
            prop_assert!(holds_exactly(a + b, s, e), "{a:?} + {b:?} at {u} + {v}");
            let (d, e) = two_sum(u, -v);
            prop_assert!(holds_exactly(a - b, d, e), "{a:?} - {b:?} at {u} - {v}");
            let p = u * v;
            prop_assert!(holds_exactly(a * b, p, u.mul_add(v, -p)), "{a:?} * {b:?} at {u} * {v}");
            if v != 0.0 {
                // u / v = q + r / v exactly, r = u - q v; only the sign of r / v matters.
                let q = u / v;
                let r = (-q).mul_add(v, u);
                prop_assert!(holds_exactly(a / b, q, r / v), "{a:?} / {b:?} at {u} / {v}");
            }
        }
        if x >= 0.0 {
            // sqrt(x) = s + e with the sign of e that of x - s² (exactly by FMA).
            let s = x.sqrt();
            prop_assert!(holds_exactly(a.sqrt(), s, (-s).mul_add(s, x)));
        }
    }

    #[test]
    fn elementary_functions_enclose_every_point((a, x) in interval_and_point(50.0), (b, y) in interval_and_point(50.0)) {
        let (s, c) = a.sin_cos();
        prop_assert!(s.contains(x.sin()) && c.contains(x.cos()), "{a:?} at {x}");
        prop_assert!(encloses(a.sqrt(), x.sqrt()));
        prop_assert!(encloses(a.ln(), x.ln()));
        prop_assert!(encloses(b.atan2(a), y.atan2(x)));
    }

    /// ẍ, θ̈, ẅ of the robot on an incline, over a box of (θ, θ̇, ẋ, T) around a state:
    /// the interval result holds the f64 model at random points of the box.
    #[test]
    fn the_equations_of_motion_enclose_every_point_of_a_box(
        slope in -0.3f64..0.3,
        centre in (-1.2f64..1.2, -3.0f64..3.0, -2.0f64..2.0, -30.0f64..30.0),
        half in (1e-9f64..0.05, 1e-9f64..0.2, 1e-9f64..0.2, 1e-9f64..2.0),
        t in (0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0),
    ) {
        let robot = Robot::new(Params::table_2_1(), Incline::new(slope).unwrap()).unwrap();
        let box_of = |c: f64, h: f64| Interval::new(c - h, c + h).unwrap();
        let (theta, theta_dot, x_dot, torque) = (
            box_of(centre.0, half.0),
            box_of(centre.1, half.1),
            box_of(centre.2, half.2),
            box_of(centre.3, half.3),
        );
        // A plane: the geometry is the same everywhere, constants on any Scalar.
        let geometry = robot.geometry(0.0);
        let (sin_t, cos_t) = theta.sin_cos();
        let enclosure = robot.accelerations_of(&geometry.lifted(), sin_t, cos_t, x_dot, theta_dot, torque);
        let at = |i: Interval, s: f64| i.lo() + s * (i.hi() - i.lo());
        let point = (at(theta, t.0), at(theta_dot, t.1), at(x_dot, t.2), at(torque, t.3));
        let (s, c) = point.0.sin_cos();
        let exact = robot.accelerations_of(&geometry, s, c, point.2, point.1, point.3);
        prop_assert!(enclosure.x_ddot.contains(exact.x_ddot), "{:?} ∌ {}", enclosure.x_ddot, exact.x_ddot);
        prop_assert!(enclosure.theta_ddot.contains(exact.theta_ddot));
        prop_assert!(enclosure.w_ddot.contains(exact.w_ddot));
        // And it is no vacuous enclosure: a box of 1e-9 gives an interval of width ~1e-6 at most.
        if half.0.max(half.1).max(half.2).max(half.3) < 1e-8 {
            prop_assert!(enclosure.theta_ddot.width() < 1e-5, "{:?}", enclosure.theta_ddot);
        }
    }
}

/// The state derivative of `robot` (a plane) with the torque held at `torque`, on intervals.
fn field(
    robot: &Robot<Incline>,
    torque: Interval,
) -> impl Fn(&[Interval; 5]) -> [Interval; 5] + '_ {
    let g = robot.geometry(0.0).lifted::<Interval>();
    let r = robot.params().r;
    move |y: &[Interval; 5]| {
        let (s, c) = y[2].sin_cos();
        let a = robot.accelerations_of(&g, s, c, y[1], y[3], torque);
        [y[1], a.x_ddot, y[3], a.theta_ddot, g.sigma * y[1] / r]
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// One communication step (1 ms, the torque held): the Picard enclosure holds the
    /// accurately integrated solution from random points of the start box at a third, two
    /// thirds and the end of the step, and the end box is no vacuous bound.
    #[test]
    fn a_validated_step_encloses_the_flow(
        slope in -0.1f64..0.1,
        centre in (-1.0f64..1.0, -2.0f64..2.0, -2.0f64..2.0, -20.0f64..20.0),
        log_half in -7.0f64..-3.0,
        t in (0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0),
    ) {
        use twr_model::dopri5::{Dopri5, Tolerance};
        use twr_model::interval::picard_step;
        let robot = Robot::new(Params::table_2_1(), Incline::new(slope).unwrap()).unwrap();
        let half = 10f64.powf(log_half);
        let around = |c: f64| Interval::new(c - half, c + half).unwrap();
        let y0 = [around(0.0), around(centre.1), around(centre.0), around(centre.2), around(0.0)];
        let h = 1e-3;
        let torque = centre.3;
        let (during, end) = picard_step(field(&robot, Interval::point(torque)), &y0, h)
            .expect("a 1 ms step from a small box has an enclosure");
        let at = |i: Interval, s: f64| i.lo() + s * (i.hi() - i.lo());
        let start = [at(y0[0], t.0), at(y0[1], t.1), at(y0[2], t.2), at(y0[3], t.0), at(y0[4], t.1)];
        let mut f = |_t: f64, y: &[f64; 5]| robot.derivative(y, torque);
        let mut solver = Dopri5::new(Tolerance { rtol: 1e-13, atol: 1e-15 }).unwrap();
        for fraction in [1.0 / 3.0, 2.0 / 3.0, 1.0] {
            let y = solver.integrate(&mut f, 0.0, &start, fraction * h).unwrap();
            for i in 0..5 {
                prop_assert!(during[i].contains(y[i]), "component {i} at {fraction} h: {:?} ∌ {}", during[i], y[i]);
            }
            if fraction == 1.0 {
                for i in 0..5 {
                    prop_assert!(end[i].contains(y[i]), "component {i} at h: {:?} ∌ {}", end[i], y[i]);
                    prop_assert!(end[i].width() < 2.0 * y0[i].width() + 0.05 * h, "{i}: {:?} from {:?}", end[i], y0[i]);
                }
            }
        }
    }
}

proptest! {
    /// Forward mode over intervals encloses forward mode at every point: the equations of
    /// motion in `IntervalDual` on a box, with a seed box, hold the `Dual` value and
    /// directional derivative at random points of the box and the seed (what the
    /// Jacobian enclosures of `twr_control::proof` rest on).
    #[test]
    fn interval_derivatives_enclose_the_point_derivatives(
        centre in (-1.2f64..1.2, -3.0f64..3.0, -2.0f64..2.0, -20.0f64..20.0),
        seed in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0, -10.0f64..10.0),
        log_half in -9.0f64..-1.0,
        t in (0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0, 0.0f64..=1.0),
        slope in -0.2f64..0.2,
    ) {
        use twr_model::dual::Dual;
        use twr_model::interval::IntervalDual;
        let robot = Robot::new(Params::table_2_1(), Incline::new(slope).unwrap()).unwrap();
        let half = 10f64.powf(log_half);
        let around = |c: f64| Interval::new(c - half, c + half).unwrap();
        let at = |i: Interval, s: f64| i.lo() + s * (i.hi() - i.lo());
        let boxes = [around(centre.0), around(centre.1), around(centre.2), around(centre.3)];
        let seeds = [around(seed.0), around(seed.1), around(seed.2), around(seed.3)];
        let v = |i: usize| IntervalDual::new(boxes[i], seeds[i]);
        let (theta, theta_dot, x_dot, torque) = (v(0), v(1), v(2), v(3));
        let g = robot.geometry(0.0);
        let (s, c) = theta.sin_cos();
        let enclosure = robot.accelerations_of(&g.lifted(), s, c, x_dot, theta_dot, torque);
        let ts = [t.0, t.1, t.2, t.3];
        let p = |i: usize| Dual::new(at(boxes[i], ts[i]), at(seeds[i], ts[(i + 1) % 4]));
        let (theta, theta_dot, x_dot, torque) = (p(0), p(1), p(2), p(3));
        let (s, c) = theta.sin_cos();
        let exact = robot.accelerations_of(&g.lifted(), s, c, x_dot, theta_dot, torque);
        for (e, x) in [(enclosure.x_ddot, exact.x_ddot), (enclosure.theta_ddot, exact.theta_ddot)] {
            prop_assert!(e.v.contains(x.v), "{:?} ∌ {}", e.v, x.v);
            prop_assert!(e.d.contains(x.d), "{:?} ∌ {}", e.d, x.d);
        }
        if half < 1e-8 {
            prop_assert!(enclosure.theta_ddot.d.width() < 1e-4, "{:?}", enclosure.theta_ddot.d);
        }
    }
}
