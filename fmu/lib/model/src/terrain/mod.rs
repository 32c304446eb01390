//! Terrain profiles z = f(x) and their validation against the wheel (MODEL.md §2, §7).

mod bump;
mod flat;
mod incline;
mod kind;
mod profile;
mod spec;
mod table;
mod wavy;

pub use bump::Bump;
pub use flat::Flat;
pub use incline::{Incline, MAX_SLOPE};
pub use spec::{TerrainSpec, parse_points};
pub use table::Table;
pub use wavy::Wavy;

pub use kind::{Kind, TerrainKind, UnknownKind};
pub use profile::{
    Extent, HollowTooTight, MIN_FEATURE, Profile, Terrain, maximize_over_extent, tightest_hollow,
    validate_terrain,
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thesis_bump_is_valid_for_table_2_1_wheels_and_a_sharp_one_is_not() {
        let r = crate::Params::table_2_1().r;
        validate_terrain(&Bump::thesis(), r).unwrap();
        let sharp = Bump::new(0.184, 2.0, 0.3).unwrap();
        let e = validate_terrain(&sharp, r).unwrap_err();
        assert!(e.radius < r && (e.x - 2.0).abs() < 0.3, "{e}");
        assert!(e.to_string().contains("curvature radius"));
    }

    #[test]
    fn wavy_hollow_radius_is_closed_form() {
        let w = Wavy::new(0.05, 2.0).unwrap();
        let (x, radius) = tightest_hollow(&w).unwrap();
        let k = std::f64::consts::TAU / 2.0;
        approx::assert_relative_eq!(radius, 2.0 / (0.05 * k * k), max_relative = 1e-9);
        assert!(x.abs() < 1e-6 || (x - 2.0).abs() < 1e-6);
    }

    #[test]
    fn planes_have_no_hollow() {
        assert_eq!(tightest_hollow(&Flat), None);
        assert_eq!(tightest_hollow(&Incline::new(0.2).unwrap()), None);
        assert!(Incline::new(2.0).is_err());
    }
}
