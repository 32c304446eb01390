//! The sample instants of a sampled part (IMU, encoder): t_k = t0 + k T_s, due at a
//! communication time t when t >= t_k - 1e-9 T_s, or at every communication point when
//! T_s = 0.

/// Relative tolerance on the sample grid: communication times are sums of steps and
/// miss t_k by rounding.
pub(crate) const GRID_TOLERANCE: f64 = 1e-9;

/// The sample grid of one part.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Clock {
    t0: f64,
    period: f64,
}

impl Clock {
    /// The grid t0 + k `period` \[s\] (`period` >= 0, checked by the part).
    pub(crate) fn new(t0: f64, period: f64) -> Self {
        Clock { t0, period }
    }

    /// The sample period T_s \[s\] (0: every communication point).
    pub(crate) fn period(&self) -> f64 {
        self.period
    }

    /// t_k \[s\].
    fn time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.period
    }

    /// Whether t_k is due at t (T_s > 0 only).
    fn reached(&self, k: u64, t: f64) -> bool {
        t >= self.time(k) - GRID_TOLERANCE * self.period
    }

    /// Whether a sample is due at the communication time `t` \[s\] and not taken yet:
    /// the next index `k` is reached (T_s > 0), or no sample was taken at `t` (T_s = 0;
    /// `last` is the time of the last sample, -inf before the first). Never before t0,
    /// never at a NaN or infinite time.
    pub(crate) fn due(&self, k: u64, last: f64, t: f64) -> bool {
        if !t.is_finite() {
            false
        } else if self.period > 0.0 {
            self.reached(k, t)
        } else {
            t >= self.t0 && t != last
        }
    }

    /// The index after a sample taken at `t` with `k` due: the first t_k not reached at
    /// `t`, so that a step spanning several t_k takes one sample (k + 1 when T_s = 0).
    pub(crate) fn next_after(&self, k: u64, t: f64) -> u64 {
        let first = k.saturating_add(1);
        if self.period == 0.0 {
            return first;
        }
        // The estimate is off by at most one either way where t_k are distinct doubles;
        // a few moves settle it on the same test as `reached`. Far out on the grid
        // (k T_s below the spacing of doubles near t) many k share one t_k and no count
        // of moves would: there the estimate stands.
        const MOVES: usize = 4;
        let estimate = ((t - self.t0) / self.period + GRID_TOLERANCE).floor();
        let mut n = if estimate >= 0.0 {
            (estimate as u64).saturating_add(1).max(first)
        } else {
            first
        };
        for _ in 0..MOVES {
            if n == u64::MAX || !self.reached(n, t) {
                break;
            }
            n += 1;
        }
        for _ in 0..MOVES {
            if n <= first || self.reached(n - 1, t) {
                break;
            }
            n -= 1;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sample_is_due_within_the_tolerance_and_k_jumps_past_t() {
        let c = Clock::new(1.0, 0.1);
        // Due a hair before t_1 = 1.1 (rounding), not a visible step before.
        assert!(c.due(1, f64::NEG_INFINITY, 1.1 - 1e-12));
        assert!(!c.due(1, f64::NEG_INFINITY, 1.1 - 1e-6));
        assert_eq!(c.next_after(1, 1.1 - 1e-12), 2);
        // A step over t_1..t_3: one sample, the next is t_4.
        assert!(c.due(1, f64::NEG_INFINITY, 1.35));
        assert_eq!(c.next_after(1, 1.35), 4);
        assert!(!c.due(4, 1.35, 1.35));
        // Found by the fuzz smoke: a period below the spacing of doubles near t0 (1e-300
        // s from t0 = 1 s) makes every t_k = t0, and the settling loop ran for ever; the
        // index now moves a few places at most and the next sample still comes later.
        let tiny = Clock::new(1.0, 1e-300);
        let k = tiny.next_after(0, 1.0);
        assert!((1..=5).contains(&k), "{k}");
        // No sample before t0.
        assert!(!c.due(0, f64::NEG_INFINITY, 0.9));
    }

    #[test]
    fn with_no_period_every_new_time_is_a_sample() {
        let c = Clock::new(0.0, 0.0);
        assert!(c.due(0, f64::NEG_INFINITY, 0.0));
        assert!(!c.due(1, 0.0, 0.0));
        assert!(c.due(1, 0.0, 1e-300));
        assert!(!c.due(1, 0.0, -1.0));
        assert!(!c.due(1, 0.0, f64::NAN));
        assert_eq!(c.next_after(7, 3.0), 8);
    }
}
