//! The loop with the experimental robot's hardware (thesis ch. 7.1): the plant, the drive,
//! the controller, the encoder and the IMU, wired as the robot is. Declared once here;
//! `twr pack` writes it as an SSP, the studies build their masters from it.
//!
//! ```text
//!   plant.theta, theta_dot ──> imu ──> theta_measured, theta_dot_measured ──> controller
//!   plant.phi, theta, x_dot ──> encoder ──> x_dot_measured, phi_measured ──> controller
//!   plant.alpha ──> controller.alpha (a controller that reads it; the gain schedule
//!                    can take alpha from the encoder instead: alpha_source = wheel_angle)
//!   controller.T ──> drive.T_command;  plant.omega_rel ──> drive.omega_left, omega_right
//!   drive.T ──> plant.T
//! ```
//!
//! The component order is the master's: it steps them in this order and propagates in
//! the reverse one (the sensors' inputs first, the plant's last), so that under
//! Gauss-Seidel every exchange of a step passes the values of the same instant, as in
//! the two-FMU loop.

use std::path::Path;

use anyhow::{Context, Result};
use twr_import::OpenedFmu;
use twr_import::model_description::{Causality, ModelDescription};
use twr_model::Preset;
use twr_registry::{Part, RegistryEntry};

/// The hardware FMUs of the loop (TwrDrive, TwrImu, TwrEncoder), opened.
#[derive(Debug)]
pub struct HardwareFmus {
    /// TwrDrive.
    pub drive: OpenedFmu,
    /// TwrImu.
    pub imu: OpenedFmu,
    /// TwrEncoder.
    pub encoder: OpenedFmu,
}

impl HardwareFmus {
    /// Opens them from `fmu_dir` (as `twr pack` writes them).
    pub fn open(fmu_dir: &Path) -> Result<Self> {
        let open = |part: Part| {
            let id = RegistryEntry::of_part(part).model_identifier;
            let path = fmu_dir.join(format!("{id}.fmu"));
            twr_import::open(&path).with_context(|| {
                format!(
                    "opening {} (build and pack the FMUs: twr pack)",
                    path.display()
                )
            })
        };
        Ok(HardwareFmus {
            drive: open(Part::Drive)?,
            imu: open(Part::Imu)?,
            encoder: open(Part::Encoder)?,
        })
    }

    /// The FMU of `element` (`drive`, `imu`, `encoder`).
    pub fn of(&self, element: &str) -> Option<&OpenedFmu> {
        match element {
            "drive" => Some(&self.drive),
            "imu" => Some(&self.imu),
            "encoder" => Some(&self.encoder),
            _ => None,
        }
    }
}

/// The element names in the master's order.
pub const ELEMENTS: [&str; 5] = ["plant", "drive", "controller", "encoder", "imu"];

/// The controller's index in [`ELEMENTS`].
pub const CONTROLLER: usize = 2;

/// Each element of [`ELEMENTS`] with its FMU: `plant`, `controller`, and `part(name)` for
/// the hardware's (`drive`, `encoder`, `imu`).
pub fn element_fmus<'a>(
    plant: &'a OpenedFmu,
    controller: &'a OpenedFmu,
    mut part: impl FnMut(&str) -> Result<&'a OpenedFmu>,
) -> Result<Vec<(&'static str, &'a OpenedFmu)>> {
    ELEMENTS
        .iter()
        .map(|&e| {
            Ok((
                e,
                match e {
                    "plant" => plant,
                    "controller" => controller,
                    other => part(other)?,
                },
            ))
        })
        .collect()
}

/// The connections `(from, to)` as `element.variable`, for a controller with the
/// description `controller` (only the measured inputs it has are wired).
pub fn connections(controller: &ModelDescription) -> Vec<(String, String)> {
    let has_input = |name: &str| {
        controller
            .find(name)
            .is_some_and(|v| v.causality == Causality::Input)
    };
    let mut out: Vec<(String, String)> = [
        ("plant.theta", "imu.theta"),
        ("plant.theta_dot", "imu.theta_dot"),
        ("plant.phi", "encoder.phi"),
        ("plant.theta", "encoder.theta"),
        ("plant.x_dot", "encoder.x_dot"),
        ("controller.T", "drive.T_command"),
        ("plant.omega_rel", "drive.omega_left"),
        ("plant.omega_rel", "drive.omega_right"),
        ("drive.T", "plant.T"),
    ]
    .iter()
    .map(|(a, b)| ((*a).to_owned(), (*b).to_owned()))
    .collect();
    for (from, input) in [
        ("imu.theta_measured", "theta"),
        ("imu.theta_dot_measured", "theta_dot"),
        ("encoder.x_dot_measured", "x_dot"),
        ("encoder.phi_measured", "phi"),
        ("plant.alpha", "alpha"),
    ] {
        if has_input(input) {
            out.push((from.to_owned(), format!("controller.{input}")));
        }
    }
    out
}

/// The chapter-7 platform's hardware as [`crate::fit`] identified it (`twr fit` prints the
/// evidence; a test checks these against the fit): the start values (`element.variable`,
/// value) that a run with `preset = "segway-p133"` and the hardware gets before its own
/// tables. The gear is the fitted ratio × efficiency Nη (efficiency left at 1: only the
/// product is identifiable from Table 7-1); the current limit is Table 2-1's ±5 A, which
/// the flat-ground observations need (a ramp of Table 7-1 needs more: see
/// [`crate::chapter7`]). The fitted 3.02° offset of Table 7-1's tilt readings is not put on
/// the IMU: whether the controllers saw it cannot be told from the table, and uncompensated
/// it would start every run with metres of drift that the chapter does not report, so the
/// controllers are taken as calibrated. The rest is the FMUs' nominal hardware (VN-100
/// noise, 400 Hz; 2048-count encoder at 1 kHz).
pub const SEGWAY_P133: &[(&str, &str)] = &[("drive.gear", "4.222"), ("drive.i_max", "5.0")];

/// The hardware start values a robot preset brings (none for the thesis' simulated bodies).
pub fn preset_hardware(preset: Preset) -> &'static [(&'static str, &'static str)] {
    match preset {
        Preset::SegwayP133 => SEGWAY_P133,
        Preset::Table2_1 | Preset::Chapter4 => &[],
    }
}

/// The start values that switch every effect of the hardware off (`element.variable`,
/// value): with them the five-FMU loop is the two-FMU loop bit for bit.
pub const IDEAL: &[(&str, &str)] = &[
    ("drive.friction", "0"),
    ("drive.i_max", "1e9"),
    ("drive.gear", "1"),
    ("drive.efficiency", "1"),
    ("drive.current_time_constant", "0"),
    ("drive.V_supply", "1e12"),
    ("imu.sample_period", "0"),
    ("imu.latency", "0"),
    ("imu.mounting_offset", "0"),
    ("imu.pitch_noise_density", "0"),
    ("imu.pitch_bias", "0"),
    ("imu.pitch_bias_walk", "0"),
    ("imu.pitch_resolution", "0"),
    ("imu.rate_noise_density", "0"),
    ("imu.rate_bias", "0"),
    ("imu.rate_bias_walk", "0"),
    ("imu.rate_resolution", "0"),
    ("encoder.counts_per_rev", "0"),
    ("encoder.sample_period", "0"),
    ("controller.sample_period", "0"),
    ("controller.computation_delay", "0"),
];
