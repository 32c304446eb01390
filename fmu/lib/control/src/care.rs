//! Continuous algebraic Riccati equation (CARE) and the LQR gain.
//!
//! Solves A'P + PA − PBR⁻¹B'P + Q = 0 for the stabilizing P by the matrix sign function of
//! the Hamiltonian (Newton iteration with determinant scaling), reads P off the stable
//! invariant subspace by least squares (Householder QR), and polishes it with
//! Newton–Kleinman steps whose residual is evaluated in compensated arithmetic, so that
//! ill-conditioned problems (‖P‖ ≫ ‖Q‖) still reach a residual near roundoff.
//! Meant for the small systems of this project (n ≲ 10 states): every step is dense.

use std::fmt;

use nalgebra::{Cholesky, Complex, DMatrix, Dyn, SVD, Schur, SymmetricEigen};
use twr_model::NanMax;

/// Cap on the Newton iterations of the sign function; quadratic convergence needs ~10.
const MAX_SIGN_ITERATIONS: usize = 100;
/// The sign iteration has converged when ‖Z₊ − Z‖₁ ≤ this · ‖Z‖₁.
const SIGN_TOLERANCE: f64 = 1e-13;
/// Below this relative change, a change that no longer shrinks means roundoff has been
/// reached (an ill-conditioned Hamiltonian): stop there and let the polish finish.
const SIGN_STAGNATION: f64 = 1e-8;
/// Determinant scaling helps only far from convergence; near it, it perturbs the
/// quadratic convergence, so it is switched off below this relative change.
const SCALING_OFF_BELOW: f64 = 1e-2;
/// Cap on the Newton–Kleinman polishing steps; 1–3 are typical, ill-conditioned problems
/// refine linearly and may take a few more.
const MAX_POLISH_ITERATIONS: usize = 10;
/// A solution is accepted when its relative residual is at most this.
const RESIDUAL_TOLERANCE: f64 = 1e-9;
/// P ≻ 0 means λ_min(P) > this · n ε ‖P‖₂: above the symmetric eigensolver's error bound,
/// so a positive answer is certain (cond(P) up to ~1e13/n is accepted).
const PD_MARGIN: f64 = 100.0;
/// Q and R count as symmetric when ‖M − M'‖_F ≤ this · ‖M‖_F.
const SYMMETRY_TOLERANCE: f64 = 1e-10;
/// Q counts as positive semidefinite when λ_min(Q) ≥ −this · ‖Q‖₂.
const PSD_TOLERANCE: f64 = 1e-10;

/// The stabilizing solution of the CARE and the LQR design derived from it.
#[derive(Clone, Debug, PartialEq)]
pub struct CareSolution {
    /// The stabilizing solution P (n×n, symmetric positive definite).
    pub p: DMatrix<f64>,
    /// The LQR gain K = R⁻¹B'P (m×n); the control law is u = −K x.
    pub k: DMatrix<f64>,
    /// Eigenvalues of A − BK, all with negative real part, in no particular order.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    /// ‖A'P + PA − PBR⁻¹B'P + Q‖_F / (‖A'P‖_F + ‖PA‖_F + ‖PBR⁻¹B'P‖_F + ‖Q‖_F).
    pub relative_residual: f64,
    /// Newton iterations of the matrix sign function.
    pub iterations: usize,
    /// Newton–Kleinman polishing steps that were accepted (they lowered the residual).
    pub polish_iterations: usize,
}

/// Why [`solve_care`] found no acceptable stabilizing solution.
#[derive(Clone, Debug, PartialEq)]
pub enum CareError {
    /// Dimension mismatch, a non-finite entry, Q not symmetric positive semidefinite, or R
    /// not symmetric positive definite.
    InvalidInput {
        /// What is wrong, in English.
        reason: String,
    },
    /// The sign iteration did not converge, or met a singular iterate (the Hamiltonian has
    /// eigenvalues on or near the imaginary axis). `change` is the last relative change,
    /// infinite when an iterate was singular.
    NotConverged {
        /// Iterations done.
        iterations: usize,
        /// Last relative change ‖Z₊ − Z‖₁ / ‖Z‖₁ (infinite for a singular iterate).
        change: f64,
    },
    /// The relative residual after polishing exceeds 1e-9.
    Residual {
        /// The relative residual reached.
        relative: f64,
    },
    /// P is not positive definite (e.g. Q leaves a stable mode unobserved).
    NotPositiveDefinite {
        /// The smallest eigenvalue of P.
        min_eigenvalue: f64,
    },
    /// A − BK is not Hurwitz, e.g. because (A, B) is not stabilizable. NaN when the
    /// closed-loop eigenvalues could not be computed.
    NotHurwitz {
        /// The largest real part among the eigenvalues of A − BK.
        max_real_part: f64,
    },
}

impl fmt::Display for CareError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CareError::InvalidInput { reason } => write!(f, "invalid CARE input: {reason}"),
            CareError::NotConverged { iterations, change } if change.is_infinite() => write!(
                f,
                "the sign iteration met a singular iterate after {iterations} iterations: the \
                 Hamiltonian has eigenvalues on the imaginary axis ((A, B) not stabilizable \
                 or (Q, A) not detectable)"
            ),
            CareError::NotConverged { iterations, change } => write!(
                f,
                "the sign iteration did not converge in {iterations} iterations (last relative \
                 change {change:e}): the Hamiltonian probably has eigenvalues on or near the \
                 imaginary axis"
            ),
            CareError::Residual { relative } => write!(
                f,
                "the CARE residual is too large: relative residual {relative:e} > \
                 {RESIDUAL_TOLERANCE:e}"
            ),
            CareError::NotPositiveDefinite { min_eigenvalue } => write!(
                f,
                "the CARE solution is not positive definite: smallest eigenvalue \
                 {min_eigenvalue:e}"
            ),
            CareError::NotHurwitz { max_real_part } if max_real_part.is_nan() => write!(
                f,
                "the eigenvalues of the closed loop A - BK could not be computed"
            ),
            CareError::NotHurwitz { max_real_part } => write!(
                f,
                "the closed loop A - BK is not stable: an eigenvalue has real part \
                 {max_real_part:e} >= 0 ((A, B) probably not stabilizable)"
            ),
        }
    }
}

impl std::error::Error for CareError {}

/// Solves A'P + PA − PBR⁻¹B'P + Q = 0 for the stabilizing P and returns it with the LQR
/// gain K = R⁻¹B'P (u = −K x).
///
/// A is n×n, B n×m, Q n×n symmetric positive semidefinite, R m×m symmetric positive
/// definite (n, m ≥ 1). The result is accepted only when its relative residual is at most
/// 1e-9, P ≻ 0 and A − BK is Hurwitz; otherwise the [`CareError`] says which test failed.
pub fn solve_care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, CareError> {
    let n = a.nrows();
    let (q, r) = validate(a, b, q, r)?;
    let r_chol = r
        .cholesky()
        .ok_or_else(|| invalid("R is not positive definite"))?;
    // G = BR⁻¹B' only seeds the Hamiltonian; the residual works from B and R themselves.
    let g = symmetrized(&(b * r_chol.solve(&b.transpose())));

    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let (w, iterations) = matrix_sign(h)?;

    let mut p = stable_subspace_solution(&w, n)?;
    let mut at = evaluate(a, b, &q, &r_chol, &p)?;
    let mut polish_iterations = 0;
    for _ in 0..MAX_POLISH_ITERATIONS {
        // Kleinman's step needs a stabilizing gain; from any other it may diverge.
        if at.relative <= 4.0 * f64::EPSILON || max_real_part(&at.eigenvalues) >= 0.0 {
            break;
        }
        // Newton–Kleinman in defect-correction form: P + Δ is the Kleinman iterate X of
        // (A−BK)'X + X(A−BK) + Q + K'RK = 0 exactly when (A−BK)'Δ + Δ(A−BK) + Res(P) = 0.
        // With Res(P) evaluated in twice the working precision this is iterative
        // refinement: the Lyapunov solver's error scales with ‖Δ‖, not with ‖P‖.
        let Some(delta) = lyapunov(&(a - b * &at.k), &at.residual) else {
            break;
        };
        let next = evaluate(a, b, &q, &r_chol, &(&p + &delta))?;
        if next.relative.is_nan() || next.relative >= at.relative {
            break;
        }
        let improvement = at.relative / next.relative;
        p += delta;
        at = next;
        polish_iterations += 1;
        // Once a step gains less than a factor of 2, the residual is at roundoff level.
        if improvement < 2.0 {
            break;
        }
    }

    let max_re = max_real_part(&at.eigenvalues);
    if max_re.is_nan() || max_re >= 0.0 {
        return Err(CareError::NotHurwitz {
            max_real_part: max_re,
        });
    }
    if at.relative.is_nan() || at.relative > RESIDUAL_TOLERANCE {
        return Err(CareError::Residual {
            relative: at.relative,
        });
    }
    let p_eigen = SymmetricEigen::new(p.clone()).eigenvalues;
    let min_eigenvalue = p_eigen.min();
    let threshold = PD_MARGIN * n as f64 * f64::EPSILON * p_eigen.amax();
    if min_eigenvalue.is_nan() || min_eigenvalue <= threshold {
        return Err(CareError::NotPositiveDefinite { min_eigenvalue });
    }
    Ok(CareSolution {
        p,
        k: at.k,
        closed_loop_eigenvalues: at.eigenvalues,
        relative_residual: at.relative,
        iterations,
        polish_iterations,
    })
}

/// The LQR design for ẋ = Ax + Bu minimizing ∫ x'Qx + u'Ru dt: an alias of [`solve_care`];
/// the gain is [`CareSolution::k`] (u = −K x).
pub fn lqr(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, CareError> {
    solve_care(a, b, q, r)
}

fn invalid(reason: impl Into<String>) -> CareError {
    CareError::InvalidInput {
        reason: reason.into(),
    }
}

fn symmetrized(m: &DMatrix<f64>) -> DMatrix<f64> {
    (m + m.transpose()) * 0.5
}

/// Checks dimensions, finiteness and definiteness; returns the symmetrized Q and R.
fn validate(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DMatrix<f64>), CareError> {
    let (n, m) = (a.nrows(), b.ncols());
    if n == 0 || a.ncols() != n {
        return Err(invalid(format!(
            "A must be square and non-empty, it is {}x{}",
            a.nrows(),
            a.ncols()
        )));
    }
    if m == 0 || b.nrows() != n {
        return Err(invalid(format!(
            "B must be {n}xm with m >= 1, it is {}x{}",
            b.nrows(),
            m
        )));
    }
    if q.shape() != (n, n) {
        return Err(invalid(format!(
            "Q must be {n}x{n}, it is {}x{}",
            q.nrows(),
            q.ncols()
        )));
    }
    if r.shape() != (m, m) {
        return Err(invalid(format!(
            "R must be {m}x{m}, it is {}x{}",
            r.nrows(),
            r.ncols()
        )));
    }
    for (name, matrix) in [("A", a), ("B", b), ("Q", q), ("R", r)] {
        if let Some(i) = matrix.iter().position(|x| !x.is_finite()) {
            // Storage is column-major.
            let (row, col) = (i % matrix.nrows(), i / matrix.nrows());
            return Err(invalid(format!(
                "{name}[{row},{col}] = {} is not finite",
                matrix[(row, col)]
            )));
        }
    }
    for (name, matrix) in [("Q", q), ("R", r)] {
        let asymmetry = (matrix - matrix.transpose()).norm();
        if asymmetry > SYMMETRY_TOLERANCE * matrix.norm() {
            return Err(invalid(format!(
                "{name} is not symmetric: ||{name} - {name}'||_F = {asymmetry:e}, ||{name}||_F = {:e}",
                matrix.norm()
            )));
        }
    }
    let (q, r) = (symmetrized(q), symmetrized(r));
    let q_eigen = SymmetricEigen::new(q.clone()).eigenvalues;
    if q_eigen.min() < -PSD_TOLERANCE * q_eigen.amax() {
        return Err(invalid(format!(
            "Q is not positive semidefinite: smallest eigenvalue {:e}",
            q_eigen.min()
        )));
    }
    let r_eigen = SymmetricEigen::new(r.clone()).eigenvalues;
    // A near-singular R makes BR⁻¹B' meaningless: ask for a condition number below 1/(m ε).
    let threshold = m as f64 * f64::EPSILON * r_eigen.amax();
    if r_eigen.min().is_nan() || r_eigen.min() <= threshold {
        return Err(invalid(format!(
            "R is not positive definite: eigenvalues in [{:e}, {:e}]",
            r_eigen.min(),
            r_eigen.max()
        )));
    }
    Ok((q, r))
}

/// sign(H) by Newton's iteration Z ← (cZ + (cZ)⁻¹)/2 with c = |det Z|^(−1/N), N = dim H.
/// Returns the sign and the number of iterations.
fn matrix_sign(mut z: DMatrix<f64>) -> Result<(DMatrix<f64>, usize), CareError> {
    let dim = z.nrows();
    let mut change = f64::INFINITY;
    for iteration in 1..=MAX_SIGN_ITERATIONS {
        let singular = CareError::NotConverged {
            iterations: iteration - 1,
            change: f64::INFINITY,
        };
        let lu = z.clone().lu();
        let Some(z_inv) = lu.try_inverse() else {
            return Err(singular);
        };
        let z_norm = z.column_iter().map(|c| c.lp_norm(1)).nan_max();
        let z_inv_norm = z_inv.column_iter().map(|c| c.lp_norm(1)).nan_max();
        // An inverse this ill-conditioned is noise, not a step towards the sign.
        let condition = z_norm * z_inv_norm;
        if condition.is_nan() || condition * f64::EPSILON >= 1.0 {
            return Err(singular);
        }
        let c = if change > SCALING_OFF_BELOW {
            // Through logarithms: det of a 20×20 iterate may over- or underflow.
            let log_det: f64 = lu.u().diagonal().iter().map(|u| u.abs().ln()).sum();
            (-log_det / dim as f64).exp()
        } else {
            1.0
        };
        let next = (&z * c + z_inv / c) * 0.5;
        let next_change = (&next - &z)
            .column_iter()
            .map(|col| col.lp_norm(1))
            .nan_max()
            / z_norm;
        if !next_change.is_finite() {
            return Err(singular);
        }
        let stagnated = next_change <= SIGN_STAGNATION && next_change > 0.5 * change;
        z = next;
        if next_change <= SIGN_TOLERANCE || stagnated {
            return Ok((z, iteration));
        }
        change = next_change;
    }
    Err(CareError::NotConverged {
        iterations: MAX_SIGN_ITERATIONS,
        change,
    })
}

/// P from W = sign(H): the stable subspace is ker(W + I) = range [I; P], so
/// [W12; W22 + I] P = −[W11 + I; W21], solved in the least-squares sense.
fn stable_subspace_solution(w: &DMatrix<f64>, n: usize) -> Result<DMatrix<f64>, CareError> {
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&w.view((n, n), (n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, 0), (n, n)));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&w.view((n, 0), (n, n)));
    for i in 0..n {
        lhs[(n + i, i)] += 1.0;
        rhs[(i, i)] += 1.0;
    }
    let rhs = -rhs;
    // Householder QR, not nalgebra 0.35's SVD: on a random 3-state problem with
    // σ_max/σ_min ≈ 3e5 its U Σ V' reproduced this matrix only to 4e-5 (dimforge/nalgebra
    // issue 1172), enough to make P destabilizing.
    let qr = lhs.clone().qr();
    let r = qr.r();
    let diagonal = r.diagonal().abs();
    if diagonal.min() > (2 * n) as f64 * f64::EPSILON * diagonal.max() {
        let mut qt_rhs = rhs.clone();
        qr.q_tr_mul(&mut qt_rhs);
        if let Some(p) = r.solve_upper_triangular(&qt_rhs.rows(0, n)) {
            return Ok(symmetrized(&p));
        }
    }
    // Rank deficient: the stable subspace is no graph over x, i.e. (A, B) is not
    // stabilizable. Any P then fails the Hurwitz test downstream, as it should; the
    // minimum-norm one keeps the reported closed loop meaningful.
    // Bounded: nalgebra's unbounded SVD loops forever on some inputs (a subnormal weight,
    // found by the FMU robustness suite).
    const SVD_ITERATIONS: usize = 10_000;
    let svd = SVD::try_new(lhs, true, true, f64::EPSILON, SVD_ITERATIONS).ok_or(
        CareError::NotConverged {
            iterations: SVD_ITERATIONS,
            change: f64::NAN,
        },
    )?;
    let eps = svd.singular_values.max() * (2 * n) as f64 * f64::EPSILON;
    let p = svd.solve(&rhs, eps).expect("U and V were computed");
    Ok(symmetrized(&p))
}

/// What is known about a candidate P.
struct Evaluation {
    /// The CARE residual A'P + PA − PBR⁻¹B'P + Q (symmetrized).
    residual: DMatrix<f64>,
    /// Its relative size (see [`CareSolution::relative_residual`]).
    relative: f64,
    /// K = R⁻¹B'P.
    k: DMatrix<f64>,
    /// The eigenvalues of A − BK.
    eigenvalues: Vec<Complex<f64>>,
}

/// Residual, gain and closed loop at P. The residual is accumulated in compensated
/// (twice working precision) arithmetic from B and R themselves, not from a rounded
/// G = BR⁻¹B': when P is large along a direction B barely reaches, ‖PGP‖ ≪ ‖P‖²‖G‖ and a
/// plain evaluation would be all rounding error, hiding what the polish can still gain.
fn evaluate(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r_chol: &Cholesky<f64, Dyn>,
    p: &DMatrix<f64>,
) -> Result<Evaluation, CareError> {
    let (n, m) = b.shape();
    let (mut f_hi, mut f_lo) = (DMatrix::zeros(n, m), DMatrix::zeros(n, m));
    for i in 0..n {
        for l in 0..m {
            let mut sum = Compensated::default();
            for k in 0..n {
                sum.add_product(p[(i, k)], b[(k, l)]);
            }
            (f_hi[(i, l)], f_lo[(i, l)]) = sum.hi_lo();
        }
    }
    // K = R⁻¹F' with F = PB; R⁻¹ is linear, so the low part follows separately.
    let (k_hi, k_lo) = (
        r_chol.solve(&f_hi.transpose()),
        r_chol.solve(&f_lo.transpose()),
    );
    let mut residual = DMatrix::zeros(n, n);
    for j in 0..n {
        for i in 0..n {
            let mut sum = Compensated::default();
            sum.add(q[(i, j)]);
            for k in 0..n {
                sum.add_product(a[(k, i)], p[(k, j)]);
                sum.add_product(p[(i, k)], a[(k, j)]);
            }
            // (PBR⁻¹B'P)[i,j] = Σ_l F[i,l] K[l,j]; the lo·lo term is below the precision.
            for l in 0..m {
                sum.add_product(-f_hi[(i, l)], k_hi[(l, j)]);
                sum.add(-(f_hi[(i, l)] * k_lo[(l, j)] + f_lo[(i, l)] * k_hi[(l, j)]));
            }
            residual[(i, j)] = sum.hi_lo().0;
        }
    }
    let residual = symmetrized(&residual);
    let scale = (a.transpose() * p).norm() + (p * a).norm() + (&f_hi * &k_hi).norm() + q.norm();
    let relative = residual.norm() / scale.max(f64::MIN_POSITIVE);
    let k = k_hi + k_lo;
    // A bounded Schur iteration instead of complex_eigenvalues(), which may loop forever.
    let schur = Schur::try_new(a - b * &k, f64::EPSILON, 10_000).ok_or(CareError::NotHurwitz {
        max_real_part: f64::NAN,
    })?;
    Ok(Evaluation {
        residual,
        relative,
        k,
        eigenvalues: schur.complex_eigenvalues().iter().copied().collect(),
    })
}

/// A sum carried as value + accumulated rounding errors (Ogita–Rump–Oishi's Sum2/Dot2):
/// as accurate as plain summation in twice the working precision.
#[derive(Default)]
struct Compensated {
    sum: f64,
    error: f64,
}

impl Compensated {
    fn add(&mut self, x: f64) {
        // Knuth's TwoSum: s + e = self.sum + x exactly.
        let s = self.sum + x;
        let virtual_x = s - self.sum;
        self.error += (self.sum - (s - virtual_x)) + (x - virtual_x);
        self.sum = s;
    }

    fn add_product(&mut self, x: f64, y: f64) {
        let product = x * y;
        // The fused multiply-add yields the product's rounding error exactly.
        self.error += x.mul_add(y, -product);
        self.add(product);
    }

    /// The sum as a double-double pair (hi + lo, |lo| ≤ ulp(hi)/2).
    fn hi_lo(&self) -> (f64, f64) {
        let hi = self.sum + self.error;
        (hi, self.error - (hi - self.sum))
    }
}

fn max_real_part(eigenvalues: &[Complex<f64>]) -> f64 {
    eigenvalues
        .iter()
        .map(|z| z.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Solves Ac'X + X Ac + M = 0 through its Kronecker form (n² unknowns, fine for n ≲ 10);
/// None when the operator is singular (Ac has eigenvalues λi + λj = 0).
fn lyapunov(ac: &DMatrix<f64>, m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = ac.nrows();
    // Column-major vec: X[i,j] is unknown i + j n.
    let mut op = DMatrix::zeros(n * n, n * n);
    for j in 0..n {
        for i in 0..n {
            for k in 0..n {
                op[(i + j * n, k + j * n)] += ac[(k, i)]; // (Ac'X)[i,j]
                op[(i + j * n, i + k * n)] += ac[(k, j)]; // (X Ac)[i,j]
            }
        }
    }
    let rhs = DMatrix::from_column_slice(n * n, 1, (-m).as_slice());
    let x = op.lu().solve(&rhs)?;
    if x.iter().any(|v| !v.is_finite()) {
        return None;
    }
    Some(symmetrized(&DMatrix::from_column_slice(n, n, x.as_slice())))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn scalar(x: f64) -> DMatrix<f64> {
        DMatrix::from_element(1, 1, x)
    }

    /// The linearization of MODEL.md Table 2-1, in the thesis' rounded numbers.
    fn table_2_1() -> (DMatrix<f64>, DMatrix<f64>) {
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(4, 4, &[
            0.0, 1.0, 0.0, 0.0,
            0.0, 0.0, -0.347890, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 17.926669, 0.0,
        ]);
        let b = DMatrix::from_column_slice(4, 1, &[0.0, 0.133707, 0.0, -1.946046]);
        (a, b)
    }

    fn sorted_eigenvalues(s: &CareSolution) -> Vec<Complex<f64>> {
        let mut e = s.closed_loop_eigenvalues.clone();
        e.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        e
    }

    fn check_table_2_1(a: &DMatrix<f64>, b: &DMatrix<f64>, label: &str) {
        let s = lqr(a, b, &DMatrix::identity(4, 4), &scalar(1.0)).unwrap();
        let e = sorted_eigenvalues(&s);
        println!("{label}: K = {:?}", s.k.as_slice());
        println!("{label}: closed-loop eigenvalues = {e:?}");
        println!(
            "{label}: relative residual = {:e}, sign iterations = {}, polish = {}",
            s.relative_residual, s.iterations, s.polish_iterations
        );
        // The quoted digits, each to half a unit of its last place.
        let quoted = [
            (-1.0, 5e-5),
            (-5.1735, 5e-5),
            (-20.597, 5e-4),
            (-5.0568, 5e-5),
        ];
        for (k, (expected, half_unit)) in s.k.iter().zip(quoted) {
            assert_abs_diff_eq!(*k, expected, epsilon = half_unit);
        }
        let expected = [
            (-5.2968, 0.0),
            (-3.4048, 0.0),
            (-0.2237, -0.2129),
            (-0.2237, 0.2129),
        ];
        for (z, (re, im)) in e.iter().zip(expected) {
            assert_abs_diff_eq!(z.re, re, epsilon = 5e-5);
            assert_abs_diff_eq!(z.im, im, epsilon = 5e-5);
        }
        assert!(s.relative_residual <= 1e-14, "{}", s.relative_residual);
    }

    #[test]
    fn table_2_1_lqr_gain_and_poles() {
        let (a, b) = table_2_1();
        check_table_2_1(&a, &b, "Table 2-1 (rounded)");
    }

    #[test]
    fn table_2_1_from_the_model_closed_form() {
        let (a4, b4) = twr_model::horizontal_closed_form(&twr_model::Params::table_2_1());
        let a = DMatrix::from_iterator(4, 4, a4.iter().copied());
        let b = DMatrix::from_iterator(4, 1, b4.iter().copied());
        check_table_2_1(&a, &b, "Table 2-1 (twr-model)");
    }

    #[test]
    fn scalar_closed_form() {
        for (a, b, q, r) in [
            (1.0, 1.0, 1.0, 1.0),
            (-2.0, 0.5, 3.0, 0.1),
            (5.0, -3.0, 1e-3, 10.0),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let s = solve_care(&scalar(a), &scalar(b), &scalar(q), &scalar(r)).unwrap();
            let p = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
            assert_abs_diff_eq!(s.p[(0, 0)], p, epsilon = 1e-13 * p);
            assert_abs_diff_eq!(s.k[(0, 0)], b * p / r, epsilon = 1e-13 * p.max(1.0));
            assert_abs_diff_eq!(
                s.closed_loop_eigenvalues[0].re,
                -(a * a + b * b * q / r).sqrt(),
                epsilon = 1e-12
            );
        }
    }

    #[test]
    fn double_integrator_closed_form() {
        // ẍ = u, Q = diag(q1, q2), R = r: P = [[√q1 √(q2 + 2√(q1 r)), √(q1 r)],
        // [√(q1 r), √r √(q2 + 2√(q1 r))]].
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
        let b = DMatrix::from_column_slice(2, 1, &[0.0, 1.0]);
        for (q1, q2, r) in [(1.0, 1.0, 1.0), (4.0, 0.5, 0.25), (100.0, 0.0, 2.0)] {
            let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[q1, q2]));
            let s = solve_care(&a, &b, &q, &scalar(r)).unwrap();
            let root: f64 = (q2 + 2.0 * (q1 * r).sqrt()).sqrt();
            #[rustfmt::skip]
            let expected = DMatrix::from_row_slice(2, 2, &[
                q1.sqrt() * root, (q1 * r).sqrt(),
                (q1 * r).sqrt(), r.sqrt() * root,
            ]);
            assert!(
                (&s.p - &expected).norm() <= 1e-13 * expected.norm(),
                "{} vs {expected}",
                s.p
            );
            assert!(s.relative_residual <= 1e-14);
        }
    }

    #[test]
    fn two_inputs_and_hamiltonian_identities() {
        #[rustfmt::skip]
        let a = DMatrix::from_row_slice(3, 3, &[
            0.5, 1.0, 0.0,
            -1.0, 0.2, 2.0,
            0.0, 0.3, -0.4,
        ]);
        let b = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.5, 0.3, 1.0]);
        let q = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.1, 1.0, 0.2, 0.0, 0.2, 0.5]);
        let r = DMatrix::from_row_slice(2, 2, &[1.0, 0.2, 0.2, 0.5]);
        let s = solve_care(&a, &b, &q, &r).unwrap();
        assert_eq!(s.k.shape(), (2, 3));
        assert_eq!(s.p, s.p.transpose());
        assert!(s.relative_residual <= 1e-14, "{}", s.relative_residual);
        // K = R⁻¹B'P by its definition.
        assert!((&r * &s.k - b.transpose() * &s.p).norm() <= 1e-12 * s.p.norm());
    }

    #[test]
    fn unstabilizable_pair_is_not_hurwitz() {
        // Mode 2 (eigenvalue 2) is unstable and B does not reach it: the Hamiltonian has no
        // imaginary eigenvalues, so the sign iteration converges, but no gain moves the
        // eigenvalue 2 of A − BK.
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 2.0]);
        let b = DMatrix::from_column_slice(2, 1, &[1.0, 0.0]);
        let err = solve_care(&a, &b, &DMatrix::identity(2, 2), &scalar(1.0)).unwrap_err();
        println!("unstabilizable: {err}");
        match err {
            CareError::NotHurwitz { max_real_part } => {
                assert_abs_diff_eq!(max_real_part, 2.0, epsilon = 1e-9)
            }
            other => panic!("expected NotHurwitz, got {other:?}"),
        }
    }

    #[test]
    fn imaginary_axis_hamiltonian_does_not_converge() {
        // An undamped oscillator not seen by Q and not actuated: eigenvalues ±i stay on the
        // axis of the Hamiltonian.
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, -1.0]);
        let b = DMatrix::from_column_slice(3, 1, &[0.0, 0.0, 1.0]);
        let q = DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&[0.0, 0.0, 1.0]));
        let err = solve_care(&a, &b, &q, &scalar(1.0)).unwrap_err();
        println!("imaginary axis: {err}");
        assert!(matches!(err, CareError::NotConverged { .. }), "{err:?}");
        // The scalar a = 0, q = 0: H = [[0, −1], [0, 0]] is exactly singular.
        let err = solve_care(&scalar(0.0), &scalar(1.0), &scalar(0.0), &scalar(1.0)).unwrap_err();
        assert_eq!(
            err,
            CareError::NotConverged {
                iterations: 0,
                change: f64::INFINITY
            }
        );
        assert!(err.to_string().contains("singular"), "{err}");
    }

    #[test]
    fn unobserved_stable_mode_is_not_positive_definite() {
        // a = −1, q = 0: the stabilizing solution is P = 0.
        let err = solve_care(&scalar(-1.0), &scalar(1.0), &scalar(0.0), &scalar(1.0)).unwrap_err();
        assert!(
            matches!(err, CareError::NotPositiveDefinite { .. }),
            "{err:?}"
        );
    }

    #[test]
    fn invalid_inputs() {
        let (a, b) = table_2_1();
        let q = DMatrix::identity(4, 4);
        let r = scalar(1.0);
        let reason = |result: Result<CareSolution, CareError>| match result {
            Err(CareError::InvalidInput { reason }) => reason,
            other => panic!("expected InvalidInput, got {other:?}"),
        };
        let mut bad = a.clone();
        bad[(1, 2)] = f64::NAN;
        assert!(reason(solve_care(&bad, &b, &q, &r)).contains("A[1,2] = NaN"));
        assert!(reason(solve_care(&a, &b, &q, &scalar(f64::INFINITY))).contains("not finite"));
        assert!(
            reason(solve_care(&a, &b, &q, &scalar(0.0))).contains("R is not positive definite")
        );
        assert!(
            reason(solve_care(&a, &b, &q, &scalar(-1.0))).contains("R is not positive definite")
        );
        let r2 = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
        let b2 = DMatrix::from_element(4, 2, 1.0);
        assert!(reason(solve_care(&a, &b2, &q, &r2)).contains("R is not positive definite"));
        let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
        assert!(reason(solve_care(&a, &b2, &q, &asym)).contains("R is not symmetric"));
        let mut q_neg = q.clone();
        q_neg[(2, 2)] = -0.1;
        assert!(reason(solve_care(&a, &b, &q_neg, &r)).contains("Q is not positive semidefinite"));
        let mut q_asym = q.clone();
        q_asym[(0, 1)] = 0.1;
        assert!(reason(solve_care(&a, &b, &q_asym, &r)).contains("Q is not symmetric"));
        assert!(reason(solve_care(&a, &b, &DMatrix::identity(3, 3), &r)).contains("Q must be 4x4"));
        assert!(reason(solve_care(&a, &b, &q, &DMatrix::identity(2, 2))).contains("R must be 1x1"));
        assert!(reason(solve_care(&a, &DMatrix::zeros(3, 1), &q, &r)).contains("B must be 4xm"));
        assert!(reason(solve_care(&a, &DMatrix::zeros(4, 0), &q, &r)).contains("B must be 4xm"));
        assert!(reason(solve_care(&DMatrix::zeros(4, 3), &b, &q, &r)).contains("A must be square"));
        let empty = DMatrix::zeros(0, 0);
        assert!(
            reason(solve_care(&empty, &DMatrix::zeros(0, 1), &empty, &r))
                .contains("A must be square")
        );
    }

    #[test]
    fn errors_display_their_numbers() {
        let shown = CareError::NotConverged {
            iterations: 100,
            change: 0.25,
        }
        .to_string();
        assert!(
            shown.contains("100 iterations") && shown.contains("2.5e-1"),
            "{shown}"
        );
        assert!(
            CareError::Residual { relative: 3e-8 }
                .to_string()
                .contains("3e-8")
        );
        assert!(
            CareError::NotPositiveDefinite {
                min_eigenvalue: -1.5
            }
            .to_string()
            .contains("-1.5e0")
        );
        assert!(
            CareError::NotHurwitz { max_real_part: 2.0 }
                .to_string()
                .contains("2e0")
        );
    }
}
