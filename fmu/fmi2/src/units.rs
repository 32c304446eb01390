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

/// The known units: name (as written in `unit=`) and base units.
pub const UNITS: &[(&str, BaseUnit)] = &[
    (
        "m",
        BaseUnit {
            kg: 0,
            m: 1,
            s: 0,
            rad: 0,
        },
    ),
    (
        "m/s",
        BaseUnit {
            kg: 0,
            m: 1,
            s: -1,
            rad: 0,
        },
    ),
    (
        "m/s2",
        BaseUnit {
            kg: 0,
            m: 1,
            s: -2,
            rad: 0,
        },
    ),
    (
        "s",
        BaseUnit {
            kg: 0,
            m: 0,
            s: 1,
            rad: 0,
        },
    ),
    (
        "rad",
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            rad: 1,
        },
    ),
    (
        "rad/s",
        BaseUnit {
            kg: 0,
            m: 0,
            s: -1,
            rad: 1,
        },
    ),
    (
        "kg",
        BaseUnit {
            kg: 1,
            m: 0,
            s: 0,
            rad: 0,
        },
    ),
    (
        "kg.m2",
        BaseUnit {
            kg: 1,
            m: 2,
            s: 0,
            rad: 0,
        },
    ),
    (
        "N",
        BaseUnit {
            kg: 1,
            m: 1,
            s: -2,
            rad: 0,
        },
    ),
    (
        "N.m",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: 0,
        },
    ),
    (
        "N.m/rad",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: -1,
        },
    ),
    (
        "N.m.s/rad",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -1,
            rad: -1,
        },
    ),
    (
        "N.m.s",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -1,
            rad: 0,
        },
    ),
    (
        "N.m.s2",
        BaseUnit {
            kg: 1,
            m: 2,
            s: 0,
            rad: 0,
        },
    ),
    (
        "N.s",
        BaseUnit {
            kg: 1,
            m: 1,
            s: -1,
            rad: 0,
        },
    ),
    (
        "J",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -2,
            rad: 0,
        },
    ),
    (
        "W",
        BaseUnit {
            kg: 1,
            m: 2,
            s: -3,
            rad: 0,
        },
    ),
    (
        "1",
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            rad: 0,
        },
    ),
];

/// The base units of `name`, if it is a known unit.
pub fn base_unit(name: &str) -> Option<BaseUnit> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}
