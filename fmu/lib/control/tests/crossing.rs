//! Certified bump crossings (sampled): the nominal start crosses for both laws that read
//! the contact angle; a torque limit below what the bump needs is caught on the bump;
//! the certified cells are exactly those whose corner margins beat the Lipschitz slack.

use twr_control::{
    AlphaSource, Certificate, Crossing, CrossingRun, CrossingSet, GainScheduled,
    GainScheduledParams, Lfbc, LfbcParams, LoopController, SampledLoop, Sampling,
};
use twr_model::Params;
use twr_model::dopri5::Tolerance;
use twr_model::terrain::Bump;

const TOL: Tolerance = Tolerance {
    rtol: 1e-8,
    atol: 1e-11,
};

fn crossing(t_max: f64) -> Crossing {
    Crossing {
        params: Params::CHAPTER_4,
        bump: Bump::THESIS,
        run_up: 1.0,
        v_ref: 0.5,
        mu: 0.8,
        t_max,
        h: 1e-3,
        tol: TOL,
        horizon: 20.0,
    }
}

fn basin<C: LoopController>(c: &C) -> Certificate {
    SampledLoop::new(Params::CHAPTER_4, 0.0, c.clone(), 0.8, 1e4, 0.5, 1e-3, TOL)
        .unwrap()
        .certify(Sampling::for_dim(C::LOOP_STATE + 3))
        .unwrap()
}

fn gain_schedule() -> GainScheduled {
    GainScheduled::new(&GainScheduledParams {
        robot: Params::CHAPTER_4,
        alpha_source: AlphaSource::Input,
        ..GainScheduledParams::DEFAULT
    })
    .unwrap()
}

#[test]
fn the_nominal_start_crosses_and_ends_in_the_basin() {
    let gs = gain_schedule();
    let lfbc = Lfbc::new(&LfbcParams {
        robot: Params::CHAPTER_4,
        ..LfbcParams::DEFAULT
    })
    .unwrap();
    for r in [
        crossing(1e4).run(&gs, &basin(&gs), 0.0, 0.5),
        crossing(1e4).run(&lfbc, &basin(&lfbc), 0.0, 0.5),
    ] {
        assert_eq!(r.outcome, "crossed", "{r:?}");
        assert!(r.margin < 0.0 && r.x > 3.0, "{r:?}");
    }
}

#[test]
fn a_torque_limit_the_bump_needs_more_than_is_caught_on_it() {
    // Holding the chapter-4 body on the bump's steepest slope (21.8°) takes more than
    // 5 N m; the flat run-up takes far less.
    let gs = gain_schedule();
    let r = crossing(5.0).run(&gs, &basin(&gs), 0.0, 0.5);
    assert_eq!(r.outcome, "|T| < T_max", "{r:?}");
    assert!(r.margin >= 0.0 && (1.0..=3.0).contains(&r.x), "{r:?}");
}

#[test]
fn a_cell_is_certified_when_its_corners_beat_the_slack() {
    // g = 0.1 θ0 − 0.5 on a 5 × 2 grid (θ0 = 0..4, ẋ0 = 0, 1): L_θ = 0.2 doubled, the
    // slack of a unit cell 0.1, so cells whose largest corner g is below −0.1 pass.
    let run = |g: f64| CrossingRun {
        margin: g,
        outcome: if g < 0.0 { "crossed" } else { "horizon" },
        time: 0.0,
        x: 4.0,
    };
    let theta: Vec<f64> = (0..5).map(f64::from).collect();
    let x_dot = [0.0, 1.0];
    let runs: Vec<CrossingRun> = (0..10).map(|k| run(0.1 * (k % 5) as f64 - 0.5)).collect();
    let set = CrossingSet::from_runs(&theta, &x_dot, &runs);
    let row: Vec<bool> = set.certified.iter().map(|c| c[0]).collect();
    // Corner maxima −0.4, −0.3, −0.2, −0.1: the last is not below the slack.
    assert_eq!(row, [true, true, true, false]);
    assert_eq!(set.theta_extent(1.5, 0.5), Some((0.0, 3.0)));
    assert_eq!(set.crossed(), (10, 10));
    assert!((set.lipschitz.0 - 0.2).abs() < 1e-12);
}
