//! The in-process reference for the FMU cross-checks (tests/test_fmpy_model_exchange.py):
//! the nonlinear model integrated by the `Stepper` with its own tolerance, no FMI in
//! between, printed as CSV `time,x,x_dot,theta,theta_dot,phi` on an output grid. Stops at
//! a fall (|theta + alpha| = pi/2, located on the dense output) and prints that row last.
//!
//! cargo run --release -p twr-model --example trajectory -- \
//!     PRESET TERRAIN X0 X_DOT0 THETA0 THETA_DOT0 TORQUE STOP STEP RTOL
//! PRESET: table-2-1 | chapter-4; TERRAIN: flat | incline:SLOPE | bump | wavy:HEIGHT:WAVELENGTH.

use twr_model::dopri5::Tolerance;
use twr_model::stepper::{StepEnd, Stepper};
use twr_model::terrain::{Bump, Flat, Incline, Wavy};
use twr_model::{Params, Robot, State, TerrainKind};

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [preset, terrain, rest @ ..] = args.as_slice() else {
        return Err(
            "usage: trajectory PRESET TERRAIN X0 X_DOT0 THETA0 THETA_DOT0 TORQUE STOP STEP RTOL"
                .into(),
        );
    };
    let numbers: Vec<f64> = rest
        .iter()
        .map(|a| a.parse().map_err(|_| format!("{a}: not a number")))
        .collect::<Result<_, _>>()?;
    let [x0, x_dot0, theta0, theta_dot0, torque, stop, step, rtol] = numbers[..] else {
        return Err("expected 8 numbers after PRESET TERRAIN".into());
    };
    let params = match preset.as_str() {
        "table-2-1" => Params::table_2_1(),
        "chapter-4" => Params::chapter_4(),
        other => return Err(format!("unknown preset {other}")),
    };
    let parts: Vec<&str> = terrain.split(':').collect();
    let number = |s: &str| s.parse::<f64>().map_err(|_| format!("{s}: not a number"));
    let terrain = match parts[..] {
        ["flat"] => TerrainKind::Flat(Flat),
        ["incline", slope] => {
            TerrainKind::Incline(Incline::new(number(slope)?).map_err(|e| e.to_string())?)
        }
        ["bump"] => TerrainKind::Bump(Bump::thesis()),
        ["wavy", h, l] => {
            TerrainKind::Wavy(Wavy::new(number(h)?, number(l)?).map_err(|e| e.to_string())?)
        }
        _ => return Err(format!("unknown terrain {terrain}")),
    };
    let robot = Robot::new(params, terrain).map_err(|e| e.to_string())?;
    let start = State {
        x: x0,
        x_dot: x_dot0,
        theta: theta0,
        theta_dot: theta_dot0,
        phi: 0.0,
    };
    let tol = Tolerance {
        rtol,
        atol: rtol * 1e-3,
    };
    let mut stepper = Stepper::new(robot, tol, start).map_err(|e| e.to_string())?;
    println!("time,x,x_dot,theta,theta_dot,phi");
    let print = |t: f64, y: &[f64; 5]| {
        println!(
            "{t:?},{:?},{:?},{:?},{:?},{:?}",
            y[0], y[1], y[2], y[3], y[4]
        );
    };
    print(0.0, stepper.y());
    let n = (stop / step).round() as u64;
    for k in 0..n {
        let t = k as f64 * step;
        match stepper
            .step(torque, t, step, true)
            .map_err(|e| e.to_string())?
        {
            StepEnd::Complete => print((k + 1) as f64 * step, stepper.y()),
            StepEnd::Fell { time } => {
                print(time, stepper.y());
                break;
            }
        }
    }
    Ok(())
}
