//! The terrain group: `terrain` (an enumeration of the kinds of [`Kind::ALL`]) and every
//! kind's parameters, with their rules, read into a [`TerrainKind`].

use twr_fmi_core::variable::{Enumeration, Variable};
use twr_fmi_core::{Key, ParameterRule, Values};
use twr_model::TerrainKind;
use twr_model::terrain::{Kind, MAX_SLOPE, MIN_FEATURE, TerrainSpec};

/// Every kind of [`Kind::ALL`] with its description, in order.
const KIND_ITEMS: [(&str, &str); Kind::ALL.len()] = {
    let mut items = [("", ""); Kind::ALL.len()];
    let mut i = 0;
    while i < Kind::ALL.len() {
        items[i] = (Kind::ALL[i].name(), Kind::ALL[i].description());
        i += 1;
    }
    items
};

/// The `terrain` parameter's enumeration (item i + 1 is `Kind::ALL[i]`).
pub static TERRAIN: Enumeration = Enumeration {
    name: "TerrainKind",
    items: &KIND_ITEMS,
};

/// The item number of a kind in [`TERRAIN`].
pub const fn item_of(kind: Kind) -> i32 {
    let mut i = 0;
    while i < Kind::ALL.len() {
        if Kind::ALL[i] as u8 == kind as u8 {
            return i as i32 + 1;
        }
        i += 1;
    }
    panic!("every kind is in Kind::ALL")
}

const D: TerrainSpec<'static> = TerrainSpec::DEFAULT;

/// `terrain`.
pub const KIND: Variable =
    Variable::enumeration_parameter(&TERRAIN, item_of(D.kind), "Terrain kind");
/// `terrain_item`: `terrain` as an Integer, for importers without Enumerations (libcosim).
pub const KIND_ITEM: Variable =
    Variable::enumeration_twin("terrain", &TERRAIN, "Terrain kind as an Integer");
/// `slope` \[rad\].
pub const SLOPE: Variable =
    Variable::real_parameter(D.slope, "rad", "Slope of the incline, > 0 uphill toward +x")
        .with_min(-MAX_SLOPE)
        .with_max(MAX_SLOPE);
/// `bump_height` \[m\].
pub const BUMP_HEIGHT: Variable =
    Variable::real_parameter(D.bump_height, "m", "Crest height of the bump");
/// `bump_center` \[m\].
pub const BUMP_CENTER: Variable =
    Variable::real_parameter(D.bump_center, "m", "Centre of the bump");
/// `bump_half_width` \[m\].
pub const BUMP_HALF_WIDTH: Variable =
    Variable::real_parameter(D.bump_half_width, "m", "Half-width of the bump")
        .with_min(MIN_FEATURE);
/// `wave_height` \[m\].
pub const WAVE_HEIGHT: Variable = Variable::real_parameter(
    D.wave_height,
    "m",
    "Crest-to-trough height of the wavy footpath",
);
/// `wavelength` \[m\].
pub const WAVELENGTH: Variable =
    Variable::real_parameter(D.wavelength, "m", "Wavelength of the wavy footpath")
        .with_min(MIN_FEATURE);
/// `table_points` \[m\].
pub const TABLE_POINTS: Variable = Variable::string_parameter(
    D.table_points,
    "Terrain points 'x z; x z; ...' [m], x increasing, flat outside",
);
/// `table_smoothing` \[m\].
pub const TABLE_SMOOTHING: Variable = Variable::real_parameter(
    D.table_smoothing,
    "m",
    "Gaussian smoothing width of the table terrain",
)
.with_min(MIN_FEATURE);

/// The terrain group's declarations, spliced by [`crate::variables!`] for `@terrain`.
#[doc(hidden)]
#[macro_export]
macro_rules! __terrain_variables {
    ([$($done:tt)*] $($rest:tt)*) => {
        $crate::__splice_groups!([$($done)*
            terrain: i32 => $crate::terrain::KIND,
            slope: f64 => $crate::terrain::SLOPE,
            bump_height: f64 => $crate::terrain::BUMP_HEIGHT,
            bump_center: f64 => $crate::terrain::BUMP_CENTER,
            bump_half_width: f64 => $crate::terrain::BUMP_HALF_WIDTH,
            wave_height: f64 => $crate::terrain::WAVE_HEIGHT,
            wavelength: f64 => $crate::terrain::WAVELENGTH,
            table_points: String => $crate::terrain::TABLE_POINTS,
            table_smoothing: f64 => $crate::terrain::TABLE_SMOOTHING,
        ] $($rest)*);
    };
}

/// The terrain group's rules.
pub const RULES: &[ParameterRule] = &[
    ParameterRule {
        parameters: &["slope"],
        rule: "finite with |slope| < pi/2 (terrain incline)",
    },
    ParameterRule {
        parameters: &[
            "bump_height",
            "bump_center",
            "bump_half_width",
            "wave_height",
            "wavelength",
        ],
        rule: "finite; half-width and wavelength >= 1e-6 m (features the terrain check can resolve), the half-width also >= 1e-9 |bump_center|",
    },
    ParameterRule {
        parameters: &["table_points", "table_smoothing"],
        rule: "2 to 100000 points `x z; x z; ...` with finite coordinates and strictly increasing x; smoothing >= 1e-6 m and >= 1e-9 max |x|",
    },
    ParameterRule {
        parameters: &["terrain", "r"],
        rule: "every hollow of the terrain has a curvature radius > r (one contact point; checked at every feature, every table knot included): the message gives the worst x and radius",
    },
];

/// Where the terrain group sits in an FMU's table.
#[derive(Clone, Copy, Debug)]
pub struct TerrainKeys {
    terrain: Key<i32>,
    slope: Key<f64>,
    bump_height: Key<f64>,
    bump_center: Key<f64>,
    bump_half_width: Key<f64>,
    wave_height: Key<f64>,
    wavelength: Key<f64>,
    table_points: Key<String>,
    table_smoothing: Key<f64>,
}

impl TerrainKeys {
    /// Finds the group in `table` (a compile-time error in a const if a member is
    /// missing or of another type).
    pub const fn of(table: &[Variable]) -> Self {
        TerrainKeys {
            terrain: Key::named(table, "terrain"),
            slope: Key::named(table, "slope"),
            bump_height: Key::named(table, "bump_height"),
            bump_center: Key::named(table, "bump_center"),
            bump_half_width: Key::named(table, "bump_half_width"),
            wave_height: Key::named(table, "wave_height"),
            wavelength: Key::named(table, "wavelength"),
            table_points: Key::named(table, "table_points"),
            table_smoothing: Key::named(table, "table_smoothing"),
        }
    }

    /// The terrain the parameters describe (its hollows are checked against the wheel
    /// by `Robot::new` or the controller that uses it); the error names the parameter.
    pub fn read(&self, values: &Values) -> Result<TerrainKind, String> {
        let item = values.get(self.terrain);
        let kind = usize::try_from(item)
            .ok()
            .and_then(|i| i.checked_sub(1))
            .and_then(|i| Kind::ALL.get(i))
            // fmi2SetInteger accepts only items of the enumeration.
            .ok_or_else(|| format!("parameter `terrain` = {item}: not an item of TerrainKind"))?;
        TerrainSpec {
            kind: *kind,
            slope: values.get(self.slope),
            bump_height: values.get(self.bump_height),
            bump_center: values.get(self.bump_center),
            bump_half_width: values.get(self.bump_half_width),
            wave_height: values.get(self.wave_height),
            wavelength: values.get(self.wavelength),
            table_points: values.get(self.table_points),
            table_smoothing: values.get(self.table_smoothing),
        }
        .build()
    }
}
