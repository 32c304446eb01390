//! The region maps of the thesis' figure set, and how a set of them was swept.

use crate::region::Kind;

/// One region map of the figure set.
#[derive(Clone, Copy, Debug)]
pub struct RegionFigure {
    /// File stem and key, e.g. `fig-3-5a`.
    pub id: &'static str,
    /// The thesis figure it stands for.
    pub figure: &'static str,
    /// What is mapped (our reading of the figure).
    pub title: &'static str,
    /// The run of `thesis-regions.toml`.
    pub run: &'static str,
    /// x axis `VAR:MIN:MAX` (the grid size is appended).
    pub x: &'static str,
    /// y axis `VAR:MIN:MAX`.
    pub y: &'static str,
}

/// The region maps. Axis pairs are our reading of the thesis' state-pair maps: the
/// remaining states start at zero (the pitch rate, the speed) or at the run's value.
pub const REGION_FIGURES: [RegionFigure; 12] = [
    RegionFigure {
        id: "fig-3-5a",
        figure: "Fig. 3-5",
        title: "baseline LQR, Table 2-1, flat: initial pitch × pitch rate",
        run: "flat-baseline-table-2-1",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5b",
        figure: "Fig. 3-5",
        title: "LFBC, Table 2-1, flat: initial pitch × pitch rate, guaranteed set outlined",
        run: "flat-lfbc-table-2-1",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5c",
        figure: "Fig. 3-5",
        title: "baseline LQR, Table 2-1 with its motors (|T| ≤ 1.911 N m), flat",
        run: "flat-baseline-table-2-1-motors",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-3-5d",
        figure: "Fig. 3-5",
        title: "LFBC, Table 2-1 with its motors (|T| ≤ 1.911 N m), flat",
        run: "flat-lfbc-table-2-1-motors",
        x: "theta0_deg:-90:90",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-4",
        figure: "Fig. 5-4",
        title: "baseline LQR, chapter-4 body, 10° incline: initial pitch × pitch rate",
        run: "incline-baseline-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-5",
        figure: "Fig. 5-5",
        title: "baseline LQR, chapter-4 body, 10° incline: initial pitch × speed",
        run: "incline-baseline-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "x_dot0:-3:3",
    },
    RegionFigure {
        id: "fig-5-6",
        figure: "Fig. 5-6",
        title: "baseline LQR, chapter-4 body, 10° incline: initial speed × pitch rate",
        run: "incline-baseline-chapter-4-10deg",
        x: "x_dot0:-3:3",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-5-7",
        figure: "Fig. 5-7",
        title: "baseline LQR (designed on each slope), chapter-4 body: slope × initial pitch",
        run: "incline-baseline-chapter-4-10deg",
        x: "slope_deg:-30:30",
        y: "theta0_deg:-90:90",
    },
    RegionFigure {
        id: "fig-5-10",
        figure: "Fig. 5-10",
        title: "gain-scheduled LQR, chapter-4 body: slope × initial pitch",
        run: "incline-gs-chapter-4-10deg",
        x: "slope_deg:-30:30",
        y: "theta0_deg:-90:90",
    },
    RegionFigure {
        id: "fig-5-14",
        figure: "Fig. 5-14",
        title: "LFBC, chapter-4 body, 10° incline: initial pitch × pitch rate, guaranteed set outlined",
        run: "incline-lfbc-chapter-4-10deg",
        x: "theta0_deg:-100:80",
        y: "theta_dot0:-5:5",
    },
    RegionFigure {
        id: "fig-6-bump-gs",
        figure: "Ch. 6",
        title: "gain-scheduled LQR, chapter-4 body, at rest anywhere on the bump: initial position × pitch",
        run: "bump-gs-chapter-4",
        x: "x0:0:4",
        y: "theta0_deg:-60:60",
    },
    RegionFigure {
        id: "fig-6-bump-lfbc",
        figure: "Ch. 6",
        title: "LFBC, chapter-4 body, at rest anywhere on the bump: initial position × pitch",
        run: "bump-lfbc-chapter-4",
        x: "x0:0:4",
        y: "theta0_deg:-60:60",
    },
];

/// How a set of region maps was swept: every region claim is read at two resolutions,
/// two horizons and each criterion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// Points per axis.
    pub grid: usize,
    /// Horizon \[s\].
    pub horizon: f64,
    /// Hold \[s\] (0: at the end of the horizon).
    pub hold: f64,
    /// Criterion.
    pub kind: Kind,
    /// Whether entering the certified set counts (convergence, Definition 2's reading;
    /// the set is the sampled estimate); off when the verdict is judged at the end of the horizon (the thesis'
    /// "stabilized within 5 s": the tolerance box at that instant is the test).
    pub certified_stop: bool,
}

impl Variant {
    /// e.g. "full, 61×61, 10 s held 1 s or certified".
    pub fn label(&self) -> String {
        let when = if self.hold > 0.0 {
            format!("{} s held {} s", self.horizon, self.hold)
        } else {
            format!("at {} s", self.horizon)
        };
        let when = if self.certified_stop {
            format!("{when} or certified")
        } else {
            format!("{when}, box only")
        };
        format!("{}, {g}×{g}, {when}", self.kind.as_str(), g = self.grid)
    }

    /// Its folder under `regions/variants/`.
    pub fn slug(&self) -> String {
        format!(
            "{}-{}-h{}-hold{}{}",
            self.kind.as_str(),
            self.grid,
            self.horizon,
            self.hold,
            if self.certified_stop {
                "-certified"
            } else {
                ""
            }
        )
    }
}
