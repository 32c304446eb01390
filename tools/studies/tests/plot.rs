//! Figures of runs: PNG and SVG are written, decode, have the promised size and carry the
//! title and run labels; bad input is an error.

use std::path::Path;

use twr_studies::plot::{PANEL_HEIGHT, Panel, RunSeries, WIDTH, plot_runs};

/// `n` samples of a damped sine `a e^{-t/tau} sin(w t)` on [0, t_end] and its derivative.
fn damped(n: usize, t_end: f64, a: f64, tau: f64, w: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let t: Vec<f64> = (0..n).map(|i| t_end * i as f64 / (n - 1) as f64).collect();
    let x = t
        .iter()
        .map(|&t| a * (-t / tau).exp() * (w * t).sin())
        .collect();
    let dx = t
        .iter()
        .map(|&t| a * (-t / tau).exp() * (w * (w * t).cos() - (w * t).sin() / tau))
        .collect();
    (t, x, dx)
}

const PANELS: [Panel<'static>; 3] = [
    Panel {
        signal: "theta",
        label: "pitch θ [rad]",
        scale: 1.0,
    },
    Panel {
        signal: "dtheta",
        label: "pitch rate dθ/dt [rad/s]",
        scale: 1.0,
    },
    Panel {
        signal: "tau",
        label: "wheel torque τ [N·m]",
        scale: 1.0,
    },
];

fn png_size(path: &Path) -> (u32, u32) {
    let img = image::open(path).expect("PNG decodes");
    (img.width(), img.height())
}

#[test]
fn two_runs_in_three_panels() {
    let dir = tempfile::tempdir().unwrap();
    let (t1, x1, dx1) = damped(2001, 10.0, 0.2, 2.0, 3.0);
    let (t2, x2, dx2) = damped(1001, 10.0, 0.15, 1.2, 4.0);
    let tau1: Vec<f64> = x1.iter().zip(&dx1).map(|(x, dx)| -8.0 * x - dx).collect();
    let mut tau2: Vec<f64> = x2
        .iter()
        .zip(&dx2)
        .map(|(x, dx)| -12.0 * x - 1.5 * dx)
        .collect();
    // A gap in the second run: NaN samples are skipped, not drawn to zero.
    tau2[300..320].fill(f64::NAN);

    let runs = [
        RunSeries {
            label: "baseline LQR",
            time: &t1,
            signals: vec![("theta", &x1), ("dtheta", &dx1), ("tau", &tau1)],
        },
        RunSeries {
            label: "gain-scheduled",
            time: &t2,
            signals: vec![("theta", &x2), ("dtheta", &dx2), ("tau", &tau2)],
        },
    ];
    let stem = dir.path().join("figures/step response");
    let (png, svg) = plot_runs(&stem, "Step response on flat ground", &PANELS, &runs).unwrap();

    assert_eq!(png, dir.path().join("figures/step response.png"));
    assert_eq!(svg, dir.path().join("figures/step response.svg"));
    assert!(png.is_file() && svg.is_file());
    let (w, h) = png_size(&png);
    assert_eq!(w, WIDTH);
    let panels_height = 3 * PANEL_HEIGHT;
    assert!(
        (panels_height..=panels_height + 200).contains(&h),
        "height {h}"
    );

    let text = std::fs::read_to_string(&svg).unwrap();
    for needle in [
        "Step response on flat ground",
        "baseline LQR",
        "gain-scheduled",
        "pitch θ [rad]",
        "wheel torque τ [N·m]",
        "time t [s]",
    ] {
        assert!(text.contains(needle), "SVG lacks {needle:?}");
    }
    if let Ok(keep) = std::env::var("TWR_PLOT_KEEP") {
        std::fs::copy(&png, Path::new(&keep).with_extension("png")).unwrap();
        std::fs::copy(&svg, Path::new(&keep).with_extension("svg")).unwrap();
    }
}

#[test]
fn long_constant_and_missing_signals() {
    let dir = tempfile::tempdir().unwrap();
    // 10^6 samples with one spike: drawn reduced, the spike must survive.
    let (t, mut x, dx) = damped(1_000_000, 100.0, 0.1, 30.0, 0.5);
    x[654_321] = 1.0;
    let zero = vec![0.0; t.len()];
    let short_t = [0.0, 50.0];
    let short_x = [0.05, 0.05];
    let runs = [
        RunSeries {
            label: "long",
            time: &t,
            signals: vec![("theta", &x), ("dtheta", &dx), ("tau", &zero)],
        },
        // Lacks "dtheta": skipped in that panel.
        RunSeries {
            label: "two samples",
            time: &short_t,
            signals: vec![("theta", &short_x), ("tau", &short_x)],
        },
    ];
    let (png, svg) = plot_runs(&dir.path().join("long"), "Long run", &PANELS, &runs).unwrap();
    assert_eq!(png_size(&png).0, WIDTH);
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains("two samples")
    );
    // Constant signals (all zero; all 0.05) still get a y-range.
    let flat = [
        RunSeries {
            signals: vec![("tau", &zero)],
            ..runs[0].clone()
        },
        runs[1].clone(),
    ];
    plot_runs(&dir.path().join("flat"), "Flat", &PANELS[2..], &flat).unwrap();
    // A signal no run recorded is an error, not an empty panel.
    let psi = [Panel {
        signal: "psi",
        label: "yaw ψ [rad]",
        scale: 1.0,
    }];
    let err = plot_runs(&dir.path().join("bad"), "Bad", &psi, &runs).unwrap_err();
    assert!(err.to_string().contains("psi"), "{err}");
    if let Ok(keep) = std::env::var("TWR_PLOT_KEEP") {
        std::fs::copy(&png, format!("{keep}-long.png")).unwrap();
    }
}

#[test]
fn empty_input_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("empty");
    assert!(plot_runs(&stem, "No runs", &PANELS, &[]).is_err());
    let empty = RunSeries {
        label: "empty",
        time: &[],
        signals: vec![("theta", &[])],
    };
    let err = plot_runs(&stem, "Empty run", &PANELS[..1], &[empty]).unwrap_err();
    assert!(err.to_string().contains("no samples"), "{err}");
    let t = [0.0, 1.0];
    let short = RunSeries {
        label: "mismatched",
        time: &t,
        signals: vec![("theta", &[1.0])],
    };
    assert!(plot_runs(&stem, "Mismatch", &PANELS[..1], &[short]).is_err());
    assert!(!stem.with_extension("png").exists());
}
