//! The FMUs of the workspace: one entry per FMU crate, the one list (`twr list` prints it;
//! packaging, the studies, the scripts, the cross-checks, the fuzz targets and the tests
//! take it from here). Adding an FMU is one line in [`REGISTRY`]; see `fmu/README.md`.
//!
//! ```
//! use twr_registry::{ControlLaw, FmuKind, REGISTRY, RegistryEntry};
//! let plant = RegistryEntry::plant();
//! assert_eq!(plant.model_identifier, "TwrPlant");
//! let lfbc = RegistryEntry::of_law(ControlLaw::Lfbc);
//! assert_eq!(lfbc.kind, FmuKind::Controller(ControlLaw::Lfbc));
//! assert_eq!(REGISTRY.iter().filter(|e| e.kind == FmuKind::Plant).count(), 1);
//! let imu = RegistryEntry::of_part(twr_registry::Part::Imu);
//! assert_eq!(imu.model_identifier, "TwrImu");
//! ```

#![warn(missing_docs)]

/// The control law of a controller FMU: what studies build in process for it (the
/// certified sets of a region, the in-process loops of a benchmark) from a run's
/// parameters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlLaw {
    /// `twr_control::Baseline`: LQR with integral of the speed error.
    Baseline,
    /// `twr_control::GainScheduled`: LQR designs scheduled over the contact angle.
    GainScheduled,
    /// `twr_control::Lfbc`: the corrected control-Lyapunov-function law.
    Lfbc,
    /// `twr_control::Pd`: PD on the pitch (no speed loop).
    Pd,
}

/// A part of the experimental robot (thesis ch. 7.1) between the plant and the
/// controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// `twr_hardware::Drive`: the two wheel motors with their drivers and gearbox
    /// (torque command in, wheel torque out).
    Drive,
    /// `twr_hardware::Imu`: pitch and pitch rate as the IMU measures them.
    Imu,
    /// `twr_hardware::Encoder`: wheel angle and speed as the encoder measures them.
    Encoder,
}

/// What an FMU is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmuKind {
    /// The robot: input `T`, the state as outputs.
    Plant,
    /// A controller: the plant's outputs in, `T` out.
    Controller(ControlLaw),
    /// A part of the experimental robot: the drive or a sensor.
    Hardware(Part),
}

impl FmuKind {
    /// `plant`, `controller` or `hardware`.
    pub fn as_str(self) -> &'static str {
        match self {
            FmuKind::Plant => "plant",
            FmuKind::Controller(_) => "controller",
            FmuKind::Hardware(_) => "hardware",
        }
    }

    /// Whether it is a controller (of any law).
    pub fn is_controller(self) -> bool {
        matches!(self, FmuKind::Controller(_))
    }
}

/// One FMU crate.
#[derive(Clone, Copy, Debug)]
pub struct RegistryEntry {
    /// The FMU's modelIdentifier.
    pub model_identifier: &'static str,
    /// The crate's library name: cargo builds `lib<lib_name>.so` (the package name with
    /// `_` for `-`).
    pub lib_name: &'static str,
    /// Plant or controller.
    pub kind: FmuKind,
    /// One line: the FMU's `description` (a test keeps the two equal).
    pub description: &'static str,
    /// The outputs of its FMI cross-check reference (`twr crosscheck`); empty: the first
    /// numeric outputs.
    pub crosscheck_outputs: &'static [&'static str],
}

impl RegistryEntry {
    const fn new(
        model_identifier: &'static str,
        lib_name: &'static str,
        kind: FmuKind,
        description: &'static str,
    ) -> Self {
        RegistryEntry {
            model_identifier,
            lib_name,
            kind,
            description,
            crosscheck_outputs: &[],
        }
    }

    const fn crosscheck(mut self, outputs: &'static [&'static str]) -> Self {
        self.crosscheck_outputs = outputs;
        self
    }

    /// The cargo package name (`twr_plant` → `twr-plant`).
    pub fn package(&self) -> String {
        self.lib_name.replace('_', "-")
    }

    /// The file cargo builds.
    pub fn library_file(&self) -> String {
        format!("lib{}.so", self.lib_name)
    }

    /// The entry of a modelIdentifier.
    pub fn find(model_identifier: &str) -> Option<&'static RegistryEntry> {
        REGISTRY
            .iter()
            .find(|e| e.model_identifier == model_identifier)
    }

    /// The plant's entry.
    pub fn plant() -> &'static RegistryEntry {
        REGISTRY
            .iter()
            .find(|e| e.kind == FmuKind::Plant)
            .expect("the registry holds the plant")
    }

    /// The entry of the controller of `law`.
    pub fn of_law(law: ControlLaw) -> &'static RegistryEntry {
        REGISTRY
            .iter()
            .find(|e| e.kind == FmuKind::Controller(law))
            .expect("the registry holds a controller of every law")
    }

    /// The crate's folder in the workspace: `fmu/adapters/<package without twr->`.
    pub fn dir(&self) -> String {
        let package = self.package();
        format!(
            "fmu/adapters/{}",
            package.strip_prefix("twr-").unwrap_or(&package)
        )
    }

    /// Its cargo-fuzz target of the fmi2 functions: `fmi_<lib name without twr_>`.
    pub fn fuzz_target(&self) -> String {
        format!(
            "fmi_{}",
            self.lib_name.strip_prefix("twr_").unwrap_or(self.lib_name)
        )
    }

    /// Its cargo-fuzz target of the fmi3 functions: `fmi3_<lib name without twr_>`.
    pub fn fuzz_target3(&self) -> String {
        format!(
            "fmi3_{}",
            self.lib_name.strip_prefix("twr_").unwrap_or(self.lib_name)
        )
    }

    /// The control law of the FMU `model_identifier`, if it is a registered controller.
    pub fn law_of(model_identifier: &str) -> Option<ControlLaw> {
        match Self::find(model_identifier)?.kind {
            FmuKind::Controller(law) => Some(law),
            FmuKind::Plant | FmuKind::Hardware(_) => None,
        }
    }

    /// The entry of the hardware part `part`.
    pub fn of_part(part: Part) -> &'static RegistryEntry {
        REGISTRY
            .iter()
            .find(|e| e.kind == FmuKind::Hardware(part))
            .expect("the registry holds every part")
    }
}

use ControlLaw::{Baseline, GainScheduled, Lfbc, Pd};
use FmuKind::{Controller, Hardware, Plant};

/// Every FMU of the workspace: the one list (`twr list` prints it; the scripts, the
/// cross-checks, the fuzz targets and the tests take it from here). Adding an FMU is one
/// line here; see `fmu/README.md`.
#[rustfmt::skip]
pub const REGISTRY: &[RegistryEntry] = &[
    RegistryEntry::new("TwrPlant", "twr_plant", Plant, "Two-wheeled robot (pendulum body on wheels, no slip) on flat, inclined or uneven terrain")
        .crosscheck(&["x", "x_dot", "theta", "theta_dot", "phi", "alpha", "E", "P_motor", "N"]),
    RegistryEntry::new("TwrBaseline", "twr_baseline", Controller(Baseline), "Baseline LQR with integral of the speed error for the two-wheeled robot"),
    RegistryEntry::new("TwrGainScheduled", "twr_gain_scheduled", Controller(GainScheduled), "Gain-scheduled LQR over the wheel-terrain contact angle for the two-wheeled robot"),
    RegistryEntry::new("TwrLfbc", "twr_lfbc", Controller(Lfbc), "Corrected control-Lyapunov-function controller (LFBC) for the two-wheeled robot"),
    RegistryEntry::new("TwrPd", "twr_pd", Controller(Pd), "PD control of the pitch of the two-wheeled robot (model validation)"),
    RegistryEntry::new("TwrDrive", "twr_drive", Hardware(Part::Drive), "The two wheel motors of the two-wheeled robot with their drivers and gearbox (current loop, limits, back-EMF, supply, power)"),
    RegistryEntry::new("TwrImu", "twr_imu", Hardware(Part::Imu), "Pitch and pitch rate of the two-wheeled robot as an IMU measures them (rate, latency, noise, bias, quantization, mounting offset)"),
    // The angle's sawtooth (it jumps back by a count) fails the cross-check's band
    // validation (fmpy's validate_signal) even against itself: the speed only.
    RegistryEntry::new("TwrEncoder", "twr_encoder", Hardware(Part::Encoder), "Wheel angle and speed of the two-wheeled robot as a wheel encoder measures them (counts, differencing at the sample rate)")
        .crosscheck(&["x_dot_measured"]),
];

/// `twr list`: the registry as a table, or as tab-separated `id package lib kind
/// description` lines for scripts.
pub fn list(tsv: bool) -> String {
    let mut out = String::new();
    if !tsv {
        out.push_str(&format!(
            "{:<18} {:<20} {:<11} {}\n",
            "id", "crate", "kind", "description"
        ));
    }
    for e in REGISTRY {
        if tsv {
            out.push_str(&format!(
                "{}\t{}\t{}\t{}\t{}\n",
                e.model_identifier,
                e.package(),
                e.lib_name,
                e.kind.as_str(),
                e.description
            ));
        } else {
            out.push_str(&format!(
                "{:<18} {:<20} {:<11} {}\n",
                e.model_identifier,
                e.package(),
                e.kind.as_str(),
                e.description
            ));
        }
    }
    out
}
