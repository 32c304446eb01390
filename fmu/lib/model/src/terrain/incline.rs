//! A plane of constant slope.

use super::profile::{Extent, Profile, Terrain};
use crate::ParamError;
use std::f64::consts::FRAC_PI_2;

/// The steepest slope accepted \[rad\]: the largest double below π/2.
pub const MAX_SLOPE: f64 = FRAC_PI_2.next_down();

/// A plane z = tan(β) x through the origin; β > 0 rises toward +x (uphill).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Incline {
    slope: f64,
    tan_slope: f64,
}

impl Incline {
    /// A plane of slope `slope` = β \[rad\], |β| < π/2.
    pub fn new(slope: f64) -> Result<Self, ParamError> {
        if !(slope.is_finite() && slope.abs() <= MAX_SLOPE) {
            return Err(ParamError {
                name: "slope",
                value: slope,
                requirement: "finite with |slope| < pi/2 rad",
            });
        }
        Ok(Incline {
            slope,
            tan_slope: slope.tan(),
        })
    }

    /// The slope β \[rad\].
    pub fn slope(&self) -> f64 {
        self.slope
    }
}

impl Terrain for Incline {
    fn profile(&self, x: f64) -> Profile {
        Profile {
            f: self.tan_slope * x,
            df: self.tan_slope,
            d2f: 0.0,
            d3f: 0.0,
            d4f: 0.0,
        }
    }

    fn curved_extent(&self) -> Option<Extent> {
        None
    }

    fn is_plane(&self) -> bool {
        true
    }
}
