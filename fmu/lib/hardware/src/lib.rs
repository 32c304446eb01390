//! The chapter-7 platform's parts as library types, for FMUs that put real hardware
//! between the controller and the plant: the wheel drive ([`Drive`]: motor, driver and
//! gearbox per side, current and voltage limits, current loop, friction, power), the IMU
//! ([`Imu`]: sampled, delayed, noisy, biased, quantized pitch and rate) and the wheel
//! encoder ([`Encoder`]: counted angle, speed by differencing), with the reproducible
//! noise generator they draw from ([`NoiseStream`]). SI units: angles in rad, torques in
//! N m, times in s.
//!
//! Every part has the same shape: `new(params, t0)` checks the parameters (the error
//! names the one at fault); `output(&self, t, input)` is pure, the same however often it
//! is called at one t; `advance(&mut self, t, input, h)` is the communication step from
//! t to t + h with the input at t held; `state()` and `set_state()` save and restore it
//! exactly. Nothing allocates in `output` or `advance` (the IMU's queue of delayed
//! samples is allocated at construction; it may grow only when its sample period is 0).
//!
//! Sampled parts (IMU, encoder) with a sample period T_s > 0 sample at t_k = t0 + k T_s:
//! a sample is due at a communication time t when t >= t_k - 1e-9 T_s (rounding of the
//! grid). A step spanning several t_k takes one sample and k jumps to the first t_k after
//! t. With T_s = 0 every communication point is a sample. Between samples the output
//! holds. `output` at a due time shows the fresh sample, its noise drawn from copies of
//! the generators; `advance` then takes that same sample and commits it.
//!
//! With every effect off each part passes its input through bit for bit.
//!
//! The drive, with a current loop of 10 ms:
//! ```
//! use twr_hardware::{Drive, DriveInput, DriveParams, MotorParams};
//! let m = MotorParams { current_time_constant: 0.01, ..MotorParams::DEFAULT };
//! let mut drive = Drive::new(DriveParams::symmetric(m), 0.0)?;
//! let input = DriveInput { torque_command: [0.3, 0.3], wheel_speed: [0.0, 0.0] };
//! for n in 0..100 {
//!     drive.advance(n as f64 * 1e-3, &input, 1e-3);
//! }
//! // Ten time constants later the torque is the command, and energy has been drawn.
//! let out = drive.output(0.1, &input);
//! assert!((out.total_torque() - 0.6).abs() < 1e-4);
//! assert!(out.energy > 0.0);
//! # Ok::<(), twr_hardware::HardwareError>(())
//! ```
//!
//! The IMU, VN-100-like, at rest:
//! ```
//! use twr_hardware::{Imu, ImuInput, ImuParams};
//! let mut imu = Imu::new(ImuParams::VN100, 0.0)?;
//! let at_rest = ImuInput { theta: 0.0, theta_dot: 0.0 };
//! let first = imu.output(0.0, &at_rest);
//! // The pitch error of a sample is 0.1 deg (1 sigma).
//! assert!(first.theta.abs() < 1.0f64.to_radians());
//! // Pure: asked again, the same; taken, the same.
//! assert_eq!(imu.output(0.0, &at_rest), first);
//! imu.advance(0.0, &at_rest, 1e-3);
//! assert_eq!(imu.output(1e-3, &at_rest), first); // held until t = 1/400 s
//! # Ok::<(), twr_hardware::HardwareError>(())
//! ```
//!
//! The encoder, 1000 counts per revolution:
//! ```
//! use twr_hardware::{Encoder, EncoderInput, EncoderParams};
//! let params = EncoderParams { counts_per_rev: 1000, ..EncoderParams::IDEAL };
//! let enc = Encoder::new(params, 0.0)?;
//! let input = EncoderInput { phi: 1.0, theta: 0.2, x_dot: 0.0 };
//! let out = enc.output(0.0, &input);
//! // Within one count below the true angle.
//! assert!(out.phi <= 1.0 && 1.0 - out.phi < std::f64::consts::TAU / 1000.0);
//! # Ok::<(), twr_hardware::HardwareError>(())
//! ```
//!
//! The noise generator:
//! ```
//! use twr_hardware::NoiseStream;
//! let mut noise = NoiseStream::new(7, 0);
//! let u = noise.uniform();
//! assert!((0.0..1.0).contains(&u));
//! let words = noise.state();
//! let z = noise.normal();
//! assert_eq!(NoiseStream::from_state(words).normal(), z);
//! ```

#![warn(missing_docs)]

mod clock;
pub mod drive;
pub mod encoder;
pub mod error;
pub mod imu;
pub mod noise;

pub use drive::{Drive, DriveInput, DriveOutput, DriveParams, DriveState, MotorParams};
pub use encoder::{Encoder, EncoderInput, EncoderOutput, EncoderParams, EncoderState};
pub use error::HardwareError;
pub use imu::{Imu, ImuChannel, ImuInput, ImuOutput, ImuParams, ImuState, Sample};
pub use noise::NoiseStream;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
