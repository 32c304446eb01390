//! A study's grid: any number of dimensions (swept variables, or random robots), its
//! points numbered by one flat index over their Cartesian product, the first dimension
//! fastest (so a 2-D grid `[x, y]` numbers its points as `twr region` does: `ix + nx·iy`).
//!
//! Every point is a pure function of its index (the robot of a sample is drawn from the
//! seed and the sample number alone), so any range of indices can be computed anywhere,
//! again after a lost worker, and the pieces join bit for bit.

use std::fmt;
use std::str::FromStr;

use anyhow::{Result, anyhow, bail, ensure};

use super::axis::{Axis, Var};

/// The robot parameters a [`RobotSamples`] dimension perturbs (plant start values).
pub const SAMPLED_PARAMETERS: [&str; 3] = ["M", "I_p", "l"];

/// Random robots: body mass `M`, pitch inertia `I_p` and centre-of-mass height `l` of the
/// run's plant each scaled by an independent factor uniform in `[1 − spread, 1 + spread]`.
/// Only the plant changes: the controller keeps the nominal robot it was designed for.
///
/// Written `robots:N:SPREAD:SEED`, e.g. `robots:1000:0.2:1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotSamples {
    /// Number of samples.
    pub n: usize,
    /// Relative half-width of each factor's interval (0.2 = ±20 %), in [0, 1).
    pub spread: f64,
    /// Seed of the draws.
    pub seed: u64,
}

/// SplitMix64 (Steele, Lea, Flood 2014): a full-period 64-bit mix, so every
/// (seed, sample, parameter) triple gets its own well-spread number without a generator
/// state to carry between points.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl RobotSamples {
    /// The factors of sample `i` for [`SAMPLED_PARAMETERS`].
    pub fn factors(&self, i: usize) -> [f64; 3] {
        std::array::from_fn(|j| {
            let bits = splitmix64(splitmix64(self.seed ^ splitmix64(i as u64)) ^ j as u64);
            // 53 random bits → [0, 1), exactly representable.
            let u = (bits >> 11) as f64 / (1u64 << 53) as f64;
            1.0 + self.spread * (2.0 * u - 1.0)
        })
    }
}

impl fmt::Display for RobotSamples {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "robots:{}:{}:{}", self.n, self.spread, self.seed)
    }
}

/// Noise seeds: the IMU's `seed` of a run with the robot's hardware, one per sample,
/// drawn from `seed` and the sample number (a Monte Carlo dimension: the success rate
/// over it, with its confidence interval, is [`super::rates::success_rates`]).
///
/// Written `seeds:N:SEED`, e.g. `seeds:100:1`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseSeeds {
    /// Number of samples.
    pub n: usize,
    /// Seed of the draws.
    pub seed: u64,
}

impl NoiseSeeds {
    /// The IMU seed of sample `i`: an FMI Integer (the FMU takes it as 32 bits).
    pub fn seed_of(&self, i: usize) -> i32 {
        splitmix64(self.seed ^ splitmix64(i as u64 ^ 0x5eed)) as u32 as i32
    }
}

impl fmt::Display for NoiseSeeds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "seeds:{}:{}", self.n, self.seed)
    }
}

/// One dimension of a grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dimension {
    /// A swept variable (`VAR:MIN:MAX:N`).
    Range(Axis),
    /// Random robots (`robots:N:SPREAD:SEED`).
    Robots(RobotSamples),
    /// Noise seeds of the hardware (`seeds:N:SEED`).
    Seeds(NoiseSeeds),
}

impl Dimension {
    /// Number of points.
    pub fn len(&self) -> usize {
        match self {
            Dimension::Range(a) => a.n,
            Dimension::Robots(s) => s.n,
            Dimension::Seeds(s) => s.n,
        }
    }

    /// Never: a dimension has at least one point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The name of the dimension (an axis' CSV column, or `robot`).
    pub fn name(&self) -> String {
        match self {
            Dimension::Range(a) => a.column(),
            Dimension::Robots(_) => "robot".to_owned(),
            Dimension::Seeds(_) => "seed".to_owned(),
        }
    }
}

impl FromStr for Dimension {
    type Err = anyhow::Error;

    fn from_str(s: &str) -> Result<Self> {
        if let Some(rest) = s.strip_prefix("seeds:") {
            let parts: Vec<&str> = rest.split(':').collect();
            let [n, seed] = parts[..] else {
                bail!("dimension \"{s}\": expected seeds:N:SEED, e.g. seeds:100:1");
            };
            let n: usize = n
                .trim()
                .parse()
                .ok()
                .filter(|&n| n >= 1)
                .ok_or_else(|| anyhow!("dimension \"{s}\": N = \"{n}\" is not a count >= 1"))?;
            let seed: u64 = seed
                .trim()
                .parse()
                .map_err(|_| anyhow!("dimension \"{s}\": SEED = \"{seed}\" is not a count"))?;
            return Ok(Dimension::Seeds(NoiseSeeds { n, seed }));
        }
        let Some(rest) = s.strip_prefix("robots:") else {
            return Ok(Dimension::Range(s.parse()?));
        };
        let parts: Vec<&str> = rest.split(':').collect();
        let [n, spread, seed] = parts[..] else {
            bail!("dimension \"{s}\": expected robots:N:SPREAD:SEED, e.g. robots:1000:0.2:1");
        };
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| anyhow!("dimension \"{s}\": N = \"{n}\" is not a count"))?;
        ensure!(n >= 1, "dimension \"{s}\": N must be ≥ 1");
        let spread: f64 = spread
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| (0.0..1.0).contains(v))
            .ok_or_else(|| {
                anyhow!("dimension \"{s}\": SPREAD = \"{spread}\" is not a number in [0, 1)")
            })?;
        let seed: u64 = seed
            .trim()
            .parse()
            .map_err(|_| anyhow!("dimension \"{s}\": SEED = \"{seed}\" is not a count"))?;
        Ok(Dimension::Robots(RobotSamples { n, spread, seed }))
    }
}

impl fmt::Display for Dimension {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Dimension::Range(a) => a.fmt(f),
            Dimension::Robots(s) => s.fmt(f),
            Dimension::Seeds(s) => s.fmt(f),
        }
    }
}

/// The grid: its dimensions, first fastest.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The dimensions.
    pub dims: Vec<Dimension>,
}

/// The values of one point.
#[derive(Clone, Debug, PartialEq)]
pub struct PointValues {
    /// Each swept variable with its SI value.
    pub vars: Vec<(Var, f64)>,
    /// The robot's factors for [`SAMPLED_PARAMETERS`], if robots are sampled.
    pub robot: Option<[f64; 3]>,
    /// The IMU's seed, if seeds are sampled.
    pub noise_seed: Option<i32>,
}

impl Grid {
    /// A grid over `dims`: at least one, no variable twice, at most one robots dimension.
    pub fn new(dims: Vec<Dimension>) -> Result<Self> {
        ensure!(!dims.is_empty(), "a grid needs at least one dimension");
        for (i, a) in dims.iter().enumerate() {
            for b in &dims[..i] {
                let same = match (a, b) {
                    (Dimension::Range(a), Dimension::Range(b)) => a.var == b.var,
                    (Dimension::Robots(_), Dimension::Robots(_))
                    | (Dimension::Seeds(_), Dimension::Seeds(_)) => true,
                    _ => false,
                };
                ensure!(
                    !same,
                    "the dimensions {b} and {a} sweep the same {}: choose different ones",
                    match a {
                        Dimension::Range(a) => a.var.name(),
                        Dimension::Robots(_) => "robots",
                        Dimension::Seeds(_) => "seeds",
                    }
                );
            }
        }
        Ok(Grid { dims })
    }

    /// Parses each dimension's text.
    pub fn parse(texts: &[impl AsRef<str>]) -> Result<Self> {
        Self::new(
            texts
                .iter()
                .map(|t| t.as_ref().parse())
                .collect::<Result<_>>()?,
        )
    }

    /// The number of points, if it fits in a u64.
    pub fn points(&self) -> Option<u64> {
        self.dims
            .iter()
            .try_fold(1u64, |n, d| n.checked_mul(d.len() as u64))
    }

    /// The per-dimension indices of point `index` (first dimension fastest).
    pub fn coords(&self, mut index: u64) -> Vec<usize> {
        self.dims
            .iter()
            .map(|d| {
                let n = d.len() as u64;
                let i = index % n;
                index /= n;
                i as usize
            })
            .collect()
    }

    /// The values of point `index`.
    pub fn values(&self, index: u64) -> PointValues {
        let mut values = PointValues {
            vars: Vec::new(),
            robot: None,
            noise_seed: None,
        };
        for (d, i) in self.dims.iter().zip(self.coords(index)) {
            match d {
                Dimension::Range(a) => values.vars.push((a.var, a.si(i))),
                Dimension::Robots(s) => values.robot = Some(s.factors(i)),
                Dimension::Seeds(s) => values.noise_seed = Some(s.seed_of(i)),
            }
        }
        values
    }

    /// Noise seeds are sampled.
    pub fn samples_seeds(&self) -> bool {
        self.dims.iter().any(|d| matches!(d, Dimension::Seeds(_)))
    }

    /// The range axes sweeping `var`, with its position.
    pub fn axis_of(&self, var: Var) -> Option<(usize, &Axis)> {
        self.dims.iter().enumerate().find_map(|(i, d)| match d {
            Dimension::Range(a) if a.var == var => Some((i, a)),
            _ => None,
        })
    }

    /// Robots are sampled.
    pub fn samples_robots(&self) -> bool {
        self.dims.iter().any(|d| matches!(d, Dimension::Robots(_)))
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn grid(texts: &[&str]) -> Grid {
        Grid::parse(texts).unwrap()
    }

    #[test]
    fn two_axes_number_their_points_as_the_region_map() {
        let g = grid(&["theta0_deg:-10:10:5", "theta_dot0:-1:1:3"]);
        assert_eq!(g.points(), Some(15));
        for iy in 0..3 {
            for ix in 0..5 {
                assert_eq!(g.coords((ix + 5 * iy) as u64), vec![ix, iy]);
            }
        }
    }

    #[test]
    fn refuses_a_variable_twice_and_two_robot_dimensions() {
        let e = Grid::parse(&["theta0:0:1:2", "x_dot0:0:1:2", "theta0_deg:0:1:2"]).unwrap_err();
        assert!(e.to_string().contains("same theta0"), "{e}");
        let e = Grid::parse(&["robots:3:0.2:1", "robots:4:0.1:2"]).unwrap_err();
        assert!(e.to_string().contains("same robots"), "{e}");
        assert!(Grid::parse(&[] as &[&str]).is_err());
        for bad in [
            "robots:0:0.2:1",
            "robots:3:1.5:1",
            "robots:3:0.2",
            "robots:3:-0.1:1",
        ] {
            assert!(bad.parse::<Dimension>().is_err(), "{bad}");
        }
    }

    #[test]
    fn a_huge_grid_has_no_point_count() {
        let g = grid(&[
            "theta0:0:1:4294967295",
            "x_dot0:0:1:4294967295",
            "slope:0:0.1:4294967295",
        ]);
        assert_eq!(g.points(), None);
    }

    proptest! {
        /// The flat index and the coordinates are one-to-one over the whole grid.
        #[test]
        fn coords_invert_the_flat_index(n in proptest::collection::vec(1usize..6, 1..5)) {
            let vars = ["theta0", "theta_dot0", "x_dot0", "x0"];
            let texts: Vec<String> =
                n.iter().zip(vars).map(|(n, v)| format!("{v}:0:1:{n}")).collect();
            let g = Grid::parse(&texts).unwrap();
            let total = g.points().unwrap();
            for index in 0..total {
                let c = g.coords(index);
                let mut back = 0u64;
                for (i, d) in c.iter().zip(&g.dims).rev() {
                    prop_assert!(*i < d.len());
                    back = back * d.len() as u64 + *i as u64;
                }
                prop_assert_eq!(back, index);
            }
        }

        /// A sample's factors depend on the seed and its number only, lie in
        /// [1 − spread, 1 + spread], and differ between samples and parameters.
        #[test]
        fn robot_factors_are_a_function_of_seed_and_sample(
            seed in any::<u64>(), i in 0usize..1_000_000, spread in 0.0f64..0.99,
        ) {
            let s = RobotSamples { n: 1_000_001, spread, seed };
            let f = s.factors(i);
            prop_assert_eq!(f, RobotSamples { n: 7, ..s }.factors(i));
            for v in f {
                prop_assert!((1.0 - spread..=1.0 + spread).contains(&v));
            }
            if spread > 0.0 {
                prop_assert_ne!(f, s.factors(i + 1));
                prop_assert!(f[0] != f[1] || f[1] != f[2]);
            }
        }
    }

    /// Seeds: parsed and refused as robots are, one per sample, distinct, a function of
    /// the seed and the sample alone.
    #[test]
    fn noise_seeds_are_distinct_per_sample() {
        let d: Dimension = "seeds:1000:7".parse().unwrap();
        let Dimension::Seeds(s) = d else {
            panic!("{d:?}")
        };
        assert_eq!(d.to_string(), "seeds:1000:7");
        let mut seen: Vec<i32> = (0..s.n).map(|i| s.seed_of(i)).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 1000, "two samples share a seed");
        assert_ne!(s.seed_of(3), NoiseSeeds { seed: 8, ..s }.seed_of(3));
        let g = grid(&["theta0:0:1:2", "seeds:3:7"]);
        assert_eq!(g.values(1 + 2 * 2).noise_seed, Some(s.seed_of(2)));
        for bad in ["seeds:0:1", "seeds:3", "seeds:3:x", "seeds:-1:2"] {
            assert!(bad.parse::<Dimension>().is_err(), "{bad}");
        }
        assert!(Grid::parse(&["seeds:3:1", "seeds:4:2"]).is_err());
    }

    /// The draws are uniform: over 20 000 samples each factor's mean is within 1 % of the
    /// spread of 1 and its variance within 5 % of spread²/3.
    #[test]
    fn robot_factors_are_uniform() {
        let s = RobotSamples {
            n: 20_000,
            spread: 0.2,
            seed: 7,
        };
        for j in 0..3 {
            let v: Vec<f64> = (0..s.n).map(|i| s.factors(i)[j]).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
            assert!((mean - 1.0).abs() < 0.01 * 0.2, "mean {mean}");
            let expected = 0.2f64.powi(2) / 3.0;
            assert!(
                (var / expected - 1.0).abs() < 0.05,
                "var {var} vs {expected}"
            );
        }
    }
}
