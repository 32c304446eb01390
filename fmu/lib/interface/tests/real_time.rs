//! The real-time loop of the controller FMUs against a discrete-time loop written out by
//! hand: samples every n communication steps, the torque d steps later, held between,
//! and the controller's state advanced with the last sample.

use proptest::prelude::*;
use twr_control::{ControlError, Controller, Measurement};
use twr_fmi_core::{
    Interface, ModelInfo, ParameterRule, Values, Variable, instance::Instance, logger::Logger,
};
use twr_interface::controller::{CLOSED_LOOP_EXPERIMENT, ControllerFmu, ControllerModel};
use twr_interface::measured::{THETA, V_REF, X_DOT};
use twr_interface::real_time::REAL_TIME_RULES;

/// T = -k theta - c I with I the integral of x_dot - v_ref: a law with a state.
#[derive(Clone, Debug)]
struct Toy {
    integral: f64,
}

const K: f64 = 3.0;
const C: f64 = 0.5;

fn law(integral: f64, m: &Measurement) -> f64 {
    -K * m.theta - C * integral
}

impl Controller for Toy {
    type Output = f64;
    const STATE_LEN: usize = 1;
    fn output(&self, m: &Measurement) -> f64 {
        law(self.integral, m)
    }
    fn advance(&mut self, m: &Measurement, h: f64) {
        self.integral += h * (m.x_dot - m.v_ref);
    }
    fn save(&self, out: &mut [f64]) {
        out[0] = self.integral;
    }
    fn restore(&mut self, saved: &[f64]) {
        self.integral = saved[0];
    }
}

twr_interface::variables! {
    x_dot: f64 => X_DOT,
    theta: f64 => THETA,
    v_ref: f64 => V_REF,
    T: f64 => Variable::real_output("N.m", "T = -k theta - c integral"),
    @real_time,
}

struct ToyFmu;

impl ControllerFmu for ToyFmu {
    type Controller = Toy;
    const TABLE: &'static [Variable] = &TABLE;
    const INFO: ModelInfo = ModelInfo {
        model_identifier: "Toy",
        description: "A test law",
        documentation: "",
        version: "0",
        default_experiment: CLOSED_LOOP_EXPERIMENT,
    };
    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = &[REAL_TIME_RULES];
    fn build(_: &Values) -> Result<Toy, ControlError> {
        Ok(Toy { integral: 0.0 })
    }
    fn write_outputs(_: &Toy, torque: &f64, values: &mut Values) {
        values.set(vr::T, *torque);
    }
}

type Fmu = Instance<ControllerModel<ToyFmu>>;

const H: f64 = 1e-3;

fn started(period: f64, delay: f64) -> Result<Fmu, String> {
    let mut fmu = Fmu::new(Logger::silent(), Interface::CoSimulation);
    fmu.setup_experiment(None, 0.0, None).unwrap();
    fmu.set_real(
        &[vr::sample_period.vr(), vr::computation_delay.vr()],
        &[period, delay],
    )
    .map_err(|e| format!("{e:?}"))?;
    fmu.enter_initialization_mode();
    fmu.exit_initialization_mode()
        .map_err(|e| format!("{e:?}"))?;
    Ok(fmu)
}

fn set_inputs(fmu: &mut Fmu, (x_dot, theta): (f64, f64)) {
    fmu.set_real(&[vr::x_dot.vr(), vr::theta.vr()], &[x_dot, theta])
        .unwrap();
}

fn torque(fmu: &mut Fmu) -> f64 {
    let mut t = [0.0];
    fmu.get_real(&[vr::T.vr()], &mut t).unwrap();
    t[0]
}

/// The loop by hand: sample at every n-th point, apply d points later (the first sample
/// from the start), the integral advanced with the last sample.
fn by_hand(inputs: &[(f64, f64)], n: usize, d: usize) -> Vec<f64> {
    let mut integral = 0.0;
    let mut sampled = Measurement::default();
    let mut computed: Vec<(usize, f64)> = Vec::new();
    let mut out = Vec::new();
    for (j, &(x_dot, theta)) in inputs.iter().enumerate() {
        let m = Measurement {
            x_dot,
            theta,
            ..Measurement::default()
        };
        if j % n == 0 {
            computed.push((j + d, law(integral, &m)));
            sampled = m;
        }
        let shown = computed
            .iter()
            .rev()
            .find(|(at, _)| *at <= j)
            .unwrap_or(&computed[0])
            .1;
        out.push(shown);
        integral += H * (sampled.x_dot - sampled.v_ref);
    }
    out
}

fn through_the_fmu(inputs: &[(f64, f64)], n: usize, d: usize) -> Vec<f64> {
    let mut fmu = started(n as f64 * H, d as f64 * H).unwrap();
    let mut out = Vec::new();
    for (j, &u) in inputs.iter().enumerate() {
        set_inputs(&mut fmu, u);
        out.push(torque(&mut fmu));
        fmu.do_step(j as f64 * H, H).unwrap();
    }
    out
}

fn inputs() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((-2.0..2.0f64, -1.0..1.0f64), 1..80)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Sample-and-hold with a computation delay is the discrete-time loop.
    #[test]
    fn the_loop_samples_holds_and_delays(inputs in inputs(), n in 1usize..8, d_frac in 0.0..=1.0f64) {
        let d = (d_frac * n as f64).floor() as usize;
        let fmu = through_the_fmu(&inputs, n, d);
        let hand = by_hand(&inputs, n, d);
        for (j, (a, b)) in fmu.iter().zip(&hand).enumerate() {
            prop_assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "point {j}: fmu {a}, by hand {b} (n {n}, d {d})");
        }
    }

    /// A sample period of 0 is the continuous law bit for bit.
    #[test]
    fn period_zero_is_the_continuous_law(inputs in inputs()) {
        let mut fmu = started(0.0, 0.0).unwrap();
        let mut integral = 0.0;
        for (j, &(x_dot, theta)) in inputs.iter().enumerate() {
            set_inputs(&mut fmu, (x_dot, theta));
            let m = Measurement { x_dot, theta, ..Measurement::default() };
            prop_assert_eq!(torque(&mut fmu).to_bits(), law(integral, &m).to_bits());
            integral += H * (x_dot - 0.0);
            fmu.do_step(j as f64 * H, H).unwrap();
        }
    }

    /// An FMU state saved mid-run restores the loop: the same outputs after it.
    #[test]
    fn a_saved_state_continues_the_same(inputs in inputs(), n in 1usize..8, d_frac in 0.0..=1.0f64, cut in 0.0..1.0f64) {
        let d = (d_frac * n as f64).floor() as usize;
        let cut = (cut * inputs.len() as f64) as usize;
        let mut fmu = started(n as f64 * H, d as f64 * H).unwrap();
        let run = |fmu: &mut Fmu, from: usize| -> Vec<u64> {
            let mut out = Vec::new();
            for (j, &u) in inputs.iter().enumerate().skip(from) {
                set_inputs(fmu, u);
                out.push(torque(fmu).to_bits());
                fmu.do_step(j as f64 * H, H).unwrap();
            }
            out
        };
        for (j, &u) in inputs.iter().enumerate().take(cut) {
            set_inputs(&mut fmu, u);
            fmu.do_step(j as f64 * H, H).unwrap();
        }
        let saved = Fmu::serialize(&fmu.snapshot());
        let first = run(&mut fmu, cut);
        // Run on elsewhere, then come back.
        set_inputs(&mut fmu, (5.0, 0.7));
        fmu.do_step(inputs.len() as f64 * H, H).unwrap();
        fmu.restore(&Fmu::deserialize(&saved).unwrap()).unwrap();
        prop_assert_eq!(run(&mut fmu, cut), first);
    }
}

/// The rule: a computation that outlasts its period, or a negative period, is refused.
#[test]
fn a_delay_longer_than_the_period_is_refused() {
    let err = started(1e-3, 2e-3).err().unwrap();
    assert!(err.contains("computation_delay"), "{err}");
    assert!(started(-1e-3, 0.0).is_err());
    assert!(started(f64::NAN, 0.0).is_err());
    assert!(started(0.0, 1e-3).is_err());
}

/// Found by the fuzz smoke: a step at a time past 2^64 periods saturates the sample counter
/// (it overflowed) and the loop goes on sampling at every later step.
#[test]
fn a_time_beyond_the_sample_grid_saturates() {
    let mut fmu = started(1e-3, 0.0).unwrap();
    set_inputs(&mut fmu, (0.5, 0.1));
    let mut t = 0.0;
    for h in [1e30, 1e30, 1e300] {
        fmu.do_step(t, h).unwrap();
        t += h;
    }
    set_inputs(&mut fmu, (0.25, 0.2));
    assert!(torque(&mut fmu).is_finite());
}
