//! The robot group: `preset` and the parameters M, I_p, l, m, I, r, n_w, g, b, with the
//! rules of [`Params::validate`], read into [`Params`].

use twr_fmi_core::variable::{Enumeration, Variable};
use twr_fmi_core::{Key, ParameterRule, Values};
use twr_model::params::Requirement;
use twr_model::{ParamError, Params, Preset};

const CUSTOM: (&str, &str) = (
    "custom",
    "The parameters M, I_p, l, m, I, r, n_w, g, b as set",
);

/// `custom`, then every preset of [`Preset::ALL`] with its description.
const PRESET_ITEMS: [(&str, &str); 1 + Preset::ALL.len()] = {
    let mut items = [CUSTOM; 1 + Preset::ALL.len()];
    let mut i = 0;
    while i < Preset::ALL.len() {
        items[i + 1] = (Preset::ALL[i].name(), Preset::ALL[i].description());
        i += 1;
    }
    items
};

/// The `preset` parameter: `custom` uses the parameters M … b; a named preset replaces
/// them (MODEL.md §10).
pub static PRESET: Enumeration = Enumeration {
    name: "RobotPreset",
    items: &PRESET_ITEMS,
};

const T21: Params = Params::TABLE_2_1;

/// `preset` (start: custom).
pub const PRESET_VARIABLE: Variable = Variable::enumeration_parameter(
    &PRESET,
    1,
    "Robot parameters: custom (the values below) or a named preset",
);
/// `preset_item`: `preset` as an Integer, for importers without Enumerations (libcosim).
pub const PRESET_ITEM: Variable =
    Variable::enumeration_twin("preset", &PRESET, "Robot parameters as an Integer");
/// `M` \[kg\].
pub const M: Variable =
    Variable::real_parameter(T21.M, "kg", "Body mass").with_min(Params::requirement_of("M").min());
/// `I_p` [kg m²].
pub const I_P: Variable = Variable::real_parameter(
    T21.I_p,
    "kg.m2",
    "Body pitch inertia about its centre of mass",
)
.with_min(Params::requirement_of("I_p").min());
/// `l` \[m\].
pub const L: Variable = Variable::real_parameter(T21.l, "m", "Axle to body centre of mass")
    .with_min(Params::requirement_of("l").min());
/// `m` \[kg\], per wheel.
pub const WHEEL_MASS: Variable = Variable::real_parameter(T21.m, "kg", "Mass of one wheel")
    .with_min(Params::requirement_of("m").min());
/// `I` [kg m²], per wheel.
pub const WHEEL_INERTIA: Variable =
    Variable::real_parameter(T21.I, "kg.m2", "Spin inertia of one wheel")
        .with_min(Params::requirement_of("I").min());
/// `r` \[m\].
pub const R: Variable = Variable::real_parameter(T21.r, "m", "Wheel radius")
    .with_min(Params::requirement_of("r").min());
/// `n_w`.
pub const N_W: Variable = Variable::integer_parameter(T21.n_w as i32, "Number of wheels")
    .with_min(Params::requirement_of("n_w").min());
/// `g` [m/s²].
pub const G: Variable = Variable::real_parameter(T21.g, "m/s2", "Gravitational acceleration")
    .with_min(Params::requirement_of("g").min());
/// `b` [N m s/rad].
pub const B: Variable = Variable::real_parameter(
    T21.b,
    "N.m.s/rad",
    "Viscous friction between body and wheels (total); the Table 2-1 motors have 0.0584",
)
.with_min(Params::requirement_of("b").min());

/// The robot group's declarations, spliced by [`crate::variables!`] for `@robot`.
#[doc(hidden)]
#[macro_export]
macro_rules! __robot_variables {
    ([$($done:tt)*] $($rest:tt)*) => {
        $crate::__splice_groups!([$($done)*
            M: f64 => $crate::robot::M,
            I_p: f64 => $crate::robot::I_P,
            l: f64 => $crate::robot::L,
            m: f64 => $crate::robot::WHEEL_MASS,
            I: f64 => $crate::robot::WHEEL_INERTIA,
            r: f64 => $crate::robot::R,
            n_w: i32 => $crate::robot::N_W,
            g: f64 => $crate::robot::G,
            b: f64 => $crate::robot::B,
        ] $($rest)*);
    };
}

/// The `preset` declaration, spliced by [`crate::variables!`] for `@preset`.
#[doc(hidden)]
#[macro_export]
macro_rules! __preset_variable {
    ([$($done:tt)*] $($rest:tt)*) => {
        $crate::__splice_groups!([$($done)*
            preset: i32 => $crate::robot::PRESET_VARIABLE,
        ] $($rest)*);
    };
}

const PRESET_RULE: ParameterRule = ParameterRule {
    parameters: &["preset"],
    rule: "custom: M, I_p, l, m, I, r, n_w, g, b are used as set and checked by the rules below; a named preset replaces them",
};

/// The preset rule, then [`Params::RULES`] and [`Params::JOINT_RULE`] (what
/// `Params::validate` checks) in words.
const ROBOT_RULES: [ParameterRule; 2 + Params::RULES.len()] = {
    let mut out = [PRESET_RULE; 2 + Params::RULES.len()];
    let mut i = 0;
    while i < Params::RULES.len() {
        out[i + 1] = ParameterRule {
            parameters: Params::RULES[i].parameters,
            rule: Params::RULES[i].requirement.text(),
        };
        i += 1;
    }
    out[1 + Params::RULES.len()] = ParameterRule {
        parameters: &["M", "I_p", "l", "m", "I", "r", "n_w", "g"],
        rule: Params::JOINT_RULE,
    };
    out
};

/// The robot group's rules: which values are checked, then what `Params::validate`
/// requires of each (a new rule there is documented by every FMU with the group).
pub const RULES: &[ParameterRule] = &ROBOT_RULES;

/// Where the robot group sits in an FMU's table.
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug)]
pub struct RobotKeys {
    preset: Key<i32>,
    M: Key<f64>,
    I_p: Key<f64>,
    l: Key<f64>,
    m: Key<f64>,
    I: Key<f64>,
    r: Key<f64>,
    n_w: Key<i32>,
    g: Key<f64>,
    b: Key<f64>,
}

impl RobotKeys {
    /// Finds the group in `table` (a compile-time error in a const if a member is
    /// missing or of another type).
    pub const fn of(table: &[Variable]) -> Self {
        RobotKeys {
            preset: Key::named(table, "preset"),
            M: Key::named(table, "M"),
            I_p: Key::named(table, "I_p"),
            l: Key::named(table, "l"),
            m: Key::named(table, "m"),
            I: Key::named(table, "I"),
            r: Key::named(table, "r"),
            n_w: Key::named(table, "n_w"),
            g: Key::named(table, "g"),
            b: Key::named(table, "b"),
        }
    }

    /// The robot: the preset's parameters, or for `custom` the values as set; validated.
    pub fn read(&self, values: &Values) -> Result<Params, ParamError> {
        // Item 1 is custom, items 2.. are Preset::ALL in order.
        let item = values.get(self.preset);
        let preset = usize::try_from(item)
            .ok()
            .and_then(|i| i.checked_sub(2))
            .and_then(|i| Preset::ALL.get(i));
        let params = match preset {
            Some(p) => p.params(),
            None => {
                let n_w = values.get(self.n_w);
                Params {
                    M: values.get(self.M),
                    I_p: values.get(self.I_p),
                    l: values.get(self.l),
                    m: values.get(self.m),
                    I: values.get(self.I),
                    r: values.get(self.r),
                    n_w: u32::try_from(n_w).map_err(|_| ParamError {
                        name: "n_w",
                        value: f64::from(n_w),
                        requirement: Requirement::AtLeastOne.text(),
                    })?,
                    g: values.get(self.g),
                    b: values.get(self.b),
                }
            }
        };
        params.validate()?;
        Ok(params)
    }
}
