//! Physical parameters of the robot and their validation (MODEL.md §1, §10).

use std::fmt;
use std::str::FromStr;

/// Physical parameters of a two-wheeled robot. SI units; `m` and `I` are **per wheel**.
///
/// Field names are the ones the FMU interface uses (MODEL.md §12).
#[allow(non_snake_case)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Body mass M \[kg\].
    pub M: f64,
    /// Body pitch inertia about its centre of mass I_p [kg m²].
    pub I_p: f64,
    /// Distance from the wheel axle to the body centre of mass l \[m\].
    pub l: f64,
    /// Mass of one wheel m \[kg\].
    pub m: f64,
    /// Spin inertia of one wheel about its axle I [kg m²].
    pub I: f64,
    /// Wheel radius r \[m\].
    pub r: f64,
    /// Number of coaxial wheels n_w [-] (2 for the thesis' robot).
    pub n_w: u32,
    /// Gravitational acceleration g [m/s²].
    pub g: f64,
    /// Total viscous friction between body and wheels b [N m s/rad] (default 0; the
    /// Table 2-1 motors' own friction is [`TABLE_2_1_MOTOR_FRICTION`]).
    pub b: f64,
}

/// Viscous friction of the two Table 2-1 motors together, K_f = 0.0292 N m s/rad each.
pub const TABLE_2_1_MOTOR_FRICTION: f64 = 2.0 * 0.0292;

/// A named parameter set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Preset {
    /// Table 2-1 of the thesis (the default): M = 43 kg, I_p = 0.56 kg m², l = 0.024 m.
    Table2_1,
    /// The Chapter 4 LFBC design body (M = 45 kg, I_p = 1.3 kg m², l = 0.19 m) on the
    /// Table 2-1 wheels: tall enough to stand on the thesis' slopes and bump.
    Chapter4,
    /// The chapter-7 platform as fitted to Table 7-1 (`twr fit`): the chapter-4 body with
    /// the centre of mass at l = 0.2008 m, on the Table 2-1 wheels.
    SegwayP133,
}

impl Preset {
    /// Every preset, in a stable order (the FMUs' `preset` enumeration lists them so).
    pub const ALL: [Preset; 3] = [Preset::Table2_1, Preset::Chapter4, Preset::SegwayP133];

    /// The preset's name as used in scenario files and FMU parameters.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Table2_1 => "table-2-1",
            Preset::Chapter4 => "chapter-4",
            Preset::SegwayP133 => "segway-p133",
        }
    }

    /// One line saying what the preset is.
    pub const fn description(self) -> &'static str {
        match self {
            Preset::Table2_1 => "Table 2-1: M = 43 kg, I_p = 0.56 kg m2, l = 0.024 m (b = 0)",
            Preset::Chapter4 => {
                "Chapter 4 body: M = 45 kg, I_p = 1.3 kg m2, l = 0.19 m, Table 2-1 wheels (b = 0)"
            }
            Preset::SegwayP133 => {
                "Chapter 7 platform fitted to Table 7-1: M = 45 kg, I_p = 1.3 kg m2, l = 0.2008 m, Table 2-1 wheels (b = 0)"
            }
        }
    }

    /// The preset's parameters.
    pub const fn params(self) -> Params {
        match self {
            Preset::Table2_1 => Params::TABLE_2_1,
            Preset::Chapter4 => Params::CHAPTER_4,
            Preset::SegwayP133 => Params::SEGWAY_P133,
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown preset name.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownPreset(pub String);

impl fmt::Display for UnknownPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<_> = Preset::ALL.iter().map(|p| p.name()).collect();
        write!(
            f,
            "unknown parameter preset `{}` (known: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownPreset {}

impl FromStr for Preset {
    type Err = UnknownPreset;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| UnknownPreset(s.to_owned()))
    }
}

/// What a robot parameter must satisfy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Requirement {
    /// Finite and > 0.
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// An integer >= 1.
    AtLeastOne,
}

impl Requirement {
    /// The requirement as the error messages and the FMU documentation word it.
    pub const fn text(self) -> &'static str {
        match self {
            Requirement::Positive => "finite and > 0",
            Requirement::NonNegative => "finite and >= 0",
            Requirement::AtLeastOne => ">= 1",
        }
    }

    /// The smallest value that satisfies the requirement: an FMU's `min` for the
    /// parameter (`> 0` is the smallest positive double, 5e-324).
    pub const fn min(self) -> f64 {
        match self {
            Requirement::Positive => f64::from_bits(1),
            Requirement::NonNegative => 0.0,
            Requirement::AtLeastOne => 1.0,
        }
    }

    /// Whether `value` satisfies the requirement.
    pub fn holds(self, value: f64) -> bool {
        match self {
            Requirement::Positive => value.is_finite() && value > 0.0,
            Requirement::NonNegative => value.is_finite() && value >= 0.0,
            Requirement::AtLeastOne => value >= 1.0,
        }
    }
}

/// One rule of [`Params::validate`]: the parameters it covers and what they must satisfy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ParamRule {
    /// Parameter names, as the fields of [`Params`].
    pub parameters: &'static [&'static str],
    /// What each of them must satisfy.
    pub requirement: Requirement,
}

/// A parameter outside its physical range, named as in [`Params`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamError {
    /// The parameter's name (`"M"`, `"l"`, `"n_w"`, ...).
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// What the value must satisfy, e.g. `"finite and > 0"`.
    pub requirement: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.requirement == Params::JOINT_RULE {
            // Not a rule of this parameter alone (its declared min/max allow the value).
            return write!(
                f,
                "the robot's parameters do not fit together: with `{}` = {} (the farthest \
                 from the Table 2-1 robot) they must be {}",
                self.name,
                crate::Num(self.value),
                self.requirement
            );
        }
        write!(
            f,
            "parameter `{}` = {} is invalid: it must be {}",
            self.name,
            crate::Num(self.value),
            self.requirement
        )
    }
}

impl std::error::Error for ParamError {}

impl Default for Params {
    fn default() -> Self {
        Self::TABLE_2_1
    }
}

#[allow(non_snake_case)]
impl Params {
    /// Table 2-1 of the thesis (MODEL.md §10), with b = 0: the one place these numbers
    /// are written (presets, FMU start values and tools read them from here).
    pub const TABLE_2_1: Params = Params {
        M: 43.0,
        I_p: 0.56,
        l: 0.024,
        m: 2.77,
        I: 0.0891,
        r: 0.196,
        n_w: 2,
        g: 9.81,
        b: 0.0,
    };

    /// The Chapter 4 body (M = 45 kg, I_p = 1.3 kg m², l = 0.19 m) on Table 2-1 wheels.
    pub const CHAPTER_4: Params = Params {
        M: 45.0,
        I_p: 1.3,
        l: 0.19,
        ..Self::TABLE_2_1
    };

    /// The chapter-7 platform: the chapter-4 body with the centre-of-mass height that
    /// Table 7-1's equilibrium tilts give (tilt from the vertical, IMU offset fitted with
    /// it; `twr fit`, tools/studies/src/fit.rs checks this value against the fit).
    pub const SEGWAY_P133: Params = Params {
        l: 0.2008,
        ..Self::CHAPTER_4
    };

    /// What [`Params::validate`] checks, in its order; the FMUs document these rules.
    pub const RULES: [ParamRule; 3] = [
        ParamRule {
            parameters: &["M", "I_p", "l", "m", "I", "r", "g"],
            requirement: Requirement::Positive,
        },
        ParamRule {
            parameters: &["b"],
            requirement: Requirement::NonNegative,
        },
        ParamRule {
            parameters: &["n_w"],
            requirement: Requirement::AtLeastOne,
        },
    ];

    /// The requirement [`Params::RULES`] places on the parameter `name` (a compile-time
    /// error in a const if no rule names it).
    pub const fn requirement_of(name: &str) -> Requirement {
        let mut i = 0;
        while i < Self::RULES.len() {
            let mut j = 0;
            while j < Self::RULES[i].parameters.len() {
                if const_str_eq(Self::RULES[i].parameters[j], name) {
                    return Self::RULES[i].requirement;
                }
                j += 1;
            }
            i += 1;
        }
        panic!("Params::RULES names no such parameter")
    }

    /// Table 2-1 of the thesis (MODEL.md §10), with b = 0.
    pub const fn table_2_1() -> Self {
        Self::TABLE_2_1
    }

    /// The Chapter 4 body (M = 45 kg, I_p = 1.3 kg m², l = 0.19 m) on Table 2-1 wheels.
    pub const fn chapter_4() -> Self {
        Self::CHAPTER_4
    }

    /// The parameter of that name (as in [`Params::RULES`]).
    fn named(&self, name: &str) -> f64 {
        match name {
            "M" => self.M,
            "I_p" => self.I_p,
            "l" => self.l,
            "m" => self.m,
            "I" => self.I,
            "r" => self.r,
            "n_w" => f64::from(self.n_w),
            "g" => self.g,
            "b" => self.b,
            other => unreachable!("Params::RULES names no parameter `{other}`"),
        }
    }

    /// What the parameters must satisfy together (beyond [`Params::RULES`], each alone):
    /// the products and quotients the equations of motion divide by or multiply with are
    /// finite and positive, so that no start computes a NaN from valid-looking values.
    pub const JOINT_RULE: &'static str = "of a size the model can compute with, together: \
         M_t = M + n_w m, m_eff = M_t + n_w I / r^2, J = M l^2 + I_p, M l, M g l and M_t g r \
         finite, and m_eff J - (M l)^2 finite and > 0";

    /// Checks every rule of [`Params::RULES`] (finite, masses, inertias, lengths and g > 0,
    /// b ≥ 0, n_w ≥ 1), then [`Params::JOINT_RULE`]. The error names the first offending
    /// parameter; for the joint rule, the one farthest (in orders of magnitude) from the
    /// Table 2-1 robot: `M = 1e300` is blamed on M, not on the NaN it would compute. (The
    /// declared min/max of each parameter are its own rule; the joint rule can refuse a
    /// value inside them when another parameter is extreme too, or it alone is.)
    pub fn validate(&self) -> Result<(), ParamError> {
        for rule in Self::RULES {
            for &name in rule.parameters {
                let value = self.named(name);
                if !rule.requirement.holds(value) {
                    return Err(ParamError {
                        name,
                        value,
                        requirement: rule.requirement.text(),
                    });
                }
            }
        }
        let (m_eff, ml) = (self.m_eff(), self.M * self.l);
        // The equations of motion divide by D = m_eff J - (M l cos(θ+α))², smallest at
        // cos = 1; the rest must be numbers.
        let d = m_eff * self.J() - ml * ml;
        let finite = [
            self.M_t(),
            m_eff,
            self.J(),
            ml,
            ml * self.g,
            self.M_t() * self.g * self.r,
            d,
        ];
        if finite.iter().all(|v| v.is_finite()) && d > 0.0 {
            return Ok(());
        }
        let typical = Self::TABLE_2_1;
        let name = ["M", "I_p", "l", "m", "I", "r", "n_w", "g"]
            .into_iter()
            .max_by(|a, b| {
                let off = |n: &str| (self.named(n) / typical.named(n)).ln().abs();
                off(a).total_cmp(&off(b))
            })
            .expect("a parameter");
        Err(ParamError {
            name,
            value: self.named(name),
            requirement: Self::JOINT_RULE,
        })
    }

    /// Total wheel count as a real number.
    pub fn wheels(&self) -> f64 {
        f64::from(self.n_w)
    }

    /// M_t = M + n_w m: the mass the wheels carry \[kg\].
    pub fn M_t(&self) -> f64 {
        self.M + self.wheels() * self.m
    }

    /// m_eff = M_t + n_w I / r²: the effective rolling mass \[kg\].
    pub fn m_eff(&self) -> f64 {
        self.M_t() + self.wheels() * self.I / (self.r * self.r)
    }

    /// J = M l² + I_p: body pitch inertia about the axle [kg m²].
    pub fn J(&self) -> f64 {
        self.M * self.l * self.l + self.I_p
    }
}

/// `a == b` in a const context.
const fn const_str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_named() {
        for preset in Preset::ALL {
            preset.params().validate().unwrap();
            assert_eq!(preset.name().parse::<Preset>().unwrap(), preset);
        }
        assert_eq!(Params::default(), Params::table_2_1());
        assert!("table-2-2".parse::<Preset>().is_err());
    }

    #[test]
    fn validation_names_the_parameter() {
        let p = Params {
            l: -0.1,
            ..Params::default()
        };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "l");
        assert!(e.to_string().contains("`l` = -0.1"));
        let p = Params {
            I: f64::NAN,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "I");
        let p = Params {
            n_w: 0,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "n_w");
        let p = Params {
            b: -1.0,
            ..Params::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "b");
        // Valid alone, not together: blamed on the parameter, not on the NaN.
        for (p, name) in [
            (
                Params {
                    M: 1e300,
                    ..Params::default()
                },
                "M",
            ),
            (
                Params {
                    r: 1e-200,
                    ..Params::default()
                },
                "r",
            ),
            (
                Params {
                    l: 1e200,
                    ..Params::default()
                },
                "l",
            ),
        ] {
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, name, "{e}");
            assert!(
                e.to_string()
                    .contains("of a size the model can compute with"),
                "{e}"
            );
        }
    }

    #[test]
    fn wheel_totals() {
        let p = Params::table_2_1();
        approx::assert_relative_eq!(p.M_t(), 48.54, epsilon = 1e-12);
        approx::assert_relative_eq!(p.J(), 0.584768, epsilon = 1e-12);
        approx::assert_relative_eq!(
            p.m_eff(),
            48.54 + 2.0 * 0.0891 / (0.196 * 0.196),
            epsilon = 1e-12
        );
    }
}
