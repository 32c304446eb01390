//! VanDerPol: the Van der Pol oscillator as an FMI 2.0 and 3.0 FMU (Co-Simulation and
//! Model Exchange), written from its equations with the twr-fmi export layers alone (no
//! robot crate), to show what an FMU of one's own takes: a variable table, a [`Model`]
//! and two export lines.
//!
//! The model, with a forcing input u:
//!
//! ```text
//! dx1/dt = x2
//! dx2/dt = mu (1 - x1^2) x2 - x1 + u
//! ```
//!
//! States x1 \[1\] and x2 [1/s] start at `x1_0`, `x2_0`; `mu` \[1\] >= 0 is the damping
//! parameter (0: the harmonic oscillator). Time in seconds. Co-Simulation integrates
//! each communication step with classical Runge-Kutta (RK4) in equal substeps of at most
//! `max_substep`; under Model Exchange the importer integrates. The directional
//! derivatives (the Jacobian of the right-hand side) are exact.

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::units::{Unit, define};
use twr_fmi_core::{
    DefaultExperiment, Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values, Variable,
    declare_variables,
};

// What each unknown depends on (ModelStructure).
const ON_X1: &[&str] = &["x1"];
const ON_X2: &[&str] = &["x2"];
const ON_ALL: &[&str] = &["u", "x1", "x2"];

/// The variable table (value references in order).
pub mod table {
    use super::*;
    declare_variables! {
        u: f64 => Variable::real_input(0.0, "1/s2", "Forcing, added to dx2/dt"),
        x1: f64 => Variable::real_output("1", "Position (continuous state)").dependencies(ON_X1),
        x2: f64 => Variable::real_output("1/s", "Velocity dx1/dt (continuous state)").dependencies(ON_X2),
        mu: f64 => Variable::real_parameter(1.0, "1", "Damping: mu (1 - x1^2) x2; 0 gives the harmonic oscillator").with_min(0.0).tunable(),
        x1_0: f64 => Variable::real_parameter(2.0, "1", "Initial x1"),
        x2_0: f64 => Variable::real_parameter(0.0, "1/s", "Initial x2"),
        max_substep: f64 => Variable::real_parameter(1e-3, "s", "Co-Simulation: longest RK4 substep of a communication step").with_min(1e-9),
        der_x1: f64 => Variable::real_derivative("x1", "1/s", "dx1/dt = x2").dependencies(ON_X2),
        der_x2: f64 => Variable::real_derivative("x2", "1/s2", "dx2/dt = mu (1 - x1^2) x2 - x1 + u").dependencies(ON_ALL),
    }
}
use table::{VARIABLES, Vars, vr};

/// The oscillator's state and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct VanDerPol {
    x: [f64; 2],
    mu: f64,
    max_substep: f64,
}

impl VanDerPol {
    /// The right-hand side at `x` with forcing `u`.
    pub fn rhs(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        [x[1], self.mu * (1.0 - x[0] * x[0]) * x[1] - x[0] + u]
    }

    /// One RK4 step of length `h` with `u` held.
    fn rk4(&self, x: [f64; 2], u: f64, h: f64) -> [f64; 2] {
        let at = |x: [f64; 2], k: [f64; 2], c: f64| [x[0] + c * k[0], x[1] + c * k[1]];
        let k1 = self.rhs(x, u);
        let k2 = self.rhs(at(x, k1, h / 2.0), u);
        let k3 = self.rhs(at(x, k2, h / 2.0), u);
        let k4 = self.rhs(at(x, k3, h), u);
        std::array::from_fn(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

/// The rules `initialize` enforces besides min/max.
const RULES: &[ParameterRule] = &[
    ParameterRule {
        parameters: &["mu"],
        rule: "must be >= 0",
    },
    ParameterRule {
        parameters: &["max_substep"],
        rule: "must be >= 1e-9",
    },
    ParameterRule {
        parameters: &["x1_0", "x2_0"],
        rule: "must be finite",
    },
];

impl Model for VanDerPol {
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "VanDerPol",
        description: "The Van der Pol oscillator (an example of the twr-fmi export layers)",
        documentation: "dx1/dt = x2, dx2/dt = mu (1 - x1^2) x2 - x1 + u, from x1_0, x2_0. Co-Simulation integrates each step with RK4 in equal substeps of at most max_substep; Model Exchange leaves the integration to the importer. The directional derivatives are the exact Jacobian.\n\nWritten from the equations with twr-fmi-core, twr-fmi2 and twr-fmi3 only: it shows that the export layers know nothing about the robot.",
        version: env!("CARGO_PKG_VERSION"),
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 20.0,
            tolerance: 1e-6,
            step_size: 1e-2,
        },
    };
    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[RULES];
    // The core knows the robot's units; this model brings the one it adds.
    const UNITS: &'static [Unit] = &[define("1/s2", (0, 0, -2, 0), None, None)];
    const MODEL_EXCHANGE: bool = true;
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = true;

    fn variables() -> &'static [Variable] {
        &VARIABLES
    }

    fn initialize(values: &Values, _: &Experiment) -> Result<Self, String> {
        if values.mu().is_nan() || values.mu() < 0.0 {
            return Err(format!("parameter `mu` = {} must be >= 0", values.mu()));
        }
        if values.max_substep().is_nan() || values.max_substep() < 1e-9 {
            let h = values.max_substep();
            return Err(format!("parameter `max_substep` = {h} must be >= 1e-9"));
        }
        let x = [values.x1_0(), values.x2_0()];
        if let Some((name, v)) = [("x1_0", x[0]), ("x2_0", x[1])]
            .into_iter()
            .find(|(_, v)| !v.is_finite())
        {
            return Err(format!("parameter `{name}` = {v} must be finite"));
        }
        Ok(VanDerPol {
            x,
            mu: values.mu(),
            max_substep: values.max_substep(),
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        values.set(vr::x1, self.x[0]);
        values.set(vr::x2, self.x[1]);
        let d = self.rhs(self.x, values.u());
        values.set(vr::der_x1, d[0]);
        values.set(vr::der_x2, d[1]);
    }

    fn do_step(&mut self, values: &Values, _t: f64, h: f64) -> Result<StepOutcome, String> {
        let n = (h / self.max_substep).ceil().max(1.0);
        let sub = h / n;
        for _ in 0..n as u64 {
            self.x = self.rk4(self.x, values.u(), sub);
        }
        if self.x.iter().all(|v| v.is_finite()) {
            Ok(StepOutcome::Complete)
        } else {
            Err(format!(
                "the state left the finite numbers (x1 = {}, x2 = {}): a smaller max_substep or a smaller forcing",
                self.x[0], self.x[1]
            ))
        }
    }

    fn save(&self, out: &mut ByteWriter) {
        out.f64(self.x[0]);
        out.f64(self.x[1]);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        let truncated = |_| "the saved VanDerPol state is truncated".to_owned();
        self.x = [
            input.f64().map_err(truncated)?,
            input.f64().map_err(truncated)?,
        ];
        Ok(())
    }

    fn continuous_states(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.x);
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        self.x.copy_from_slice(states);
    }

    fn derivatives(&self, values: &Values, out: &mut [f64]) {
        out.copy_from_slice(&self.rhs(self.x, values.u()));
    }

    /// The Jacobian of (x1, x2, der_x1, der_x2) over (u, x1, x2) along `seed`.
    fn directional_derivative(
        &self,
        _values: &Values,
        known: &[u32],
        seed: &[f64],
        unknown: &[u32],
        out: &mut [f64],
    ) {
        let (mut du, mut dx1, mut dx2) = (0.0, 0.0, 0.0);
        for (&k, &s) in known.iter().zip(seed) {
            match k {
                k if k == vr::u.vr() => du += s,
                k if k == vr::x1.vr() => dx1 += s,
                k if k == vr::x2.vr() => dx2 += s,
                _ => {}
            }
        }
        let [x1, x2] = self.x;
        let d_der_x2 =
            (-2.0 * self.mu * x1 * x2 - 1.0) * dx1 + self.mu * (1.0 - x1 * x1) * dx2 + du;
        for (&u, o) in unknown.iter().zip(out.iter_mut()) {
            *o = match u {
                u if u == vr::x1.vr() => dx1,
                u if u == vr::x2.vr() || u == vr::der_x1.vr() => dx2,
                u if u == vr::der_x2.vr() => d_der_x2,
                _ => 0.0,
            };
        }
    }
}

twr_fmi2::export_fmi2!(VanDerPol, model_exchange);
twr_fmi3::export_fmi3!(VanDerPol);

#[cfg(test)]
mod tests {
    use super::*;

    fn oscillator(mu: f64) -> VanDerPol {
        VanDerPol {
            x: [2.0, 0.0],
            mu,
            max_substep: 1e-3,
        }
    }

    /// With mu = 0 the oscillator is harmonic: x1 = 2 cos t, x2 = -2 sin t, and RK4's
    /// error over a period is far below 1e-9.
    #[test]
    fn without_damping_it_is_the_harmonic_oscillator() {
        let mut m = oscillator(0.0);
        let h = 1e-3;
        let steps = (2.0 * std::f64::consts::PI / h).round() as usize;
        for _ in 0..steps {
            m.x = m.rk4(m.x, 0.0, h);
        }
        let t = steps as f64 * h;
        assert!((m.x[0] - 2.0 * t.cos()).abs() < 1e-9, "{:?}", m.x);
        assert!((m.x[1] + 2.0 * t.sin()).abs() < 1e-9, "{:?}", m.x);
    }

    /// The directional derivative is the Jacobian of (x1, x2, der_x1, der_x2) over
    /// (u, x1, x2): it matches central differences, every entry.
    #[test]
    fn directional_derivative_matches_finite_differences() {
        let m = VanDerPol {
            x: [0.7, -1.3],
            mu: 2.5,
            max_substep: 1e-3,
        };
        let values = Values::start(&VARIABLES);
        let knowns = [vr::u.vr(), vr::x1.vr(), vr::x2.vr()];
        let unknowns = [vr::x1.vr(), vr::x2.vr(), vr::der_x1.vr(), vr::der_x2.vr()];
        // The unknowns at a perturbed (u, x1, x2).
        let at = |du: f64, dx: [f64; 2]| {
            let x = [m.x[0] + dx[0], m.x[1] + dx[1]];
            let d = m.rhs(x, du);
            [x[0], x[1], d[0], d[1]]
        };
        for (j, &k) in knowns.iter().enumerate() {
            let mut seed = [0.0; 3];
            seed[j] = 1.0;
            let mut out = [0.0; 4];
            m.directional_derivative(&values, &knowns, &seed, &unknowns, &mut out);
            let e = 1e-6;
            let step = |d: f64| at(d * seed[0], [d * seed[1], d * seed[2]]);
            let (plus, minus) = (step(e), step(-e));
            for i in 0..4 {
                let numeric = (plus[i] - minus[i]) / (2.0 * e);
                assert!(
                    (out[i] - numeric).abs() < 1e-7,
                    "d unknown {i} / d known {k}: {} vs {numeric}",
                    out[i]
                );
            }
        }
    }

    /// Every unit of the table is defined (the modelDescription declares each).
    #[test]
    fn every_unit_is_defined() {
        assert_eq!(twr_fmi_core::units::unknown_unit::<VanDerPol>(), None);
    }

    /// The declared min/max are the bounds the instance enforces.
    #[test]
    fn declared_bounds_agree_with_the_rules() {
        assert!(twr_fmi_core::conformance::declared_bounds_agree::<VanDerPol>().unwrap() > 0);
    }
}
