//! The measured inputs of the controllers, named like the plant outputs they are wired to,
//! read into a [`Measurement`].

use twr_control::Measurement;
use twr_fmi_core::variable::{Enumeration, Variable};
use twr_fmi_core::{Key, Values};
use twr_model::dual::Dual;

/// `x_dot` [m/s].
pub const X_DOT: Variable =
    Variable::real_input(0.0, "m/s", "Measured horizontal speed (plant output x_dot)");
/// `theta` \[rad\].
pub const THETA: Variable = Variable::real_input(0.0, "rad", "Measured pitch (plant output theta)");
/// `theta_dot` [rad/s].
pub const THETA_DOT: Variable =
    Variable::real_input(0.0, "rad/s", "Measured pitch rate (plant output theta_dot)");
/// `alpha` \[rad\].
pub const ALPHA: Variable =
    Variable::real_input(0.0, "rad", "Measured contact angle (plant output alpha)");
/// `phi` \[rad\].
pub const PHI: Variable = Variable::real_input(0.0, "rad", "Wheel angle (plant output phi)");
/// `v_ref` [m/s].
pub const V_REF: Variable = Variable::real_input(0.0, "m/s", "Speed reference");

/// Where a controller's contact angle comes from (items in the order of
/// [`twr_control::AlphaSource`]): the gain schedule's scheduling angle, the LFBC's slope.
pub static ALPHA_SOURCE: Enumeration = Enumeration {
    name: "AlphaSource",
    items: &[
        ("input", "The alpha input (e.g. the plant output alpha)"),
        (
            "wheel_angle",
            "The phi input and the terrain parameters: x from dx/dphi = r/sigma(x), alpha = atan f'(x)",
        ),
    ],
};

/// The item number of `wheel_angle` in [`ALPHA_SOURCE`].
pub const WHEEL_ANGLE: i32 = 2;

/// Which measured inputs an FMU has; the others read as 0.
#[derive(Clone, Copy, Debug)]
pub struct MeasurementKeys {
    x_dot: Option<Key<f64>>,
    theta: Option<Key<f64>>,
    theta_dot: Option<Key<f64>>,
    alpha: Option<Key<f64>>,
    phi: Option<Key<f64>>,
    v_ref: Option<Key<f64>>,
}

impl MeasurementKeys {
    /// Finds the measured inputs of `table` by name.
    pub const fn of(table: &[Variable]) -> Self {
        MeasurementKeys {
            x_dot: Key::find(table, "x_dot"),
            theta: Key::find(table, "theta"),
            theta_dot: Key::find(table, "theta_dot"),
            alpha: Key::find(table, "alpha"),
            phi: Key::find(table, "phi"),
            v_ref: Key::find(table, "v_ref"),
        }
    }

    /// The measurement from the current inputs, moving along `seed` over the inputs
    /// `known` (value references; those that are not measured inputs move nothing).
    pub fn read_seeded(&self, values: &Values, known: &[u32], seed: &[f64]) -> Measurement<Dual> {
        let along = |k: Option<Key<f64>>| {
            let Some(k) = k else {
                return Dual::default();
            };
            let d = known
                .iter()
                .zip(seed)
                .filter(|(vr, _)| **vr == k.vr())
                .map(|(_, s)| s)
                .sum();
            Dual::new(values.get(k), d)
        };
        Measurement {
            x_dot: along(self.x_dot),
            theta: along(self.theta),
            theta_dot: along(self.theta_dot),
            alpha: along(self.alpha),
            phi: along(self.phi),
            v_ref: along(self.v_ref),
        }
    }

    /// The measurement from the current inputs.
    #[inline]
    pub fn read(&self, values: &Values) -> Measurement {
        let get = |k: Option<Key<f64>>| k.map_or(0.0, |k| values.get(k));
        Measurement {
            x_dot: get(self.x_dot),
            theta: get(self.theta),
            theta_dot: get(self.theta_dot),
            alpha: get(self.alpha),
            phi: get(self.phi),
            v_ref: get(self.v_ref),
        }
    }
}
