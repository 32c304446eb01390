//! Certified basins of attraction of the sampled-data closed loop on a plane.
//!
//! What is certified is the map F that one communication step applies to the closed-loop
//! state X = [controller state (the speed-error integral, if any), ẋ, θ, θ̇]: the torque
//! computed from X, held for h (the zero-order hold is inside F), the plant integrated by
//! the same [`Stepper`] as TwrPlant, the controller advanced. With X_e its fixed point and
//! A_d = ∂F/∂X there (central differences), P solves the discrete Lyapunov equation
//! A_dᵀ P A_d − P = −h W (W a diagonal of weights, [`Sampling::weights`]), V = (X − X_e)ᵀ P (X − X_e), and the certificate is a
//! level c such that on {0 < V ≤ c}, at every communication point:
//! - V(F(X)) < V(X) (so a trajectory that enters stays and converges to X_e: V is a
//!   strict Lyapunov function of the sampled loop there, and the set is compact),
//! - |T(X)| < T_max (the saturation never acts), N > 0 (no lift-off),
//!   |F_t| < μ N (no slip), and the step does not reach the ground.
//!
//! The proof is a sampling bound. With P = LᵀL and Y = L (X − X_e), V = |Y|²; Y = r u is
//! sampled on directions u from a grid on the faces of the cube [−1, 1]ⁿ (projected on
//! the sphere: every unit vector is within δ = 2√(n−1)/m of one of them) and radii
//! r_j = j Δr. Each condition is a function g(u, r) < 0, smooth on the set where it
//! holds (no saturation, no contact change); the ratio ΔV / (h V) is smooth down to r = 0,
//! where it is the linear value −1 (the decrease is measured against h (X − X_e)ᵀW(X − X_e)). With Lipschitz constants L_u, L_r of
//! g in u and r, every point of the ball |Y| ≤ R lies within δ in u and Δr in r of a
//! sample, so g < 0 there if every sample up to R has g + L_u δ + L_r Δr < 0. The
//! constants are estimated from the samples themselves (the largest difference quotient
//! between grid neighbours) and doubled: a measured bound, not a symbolic one, checked by
//! the property tests with independent random points.

use nalgebra::{DMatrix, DVector};
use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::Incline;
use twr_model::{ContactForces, Params, Robot, State, equilibrium};

use crate::baseline::Baseline;
use crate::controller::Controller;
use crate::gain_scheduled::GainScheduled;
use crate::lfbc::Lfbc;
use crate::measurement::Measurement;
use twr_model::NanMax;

/// A controller whose sampled closed loop can be certified: how many of its saved
/// numbers ([`Controller::save`]) belong to the closed-loop state (the rest, such as an
/// odometry estimate, does not act on a plane).
pub trait LoopController: Controller + Clone {
    /// 0 for a static law, 1 for the speed-error integral.
    const LOOP_STATE: usize;
}

impl LoopController for Baseline {
    const LOOP_STATE: usize = 1;
}

impl LoopController for GainScheduled {
    const LOOP_STATE: usize = 1;
}

impl LoopController for Lfbc {
    const LOOP_STATE: usize = 0;
}

/// The closed loop of a controller and the plant on a plane, sampled every `h`.
#[derive(Clone, Debug)]
pub struct SampledLoop<C: LoopController> {
    robot: Robot<Incline>,
    alpha: f64,
    controller: C,
    mu: f64,
    t_max: f64,
    v_ref: f64,
    h: f64,
    tol: Tolerance,
}

/// What one communication step from a state gives.
#[derive(Clone, Copy, Debug)]
pub struct LoopStep {
    /// The state at the next communication point (layout of [`SampledLoop::state`]).
    pub next: [f64; 4],
    /// The torque held over the step [N m].
    pub torque: f64,
    /// The contact forces at the start of the step with that torque.
    pub contact: ContactForces,
    /// The body reached the ground inside the step.
    pub fell: bool,
}

/// Why no certificate exists.
#[derive(Clone, Debug, PartialEq)]
pub enum CertificateError {
    /// The slope has no equilibrium, or Newton's method found no fixed point of F.
    NoFixedPoint(String),
    /// The linearized sampled loop is not stable (spectral radius of A_d ≥ 1).
    Unstable(f64),
    /// The Lyapunov equation gave no positive definite P.
    Lyapunov,
    /// Even the smallest sampled ball violates a condition.
    Empty(&'static str),
}

impl std::fmt::Display for CertificateError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CertificateError::NoFixedPoint(why) => write!(f, "no equilibrium of the loop: {why}"),
            CertificateError::Unstable(rho) => write!(
                f,
                "the linearized sampled loop is not stable (spectral radius {rho:.6})"
            ),
            CertificateError::Lyapunov => {
                f.write_str("the Lyapunov equation has no positive definite solution")
            }
            CertificateError::Empty(what) => {
                write!(f, "no ball around the equilibrium passes: {what}")
            }
        }
    }
}

impl std::error::Error for CertificateError {}

/// The conditions checked on the set, in the order of [`Certificate::lipschitz`].
pub const CONDITIONS: [&str; 4] = ["V decreases", "|T| < T_max", "N > 0", "|F_t| < mu N"];

/// Grid density of the sampling.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// Grid points per cube-face edge m (directions: 2 n m^(n−1)).
    pub per_edge: usize,
    /// Radii sampled up to the ground (the largest ball that keeps |θ + α| < π/2).
    pub radii: usize,
    /// W of the Lyapunov equation A_dᵀPA_d − P = −h W, W = diag(w) over [∫(ẋ − v_ref),
    /// ẋ, θ, θ̇] (the last three for a static law): 1/w is the square of the scale at
    /// which a deviation counts, so small weights on the slow integral and speed let the
    /// set stretch along them, where the loop is nearly linear.
    pub weights: [f64; 4],
}

impl Sampling {
    /// 8 per edge (4096 directions in 4-D), 48 radii, scales 31.6 m, 10 m/s, 1 rad,
    /// 3.16 rad/s: about 0.2 s for a 4-D loop.
    pub const DEFAULT: Sampling = Sampling {
        per_edge: 8,
        radii: 48,
        weights: [1e-3, 1e-2, 1.0, 0.1],
    };

    /// [`Sampling::DEFAULT`], with 16 per edge in 3-D (1536 directions, about 0.1 s).
    pub fn for_dim(n: usize) -> Sampling {
        Sampling {
            per_edge: if n <= 3 { 16 } else { 8 },
            ..Sampling::DEFAULT
        }
    }
}

/// How the level of a certified set was obtained.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Estimated by sampling (the grid bound of this module): a measured bound.
    Sampled,
    /// Proven by interval arithmetic ([`crate::proof`]).
    Proven {
        /// The sampled estimate the proof started from.
        sampled_level: f64,
        /// The contraction factor bounded over the set.
        contraction: f64,
        /// Boxes evaluated (the proof is deterministic; its time is not, and is not kept).
        boxes: usize,
    },
}

/// A certified sublevel set {V ≤ level} of V = (X − X_e)ᵀ P (X − X_e).
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// How `level` was obtained.
    pub method: Method,
    /// State dimension n (3 or 4).
    pub dim: usize,
    /// The fixed point X_e.
    pub equilibrium: Vec<f64>,
    /// P (n × n, symmetric positive definite).
    pub p: DMatrix<f64>,
    /// The certified level c.
    pub level: f64,
    /// The condition that limited the level (one of [`CONDITIONS`], or "ground" when the
    /// sampled radii ran out first).
    pub binding: &'static str,
    /// Estimated Lipschitz constants (L_u, L_r) of each condition, doubled.
    pub lipschitz: [(f64, f64); 4],
    /// Map evaluations spent.
    pub evaluations: usize,
    /// Spectral radius of A_d.
    pub spectral_radius: f64,
    /// The time step h \[s\].
    pub h: f64,
}

impl<C: LoopController> SampledLoop<C> {
    /// The loop of `controller` (its state is taken as the starting state) with the plant
    /// `params` on the plane of slope `alpha` \[rad\], friction coefficient `mu`, the
    /// controller's torque limit `t_max` [N m], reference `v_ref` [m/s], step `h` \[s\] and
    /// the plant's integrator tolerance `tol`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        params: Params,
        alpha: f64,
        controller: C,
        mu: f64,
        t_max: f64,
        v_ref: f64,
        h: f64,
        tol: Tolerance,
    ) -> Result<Self, CertificateError> {
        let refuse = |why: String| Err(CertificateError::NoFixedPoint(why));
        if let Err(e) = tol.validate() {
            return refuse(e.to_string());
        }
        if !(h.is_finite() && h > 0.0 && t_max > 0.0 && mu >= 0.0 && v_ref.is_finite()) {
            return refuse(format!(
                "step {h} s, T_max {t_max} N m, mu {mu}, v_ref {v_ref} m/s: not a loop to certify"
            ));
        }
        let plane =
            Incline::new(alpha).map_err(|e| CertificateError::NoFixedPoint(e.to_string()))?;
        let robot =
            Robot::new(params, plane).map_err(|e| CertificateError::NoFixedPoint(e.to_string()))?;
        Ok(SampledLoop {
            robot,
            alpha,
            controller,
            mu,
            t_max,
            v_ref,
            h,
            tol,
        })
    }

    /// The torque the loop must stay under [N m].
    pub fn torque_limit(&self) -> f64 {
        self.t_max
    }

    /// The plant on the plane.
    pub fn robot(&self) -> &Robot<Incline> {
        &self.robot
    }

    /// The controller (its state is the loop's starting state).
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The slope α \[rad\].
    pub fn slope(&self) -> f64 {
        self.alpha
    }

    /// The speed reference v_ref [m/s].
    pub fn reference(&self) -> f64 {
        self.v_ref
    }

    /// The communication step h \[s\].
    pub fn period(&self) -> f64 {
        self.h
    }

    /// The friction coefficient μ.
    pub fn friction(&self) -> f64 {
        self.mu
    }

    /// n = controller loop state + 3.
    pub fn dim(&self) -> usize {
        C::LOOP_STATE + 3
    }

    /// The closed-loop state of a controller state and the plant's ẋ, θ, θ̇.
    pub fn state(controller_state: &[f64], x_dot: f64, theta: f64, theta_dot: f64) -> [f64; 4] {
        let mut x = [0.0; 4];
        x[..C::LOOP_STATE].copy_from_slice(&controller_state[..C::LOOP_STATE]);
        x[C::LOOP_STATE..C::LOOP_STATE + 3].copy_from_slice(&[x_dot, theta, theta_dot]);
        x
    }

    fn stepper(&self) -> Stepper<Incline> {
        // The tolerance was checked in `new`.
        Stepper::new(self.robot.clone(), self.tol, State::default())
            .unwrap_or_else(|_| unreachable!("tolerance checked in SampledLoop::new"))
    }

    /// One communication step from `x` (length [`SampledLoop::dim`]), with a fresh
    /// integrator (the plant's warm start differs by the integrator's tolerance only).
    pub fn step(&self, x: &[f64]) -> LoopStep {
        let mut stepper = self.stepper();
        self.step_with(&mut stepper, x)
    }

    fn step_with(&self, stepper: &mut Stepper<Incline>, x: &[f64]) -> LoopStep {
        let k = C::LOOP_STATE;
        let m = Measurement {
            x_dot: x[k],
            theta: x[k + 1],
            theta_dot: x[k + 2],
            alpha: self.alpha,
            phi: 0.0,
            v_ref: self.v_ref,
        };
        // A law with loop state runs on a copy holding X's part; a static law (the LFBC,
        // whose copy would be its 33 KB table) is evaluated as it is.
        let mut copy = (k > 0).then(|| {
            let mut c = self.controller.clone();
            let mut saved = vec![0.0; C::STATE_LEN];
            c.save(&mut saved);
            saved[..k].copy_from_slice(&x[..k]);
            c.restore(&saved);
            c
        });
        let torque = copy.as_ref().unwrap_or(&self.controller).torque(&m);
        let start = State {
            x: 0.0,
            x_dot: m.x_dot,
            theta: m.theta,
            theta_dot: m.theta_dot,
            phi: 0.0,
        };
        stepper.restore(start.to_array(), false, (0.0, 0.0));
        let contact = stepper.contact_forces(torque);
        let fell = !matches!(
            stepper.step(torque, 0.0, self.h, true),
            Ok(StepEnd::Complete)
        );
        let mut saved = [0.0; 4];
        if let Some(c) = copy.as_mut() {
            c.advance(&m, self.h);
            let mut all = vec![0.0; C::STATE_LEN];
            c.save(&mut all);
            saved[..k].copy_from_slice(&all[..k]);
        }
        let s = stepper.state();
        LoopStep {
            next: Self::state(&saved, s.x_dot, s.theta, s.theta_dot),
            torque,
            contact,
            fell,
        }
    }

    /// ∂F/∂X at `x` by central differences.
    fn jacobian(&self, stepper: &mut Stepper<Incline>, x: &[f64]) -> DMatrix<f64> {
        let n = self.dim();
        let mut j = DMatrix::zeros(n, n);
        for c in 0..n {
            let d = 1e-6 * x[c].abs().max(1.0);
            let (mut plus, mut minus) = (x.to_vec(), x.to_vec());
            plus[c] += d;
            minus[c] -= d;
            let (fp, fm) = (
                self.step_with(stepper, &plus),
                self.step_with(stepper, &minus),
            );
            for r in 0..n {
                j[(r, c)] = (fp.next[r] - fm.next[r]) / (2.0 * d);
            }
        }
        j
    }

    /// The fixed point of F near the plant's equilibrium on the plane (Newton's method).
    fn fixed_point(&self, stepper: &mut Stepper<Incline>) -> Result<Vec<f64>, CertificateError> {
        let eq = equilibrium(self.robot.params(), self.alpha)
            .map_err(|e| CertificateError::NoFixedPoint(e.to_string()))?;
        let n = self.dim();
        let mut x = vec![0.0; n];
        x[n - 3] = self.v_ref;
        x[n - 2] = eq.theta_e;
        for _ in 0..20 {
            let f = self.step_with(stepper, &x);
            let g = DVector::from_fn(n, |i, _| f.next[i] - x[i]);
            let scale: f64 = x.iter().fold(1.0, |m, v| m.max(v.abs()));
            // F is one step of h: its residual is O(h) times the state's rate.
            if g.amax() <= 1e-12 * scale {
                return Ok(x);
            }
            let a = self.jacobian(stepper, &x) - DMatrix::identity(n, n);
            let dx = a
                .lu()
                .solve(&(-g))
                .ok_or_else(|| CertificateError::NoFixedPoint("singular Newton step".to_owned()))?;
            for (xi, d) in x.iter_mut().zip(dx.iter()) {
                *xi += d;
            }
        }
        Err(CertificateError::NoFixedPoint(
            "Newton's method did not converge in 20 iterations".to_owned(),
        ))
    }

    /// The condition values of the step `s` from a state at weighted squared distance
    /// `d2` = (X − X_e)ᵀW(X − X_e) from the fixed point (a value ≥ 0 fails). The decrease
    /// is measured against h d2, which is exactly the linear loop's: −1 near X_e in every
    /// direction, however P is conditioned.
    fn conditions(&self, s: &LoopStep, d2: f64, v_now: f64, v_next: f64) -> [f64; 4] {
        let [t, n, f] = limit_margins(
            self.robot.params(),
            s.torque,
            self.t_max,
            &s.contact,
            self.mu,
        );
        [(v_next - v_now) / (self.h * d2), t, n, f]
    }

    /// Computes the certificate with the given sampling.
    pub fn certify(&self, sampling: Sampling) -> Result<Certificate, CertificateError> {
        let n = self.dim();
        let mut stepper = self.stepper();
        let xe = self.fixed_point(&mut stepper)?;
        let ad = self.jacobian(&mut stepper, &xe);
        // Eigenvalues of a matrix with NaN do not converge (nalgebra loops): refuse first.
        if ad.iter().any(|v| !v.is_finite()) {
            return Err(CertificateError::NoFixedPoint(
                "the loop's linearization is not finite".to_owned(),
            ));
        }
        let spectral_radius = ad.complex_eigenvalues().iter().map(|z| z.norm()).nan_max();
        if spectral_radius.is_nan() || spectral_radius >= 1.0 {
            return Err(CertificateError::Unstable(spectral_radius));
        }
        let w = &sampling.weights[4 - n..];
        let p = discrete_lyapunov(&ad, self.h, w).ok_or(CertificateError::Lyapunov)?;
        let chol = p.clone().cholesky().ok_or(CertificateError::Lyapunov)?;
        // P = Lᵀ L with L = chol.l()ᵀ; X − X_e = L⁻¹ Y.
        let l = chol.l().transpose();
        let l_inv = l.clone().try_inverse().ok_or(CertificateError::Lyapunov)?;
        let v_of = |x: &[f64]| {
            let d = DVector::from_fn(n, |i, _| x[i] - xe[i]);
            (&l * d).norm_squared()
        };
        // The largest radius that keeps |θ + α| < π/2: θ moves at most r ‖row_θ(L⁻¹)‖.
        let theta_row = l_inv.row(n - 2).norm();
        let ground = std::f64::consts::FRAC_PI_2 - (xe[n - 2] + self.alpha).abs();
        // Sampled up to the ground first; when even the first radius fails (a torque limit
        // that binds close to the equilibrium), again on a ball 8 times smaller.
        let mut r_max = ground / theta_row;
        let mut evaluations = 0;
        let mut failed_before = "ground";
        let mut attempt = 0;
        let grid = CubeGrid::new(n, sampling.per_edge);
        let directions = grid.directions();
        let (radius, binding, lip) = loop {
            let dr = r_max / sampling.radii as f64;
            let linear = |u: &DVector<f64>| {
                let d = &l_inv * u;
                let d2 = (0..n).map(|i| w[i] * d[i] * d[i]).sum::<f64>();
                ((&l * (&ad * &d)).norm_squared() - 1.0) / (self.h * d2)
            };
            // samples[d][j] = conditions at r = (j + 1) Δr, until the first failure.
            let mut samples: Vec<Vec<[f64; 4]>> = Vec::with_capacity(directions.len());
            for u in &directions {
                let mut row = Vec::new();
                for j in 1..=sampling.radii {
                    let y = u * (j as f64 * dr);
                    let dx = &l_inv * y;
                    let x: Vec<f64> = (0..n).map(|i| xe[i] + dx[i]).collect();
                    let s = self.step_with(&mut stepper, &x);
                    evaluations += 1;
                    let (v_now, v_next) = (v_of(&x), v_of(&s.next[..n]));
                    let d2 = (0..n).map(|i| w[i] * dx[i] * dx[i]).sum::<f64>();
                    let g = self.conditions(&s, d2, v_now, v_next);
                    let failed = s.fell || g.iter().any(|v| v.is_nan() || *v >= 0.0);
                    if s.fell || g.iter().any(|v| !v.is_finite()) {
                        break;
                    }
                    row.push(g);
                    if failed {
                        break;
                    }
                }
                samples.push(row);
            }
            // Lipschitz estimates over neighbour pairs, per radius: lip[j][c] = (L_u, L_r) of
            // condition c from the pairs at radii up to r_(j+2) (the shell a sample at r_(j+1)
            // stands for, and everything inside), doubled.
            let radii = sampling.radii;
            let mut shell = vec![[(0.0f64, 0.0f64); 4]; radii + 1];
            for (d, row) in samples.iter().enumerate() {
                for j in 1..row.len() {
                    for (c, l) in shell[j].iter_mut().enumerate() {
                        l.1 = l.1.max((row[j][c] - row[j - 1][c]).abs() / dr);
                    }
                }
                for e in grid.neighbours(d) {
                    let du = (&directions[d] - &directions[e]).norm();
                    for (j, (a, b)) in row.iter().zip(&samples[e]).enumerate() {
                        for (c, l) in shell[j].iter_mut().enumerate() {
                            l.0 = l.0.max((a[c] - b[c]).abs() / du);
                        }
                    }
                }
            }
            let mut lip = vec![[(0.0f64, 0.0f64); 4]; radii];
            let mut envelope = [(0.0f64, 0.0f64); 4];
            for (j, doubled) in lip.iter_mut().enumerate() {
                for near in &shell[j..=(j + 1).min(radii)] {
                    for (e, l) in envelope.iter_mut().zip(near) {
                        *e = (e.0.max(l.0), e.1.max(l.1));
                    }
                }
                *doubled = envelope.map(|(u, r)| (2.0 * u, 2.0 * r));
            }
            let delta = grid.covering();
            let margin = |j: usize, c: usize| lip[j][c].0 * delta + lip[j][c].1 * dr;
            // r*(d): the largest sampled radius up to which every sample passes with margin;
            // the linear value (−1 for the decrease, the equilibrium's values for the rest)
            // stands for r = 0.
            let mut radius = r_max;
            let mut binding = "ground";
            for (u, row) in directions.iter().zip(&samples) {
                if linear(u) + margin(0, 0) >= 0.0 {
                    return Err(CertificateError::Empty(CONDITIONS[0]));
                }
                let mut reach = row.len();
                let mut why = if row.len() < radii { "ground" } else { "" };
                for (j, g) in row.iter().enumerate() {
                    if let Some(c) = (0..4)
                        .find(|&c| (g[c] + margin(j, c)).is_nan() || g[c] + margin(j, c) >= 0.0)
                    {
                        reach = j;
                        why = CONDITIONS[c];
                        break;
                    }
                }
                let r = reach as f64 * dr;
                if r < radius {
                    radius = r;
                    binding = if why.is_empty() { "ground" } else { why };
                }
            }
            if radius > 0.0 {
                let reached = (radius / dr).round() as usize;
                let binding = if radius == r_max && attempt > 0 {
                    failed_before
                } else {
                    binding
                };
                break (
                    radius,
                    binding,
                    lip[reached.saturating_sub(1).min(radii - 1)],
                );
            }
            if attempt == 7 {
                return Err(CertificateError::Empty(binding));
            }
            failed_before = binding;
            r_max /= 8.0;
            attempt += 1;
        };
        Ok(Certificate {
            method: Method::Sampled,
            dim: n,
            equilibrium: xe,
            p,
            level: radius * radius,
            binding,
            lipschitz: lip,
            evaluations,
            spectral_radius,
            h: self.h,
        })
    }
}

/// The limits of [`CONDITIONS`] after the decrease, normalized (a value ≥ 0 fails):
/// |T|/T_max − 1, −N/W and (|F_t| − μ N)/W, W = M_t g the robot's weight.
pub fn limit_margins(
    params: &Params,
    torque: f64,
    t_max: f64,
    contact: &ContactForces,
    mu: f64,
) -> [f64; 3] {
    let weight = params.M_t() * params.g;
    let n = contact.normal;
    [
        torque.abs() / t_max - 1.0,
        -n / weight,
        (contact.tangential.abs() - mu * n) / weight,
    ]
}

/// Solves Aᵀ P A − P = −h diag(w) for symmetric P (Kronecker form; n ≤ 4).
fn discrete_lyapunov(a: &DMatrix<f64>, h: f64, w: &[f64]) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let kron = at.kronecker(&at) - DMatrix::identity(n * n, n * n);
    let q = DVector::from_fn(n * n, |i, _| {
        if i % (n + 1) == 0 {
            -h * w[i / (n + 1)]
        } else {
            0.0
        }
    });
    let vec_p = kron.lu().solve(&q)?;
    let p = DMatrix::from_column_slice(n, n, vec_p.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// Directions on the faces of [−1, 1]ⁿ, m × … × m cell centres per face, projected on
/// the unit sphere.
struct CubeGrid {
    n: usize,
    m: usize,
}

impl CubeGrid {
    fn new(n: usize, m: usize) -> Self {
        CubeGrid { n, m: m.max(1) }
    }

    fn per_face(&self) -> usize {
        self.m.pow(self.n as u32 - 1)
    }

    /// The point of face `f` (axis f / 2, sign of f % 2) at cell `cell`.
    fn point(&self, f: usize, cell: usize) -> DVector<f64> {
        let (axis, sign) = (f / 2, if f.is_multiple_of(2) { 1.0 } else { -1.0 });
        let mut v = DVector::zeros(self.n);
        let mut rest = cell;
        for i in 0..self.n {
            if i == axis {
                v[i] = sign;
                continue;
            }
            let k = rest % self.m;
            rest /= self.m;
            v[i] = -1.0 + (2.0 * k as f64 + 1.0) / self.m as f64;
        }
        v.normalize()
    }

    fn directions(&self) -> Vec<DVector<f64>> {
        (0..2 * self.n)
            .flat_map(|f| (0..self.per_face()).map(move |c| (f, c)))
            .map(|(f, c)| self.point(f, c))
            .collect()
    }

    /// The next cell along each in-face axis (same face).
    fn neighbours(&self, d: usize) -> Vec<usize> {
        let (f, cell) = (d / self.per_face(), d % self.per_face());
        let mut out = Vec::new();
        let mut stride = 1;
        for _ in 0..self.n - 1 {
            if (cell / stride) % self.m + 1 < self.m {
                out.push(f * self.per_face() + cell + stride);
            }
            stride *= self.m;
        }
        out
    }

    /// Every unit vector is within this distance of a grid direction: a point a of the
    /// cube surface is within √(n−1)/m of a cell centre b, and projecting two points of
    /// norm ≥ 1 on the sphere at most doubles their distance.
    fn covering(&self) -> f64 {
        2.0 * ((self.n - 1) as f64).sqrt() / self.m as f64
    }
}

impl Certificate {
    /// The same set at the level `proof` proved, marked as proven.
    pub fn proven(&self, proof: &crate::proof::Proof) -> Certificate {
        let sampled_level = match self.method {
            Method::Sampled => self.level,
            Method::Proven { sampled_level, .. } => sampled_level,
        };
        Certificate {
            method: Method::Proven {
                sampled_level,
                contraction: proof.contraction,
                boxes: proof.boxes,
            },
            level: proof.level,
            ..self.clone()
        }
    }

    /// How the level was obtained, in words (the maps' and reports' wording).
    pub fn method_text(&self) -> String {
        match self.method {
            Method::Sampled => {
                "estimated by sampling (twr_control::certificate; not a proof)".to_owned()
            }
            Method::Proven {
                sampled_level,
                contraction,
                boxes,
            } => format!(
                "proven by interval arithmetic (twr_control::proof: contraction factor {contraction:.9} over the set, {boxes} boxes; the sampled estimate is {sampled_level:.6e})"
            ),
        }
    }

    /// V(X) = (X − X_e)ᵀ P (X − X_e).
    /// No allocation: the sweeps evaluate it at every communication step.
    pub fn value(&self, x: &[f64]) -> f64 {
        let n = self.dim;
        let mut d = [0.0; 4];
        for (di, (xi, ei)) in d.iter_mut().zip(x.iter().zip(&self.equilibrium)).take(n) {
            *di = xi - ei;
        }
        (0..n)
            .map(|i| d[i] * (0..n).map(|j| self.p[(i, j)] * d[j]).sum::<f64>())
            .sum()
    }

    /// X is in the certified set.
    pub fn contains(&self, x: &[f64]) -> bool {
        self.value(x) <= self.level
    }

    /// The half-width of the set along coordinate `i` (the largest |X_i − X_e,i| in it):
    /// √(c (P⁻¹)_ii).
    pub fn extent(&self, i: usize) -> f64 {
        let inv = self
            .p
            .clone()
            .try_inverse()
            .unwrap_or_else(|| DMatrix::zeros(1, 1));
        (self.level * inv[(i, i)]).sqrt()
    }

    /// The half-width along coordinate `i` with the others at the equilibrium:
    /// √(c / P_ii).
    pub fn axis_extent(&self, i: usize) -> f64 {
        (self.level / self.p[(i, i)]).sqrt()
    }
}
