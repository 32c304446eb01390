//! The variable table: each FMU declares its variables once, with [`crate::declare_variables!`];
//! the value references, the value store, the XML and the documentation come from it.

/// `causality` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the user before initialization.
    Parameter,
    /// Computed by the FMU from parameters during initialization.
    CalculatedParameter,
    /// Set by the importer at communication points.
    Input,
    /// Computed by the FMU at communication points.
    Output,
    /// Computed by the FMU, not meant for connections (the state derivatives).
    Local,
}

impl Causality {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// `variability` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May change at communication points (inputs, tunable parameters).
    Tunable,
    /// Changes only at communication points (Booleans, Integers).
    Discrete,
    /// Changes continuously in time.
    Continuous,
}

impl Variability {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// `initial` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// The start value is used as given.
    Exact,
    /// Computed by the FMU; no start value.
    Calculated,
}

impl Initial {
    /// The XML attribute value.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Calculated => "calculated",
        }
    }
}

/// The type of a variable, with its type-specific attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarType {
    /// `<Real>` with a unit from [`crate::units`] and optional bounds.
    Real {
        /// Unit name, e.g. `"m/s"`, or `""` for dimensionless without unit.
        unit: &'static str,
        /// Smallest allowed value.
        min: Option<f64>,
        /// Largest allowed value.
        max: Option<f64>,
    },
    /// `<Integer>` with optional bounds.
    Integer {
        /// Smallest allowed value.
        min: Option<i32>,
        /// Largest allowed value.
        max: Option<i32>,
    },
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
    /// `<Enumeration>` of a declared type; values are the items' numbers (1-based).
    Enumeration(&'static Enumeration),
}

/// The coarse type used for dispatch (`fmi2GetReal` reads Real variables, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BaseType {
    /// Read and written with fmi2Get/SetReal.
    Real,
    /// Read and written with fmi2Get/SetInteger (Integers and Enumerations).
    Integer,
    /// Read and written with fmi2Get/SetBoolean.
    Boolean,
    /// Read and written with fmi2Get/SetString.
    String,
}

impl BaseType {
    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

impl VarType {
    /// The base type for dispatch.
    pub const fn base(&self) -> BaseType {
        match self {
            VarType::Real { .. } => BaseType::Real,
            VarType::Integer { .. } | VarType::Enumeration(_) => BaseType::Integer,
            VarType::Boolean => BaseType::Boolean,
            VarType::String => BaseType::String,
        }
    }
}

/// An enumeration type: its name and items (numbered from 1).
#[derive(Debug, PartialEq)]
pub struct Enumeration {
    /// The declared type name, e.g. `"TerrainKind"`.
    pub name: &'static str,
    /// (item name, description), numbered 1, 2, ...
    pub items: &'static [(&'static str, &'static str)],
}

impl Enumeration {
    /// The item name of value `v`, if any.
    pub fn item(&self, v: i32) -> Option<&'static str> {
        // checked: `v - 1` overflows for i32::MIN (found by tests/fuzz).
        usize::try_from(v)
            .ok()
            .and_then(|v| v.checked_sub(1))
            .and_then(|i| self.items.get(i))
            .map(|(n, _)| *n)
    }
}

/// A start value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// Real start value.
    Real(f64),
    /// Integer or Enumeration start value.
    Integer(i32),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    String(&'static str),
}

/// `x` as an Integer bound (a compile-time error in a const if it is not whole).
const fn whole(x: f64) -> i32 {
    let i = x as i32;
    assert!(i as f64 == x, "an Integer bound must be a whole number");
    i
}

/// One scalar variable of an FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Name, as importers and scripts see it.
    pub name: &'static str,
    /// Value reference; equal to the variable's index in its table.
    pub vr: u32,
    /// Type and type attributes.
    pub ty: VarType,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Initial; `Calculated` variables have no start value.
    pub initial: Initial,
    /// Start value (`None` exactly when `initial` is `Calculated`).
    pub start: Option<Start>,
    /// One-line description with sign convention.
    pub description: &'static str,
    /// Outputs and state derivatives: the knowns this unknown depends on directly, by
    /// name: inputs (direct feedthrough) and, for a Model Exchange model, continuous
    /// states (ModelStructure `dependencies`).
    pub depends_on: &'static [&'static str],
    /// State derivatives only: the name of the continuous state this is the derivative of
    /// (Model Exchange; the `derivative` attribute).
    pub derivative_of: Option<&'static str>,
    /// Integer twins only: the Enumeration parameter this Integer stands in for.
    pub twin_of: Option<Twin>,
}

/// What an Integer twin stands in for: an Enumeration parameter (by name) and its type.
///
/// Some importers cannot set an FMI 2.0 Enumeration (libcosim skips every Enumeration
/// variable; fmpy's SSP parameter sets int() an Enumeration's item name), so every
/// Enumeration parameter has an Integer twin with the same items: 0 leaves the
/// Enumeration in charge, k > 0 selects item k (see [`crate::model::initialize`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Twin {
    /// The Enumeration parameter's name.
    pub of: &'static str,
    /// Its type (the items the twin numbers).
    pub ty: &'static Enumeration,
}

impl Variable {
    const fn new(
        ty: VarType,
        causality: Causality,
        variability: Variability,
        start: Option<Start>,
        description: &'static str,
    ) -> Self {
        let initial = if start.is_some() {
            Initial::Exact
        } else {
            Initial::Calculated
        };
        Variable {
            name: "",
            vr: 0,
            ty,
            causality,
            variability,
            initial,
            start,
            description,
            depends_on: &[],
            derivative_of: None,
            twin_of: None,
        }
    }

    /// A Real input held over each communication step.
    pub const fn real_input(start: f64, unit: &'static str, description: &'static str) -> Self {
        Self::new(
            VarType::Real {
                unit,
                min: None,
                max: None,
            },
            Causality::Input,
            Variability::Continuous,
            Some(Start::Real(start)),
            description,
        )
    }

    /// A continuous Real output.
    pub const fn real_output(unit: &'static str, description: &'static str) -> Self {
        Self::new(
            VarType::Real {
                unit,
                min: None,
                max: None,
            },
            Causality::Output,
            Variability::Continuous,
            None,
            description,
        )
    }

    /// The time derivative of the continuous state `state` (a Real output or local of
    /// the same table), computed by the model: a local variable with the `derivative`
    /// attribute, listed in ModelStructure/Derivatives.
    pub const fn real_derivative(
        state: &'static str,
        unit: &'static str,
        description: &'static str,
    ) -> Self {
        let mut v = Self::new(
            VarType::Real {
                unit,
                min: None,
                max: None,
            },
            Causality::Local,
            Variability::Continuous,
            None,
            description,
        );
        v.derivative_of = Some(state);
        v
    }

    /// Whether the model computes this variable (outputs, locals, calculated parameters).
    pub const fn is_computed(&self) -> bool {
        matches!(
            self.causality,
            Causality::Output | Causality::Local | Causality::CalculatedParameter
        )
    }

    /// A discrete Boolean output (a flag evaluated at communication points).
    pub const fn boolean_output(description: &'static str) -> Self {
        Self::new(
            VarType::Boolean,
            Causality::Output,
            Variability::Discrete,
            None,
            description,
        )
    }

    /// A fixed Real parameter.
    pub const fn real_parameter(start: f64, unit: &'static str, description: &'static str) -> Self {
        Self::new(
            VarType::Real {
                unit,
                min: None,
                max: None,
            },
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::Real(start)),
            description,
        )
    }

    /// A fixed Integer parameter.
    pub const fn integer_parameter(start: i32, description: &'static str) -> Self {
        Self::new(
            VarType::Integer {
                min: None,
                max: None,
            },
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::Integer(start)),
            description,
        )
    }

    /// A fixed Boolean parameter.
    pub const fn boolean_parameter(start: bool, description: &'static str) -> Self {
        Self::new(
            VarType::Boolean,
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::Boolean(start)),
            description,
        )
    }

    /// A fixed String parameter.
    pub const fn string_parameter(start: &'static str, description: &'static str) -> Self {
        Self::new(
            VarType::String,
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::String(start)),
            description,
        )
    }

    /// A fixed Enumeration parameter with start item number `start` (1-based).
    pub const fn enumeration_parameter(
        ty: &'static Enumeration,
        start: i32,
        description: &'static str,
    ) -> Self {
        Self::new(
            VarType::Enumeration(ty),
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::Integer(start)),
            description,
        )
    }

    /// The Integer twin of the fixed Enumeration parameter `of` of type `ty`: start 0
    /// (the Enumeration decides), min 0, max the number of items; `description` says
    /// what is chosen, the item list is added by [`Variable::full_description`].
    pub const fn enumeration_twin(
        of: &'static str,
        ty: &'static Enumeration,
        description: &'static str,
    ) -> Self {
        let mut v = Self::new(
            VarType::Integer {
                min: Some(0),
                max: Some(ty.items.len() as i32),
            },
            Causality::Parameter,
            Variability::Fixed,
            Some(Start::Integer(0)),
            description,
        );
        v.twin_of = Some(Twin { of, ty });
        v
    }

    /// The description as the modelDescription and the documentation give it: a twin's
    /// with the meaning of its values ("0: as `terrain`; 1: flat; 2: incline; ...").
    pub fn full_description(&self) -> std::borrow::Cow<'static, str> {
        match self.twin_of {
            None => self.description.into(),
            Some(Twin { of, ty }) => {
                let items: Vec<String> = ty
                    .items
                    .iter()
                    .enumerate()
                    .map(|(i, (name, _))| format!("{}: {name}", i + 1))
                    .collect();
                format!(
                    "{} (Integer twin of `{of}`, for importers without Enumerations; 0: as `{of}`; {})",
                    self.description,
                    items.join("; ")
                )
                .into()
            }
        }
    }

    /// A Real computed from the parameters during initialization.
    pub const fn real_calculated_parameter(unit: &'static str, description: &'static str) -> Self {
        Self::new(
            VarType::Real {
                unit,
                min: None,
                max: None,
            },
            Causality::CalculatedParameter,
            Variability::Fixed,
            None,
            description,
        )
    }

    /// The same output, depending directly on the named inputs.
    pub const fn feedthrough(self, inputs: &'static [&'static str]) -> Self {
        self.dependencies(inputs)
    }

    /// The same unknown, depending directly on the named knowns (inputs and continuous
    /// states) and on nothing else.
    pub const fn dependencies(mut self, knowns: &'static [&'static str]) -> Self {
        self.depends_on = knowns;
        self
    }

    /// The same Real or Integer variable with the smallest value it accepts (`min`):
    /// fmi2SetReal/fmi2SetInteger refuse anything below. An Integer's bound must be a
    /// whole number.
    pub const fn with_min(mut self, min: f64) -> Self {
        self.ty = match self.ty {
            VarType::Real { unit, max, .. } => VarType::Real {
                unit,
                min: Some(min),
                max,
            },
            VarType::Integer { max, .. } => VarType::Integer {
                min: Some(whole(min)),
                max,
            },
            _ => panic!("min/max apply to Real and Integer variables"),
        };
        self
    }

    /// The same Real or Integer variable with the largest value it accepts (`max`).
    pub const fn with_max(mut self, max: f64) -> Self {
        self.ty = match self.ty {
            VarType::Real { unit, min, .. } => VarType::Real {
                unit,
                min,
                max: Some(max),
            },
            VarType::Integer { min, .. } => VarType::Integer {
                min,
                max: Some(whole(max)),
            },
            _ => panic!("min/max apply to Real and Integer variables"),
        };
        self
    }

    /// The same parameter, tunable: it may be set between steps (Co-Simulation) and in
    /// event mode (Model Exchange); the glue then rebuilds the model from the new
    /// parameters and carries its dynamic state over ([`crate::Model::save`]/`restore`),
    /// so whatever depends on the parameter (gains, limits) is derived again.
    pub const fn tunable(mut self) -> Self {
        assert!(
            matches!(self.causality, Causality::Parameter),
            "only parameters are tunable"
        );
        self.variability = Variability::Tunable;
        self
    }

    /// The same output, discrete: the output of a sampled-data system, which changes only
    /// at communication points (FMI 2.0 Co-Simulation's `discrete`: a sensor's sample,
    /// held until the next), so that no tool expects it to converge with the step.
    pub const fn discrete(mut self) -> Self {
        assert!(
            matches!(self.causality, Causality::Output),
            "only outputs are declared discrete here"
        );
        self.variability = Variability::Discrete;
        self
    }

    /// The same variable with another description (a shared declaration reused with
    /// wording of its own).
    pub const fn describe(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }

    /// The variable with its name and value reference (used by [`crate::declare_variables!`]).
    pub const fn named(mut self, name: &'static str, vr: u32) -> Self {
        self.name = name;
        self.vr = vr;
        self
    }
}

/// Declares an FMU's variables once, each with its Rust type (`f64` Real, `i32` Integer
/// or Enumeration, `bool` Boolean, `String` String). Generates
/// - `pub mod vr`: one typed [`crate::values::Key`] per variable (value references
///   numbered in declaration order), checked at compile time against the table's type;
/// - `pub const TABLE` and `pub static VARIABLES`: the variable table;
/// - `pub trait Vars`, implemented for [`crate::Values`]: a typed read per variable
///   (`values.theta0()`).
///
/// ```
/// mod pendulum {
///     use twr_fmi_core::declare_variables;
///     use twr_fmi_core::variable::Variable;
///     declare_variables! {
///         u: f64 => Variable::real_input(0.0, "N.m", "Torque"),
///         y: f64 => Variable::real_output("rad", "Angle"),
///     }
/// }
/// use pendulum::Vars;
/// assert_eq!(pendulum::vr::y.vr(), 1);
/// assert_eq!(pendulum::VARIABLES[1].name, "y");
/// let mut values = twr_fmi_core::Values::start(&pendulum::VARIABLES);
/// values.set(pendulum::vr::y, 0.5);
/// assert_eq!(values.y(), 0.5);
/// ```
///
/// A variable declared with the wrong Rust type does not compile:
/// ```compile_fail
/// mod pendulum {
///     use twr_fmi_core::declare_variables;
///     use twr_fmi_core::variable::Variable;
///     declare_variables! {
///         u: bool => Variable::real_input(0.0, "N.m", "Torque"),
///     }
/// }
/// ```
#[macro_export]
macro_rules! declare_variables {
    ($($name:ident : $ty:ty => $spec:expr),+ $(,)?) => {
        #[allow(non_camel_case_types, dead_code)]
        #[repr(u32)]
        enum __VariableIndex { $($name),+ }

        /// Typed value references, one per variable, named as the variables.
        #[allow(non_upper_case_globals, dead_code)]
        pub mod vr {
            $(
                #[doc = concat!("The value reference of `", stringify!($name), "`.")]
                pub const $name: $crate::values::Key<$ty> =
                    $crate::values::Key::at(&super::TABLE, super::__VariableIndex::$name as usize);
            )+
        }

        /// The variable table: the one declaration of this FMU's interface.
        pub const TABLE: [$crate::variable::Variable; [$(stringify!($name)),+].len()] = [
            $($spec.named(stringify!($name), __VariableIndex::$name as u32)),+
        ];

        /// [`TABLE`], with a fixed address (what `Model::variables` returns).
        pub static VARIABLES: [$crate::variable::Variable; TABLE.len()] = TABLE;

        /// Typed reads of this FMU's variables from its value store.
        #[allow(non_snake_case, dead_code)]
        pub trait Vars {
            $(
                #[doc = concat!("The value of `", stringify!($name), "`.")]
                fn $name(&self) -> <$ty as $crate::values::ValueType>::Read<'_>;
            )+
        }

        impl Vars for $crate::Values {
            $(
                #[inline]
                fn $name(&self) -> <$ty as $crate::values::ValueType>::Read<'_> {
                    self.get(vr::$name)
                }
            )+
        }
    };
}
