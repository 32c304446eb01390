//! The terrains by kind: [`TerrainKind`] holds any of them (the FMU's `terrain`
//! enumeration), [`Kind`] names them.

use std::fmt;

use super::bump::Bump;
use super::flat::Flat;
use super::incline::Incline;
use super::profile::{Extent, Profile, Terrain};
use super::table::Table;
use super::wavy::Wavy;

/// Declares the built-in terrains once: [`TerrainKind`] (a terrain of any kind, chosen at
/// run time), [`Kind`] (the kinds by name, for FMU enumerations, scenario files and the
/// CLI) and the dispatch of [`Terrain`]. Adding a terrain is one line here, its file, and
/// its parameters in [`TerrainSpec`].
macro_rules! terrain_kinds {
    ($($variant:ident($ty:ty) = $name:literal: $description:literal),+ $(,)?) => {
        /// Any of the built-in terrains, chosen at run time (e.g. by an FMU parameter).
        #[derive(Clone, Debug, PartialEq)]
        pub enum TerrainKind {
            $(#[doc = $description] $variant($ty)),+
        }

        /// The kind of a built-in terrain, without its parameters.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Kind {
            $(#[doc = $description] $variant),+
        }

        impl Kind {
            /// Every kind, in a stable order (the FMUs' `terrain` enumeration lists them so).
            pub const ALL: [Kind; [$($name),+].len()] = [$(Kind::$variant),+];

            /// The kind's name: flat, incline, bump, ...
            pub const fn name(self) -> &'static str {
                match self {
                    $(Kind::$variant => $name),+
                }
            }

            /// One line saying what the terrain is and which parameters shape it.
            pub const fn description(self) -> &'static str {
                match self {
                    $(Kind::$variant => $description),+
                }
            }
        }

        impl TerrainKind {
            /// The terrain's kind.
            pub fn kind(&self) -> Kind {
                match self {
                    $(TerrainKind::$variant(_) => Kind::$variant),+
                }
            }
        }

        impl Terrain for TerrainKind {
            #[inline]
            fn profile(&self, x: f64) -> Profile {
                match self {
                    $(TerrainKind::$variant(t) => t.profile(x)),+
                }
            }

            fn curved_extent(&self) -> Option<Extent> {
                match self {
                    $(TerrainKind::$variant(t) => t.curved_extent()),+
                }
            }

            fn curved_pieces(&self, each: &mut dyn FnMut(Extent)) {
                match self {
                    $(TerrainKind::$variant(t) => t.curved_pieces(each)),+
                }
            }

            fn is_plane(&self) -> bool {
                match self {
                    $(TerrainKind::$variant(t) => t.is_plane()),+
                }
            }
        }
    };
}

terrain_kinds! {
    Flat(Flat) = "flat": "Horizontal ground z = 0",
    Incline(Incline) = "incline": "Plane of slope `slope` through the origin",
    Bump(Bump) = "bump": "Corrected (6.1) bump: bump_height, bump_center, bump_half_width",
    Wavy(Wavy) = "wavy": "Footpath z = wave_height/2 (1 - cos(2 pi x / wavelength))",
    Table(Table) = "table": "Points `table_points` smoothed by a Gaussian of width table_smoothing",
}

impl Default for TerrainKind {
    fn default() -> Self {
        TerrainKind::Flat(Flat)
    }
}

impl TerrainKind {
    /// The kind's name as in the FMU enumeration: flat, incline, bump, wavy, table.
    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A terrain kind name that is none of [`Kind::ALL`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownKind(pub String);

impl fmt::Display for UnknownKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<_> = Kind::ALL.iter().map(|k| k.name()).collect();
        write!(
            f,
            "unknown terrain kind `{}` (known: {})",
            self.0,
            names.join(", ")
        )
    }
}

impl std::error::Error for UnknownKind {}

impl std::str::FromStr for Kind {
    type Err = UnknownKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Kind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownKind(s.to_owned()))
    }
}
