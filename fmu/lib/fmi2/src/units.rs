//! The units FMUs may use, with their SI base-unit exponents for `<UnitDefinitions>`.

/// Exponents of the SI base units (and rad) of a unit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BaseUnit {
    /// Kilogram exponent.
    pub kg: i8,
    /// Metre exponent.
    pub m: i8,
    /// Second exponent.
    pub s: i8,
    /// Radian exponent.
    pub rad: i8,
}

const fn unit(kg: i8, m: i8, s: i8, rad: i8) -> BaseUnit {
    BaseUnit { kg, m, s, rad }
}

/// The known units: name (as written in `unit=`) and base units (kg, m, s, rad).
pub const UNITS: &[(&str, BaseUnit)] = &[
    ("m", unit(0, 1, 0, 0)),
    ("m/s", unit(0, 1, -1, 0)),
    ("m/s2", unit(0, 1, -2, 0)),
    ("s", unit(0, 0, 1, 0)),
    ("1/s", unit(0, 0, -1, 0)),
    ("rad", unit(0, 0, 0, 1)),
    ("rad/s", unit(0, 0, -1, 1)),
    ("rad/s2", unit(0, 0, -2, 1)),
    ("kg", unit(1, 0, 0, 0)),
    ("kg.m2", unit(1, 2, 0, 0)),
    ("N", unit(1, 1, -2, 0)),
    ("N.s", unit(1, 1, -1, 0)),
    ("N.m", unit(1, 2, -2, 0)),
    ("N.m/m", unit(1, 1, -2, 0)),
    ("N.m/rad", unit(1, 2, -2, -1)),
    ("N.m.s/rad", unit(1, 2, -1, -1)),
    ("J", unit(1, 2, -2, 0)),
    ("W", unit(1, 2, -3, 0)),
    ("1", unit(0, 0, 0, 0)),
];

/// The base units of `name`, if it is a known unit.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}
