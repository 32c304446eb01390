//! Terrain derivatives against finite differences, and the bump facts of MODEL.md §7.

mod strategies;

use proptest::prelude::*;
use strategies::{central_difference, check_property, terrain};
use twr_model::NanMax;
use twr_model::terrain::{Bump, Profile, maximize_over_extent, tightest_hollow, validate_terrain};
use twr_model::{Params, Terrain, TerrainKind};

/// A finite-difference step a thousand times finer than the terrain's features.
fn step_for(t: &TerrainKind) -> f64 {
    t.curved_extent()
        .map_or(1e-3, |e| e.resolution.max(1e-4) * 0.05)
}

/// The largest |d^k f| of the terrain over its curved extent (1 for planes).
fn peak(t: &TerrainKind, k: usize) -> f64 {
    let get = move |p: &Profile| [p.f, p.df, p.d2f, p.d3f, p.d4f][k].abs();
    maximize_over_extent(t, get).map_or(1.0, |(_, v)| v.max(1e-12))
}

/// f', f'', f''', f'''' are the derivatives of f, f', f'', f''' (to 1e-6 of each one's peak).
#[test]
fn derivatives_match_finite_differences() {
    check_property(
        "terrain derivatives vs finite differences (of peak)",
        512,
        (terrain(), 0.0f64..1.0),
        1e-6,
        |(t, at)| {
            let x = t
                .curved_extent()
                .map_or(10.0 * (at - 0.5), |e| e.start + at * (e.end - e.start));
            let h = step_for(&t);
            let p = t.profile(x);
            let checks = [
                (p.df, central_difference(|x| t.profile(x).f, x, h), 1),
                (p.d2f, central_difference(|x| t.profile(x).df, x, h), 2),
                (p.d3f, central_difference(|x| t.profile(x).d2f, x, h), 3),
                (p.d4f, central_difference(|x| t.profile(x).d3f, x, h), 4),
            ];
            Ok(checks
                .iter()
                .map(|&(analytic, numeric, k)| (analytic - numeric).abs() / peak(&t, k))
                .nan_max())
        },
    );
}

proptest! {
    /// The validation finds the true tightest hollow: no sampled point is tighter.
    #[test]
    fn validation_finds_the_tightest_hollow(t in terrain(), at in prop::collection::vec(0.0f64..1.0, 50)) {
        if let (Some(e), Some((_, radius))) = (t.curved_extent(), tightest_hollow(&t)) {
            for a in at {
                let kappa = t.profile(e.start + a * (e.end - e.start)).curvature();
                prop_assert!(kappa <= 1.0 / radius * (1.0 + 1e-9));
            }
            prop_assert_eq!(validate_terrain(&t, radius * 0.999).is_ok(), true);
            let err = validate_terrain(&t, radius * 1.001).unwrap_err();
            prop_assert!((err.radius - radius).abs() < 1e-12);
        }
    }
}

/// MODEL.md §7: the 0.184 m bump at c = 2 m, h = 1 m.
#[test]
fn thesis_bump_facts() {
    let bump = Bump::thesis();
    assert!((bump.profile(2.0).f - 0.184).abs() < 1e-15);
    for x in [0.5, 1.0, 3.0, 3.5] {
        assert_eq!(bump.profile(x), Profile::default());
    }
    // Smooth at the ends: every derivative tends to zero.
    let near = bump.profile(1.0 + 0.01);
    assert!(near.f.abs() < 1e-8 && near.df.abs() < 1e-5 && near.d3f.abs() < 1e-1);

    let (x_up, up) = maximize_over_extent(&bump, |p| p.df).unwrap();
    let (x_down, down) = maximize_over_extent(&bump, |p| -p.df).unwrap();
    assert!(
        (up.atan().to_degrees() - 21.77).abs() < 0.005,
        "{}",
        up.atan().to_degrees()
    );
    assert!((down.atan().to_degrees() - 21.77).abs() < 0.005);
    assert!(
        (x_up - 1.240).abs() < 5e-4 && (x_down - 2.760).abs() < 5e-4,
        "{x_up} {x_down}"
    );

    let (_, hollow) = tightest_hollow(&bump).unwrap();
    assert!((hollow - 0.2659).abs() < 5e-5, "{hollow}");
    assert!(hollow > Params::table_2_1().r);
    let (_, crest_curvature) = maximize_over_extent(&bump, |p| -p.curvature()).unwrap();
    assert!(
        (1.0 / crest_curvature - 1.496).abs() < 5e-4,
        "{}",
        1.0 / crest_curvature
    );
}

/// A tight hollow anywhere on a long table is found: every knot's neighbourhood is
/// sampled at its own resolution (a sampling cap over the whole table used to step over
/// it, and the run failed later as "step size underflow").
#[test]
fn the_hollow_check_sees_one_tight_knot_on_a_long_table() {
    use twr_model::terrain::Table;
    let r = Params::table_2_1().r;
    // 50001 points, 1 m apart, gently rolling, smoothed over 2 mm: a sampling cap of
    // 4e6 points over the whole table would sample every 12.5 mm, six widths apart.
    let w = 0.002;
    let mut points: Vec<(f64, f64)> = (0..=50_000)
        .map(|i| (i as f64, 0.01 * (i as f64 * 0.3).sin()))
        .collect();
    validate_terrain(&Table::new(&points, w).unwrap(), r).unwrap();
    // One V-shaped dip of 5 cm at x = 13 579 m: slope change 0.1, hollow radius about
    // w sqrt(2 pi) / 0.1 = 5 cm, tighter than the wheel.
    let k = 13_579;
    points[k].1 -= 0.05;
    let dipped = Table::new(&points, w).unwrap();
    let err = validate_terrain(&dipped, r).unwrap_err();
    assert!((err.x - k as f64).abs() < 2.0 * w, "{err}");
    assert!(err.radius < r);
    assert!(err.to_string().contains("x = 13579"), "{err}");
}

/// Features the validation and f''' cannot resolve are refused by name.
#[test]
fn degenerate_terrain_shapes_are_refused() {
    use twr_model::terrain::{MIN_FEATURE, Table, Wavy};
    for hw in [1e-150, 0.0, MIN_FEATURE / 2.0] {
        let e = Bump::new(0.1, 2.0, hw).unwrap_err();
        assert_eq!(e.name, "bump_half_width");
    }
    // Far from the origin the feature must also be wider than 1e-9 of its distance.
    assert!(Bump::new(0.1, 1e9, 0.5).is_err());
    assert!(Bump::new(1e-6, 2.0, MIN_FEATURE).is_ok());
    assert_eq!(Wavy::new(0.01, 1e-9).unwrap_err().name, "wavelength");
    let e = Table::new(&[(0.0, 0.0), (1.0, 0.0)], 1e-12).unwrap_err();
    assert_eq!(e.name, "table_smoothing");
    let many: Vec<(f64, f64)> = (0..100_001).map(|i| (i as f64, 0.0)).collect();
    assert_eq!(Table::new(&many, 0.1).unwrap_err().name, "table_points");
    assert!(e.to_string().contains("= 1e-12 is invalid"), "{e}");
}
