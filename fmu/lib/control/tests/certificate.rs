//! The certified basins: points drawn at random inside a certified set converge in the
//! real sampled loop (the plant's warm-started integrator, as in TwrPlant), never
//! saturating, slipping or lifting; points on its boundary see V decrease over a step.

use std::sync::OnceLock;

use nalgebra::DVector;
use proptest::prelude::*;
use twr_control::{
    Baseline, BaselineParams, Certificate, Controller, Lfbc, LfbcParams, LoopController,
    Measurement, SampledLoop, Sampling,
};
use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::Incline;
use twr_model::{Params, Robot, State};

const H: f64 = 1e-3;
const MU: f64 = 0.8;
const TOL: Tolerance = Tolerance {
    rtol: 1e-8,
    atol: 1e-11,
};

fn sampled<C: LoopController>(c: C) -> SampledLoop<C> {
    SampledLoop::new(Params::TABLE_2_1, 0.0, c, MU, 1e4, 0.0, H, TOL).unwrap()
}

fn baseline() -> &'static (SampledLoop<Baseline>, Certificate) {
    static CELL: OnceLock<(SampledLoop<Baseline>, Certificate)> = OnceLock::new();
    CELL.get_or_init(|| {
        let l = sampled(Baseline::new(&BaselineParams::DEFAULT).unwrap());
        let c = l.certify(Sampling::for_dim(4)).unwrap();
        (l, c)
    })
}

/// Table 2-1's motors: |T| ≤ 1.911 N m binds close to the equilibrium.
const MOTORS: f64 = 1.911;

fn baseline_with_motors() -> &'static (SampledLoop<Baseline>, Certificate) {
    static CELL: OnceLock<(SampledLoop<Baseline>, Certificate)> = OnceLock::new();
    CELL.get_or_init(|| {
        let b = Baseline::new(&BaselineParams {
            t_max: MOTORS,
            ..BaselineParams::DEFAULT
        })
        .unwrap();
        let l = SampledLoop::new(Params::TABLE_2_1, 0.0, b, MU, MOTORS, 0.0, H, TOL).unwrap();
        let c = l.certify(Sampling::for_dim(4)).unwrap();
        (l, c)
    })
}

fn lfbc() -> &'static (SampledLoop<Lfbc>, Certificate) {
    static CELL: OnceLock<(SampledLoop<Lfbc>, Certificate)> = OnceLock::new();
    CELL.get_or_init(|| {
        let l = sampled(Lfbc::new(&LfbcParams::DEFAULT).unwrap());
        let c = l.certify(Sampling::for_dim(3)).unwrap();
        (l, c)
    })
}

/// The state at fraction `radius` (of the boundary, in V's square root) along the
/// direction of `gauss` (normal draws: uniform on the sphere of Y = L (X − X_e)).
fn point(c: &Certificate, gauss: &[f64], radius: f64) -> Vec<f64> {
    let n = c.dim;
    let u = DVector::from_fn(n, |i, _| gauss[i]).normalize();
    let l = c.p.clone().cholesky().unwrap().l().transpose();
    let dx = l.try_inverse().unwrap() * u * (radius * c.level.sqrt());
    (0..n).map(|i| c.equilibrium[i] + dx[i]).collect()
}

/// Runs the loop from `x` with one warm-started plant integrator, like TwrPlant in a
/// co-simulation, for `steps` steps; checks V falls at every step and no limit acts;
/// returns V at the end over V at the start.
fn run<C: LoopController>(c: &Certificate, controller: &C, x: &[f64], steps: usize) -> f64 {
    let k = C::LOOP_STATE;
    let mut law = controller.clone();
    let mut saved = vec![0.0; C::STATE_LEN];
    law.save(&mut saved);
    saved[..k].copy_from_slice(&x[..k]);
    law.restore(&saved);
    let robot = Robot::new(Params::TABLE_2_1, Incline::new(0.0).unwrap()).unwrap();
    let start = State {
        x: 0.0,
        x_dot: x[k],
        theta: x[k + 1],
        theta_dot: x[k + 2],
        phi: 0.0,
    };
    let mut plant = Stepper::new(robot, TOL, start).unwrap();
    let v0 = c.value(x);
    let mut v = v0;
    for step in 0..steps {
        let s = plant.state();
        let m = Measurement {
            x_dot: s.x_dot,
            theta: s.theta,
            theta_dot: s.theta_dot,
            alpha: 0.0,
            phi: s.phi,
            v_ref: 0.0,
        };
        let torque = law.torque(&m);
        let contact = plant.contact_forces(torque);
        assert!(torque.abs() < 1e4, "saturated at step {step}");
        assert!(contact.normal > 0.0, "lifted at step {step}");
        assert!(!contact.slipping(MU), "slipped at step {step}: {contact:?}");
        let end = plant.step(torque, step as f64 * H, H, true).unwrap();
        assert_eq!(end, StepEnd::Complete, "fell at step {step}");
        law.advance(&m, H);
        law.save(&mut saved);
        let s = plant.state();
        let mut next = saved[..k].to_vec();
        next.extend([s.x_dot, s.theta, s.theta_dot]);
        let v_next = c.value(&next);
        // Below 1e-12 of the start, V is at the integrator's noise.
        if v > 1e-12 * v0 {
            assert!(v_next < v, "V rose at step {step}: {v} -> {v_next}");
        }
        v = v_next;
    }
    v / v0
}

fn boundary_decrease<C: LoopController>(l: &SampledLoop<C>, c: &Certificate, x: &[f64]) {
    let s = l.step(x);
    assert!(
        s.torque.abs() < l.torque_limit(),
        "saturated on the boundary: {}",
        s.torque
    );
    assert!(!s.fell);
    let (v, v_next) = (c.value(x), c.value(&s.next[..c.dim]));
    assert!((v / c.level - 1.0).abs() < 1e-9);
    assert!(v_next < v, "V rose on the boundary: {v} -> {v_next}");
    assert!(s.contact.normal > 0.0 && !s.contact.slipping(MU));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Inside the baseline's certified set: V falls at every step and the state comes
    /// within 1e-3 of X_e in V after 20 s (slowest pair |z| = 0.99978 per step).
    #[test]
    fn baseline_inside_converges(g in prop::array::uniform4(-1.0f64..1.0), r in 0.05f64..1.0) {
        prop_assume!(g.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let (l, c) = baseline();
        let x = point(c, &g, r.powf(0.25));
        let _ = l;
        let ratio = run(c, &Baseline::new(&BaselineParams::DEFAULT).unwrap(), &x, 20_000);
        prop_assert!(ratio < 1e-3, "V(20 s)/V(0) = {ratio}");
    }

    /// Inside the LFBC's certified set, the same within 10 s.
    #[test]
    fn lfbc_inside_converges(g in prop::array::uniform3(-1.0f64..1.0), r in 0.05f64..1.0) {
        prop_assume!(g.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let (_, c) = lfbc();
        let x = point(c, &g, r.powf(1.0 / 3.0));
        let ratio = run(c, &Lfbc::new(&LfbcParams::DEFAULT).unwrap(), &x, 10_000);
        prop_assert!(ratio < 1e-3, "V(10 s)/V(0) = {ratio}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// On the boundary V = c: V decreases over the step, no slip, no lift.
    #[test]
    fn baseline_boundary_decreases(g in prop::array::uniform4(-1.0f64..1.0)) {
        prop_assume!(g.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let (l, c) = baseline();
        boundary_decrease(l, c, &point(c, &g, 1.0));
    }

    #[test]
    fn motor_limited_boundary_decreases(g in prop::array::uniform4(-1.0f64..1.0)) {
        prop_assume!(g.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let (l, c) = baseline_with_motors();
        boundary_decrease(l, c, &point(c, &g, 1.0));
    }

    #[test]
    fn lfbc_boundary_decreases(g in prop::array::uniform3(-1.0f64..1.0)) {
        prop_assume!(g.iter().map(|v| v * v).sum::<f64>() > 1e-3);
        let (l, c) = lfbc();
        boundary_decrease(l, c, &point(c, &g, 1.0));
    }
}

/// A certificate is not vacuous: at twice its radius (4 × the level) some boundary point
/// fails one of the conditions, so the set is within a factor 2 of the largest one.
#[test]
fn twice_the_radius_is_not_certified() {
    for (l, c) in [
        (&baseline().0 as &dyn Probe, &baseline().1),
        (&lfbc().0, &lfbc().1),
    ] {
        let mut big = c.clone();
        big.level *= 4.0;
        let fails = (0..20_000).any(|k| {
            let g: Vec<f64> = (0..c.dim)
                .map(|i| ((k * 7919 + i * 104_729) as f64 * 0.618_034).fract() * 2.0 - 1.0)
                .collect();
            !l.passes(&big, &point(&big, &g, 1.0))
        });
        assert!(
            fails,
            "4 × the level ({}) still passes everywhere: the certificate is loose",
            big.level
        );
    }
}

trait Probe {
    fn passes(&self, c: &Certificate, x: &[f64]) -> bool;
}

impl<C: LoopController> Probe for SampledLoop<C> {
    fn passes(&self, c: &Certificate, x: &[f64]) -> bool {
        let s = self.step(x);
        !s.fell
            && c.value(&s.next[..c.dim]) < c.value(x)
            && s.contact.normal > 0.0
            && !s.contact.slipping(MU)
            && s.torque.abs() < self.torque_limit()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, ..ProptestConfig::default() })]

    /// The LFBC's V1 set with its limits (Table 2-1's motors, μ = 0.8): at random states
    /// of the 3-D set {V1 < level, θ in the band} (any speed) the torque stays under T_max
    /// and the wheels neither lift nor slip.
    #[test]
    fn the_lfbc_v1_set_with_limits_keeps_them(
        u in 0.0f64..1.0, a in -1.0f64..1.0, b in -1.0f64..1.0,
    ) {
        let (lfbc, level, (lo, hi)) = limited_lfbc();
        let set = lfbc.guaranteed_set(0.0, 0.0);
        let theta = lo + (hi - lo) * u;
        // θ̇ and ẋ on the boundary along the direction (a, b) from (θ, 0, 0), by bisection.
        let v1 = |s: f64| set.v1_at(theta, s * a * 8.0, s * b * 4.0);
        prop_assume!(v1(0.0) < *level);
        let (mut inside, mut outside) = (0.0, 1.0);
        if v1(outside) < *level {
            inside = outside;
        } else {
            for _ in 0..50 {
                let mid = 0.5 * (inside + outside);
                if v1(mid) < *level { inside = mid } else { outside = mid }
            }
        }
        let (theta_dot, x_dot) = (inside * a * 8.0, inside * b * 4.0);
        let m = Measurement { x_dot, theta, theta_dot, alpha: 0.0, phi: 0.0, v_ref: 0.0 };
        let torque = lfbc.torque(&m);
        prop_assert!(torque.abs() < MOTORS, "T = {torque} at {m:?}");
        let robot = Robot::new(Params::TABLE_2_1, Incline::new(0.0).unwrap()).unwrap();
        let c = robot.contact_forces(&State { x: 0.0, x_dot, theta, theta_dot, phi: 0.0 }, torque);
        prop_assert!(!c.lifted() && !c.slipping(MU), "{c:?} at {m:?}");
    }
}

/// The motor-limited LFBC, its limited level and the pitch range of that set.
fn limited_lfbc() -> &'static (Lfbc, f64, (f64, f64)) {
    static CELL: OnceLock<(Lfbc, f64, (f64, f64))> = OnceLock::new();
    CELL.get_or_init(|| {
        let lfbc = Lfbc::new(&LfbcParams {
            t_max: MOTORS,
            ..LfbcParams::DEFAULT
        })
        .unwrap();
        let limited = lfbc.limited_level(0.0, MU);
        assert_eq!(limited.binding, "|T| < T_max");
        let set = lfbc.guaranteed_set(0.0, 0.0);
        let r = *lfbc.region();
        let inside: Vec<f64> = (0..=20_000)
            .map(|k| r.theta_min + (r.theta_max - r.theta_min) * k as f64 / 20_000.0)
            .filter(|&t| set.v1_at(t, 0.0, 0.0) < limited.level)
            .collect();
        let range = (inside[0], inside[inside.len() - 1]);
        (lfbc, limited.level, range)
    })
}

/// Loops that cannot be certified are errors, never a panic or a hang.
#[test]
fn impossible_loops_are_refused() {
    let b = || Baseline::new(&BaselineParams::DEFAULT).unwrap();
    let bad_tol = Tolerance {
        rtol: 5.0,
        atol: 1e-3,
    };
    assert!(SampledLoop::new(Params::TABLE_2_1, 0.0, b(), MU, 1e4, 0.0, H, bad_tol).is_err());
    for (mu, t_max, v_ref, h) in [
        (f64::NAN, 1e4, 0.0, H),
        (MU, -1.0, 0.0, H),
        (MU, 1e4, f64::INFINITY, H),
        (MU, 1e4, 0.0, 0.0),
    ] {
        assert!(SampledLoop::new(Params::TABLE_2_1, 0.0, b(), mu, t_max, v_ref, h, TOL).is_err());
    }
    // No equilibrium on 10° for Table 2-1; a huge body overflows the fixed point.
    let steep = SampledLoop::new(Params::TABLE_2_1, 0.17, b(), MU, 1e4, 0.0, H, TOL).unwrap();
    assert!(steep.certify(Sampling::for_dim(4)).is_err());
    let huge = Params {
        M: 1e300,
        ..Params::TABLE_2_1
    };
    if let Ok(l) = SampledLoop::new(huge, 0.0, b(), MU, 1e4, 0.0, H, TOL) {
        assert!(l.certify(Sampling::for_dim(4)).is_err());
    }
    // A torque limit too small for any ball.
    let weak = Baseline::new(&BaselineParams {
        t_max: 1e-12,
        ..BaselineParams::DEFAULT
    })
    .unwrap();
    let l = SampledLoop::new(Params::TABLE_2_1, 0.0, weak, MU, 1e-12, 0.0, H, TOL).unwrap();
    assert!(l.certify(Sampling::for_dim(4)).is_err());
}
