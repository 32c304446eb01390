//! A terrain described by its kind's name and parameters, as FMU parameters give it.

use super::{Bump, Flat, Incline, Table, TerrainKind, Wavy};

/// The parameters of every terrain kind; `kind` chooses which are used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerrainSpec<'a> {
    /// `flat`, `incline`, `bump`, `wavy` or `table`.
    pub kind: &'a str,
    /// Incline slope [rad].
    pub slope: f64,
    /// Bump crest height [m].
    pub bump_height: f64,
    /// Bump centre [m].
    pub bump_center: f64,
    /// Bump half-width [m].
    pub bump_half_width: f64,
    /// Wavy crest-to-trough height [m].
    pub wave_height: f64,
    /// Wavy wavelength [m].
    pub wavelength: f64,
    /// Table points `"x z; x z; ..."` [m].
    pub table_points: &'a str,
    /// Table smoothing width [m].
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

impl TerrainSpec<'_> {
    /// The terrain; errors name the parameter and the requirement.
    pub fn build(&self) -> Result<TerrainKind, String> {
        let named = |e: crate::ParamError| e.to_string();
        Ok(match self.kind {
            "flat" => TerrainKind::Flat(Flat),
            "incline" => TerrainKind::Incline(Incline::new(self.slope).map_err(named)?),
            "bump" => TerrainKind::Bump(
                Bump::new(self.bump_height, self.bump_center, self.bump_half_width)
                    .map_err(named)?,
            ),
            "wavy" => {
                TerrainKind::Wavy(Wavy::new(self.wave_height, self.wavelength).map_err(named)?)
            }
            "table" => TerrainKind::Table(
                Table::new(&parse_points(self.table_points)?, self.table_smoothing)
                    .map_err(named)?,
            ),
            other => return Err(format!("unknown terrain kind `{other}`")),
        })
    }
}
