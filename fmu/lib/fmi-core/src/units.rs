//! The units FMUs may use, with their SI base-unit exponents for `<UnitDefinitions>`, the
//! physical quantity they measure (the `quantity` attribute) and the display unit tools
//! offer for them (degrees for angles).

/// Exponents of the SI base units (and rad) of a unit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BaseUnit {
    /// Kilogram exponent.
    pub kg: i8,
    /// Metre exponent.
    pub m: i8,
    /// Second exponent.
    pub s: i8,
    /// Ampere exponent.
    pub a: i8,
    /// Radian exponent.
    pub rad: i8,
}

impl BaseUnit {
    /// The exponents by their `<BaseUnit>` attribute names, in the standard's order.
    pub fn named_exponents(&self) -> [(&'static str, i8); 5] {
        [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("A", self.a),
            ("rad", self.rad),
        ]
    }

    /// The eight exponents of kg, m, s, A, K, mol, cd, rad.
    pub fn exponents(&self) -> [i32; 8] {
        [self.kg, self.m, self.s, self.a, 0, 0, 0, self.rad].map(i32::from)
    }
}

/// A known unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// The name, as written in `unit=`.
    pub name: &'static str,
    /// Its base units; `None` for a unit SI cannot write with whole exponents (a noise
    /// density per square root of hertz), declared without `<BaseUnit>`.
    pub base: Option<BaseUnit>,
    /// The quantity a variable of this unit measures, if it names one (gains do not).
    pub quantity: Option<&'static str>,
    /// A display unit: (name, factor) with display value = factor × value.
    pub display: Option<(&'static str, f64)>,
}

/// Degrees per radian.
const DEG: f64 = 180.0 / std::f64::consts::PI;

const fn unit(
    name: &'static str,
    (kg, m, s, rad): (i8, i8, i8, i8),
    quantity: Option<&'static str>,
    display: Option<(&'static str, f64)>,
) -> Unit {
    electric(name, (kg, m, s, 0, rad), quantity, display)
}

const fn electric(
    name: &'static str,
    (kg, m, s, a, rad): (i8, i8, i8, i8, i8),
    quantity: Option<&'static str>,
    display: Option<(&'static str, f64)>,
) -> Unit {
    Unit {
        name,
        base: Some(BaseUnit { kg, m, s, a, rad }),
        quantity,
        display,
    }
}

/// A unit without whole SI exponents (no `<BaseUnit>`).
const fn fractional(name: &'static str, display: Option<(&'static str, f64)>) -> Unit {
    Unit {
        name,
        base: None,
        quantity: None,
        display,
    }
}

/// The known units.
pub const UNITS: &[Unit] = &[
    unit("m", (0, 1, 0, 0), Some("Length"), None),
    unit("m/s", (0, 1, -1, 0), Some("Velocity"), None),
    unit("m/s2", (0, 1, -2, 0), Some("Acceleration"), None),
    unit("s", (0, 0, 1, 0), Some("Time"), None),
    unit("1/s", (0, 0, -1, 0), Some("Frequency"), None),
    unit("rad", (0, 0, 0, 1), Some("Angle"), Some(("deg", DEG))),
    unit(
        "rad/s",
        (0, 0, -1, 1),
        Some("AngularVelocity"),
        Some(("deg/s", DEG)),
    ),
    unit(
        "rad/s2",
        (0, 0, -2, 1),
        Some("AngularAcceleration"),
        Some(("deg/s2", DEG)),
    ),
    unit("kg", (1, 0, 0, 0), Some("Mass"), None),
    unit("kg.m2", (1, 2, 0, 0), Some("MomentOfInertia"), None),
    unit("N", (1, 1, -2, 0), Some("Force"), None),
    unit("N.s", (1, 1, -1, 0), None, None),
    unit("N.m", (1, 2, -2, 0), Some("Torque"), None),
    unit("N.m/m", (1, 1, -2, 0), None, None),
    unit(
        "N.m/rad",
        (1, 2, -2, -1),
        Some("RotationalSpringConstant"),
        None,
    ),
    unit(
        "N.m.s/rad",
        (1, 2, -1, -1),
        Some("RotationalDampingConstant"),
        None,
    ),
    unit("J", (1, 2, -2, 0), Some("Energy"), None),
    unit("W", (1, 2, -3, 0), Some("Power"), None),
    unit("1", (0, 0, 0, 0), None, None),
    // The drive's.
    electric("A", (0, 0, 0, 1, 0), Some("ElectricCurrent"), None),
    electric("V", (1, 2, -3, -1, 0), Some("ElectricPotential"), None),
    electric("Ohm", (1, 2, -3, -2, 0), Some("Resistance"), None),
    electric("N.m/A", (1, 2, -2, -1, 0), None, None),
    electric("V.s/rad", (1, 2, -2, -1, -1), None, None),
    // The IMU's noise and bias-walk densities (square roots of time: no whole exponents).
    fractional("rad/sqrt(Hz)", Some(("deg/sqrt(Hz)", DEG))),
    fractional("rad/s/sqrt(Hz)", Some(("deg/s/sqrt(Hz)", DEG))),
    fractional("rad/sqrt(s)", Some(("deg/sqrt(s)", DEG))),
    fractional("rad/s/sqrt(s)", Some(("deg/s/sqrt(s)", DEG))),
];

/// The unit called `name`, if it is known.
pub fn unit_named(name: &str) -> Option<&'static Unit> {
    UNITS.iter().find(|u| u.name == name)
}

/// The unit called `name` for model `M`: its own [`crate::Model::UNITS`] first, then
/// the known ones.
pub fn unit_of<M: crate::Model>(name: &str) -> Option<&'static Unit> {
    M::UNITS
        .iter()
        .find(|u| u.name == name)
        .or_else(|| unit_named(name))
}

/// A unit with its base-unit exponents (kg, m, s, rad), the quantity it measures and a
/// display unit (name, factor): for [`crate::Model::UNITS`].
pub const fn define(
    name: &'static str,
    exponents: (i8, i8, i8, i8),
    quantity: Option<&'static str>,
    display: Option<(&'static str, f64)>,
) -> Unit {
    unit(name, exponents, quantity, display)
}

/// The first unit of `M`'s table that neither `M::UNITS` nor [`UNITS`] defines (the
/// modelDescription could not declare it): for an FMU crate's tests.
pub fn unknown_unit<M: crate::Model>() -> Option<&'static str> {
    M::variables().iter().find_map(|v| match v.ty {
        crate::variable::VarType::Real { unit, .. }
            if !unit.is_empty() && unit_of::<M>(unit).is_none() =>
        {
            Some(unit)
        }
        _ => None,
    })
}

/// The base units of `name`, if it is a known unit.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    unit_named(name).and_then(|u| u.base)
}
