//! The proven basins: what `SampledLoop::prove` proves holds in the loop (random starts
//! in a proven set stay in it within the limits and approach the equilibrium), a proof
//! reaches the sampled level where the torque limit binds near the equilibrium, and a
//! limit the set breaks is never proven away (checked against the analytic torque bound
//! of the affine law over the ellipsoid).

use std::sync::OnceLock;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use twr_control::{
    Baseline, BaselineParams, Certificate, Method, Proof, ProofBudget, SampledLoop, Sampling,
};
use twr_model::Params;
use twr_model::dopri5::Tolerance;

const H: f64 = 1e-3;
const MU: f64 = 0.8;
const TOL: Tolerance = Tolerance {
    rtol: 1e-10,
    atol: 1e-13,
};
/// Table 2-1's motors [N m].
const MOTORS: f64 = 1.911;

fn baseline(t_max: f64) -> Baseline {
    Baseline::new(&BaselineParams {
        t_max,
        ..BaselineParams::DEFAULT
    })
    .unwrap()
}

/// The motor-limited baseline, its sampled certificate and its proof.
fn motors() -> &'static (SampledLoop<Baseline>, Certificate, Proof) {
    static CELL: OnceLock<(SampledLoop<Baseline>, Certificate, Proof)> = OnceLock::new();
    CELL.get_or_init(|| {
        let l = SampledLoop::new(
            Params::TABLE_2_1,
            0.0,
            baseline(MOTORS),
            MU,
            MOTORS,
            0.0,
            H,
            TOL,
        )
        .unwrap();
        let c = l.certify(Sampling::for_dim(4)).unwrap();
        let p = l.prove(&c, ProofBudget::DEFAULT).unwrap();
        (l, c, p)
    })
}

#[test]
fn where_the_motors_bind_first_the_sampled_level_is_proven() {
    let (_, c, p) = motors();
    assert_eq!(c.binding, "|T| < T_max");
    assert_eq!(p.level, c.level, "{p:?}");
    assert_eq!(p.failed_above, "none");
    assert!(p.contraction < 1.0 && p.offset < 1e-12, "{p:?}");
    let proven = c.proven(p);
    assert!(
        matches!(proven.method, Method::Proven { sampled_level, .. } if sampled_level == c.level)
    );
    assert!(
        proven
            .method_text()
            .starts_with("proven by interval arithmetic")
    );
    assert!(c.method_text().starts_with("estimated by sampling"));
}

/// The largest level at which the affine law's torque stays below `t_max` on the
/// ellipsoid {(X − X_e)ᵀ P (X − X_e) ≤ c}: max |T − T(X_e)| = √(c Kᵀ P⁻¹ K).
fn torque_level(b: &Baseline, l: &SampledLoop<Baseline>, c: &Certificate, t_max: f64) -> f64 {
    let k = DVector::from_row_slice(&b.design().k);
    let p_inv: DMatrix<f64> = c.p.clone().try_inverse().unwrap();
    let at_equilibrium = l.step(&c.equilibrium).torque.abs();
    let spread = k.dot(&(&p_inv * &k));
    (t_max - at_equilibrium).powi(2) / spread
}

#[test]
fn a_torque_limit_inside_the_set_is_never_proven_away() {
    // The unlimited loop's set (bound by slip at 0.37) checked against a loop limited to
    // 0.5 N m: the torque bound cuts it near 9e-5, well below the level the prover
    // reaches on the unlimited loop (7.2e-4 at this budget).
    const LIMIT: f64 = 0.5;
    let free =
        SampledLoop::new(Params::TABLE_2_1, 0.0, baseline(1e4), MU, 1e4, 0.0, H, TOL).unwrap();
    let wide = free.certify(Sampling::for_dim(4)).unwrap();
    let limited = SampledLoop::new(
        Params::TABLE_2_1,
        0.0,
        baseline(1e4),
        MU,
        LIMIT,
        0.0,
        H,
        TOL,
    )
    .unwrap();
    let budget = ProofBudget {
        boxes: 4000,
        ..ProofBudget::DEFAULT
    };
    let unlimited = free.prove(&wide, budget).unwrap();
    let bound = torque_level(&baseline(1e4), &limited, &wide, LIMIT);
    assert!(unlimited.level > bound, "{unlimited:?} vs {bound}");
    let p = limited.prove(&wide, budget).unwrap();
    assert!(
        p.level <= bound,
        "proven {} above the torque bound {bound}",
        p.level
    );
    assert_eq!(p.failed_above, "|T| < T_max");
}

fn point(c: &Certificate, level: f64, gauss: &[f64], radius: f64) -> Vec<f64> {
    let u = DVector::from_fn(c.dim, |i, _| gauss[i]).normalize();
    let l = c.p.clone().cholesky().unwrap().l().transpose();
    let dx = l.try_inverse().unwrap() * u * (radius * level.sqrt());
    (0..c.dim).map(|i| c.equilibrium[i] + dx[i]).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Inside the proven set, the real sampled loop (the plant's integrator) stays in it
    /// for 1.5 s, never reaching the torque limit, lifting off or slipping, and its
    /// distance to X_e shrinks.
    #[test]
    fn a_start_in_the_proven_set_stays_within_the_limits(
        gauss in prop::collection::vec(-1.0f64..1.0, 4),
        radius in 0.5f64..1.0,
    ) {
        prop_assume!(gauss.iter().any(|g| g.abs() > 0.1));
        let (l, c, p) = motors();
        let mut x = point(c, p.level, &gauss, radius);
        let v0 = c.value(&x);
        for k in 0..1500 {
            let s = l.step(&x);
            prop_assert!(!s.fell && s.torque.abs() < MOTORS, "step {k}: {s:?}");
            prop_assert!(s.contact.normal > 0.0 && s.contact.tangential.abs() < MU * s.contact.normal);
            x = s.next[..4].to_vec();
            // The integrator's rounding and tolerance, not the proof's margin.
            prop_assert!(c.value(&x) <= p.level * (1.0 + 1e-6), "left the set at step {k}");
        }
        prop_assert!(c.value(&x) < v0, "V {} did not fall below its start {v0}", c.value(&x));
    }
}
