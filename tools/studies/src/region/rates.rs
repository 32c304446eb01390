//! Success probabilities of a Monte Carlo study: over its noise seeds (or sampled
//! robots), the share of samples that converged at each point of the other dimensions,
//! with the Wilson score interval (it stays inside [0, 1] and is not degenerate at 0 or n
//! successes, where the normal approximation's is).

use anyhow::{Result, ensure};

use super::criterion::Verdict;
use super::grid::{Dimension, Grid};

/// The success rate at one point of the other dimensions.
#[derive(Clone, Debug, PartialEq)]
pub struct SuccessRate {
    /// The point's index in each other dimension, in the grid's order.
    pub coords: Vec<usize>,
    /// Samples that converged (or entered the certified set).
    pub successes: usize,
    /// Samples.
    pub n: usize,
    /// The interval's lower end.
    pub low: f64,
    /// Its upper end.
    pub high: f64,
}

impl SuccessRate {
    /// successes / n.
    pub fn rate(&self) -> f64 {
        self.successes as f64 / self.n as f64
    }
}

/// The standard normal quantile of a two-sided 95 % interval.
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of `k` successes in `n` trials at the normal quantile `z`.
pub fn wilson(k: usize, n: usize, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The success rate over the grid's seeds dimension (else its robots dimension) at
/// every point of the others, from the verdicts of all points (index order); `z` the
/// interval's normal quantile ([`Z95`]).
pub fn success_rates(grid: &Grid, verdicts: &[Verdict], z: f64) -> Result<Vec<SuccessRate>> {
    let over = grid
        .dims
        .iter()
        .position(|d| matches!(d, Dimension::Seeds(_)))
        .or_else(|| {
            grid.dims
                .iter()
                .position(|d| matches!(d, Dimension::Robots(_)))
        });
    let Some(over) = over else {
        anyhow::bail!("the grid has no seeds or robots dimension to take a rate over");
    };
    ensure!(
        grid.points() == Some(verdicts.len() as u64),
        "{} verdicts for a grid of {:?} points",
        verdicts.len(),
        grid.points()
    );
    let others: Vec<usize> = (0..grid.dims.len()).filter(|&d| d != over).collect();
    let cells: usize = others.iter().map(|&d| grid.dims[d].len()).product();
    let mut counts = vec![(0usize, 0usize); cells];
    for (index, verdict) in verdicts.iter().enumerate() {
        let coords = grid.coords(index as u64);
        let cell = others
            .iter()
            .rev()
            .fold(0, |acc, &d| acc * grid.dims[d].len() + coords[d]);
        counts[cell].1 += 1;
        counts[cell].0 += usize::from(verdict.is_converged());
    }
    Ok(counts
        .into_iter()
        .enumerate()
        .map(|(cell, (successes, n))| {
            let mut rest = cell;
            let coords = others
                .iter()
                .map(|&d| {
                    let len = grid.dims[d].len();
                    let i = rest % len;
                    rest /= len;
                    i
                })
                .collect();
            let (low, high) = wilson(successes, n, z);
            SuccessRate {
                coords,
                successes,
                n,
                low,
                high,
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// Values of the interval tabulated by Wilson's formula (Newcombe 1998, table I:
    /// 81/263 → 0.2553-0.3662; 15/148 → 0.0624-0.1605; 0/20 → 0-0.1611).
    #[test]
    fn wilson_matches_newcombes_table() {
        for (k, n, lo, hi) in [
            (81, 263, 0.2553, 0.3662),
            (15, 148, 0.0624, 0.1605),
            (0, 20, 0.0, 0.1611),
        ] {
            let (l, h) = wilson(k, n, Z95);
            assert!(
                (l - lo).abs() < 5e-5 && (h - hi).abs() < 5e-5,
                "{k}/{n}: {l} {h}"
            );
        }
    }

    proptest! {
        /// The interval holds the observed rate, lies in [0, 1], is symmetric under
        /// k → n − k, and narrows as n grows at the same rate.
        #[test]
        fn wilson_is_a_sound_interval(n in 1usize..2000, f in 0.0f64..=1.0) {
            let k = (f * n as f64).round() as usize;
            let (l, h) = wilson(k, n, Z95);
            let p = k as f64 / n as f64;
            prop_assert!(0.0 <= l && l <= p + 1e-15 && p <= h + 1e-15 && h <= 1.0);
            let (l2, h2) = wilson(n - k, n, Z95);
            prop_assert!((l - (1.0 - h2)).abs() < 1e-12 && (h - (1.0 - l2)).abs() < 1e-12);
            let (l4, h4) = wilson(4 * k, 4 * n, Z95);
            prop_assert!(h4 - l4 <= h - l + 1e-15);
        }
    }

    /// The rates group the samples by the other dimensions' point, whatever the seeds
    /// dimension's place.
    #[test]
    fn rates_are_taken_over_the_seeds_at_each_point() {
        let grid = Grid::parse(&["theta0:0:1:3", "seeds:4:1"]).unwrap();
        // Point (i, s): converged when s < i + 1 (1, 2, 3 of 4).
        let verdicts: Vec<Verdict> = (0..12u64)
            .map(|index| {
                let c = grid.coords(index);
                if c[1] < c[0] + 1 {
                    Verdict::Converged
                } else {
                    Verdict::Fell
                }
            })
            .collect();
        let rates = success_rates(&grid, &verdicts, Z95).unwrap();
        let got: Vec<(Vec<usize>, usize, usize)> = rates
            .iter()
            .map(|r| (r.coords.clone(), r.successes, r.n))
            .collect();
        assert_eq!(got, vec![(vec![0], 1, 4), (vec![1], 2, 4), (vec![2], 3, 4)]);
        let first = Grid::parse(&["seeds:4:1", "theta0:0:1:3"]).unwrap();
        let transposed: Vec<Verdict> = (0..12u64)
            .map(|index| {
                let c = first.coords(index);
                verdicts[c[1] + 3 * c[0]]
            })
            .collect();
        assert_eq!(success_rates(&first, &transposed, Z95).unwrap(), rates);
        assert!(
            success_rates(
                &Grid::parse(&["theta0:0:1:3"]).unwrap(),
                &verdicts[..3],
                Z95
            )
            .is_err()
        );
    }
}
