//! The one [`Model`] of every controller FMU: [`ControllerModel`] wraps a
//! [`twr_control::Controller`] so that a controller crate writes only its variable table,
//! how to build the controller from the parameters and which outputs to write.

use std::marker::PhantomData;

use twr_control::{ControlError, Controller, DEFAULT_TORQUE_LIMIT, Measurement};
use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::variable::Variable;
use twr_fmi_core::{
    DefaultExperiment, Experiment, Key, Model, ModelInfo, ParameterRule, StepOutcome, Values,
};
use twr_model::dual::Dual;
use twr_model::params::Requirement;

use crate::measured::MeasurementKeys;
use crate::real_time::{RealTimeKeys, RealTimeLoop};

/// What a controller crate supplies.
pub trait ControllerFmu: 'static {
    /// The controller it exports.
    type Controller: Controller;

    /// Identity and summary.
    const INFO: ModelInfo;

    /// The variable table (`&TABLE` of [`crate::variables!`]).
    const TABLE: &'static [Variable];

    /// Its rule groups (e.g. `&[robot::RULES[0], robot::RULES[1], TORQUE_LIMIT_RULES, &[...]]`).
    const PARAMETER_RULES: &'static [&'static [ParameterRule]];

    /// Builds the controller from the parameters (fmi2ExitInitializationMode).
    fn build(values: &Values) -> Result<Self::Controller, ControlError>;

    /// Writes the outputs and calculated parameters from an evaluation.
    fn write_outputs(
        controller: &Self::Controller,
        output: &<Self::Controller as Controller>::Output,
        values: &mut Values,
    );

    /// [`ControllerFmu::output_derivatives`] is implemented, exactly
    /// (providesDirectionalDerivative).
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = false;

    /// The derivatives of the Real outputs along the seeded measurement `m` (the law over
    /// dual numbers), as (output, derivative) for each output that depends on the inputs;
    /// the others' are 0.
    fn output_derivatives(
        _controller: &Self::Controller,
        _m: &Measurement<Dual>,
        _out: &mut dyn FnMut(Key<f64>, f64),
    ) {
    }
}

/// A controller FMU: the measured inputs read into a [`twr_control::Measurement`], the
/// controller evaluated and advanced with them, its state saved as numbers; with a
/// `sample_period` (the group `@real_time`), through its [`RealTimeLoop`].
pub struct ControllerModel<F: ControllerFmu> {
    controller: F::Controller,
    /// `None`: the continuous law (every communication point a sample, no delay).
    real_time: Option<RealTimeLoop<F::Controller>>,
    /// The current communication point \[s\] (outputs are read between steps).
    now: f64,
    fmu: PhantomData<F>,
}

impl<F: ControllerFmu> ControllerModel<F> {
    const MEASURED: MeasurementKeys = MeasurementKeys::of(F::TABLE);
    const REAL_TIME: RealTimeKeys = RealTimeKeys::of(F::TABLE);
}

impl<F: ControllerFmu> Model for ControllerModel<F> {
    const INFO: ModelInfo = F::INFO;
    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = F::PARAMETER_RULES;

    fn variables() -> &'static [Variable] {
        F::TABLE
    }

    fn initialize(values: &Values, experiment: &Experiment) -> Result<Self, String> {
        let real_time = Self::REAL_TIME.read(values, experiment.start_time)?;
        Ok(ControllerModel {
            controller: F::build(values).map_err(|e| e.to_string())?,
            real_time,
            now: experiment.start_time,
            fmu: PhantomData,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        let m = Self::MEASURED.read(values);
        let output = match &self.real_time {
            None => self.controller.output(&m),
            Some(rt) => rt.output(&self.controller, self.now, &m),
        };
        F::write_outputs(&self.controller, &output, values);
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepOutcome, String> {
        let m = Self::MEASURED.read(values);
        match &mut self.real_time {
            None => self.controller.advance(&m, h),
            Some(rt) => rt.advance(&mut self.controller, t, &m, h),
        }
        self.now = t + h;
        Ok(StepOutcome::Complete)
    }

    fn save(&self, out: &mut ByteWriter) {
        let mut state = vec![0.0; F::Controller::STATE_LEN];
        self.controller.save(&mut state);
        out.f64(self.now);
        if let Some(rt) = &self.real_time {
            rt.save(&mut state);
        }
        for v in state {
            out.f64(v);
        }
    }

    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = F::PROVIDES_DIRECTIONAL_DERIVATIVE;

    fn directional_derivative(
        &self,
        values: &Values,
        known: &[u32],
        seed: &[f64],
        unknown: &[u32],
        out: &mut [f64],
    ) {
        let m = Self::MEASURED.read_seeded(values, known, seed);
        out.fill(0.0);
        // Between samples, or with a computation delay, the output holds: no input moves it.
        if let Some(rt) = &self.real_time
            && !rt.feeds_through(self.now)
        {
            return;
        }
        F::output_derivatives(&self.controller, &m, &mut |key, d| {
            for (u, o) in unknown.iter().zip(out.iter_mut()) {
                if *u == key.vr() {
                    *o = d;
                }
            }
        });
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        let truncated = || "truncated controller state".to_owned();
        self.now = input.f64().map_err(|_| truncated())?;
        let mut state = vec![0.0; F::Controller::STATE_LEN];
        for v in &mut state {
            *v = input.f64().map_err(|_| truncated())?;
        }
        self.controller.restore(&state);
        if let Some(rt) = &mut self.real_time {
            rt.restore(&mut self.controller, &mut || input.f64().ok())
                .ok_or_else(truncated)?;
        }
        Ok(())
    }
}

/// `T_max` of every controller [N m]: not binding unless set.
pub const T_MAX: Variable = Variable::real_parameter(
    DEFAULT_TORQUE_LIMIT,
    "N.m",
    "Torque limit (default not binding)",
)
.with_min(Requirement::Positive.min())
.tunable();

/// The rule of `T_max`.
pub const TORQUE_LIMIT_RULES: &[ParameterRule] = &[ParameterRule {
    parameters: &["T_max"],
    rule: "finite and > 0",
}];

/// The rule of a design slope: the robot must have an equilibrium there.
pub const DESIGN_SLOPE_RULES: &[ParameterRule] = &[ParameterRule {
    parameters: &["design_slope"],
    rule: "an equilibrium exists: |sin(design_slope)| < M l/((M + n_w m) r) (6.227 deg for Table 2-1)",
}];

/// The default experiment of the closed-loop controllers: 10 s at 1 ms steps.
pub const CLOSED_LOOP_EXPERIMENT: DefaultExperiment = DefaultExperiment {
    start_time: 0.0,
    stop_time: 10.0,
    tolerance: 1e-8,
    step_size: 1e-3,
};
