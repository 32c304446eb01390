//! A terrain described by its kind and parameters, as FMU parameters give it.

use super::bump::Bump;
use super::flat::Flat;
use super::incline::Incline;
use super::kind::{Kind, TerrainKind};
use super::table::Table;
use super::wavy::Wavy;

/// The parameters of every terrain kind; `kind` chooses which are used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainSpec<'a> {
    /// Which terrain.
    pub kind: Kind,
    /// Incline slope \[rad\].
    pub slope: f64,
    /// Bump crest height \[m\].
    pub bump_height: f64,
    /// Bump centre \[m\].
    pub bump_center: f64,
    /// Bump half-width \[m\].
    pub bump_half_width: f64,
    /// Wavy crest-to-trough height \[m\].
    pub wave_height: f64,
    /// Wavy wavelength \[m\].
    pub wavelength: f64,
    /// Table points `"x z; x z; ..."` \[m\].
    pub table_points: &'a str,
    /// Table smoothing width \[m\].
    pub table_smoothing: f64,
}

/// Parses `"x z; x z; ..."` (pairs separated by `;` or newlines, numbers by spaces,
/// commas or tabs).
pub fn parse_points(text: &str) -> Result<Vec<(f64, f64)>, String> {
    text.split([';', '\n'])
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            let xz: Vec<f64> = p
                .split([' ', ',', '\t'])
                .filter(|s| !s.is_empty())
                .map(str::parse::<f64>)
                .collect::<Result<_, _>>()
                .map_err(|e| format!("parameter `table_points`: `{p}`: {e}"))?;
            match xz[..] {
                [x, z] => Ok((x, z)),
                _ => Err(format!(
                    "parameter `table_points`: `{p}` is not a pair 'x z'"
                )),
            }
        })
        .collect()
}

impl TerrainSpec<'static> {
    /// Flat ground, with every other kind's parameters at their defaults (the FMUs' start
    /// values): the thesis' bump (0.184 m at 2 m, half-width 1 m), a 0.05 m footpath of
    /// 2 m wavelength, and a small table step.
    pub const DEFAULT: TerrainSpec<'static> = TerrainSpec {
        kind: Kind::Flat,
        slope: 0.0,
        bump_height: Bump::THESIS.height(),
        bump_center: Bump::THESIS.center(),
        bump_half_width: Bump::THESIS.half_width(),
        wave_height: 0.05,
        wavelength: 2.0,
        table_points: "0 0; 1 0; 1.5 0.05; 2.5 0.05; 3 0",
        table_smoothing: 0.1,
    };

    /// The terrain of `kind` with the default parameters.
    pub const fn of(kind: Kind) -> Self {
        TerrainSpec {
            kind,
            ..Self::DEFAULT
        }
    }
}

impl TerrainSpec<'_> {
    /// The terrain; errors name the parameter and the requirement.
    pub fn build(&self) -> Result<TerrainKind, String> {
        let named = |e: crate::ParamError| e.to_string();
        Ok(match self.kind {
            Kind::Flat => TerrainKind::Flat(Flat),
            Kind::Incline => TerrainKind::Incline(Incline::new(self.slope).map_err(named)?),
            Kind::Bump => TerrainKind::Bump(
                Bump::new(self.bump_height, self.bump_center, self.bump_half_width)
                    .map_err(named)?,
            ),
            Kind::Wavy => {
                TerrainKind::Wavy(Wavy::new(self.wave_height, self.wavelength).map_err(named)?)
            }
            Kind::Table => TerrainKind::Table(
                Table::new(&parse_points(self.table_points)?, self.table_smoothing)
                    .map_err(named)?,
            ),
        })
    }
}
