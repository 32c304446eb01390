//! Properties of the CARE solver on random stabilizable problems: it succeeds, the residual
//! is at roundoff level, P ≻ 0, the closed loop is Hurwitz, and the solution scales as the
//! Riccati equation says it must.

use std::cell::Cell;
use std::time::Instant;

use nalgebra::{DMatrix, SymmetricEigen};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use twr_control::care::solve_care;

const CASES: u32 = 256;

/// A random problem with n ≤ 6 states and m ≤ 2 inputs: A in [−3, 3], B in [−2, 2],
/// Q = C'C + εI, R = LL' + 0.1 I.
fn problem() -> impl Strategy<Value = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>)> {
    (1..=6usize, 1..=2usize).prop_flat_map(|(n, m)| {
        (
            vec(-3.0..3.0f64, n * n),
            vec(-2.0..2.0f64, n * m),
            vec(-1.0..1.0f64, n * n),
            1e-3..1.0f64,
            vec(-1.0..1.0f64, m * m),
        )
            .prop_map(move |(a, b, c, eps, l)| {
                let a = DMatrix::from_vec(n, n, a);
                let b = DMatrix::from_vec(n, m, b);
                let c = DMatrix::from_vec(n, n, c);
                let l = DMatrix::from_vec(m, m, l);
                let q = c.transpose() * &c + DMatrix::identity(n, n) * eps;
                let r = &l * l.transpose() + DMatrix::identity(m, m) * 0.1;
                (a, b, q, r)
            })
    })
}

/// σ_min / σ_max of [B, ÂB, …, Â^(n−1)B] with Â = A/max(1, ‖A‖_F): controllability is
/// invariant under that scaling, which keeps the powers from swamping the test. Through the
/// eigenvalues of CC' (accurate to ε σ_max², ample for a 1e-6 ratio): nalgebra 0.35's SVD
/// loses small singular values (dimforge/nalgebra issue 1172).
fn controllability(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    let (n, m) = b.shape();
    let a_hat = a / a.norm().max(1.0);
    let mut c = DMatrix::zeros(n, n * m);
    let mut block = b.clone();
    for k in 0..n {
        c.view_mut((0, k * m), (n, m)).copy_from(&block);
        block = &a_hat * block;
    }
    let gram = SymmetricEigen::new(&c * c.transpose()).eigenvalues;
    (gram.min().max(0.0) / gram.max()).sqrt()
}

#[test]
fn random_stabilizable_problems_are_solved() {
    let worst_residual = Cell::new(0.0f64);
    let worst_scaling = Cell::new(0.0f64);
    let max_iterations = Cell::new(0usize);
    let max_polish = Cell::new(0usize);
    let solves = Cell::new(0u32);
    let start = Instant::now();
    let mut runner = TestRunner::new(Config {
        cases: CASES,
        ..Config::default()
    });
    let result = runner.run(&problem(), |(a, b, q, r)| {
        prop_assume!(controllability(&a, &b) > 1e-6);
        let s = solve_care(&a, &b, &q, &r).map_err(|e| TestCaseError::fail(format!("{e}")))?;
        solves.set(solves.get() + 1);
        worst_residual.set(worst_residual.get().max(s.relative_residual));
        max_iterations.set(max_iterations.get().max(s.iterations));
        max_polish.set(max_polish.get().max(s.polish_iterations));
        prop_assert!(
            s.relative_residual <= 1e-9,
            "residual {:e}",
            s.relative_residual
        );
        prop_assert_eq!(&s.p, &s.p.transpose());
        let eigen = SymmetricEigen::new(s.p.clone()).eigenvalues;
        prop_assert!(eigen.min() > 0.0, "P has eigenvalue {:e}", eigen.min());
        for z in &s.closed_loop_eigenvalues {
            prop_assert!(z.re < 0.0, "closed-loop eigenvalue {z}");
        }
        // Scaling Q and R by the same α scales P by α. This compares forward errors, which
        // grow with the conditioning; ‖P‖/‖Q‖ stands in for it (it reaches 1e10 here).
        let alpha = 7.5;
        let scaled = solve_care(&a, &b, &(&q * alpha), &(&r * alpha))
            .map_err(|e| TestCaseError::fail(format!("scaled: {e}")))?;
        let deviation = (&scaled.p - &s.p * alpha).norm() / (s.p.norm() * alpha);
        worst_scaling.set(worst_scaling.get().max(deviation));
        prop_assert!(
            deviation <= 1e-8,
            "P(αQ, αR) ≠ αP(Q, R): relative deviation {deviation:e}"
        );
        Ok(())
    });
    let elapsed = start.elapsed();
    println!(
        "{} problems solved (x2 with the scaled copy): worst relative residual {:e}, worst \
         scaling deviation {:e}, at most {} sign iterations and {} polish steps, {:.1} µs per \
         solve",
        solves.get(),
        worst_residual.get(),
        worst_scaling.get(),
        max_iterations.get(),
        max_polish.get(),
        elapsed.as_secs_f64() * 1e6 / (2.0 * f64::from(solves.get().max(1)))
    );
    if let Err(e) = result {
        panic!("{e}");
    }
}
