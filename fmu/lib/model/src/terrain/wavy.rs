//! A periodic footpath.

use super::profile::{Extent, Profile, Terrain, resolvable};
use crate::ParamError;
use std::f64::consts::TAU;

/// z = (H/2)(1 − cos(2π x/λ)): a periodic footpath of crest-to-trough height H and
/// wavelength λ, with a trough (α = 0) at x = 0. Its tightest hollow has radius
/// 2/(H k²), k = 2π/λ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wavy {
    height: f64,
    wavelength: f64,
    wavenumber: f64,
}

impl Wavy {
    /// A footpath of crest-to-trough `height` H \[m\] and `wavelength` λ \[m\] > 0.
    pub fn new(height: f64, wavelength: f64) -> Result<Self, ParamError> {
        if !height.is_finite() {
            return Err(ParamError {
                name: "wave_height",
                value: height,
                requirement: "finite",
            });
        }
        if !resolvable(wavelength, 0.0) {
            return Err(ParamError {
                name: "wavelength",
                value: wavelength,
                requirement: "finite and >= 1e-6 m",
            });
        }
        Ok(Wavy {
            height,
            wavelength,
            wavenumber: TAU / wavelength,
        })
    }

    /// Crest-to-trough height H \[m\].
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Wavelength λ \[m\].
    pub fn wavelength(&self) -> f64 {
        self.wavelength
    }
}

impl Terrain for Wavy {
    fn profile(&self, x: f64) -> Profile {
        let k = self.wavenumber;
        let a = 0.5 * self.height;
        let (s, c) = (k * x).sin_cos();
        Profile {
            f: a * (1.0 - c),
            df: a * k * s,
            d2f: a * k * k * c,
            d3f: -a * k * k * k * s,
            d4f: -a * k * k * k * k * c,
        }
    }

    fn curved_extent(&self) -> Option<Extent> {
        Some(Extent {
            start: 0.0,
            end: self.wavelength,
            resolution: self.wavelength / 4000.0,
        })
    }
}
