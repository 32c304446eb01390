//! Proven basins: a certified set of [`crate::certificate`] checked by interval arithmetic
//! over the exact flow, not sampled.
//!
//! What is proven, for S = {X : |L (X − X_e)|² ≤ c} (P = LᵀL the certificate's matrix):
//! 1. for every X in S, every point of the step's trajectory (not only its ends) has
//!    N > 0, |F_t| < μ N and |θ + α| < π/2, and the held torque has |T| < T_max (so the
//!    saturation never acts and the law is the smooth one);
//! 2. the step map F is a contraction of S in the norm |L ·|: ‖L J_F(X) L⁻¹‖₂ ≤ q < 1
//!    at every X in S, and q √c + |L (F(X_e) − X_e)| ≤ √c.
//!
//! Then F maps S into itself (|L(F(X) − X_e)| ≤ |L(F(X) − F(X_e))| + |L(F(X_e) − X_e)|),
//! and by Banach's theorem it has one fixed point X* in S to which every trajectory from
//! S converges geometrically (|L(X_k − X*)| ≤ qᵏ |L(X_0 − X*)|), within the limits at
//! every instant. X* is the exact flow's equilibrium, within
//! |L(F(X_e) − X_e)| / (1 − q) of the integrator's X_e.
//!
//! How: branch and bound over boxes of Y = L (X − X_e) covering the ball |Y|² ≤ c; each
//! box mapped to X by an enclosure of L⁻¹ (the float inverse and a bound of its
//! residual); the torque and its gradient over the box in [`IntervalDual`] arithmetic;
//! the step integrated by `substeps` validated Picard enclosures
//! ([`twr_model::interval::picard_step`]) of the plant and its variational equation (the
//! state's Jacobian, seeded per X direction), which bound the state over each substep
//! (`during`, where the contact conditions are checked) and at its end; the controller's
//! integral advanced exactly. A box whose conditions do not hold is bisected along its
//! widest side, down to a smallest width; one that fails there fails the level.
//!
//! Two assumptions: the platform's sin, cos, ln and atan2 are within 4 ulp (see
//! [`twr_model::interval`]), and the float singular value decomposition of the midpoint
//! matrix is backward stable (its largest singular value is then within 1e-12 of the
//! exact one by Weyl's inequality: a margin we add).

use std::time::Instant;

use nalgebra::DMatrix;
use twr_model::dual::Scalar;
use twr_model::interval::{Interval, IntervalDual, picard_step};
use twr_model::terrain::Incline;
use twr_model::{ContactGeometry, Robot};

use crate::baseline::Baseline;
use crate::certificate::{Certificate, LoopController, SampledLoop};
use crate::gain_scheduled::GainScheduled;
use crate::lfbc::Lfbc;
use crate::measurement::Measurement;

/// The torque of a law over any [`Scalar`] from the closed-loop state, as long as the
/// law's smooth branch holds (no saturation; the LFBC's guard inactive).
pub trait ProvableLaw: LoopController {
    /// The unsaturated torque at closed-loop state `x` ([`SampledLoop::state`]'s layout)
    /// on the plane `alpha` with reference `v_ref`, and the margin that must stay
    /// positive over a box for that formula to be the law's (`None`: always).
    fn smooth_torque<S: Scalar>(&self, x: &[S; 4], alpha: f64, v_ref: f64) -> (S, Option<S>);

    /// The law's own saturation [N m].
    fn saturation(&self) -> f64;
}

/// T = T_e − K [∫(ẋ − v_ref), ẋ − v_ref, θ − θ_e, θ̇] (lqr::state_feedback without its
/// saturation).
fn affine<S: Scalar>(k: [f64; 4], theta_e: f64, torque_e: f64, x: &[S; 4], v_ref: f64) -> S {
    let e = [x[0], x[1] - v_ref, x[2] - theta_e, x[3]];
    let u = (0..4).fold(S::constant(0.0), |acc, i| acc + e[i] * k[i]);
    S::constant(torque_e) - u
}

impl ProvableLaw for Baseline {
    fn smooth_torque<S: Scalar>(&self, x: &[S; 4], _: f64, v_ref: f64) -> (S, Option<S>) {
        let d = self.design();
        (affine(d.k, d.theta_e, d.torque_e, x, v_ref), None)
    }

    fn saturation(&self) -> f64 {
        self.torque_limit()
    }
}

impl ProvableLaw for GainScheduled {
    fn smooth_torque<S: Scalar>(&self, x: &[S; 4], alpha: f64, v_ref: f64) -> (S, Option<S>) {
        let (k, theta_e, torque_e) = self.schedule().at(alpha);
        (affine(k, theta_e, torque_e, x, v_ref), None)
    }

    fn saturation(&self) -> f64 {
        self.torque_limit()
    }
}

impl ProvableLaw for Lfbc {
    fn smooth_torque<S: Scalar>(&self, x: &[S; 4], alpha: f64, v_ref: f64) -> (S, Option<S>) {
        let m = Measurement {
            x_dot: x[0],
            theta: x[1],
            theta_dot: x[2],
            alpha: S::constant(alpha),
            phi: S::constant(0.0),
            v_ref: S::constant(v_ref),
        };
        let law = self.law();
        let out = law.torque_with_of(&self.design().lifted(), &m);
        // Unsaturated where the proof holds (|T| < T_max is checked over the box).
        (out.torque, Some(out.terms.margin - law.guard()))
    }

    fn saturation(&self) -> f64 {
        self.law().torque_limit()
    }
}

/// How hard the prover tries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProofBudget {
    /// Picard substeps per communication step (the enclosure's width falls as 1/m).
    pub substeps: usize,
    /// Boxes evaluated per level tried before the level is given up.
    pub boxes: usize,
    /// Smallest box side, as a fraction of the ball's radius √c.
    pub smallest: f64,
    /// Levels tried: the sampled level c times 2⁻ᵏ, k < levels, from the smallest up.
    pub levels: usize,
}

impl ProofBudget {
    /// 32 substeps, 20 000 boxes per level, sides down to 1/64 of the radius, 40 levels
    /// (from c / 2⁴⁰ up): seconds per set.
    pub const DEFAULT: ProofBudget = ProofBudget {
        substeps: 32,
        boxes: 20_000,
        smallest: 1.0 / 64.0,
        levels: 40,
    };
}

/// The conditions a box can fail, in the order they are checked.
pub const PROOF_CONDITIONS: [&str; 8] = [
    "enclosure",
    "law's smooth branch",
    "|T| < T_max",
    "N > 0",
    "|F_t| < mu N",
    "ground",
    "contraction",
    "box budget",
];

/// A level proven by interval arithmetic.
#[derive(Clone, Debug, PartialEq)]
pub struct Proof {
    /// The proven level c of the certificate's V (≤ the sampled level it started from).
    pub level: f64,
    /// The contraction factor q bounded over the set.
    pub contraction: f64,
    /// |L (F(X_e) − X_e)| (upper bound): how far the integrator's fixed point is from
    /// being the flow's.
    pub offset: f64,
    /// Boxes evaluated, over all levels tried.
    pub boxes: usize,
    /// The condition that failed at the next level up ("none" if the sampled level itself
    /// was proven).
    pub failed_above: &'static str,
    /// Wall time \[s\].
    pub seconds: f64,
    /// The budget used.
    pub budget: ProofBudget,
}

/// Why nothing was proven.
#[derive(Clone, Debug, PartialEq)]
pub enum ProofError {
    /// The enclosure of L⁻¹ or of the step at X_e failed.
    Enclosure(&'static str),
    /// No level tried passed; the condition that failed at the smallest.
    Nothing(&'static str),
}

impl std::fmt::Display for ProofError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ProofError::Enclosure(what) => write!(f, "no validated enclosure: {what}"),
            ProofError::Nothing(why) => {
                write!(f, "no level proven; at the smallest tried: {why}")
            }
        }
    }
}

impl std::error::Error for ProofError {}

/// A point interval.
fn pt(x: f64) -> Interval {
    Interval::point(x)
}

/// Interval matrix times interval vector.
fn mat_vec(m: &[[Interval; 4]; 4], v: &[Interval; 4], n: usize) -> [Interval; 4] {
    std::array::from_fn(|i| {
        if i >= n {
            return pt(0.0);
        }
        (0..n).fold(pt(0.0), |acc, j| acc + m[i][j] * v[j])
    })
}

/// The interval matrix of a float matrix.
fn points(m: &DMatrix<f64>) -> [[Interval; 4]; 4] {
    std::array::from_fn(|i| {
        std::array::from_fn(|j| {
            if i < m.nrows() && j < m.ncols() {
                pt(m[(i, j)])
            } else {
                pt(0.0)
            }
        })
    })
}

/// The prover of one loop and one certificate.
struct Prover<'a, C: ProvableLaw> {
    sampled: &'a SampledLoop<C>,
    cert: &'a Certificate,
    robot: Robot<Incline>,
    geometry: ContactGeometry<f64>,
    n: usize,
    l: [[Interval; 4]; 4],
    l_inv: [[Interval; 4]; 4],
    limit: f64,
    budget: ProofBudget,
}

/// What one box gave.
enum Verdict {
    /// Holds, with this bound of ‖L J L⁻¹‖₂.
    Holds(f64),
    /// Fails this condition (index into [`PROOF_CONDITIONS`]).
    Fails(usize),
}

impl<'a, C: ProvableLaw> Prover<'a, C> {
    /// The prover of the ball of |L (X − X_e)| around the certificate's X_e.
    fn new(
        sampled: &'a SampledLoop<C>,
        cert: &'a Certificate,
        l: &DMatrix<f64>,
        budget: ProofBudget,
    ) -> Result<Self, ProofError> {
        let n = cert.dim;
        let approx = l
            .clone()
            .try_inverse()
            .ok_or(ProofError::Enclosure("L is singular"))?;
        // L⁻¹ = Ã (I − R)⁻¹ with R = I − L Ã: every entry of L⁻¹ − Ã is within
        // ‖Ã‖∞ η / (1 − η), η = ‖R‖∞ (bounded in interval arithmetic).
        let (li, ai) = (points(l), points(&approx));
        let eta = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let lj = (0..n).fold(pt(0.0), |acc, k| acc + li[i][k] * ai[k][j]);
                        let r = pt(if i == j { 1.0 } else { 0.0 }) - lj;
                        r.lo().abs().max(r.hi().abs())
                    })
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        if eta.is_nan() || eta >= 0.5 {
            return Err(ProofError::Enclosure("the residual of L⁻¹ is not small"));
        }
        let norm_a = (0..n)
            .map(|i| (0..n).map(|j| approx[(i, j)].abs()).sum::<f64>())
            .fold(0.0, f64::max);
        let err = (norm_a * eta / (1.0 - eta)).next_up() * (1.0 + 1e-12);
        let l_inv = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                if i < n && j < n {
                    let a = approx[(i, j)];
                    Interval::new(a - err, a + err).unwrap_or(Interval::ENTIRE) + pt(0.0)
                } else {
                    pt(0.0)
                }
            })
        });
        let robot = sampled.robot().clone();
        let geometry = robot.geometry(0.0);
        let limit = sampled
            .torque_limit()
            .min(sampled.controller().saturation());
        Ok(Prover {
            sampled,
            cert,
            robot,
            geometry,
            n,
            l: li,
            l_inv,
            limit,
            budget,
        })
    }

    /// The closed-loop state box of a Y box.
    fn state_box(&self, y: &[Interval; 4]) -> [Interval; 4] {
        let d = mat_vec(&self.l_inv, y, self.n);
        std::array::from_fn(|i| {
            if i < self.n {
                d[i] + self.cert.equilibrium[i]
            } else {
                pt(0.0)
            }
        })
    }

    /// One communication step over the box `x` of closed-loop states: the conditions
    /// over the whole step, the interval Jacobian J_F, and the end box.
    #[allow(clippy::type_complexity)]
    fn step(&self, x: &[Interval; 4]) -> Result<([[Interval; 4]; 4], [Interval; 4]), usize> {
        let n = self.n;
        let k = C::LOOP_STATE;
        let (alpha, v_ref, h) = (
            self.sampled.slope(),
            self.sampled.reference(),
            self.sampled.period(),
        );
        let law = self.sampled.controller();
        // Torque and its gradient: one seed per direction of X.
        let mut torque = pt(0.0);
        let mut grad = [pt(0.0); 4];
        for (j, g) in grad.iter_mut().enumerate().take(n) {
            let seeded: [IntervalDual; 4] = std::array::from_fn(|i| {
                IntervalDual::new(x[i], pt(if i == j { 1.0 } else { 0.0 }))
            });
            let (t, margin) = law.smooth_torque(&seeded, alpha, v_ref);
            if let Some(m) = margin
                && m.v.lo() <= 0.0
            {
                return Err(1);
            }
            torque = t.v;
            *g = t.d;
        }
        if !(torque.hi() < self.limit && torque.lo() > -self.limit) {
            return Err(2);
        }
        let g = self.geometry.lifted::<IntervalDual>();
        let gi = self.geometry.lifted::<Interval>();
        let robot = &self.robot;
        // y = [ẋ, θ, θ̇] and its Jacobian Φ = ∂y/∂X (3 × 4, column-major after y).
        let field = |b: &[Interval; 15]| -> [Interval; 15] {
            let mut out = [pt(0.0); 15];
            for j in 0..n {
                let dual = |i: usize| IntervalDual::new(b[i], b[3 + 3 * j + i]);
                let (x_dot, theta, theta_dot) = (dual(0), dual(1), dual(2));
                let (s, c) = theta.sin_cos();
                let t = IntervalDual::new(torque, grad[j]);
                let a = robot.accelerations_of(&g, s, c, x_dot, theta_dot, t);
                out[0] = a.x_ddot.v;
                out[1] = theta_dot.v;
                out[2] = a.theta_ddot.v;
                out[3 + 3 * j] = a.x_ddot.d;
                out[3 + 3 * j + 1] = theta_dot.d;
                out[3 + 3 * j + 2] = a.theta_ddot.d;
            }
            out
        };
        let mut y = [pt(0.0); 15];
        y[..3].copy_from_slice(&x[k..k + 3]);
        for i in 0..3 {
            y[3 + 3 * (k + i) + i] = pt(1.0);
        }
        let hk = h / self.budget.substeps as f64;
        let mu = self.sampled.friction();
        let ground = std::f64::consts::FRAC_PI_2;
        for _ in 0..self.budget.substeps {
            let (during, end) = picard_step(field, &y, hk).ok_or(0usize)?;
            let (s, c) = during[1].sin_cos();
            let f = robot.contact_forces_of(&gi, s, c, during[0], during[2], torque);
            if f.normal.lo() <= 0.0 {
                return Err(3);
            }
            let grip = f.normal * mu;
            if !(f.tangential.hi() < grip.lo() && -f.tangential.lo() < grip.lo()) {
                return Err(4);
            }
            let tilt = during[1] + alpha;
            if !(tilt.hi() < ground && tilt.lo() > -ground) {
                return Err(5);
            }
            y = end;
        }
        let mut jac = [[pt(0.0); 4]; 4];
        let mut next = [pt(0.0); 4];
        if k == 1 {
            // ∫ advances by (ẋ − v_ref) h with the ẋ of the step's start.
            jac[0][0] = pt(1.0);
            jac[0][1] = pt(h);
            next[0] = x[0] + (x[1] - v_ref) * h;
        }
        for i in 0..3 {
            next[k + i] = y[i];
            for (j, col) in jac[k + i].iter_mut().enumerate().take(n) {
                *col = y[3 + 3 * j + i];
            }
        }
        Ok((jac, next))
    }

    /// ‖L J L⁻¹‖₂ bounded: ‖mid‖₂ + ‖R‖₂ with R the entrywise radius (‖E‖₂ ≤ ‖|E|‖₂ ≤
    /// ‖R‖₂ for |E| ≤ R), both by float SVD with 1e-12 added.
    fn contraction(&self, jac: &[[Interval; 4]; 4]) -> f64 {
        let n = self.n;
        let lj: [[Interval; 4]; 4] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..n).fold(pt(0.0), |a, k| a + self.l[i][k] * jac[k][j]))
        });
        let m: [[Interval; 4]; 4] = std::array::from_fn(|i| {
            std::array::from_fn(|j| (0..n).fold(pt(0.0), |a, k| a + lj[i][k] * self.l_inv[k][j]))
        });
        let mid = DMatrix::from_fn(n, n, |i, j| m[i][j].mid());
        let radius = DMatrix::from_fn(n, n, |i, j| {
            let (c, e) = (m[i][j].mid(), m[i][j]);
            (e.hi() - c).max(c - e.lo()).next_up()
        });
        let norm = |a: DMatrix<f64>| a.singular_values().max() + 1e-12;
        (norm(mid) + norm(radius)).next_up()
    }

    fn verdict(&self, y: &[Interval; 4]) -> Verdict {
        let x = self.state_box(y);
        match self.step(&x) {
            Ok((jac, _)) => {
                let q = self.contraction(&jac);
                if q < 1.0 {
                    Verdict::Holds(q)
                } else {
                    Verdict::Fails(6)
                }
            }
            Err(c) => Verdict::Fails(c),
        }
    }

    /// Branch and bound over the ball |Y|² ≤ c: the largest q, or the failed condition.
    fn level(&self, c: f64, boxes: &mut usize) -> Result<f64, usize> {
        let n = self.n;
        let r = c.sqrt();
        let smallest = self.budget.smallest * r;
        let whole = Interval::new(-r, r).unwrap_or(Interval::ENTIRE);
        let mut stack = vec![std::array::from_fn::<Interval, 4, _>(|i| {
            if i < n { whole } else { pt(0.0) }
        })];
        let mut q_max: f64 = 0.0;
        let mut spent = 0;
        while let Some(b) = stack.pop() {
            // The squared distance of the box from 0: outside the ball, nothing to prove.
            let near: f64 = b[..n]
                .iter()
                .map(|i| {
                    let d = if i.lo() > 0.0 {
                        i.lo()
                    } else if i.hi() < 0.0 {
                        -i.hi()
                    } else {
                        0.0
                    };
                    d * d
                })
                .sum();
            if near > c {
                continue;
            }
            spent += 1;
            *boxes += 1;
            if spent > self.budget.boxes {
                return Err(7);
            }
            match self.verdict(&b) {
                Verdict::Holds(q) => q_max = q_max.max(q),
                Verdict::Fails(why) => {
                    let (widest, w) = (0..n)
                        .map(|i| (i, b[i].width()))
                        .fold((0, 0.0), |a, e| if e.1 > a.1 { e } else { a });
                    if w < smallest {
                        return Err(why);
                    }
                    let m = b[widest].mid();
                    let mut lo = b;
                    let mut hi = b;
                    lo[widest] = Interval::new(b[widest].lo(), m).unwrap_or(b[widest]);
                    hi[widest] = Interval::new(m, b[widest].hi()).unwrap_or(b[widest]);
                    stack.push(lo);
                    stack.push(hi);
                }
            }
        }
        Ok(q_max)
    }

    /// |L (F(X_e) − X_e)|, bounded above.
    fn offset(&self) -> Result<f64, ProofError> {
        let xe: [Interval; 4] = std::array::from_fn(|i| {
            if i < self.n {
                pt(self.cert.equilibrium[i])
            } else {
                pt(0.0)
            }
        });
        let (_, next) = self
            .step(&xe)
            .map_err(|c| ProofError::Enclosure(PROOF_CONDITIONS[c]))?;
        let d: [Interval; 4] = std::array::from_fn(|i| next[i] - xe[i]);
        let y = mat_vec(&self.l, &d, self.n);
        let s: f64 = y[..self.n]
            .iter()
            .map(|i| {
                let m = i.lo().abs().max(i.hi().abs());
                m * m
            })
            .sum();
        Ok(s.sqrt().next_up() * (1.0 + 1e-12))
    }
}

impl<C: ProvableLaw> SampledLoop<C> {
    /// Proves the largest level of the certificate's V it can among the sampled level's
    /// halvings (see the module text for what is proven).
    pub fn prove(&self, cert: &Certificate, budget: ProofBudget) -> Result<Proof, ProofError> {
        let start = Instant::now();
        let l = cert
            .p
            .clone()
            .cholesky()
            .ok_or(ProofError::Enclosure("P is not positive definite"))?
            .l()
            .transpose();
        let prover = Prover::new(self, cert, &l, budget)?;
        let offset = prover.offset()?;
        let mut boxes = 0;
        let mut failed_above = "none";
        // From the smallest level up, doubling c, until one fails: a passing level costs
        // few boxes, so the whole search costs about one failing level.
        let mut best = None;
        for k in (0..budget.levels.max(1)).rev() {
            let c = cert.level * 0.5f64.powi(k as i32);
            // The ball of |L ·| a little larger than {V ≤ c}: P and LᵀL differ by rounding.
            match prover.level(c * (1.0 + 1e-9), &mut boxes) {
                Ok(q) if q * c.sqrt() + offset <= c.sqrt() => best = Some((c, q)),
                Ok(_) => {
                    failed_above = "contraction";
                    break;
                }
                Err(why) => {
                    failed_above = PROOF_CONDITIONS[why];
                    break;
                }
            }
        }
        if let Some((level, contraction)) = best {
            return Ok(Proof {
                level,
                contraction,
                offset,
                boxes,
                failed_above,
                seconds: start.elapsed().as_secs_f64(),
                budget,
            });
        }
        Err(ProofError::Nothing(failed_above))
    }
}
