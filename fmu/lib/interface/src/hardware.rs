//! The one [`Model`] of every hardware FMU (the robot's drive and sensors, thesis ch.
//! 7.1): [`HardwareModel`] wraps a part of `twr-hardware` so that its crate writes only
//! its variable table, how to build the part from the parameters, and how inputs and
//! outputs map onto the part's. A part is a discrete-time system with a time base: its
//! output at a communication point depends on its state and, where it feeds through,
//! on the inputs at that point; a step advances it with the inputs held.

use std::marker::PhantomData;

use twr_fmi_core::bytes::{ByteReader, ByteWriter};
use twr_fmi_core::variable::Variable;
use twr_fmi_core::{Experiment, Model, ModelInfo, ParameterRule, StepOutcome, Values};

/// What a hardware crate supplies.
pub trait HardwareFmu: 'static {
    /// The part it exports (a `twr-hardware` type).
    type Part;

    /// Identity and summary.
    const INFO: ModelInfo;

    /// The variable table (`&TABLE` of [`crate::variables!`]).
    const TABLE: &'static [Variable];

    /// Its rule groups, listed in the documentation.
    const PARAMETER_RULES: &'static [&'static [ParameterRule]];

    /// Builds the part from the parameters, starting at `t0` \[s\]
    /// (fmi2ExitInitializationMode).
    fn build(values: &Values, t0: f64) -> Result<Self::Part, String>;

    /// Writes the outputs at communication point `t` \[s\] from the part and the inputs in
    /// `values` (pure: getReal may ask many times).
    fn write_outputs(part: &Self::Part, t: f64, values: &mut Values);

    /// The step from `t` by `h` \[s\] with the inputs in `values` held.
    fn advance(part: &mut Self::Part, t: f64, values: &Values, h: f64);

    /// Appends the part's dynamic state.
    fn save(part: &Self::Part, out: &mut ByteWriter);

    /// Restores a state of [`HardwareFmu::save`] into a freshly built part.
    fn restore(part: &mut Self::Part, input: &mut ByteReader) -> Result<(), String>;
}

/// A hardware FMU: a part with its communication point.
pub struct HardwareModel<F: HardwareFmu> {
    part: F::Part,
    /// The current communication point \[s\] (outputs are read between steps).
    now: f64,
    fmu: PhantomData<F>,
}

impl<F: HardwareFmu> Model for HardwareModel<F> {
    const INFO: ModelInfo = F::INFO;
    const PARAMETER_RULES: &'static [&'static [ParameterRule]] = F::PARAMETER_RULES;

    fn variables() -> &'static [Variable] {
        F::TABLE
    }

    fn initialize(values: &Values, experiment: &Experiment) -> Result<Self, String> {
        Ok(HardwareModel {
            part: F::build(values, experiment.start_time)?,
            now: experiment.start_time,
            fmu: PhantomData,
        })
    }

    fn update_outputs(&self, values: &mut Values) {
        F::write_outputs(&self.part, self.now, values);
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepOutcome, String> {
        F::advance(&mut self.part, t, values, h);
        self.now = t + h;
        Ok(StepOutcome::Complete)
    }

    fn save(&self, out: &mut ByteWriter) {
        out.f64(self.now);
        F::save(&self.part, out);
    }

    fn restore(&mut self, input: &mut ByteReader) -> Result<(), String> {
        self.now = input
            .f64()
            .map_err(|_| "truncated hardware state".to_owned())?;
        F::restore(&mut self.part, input)
    }
}
