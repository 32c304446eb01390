//! Time signals for inputs nobody drives (a speed reference, a test torque).

/// A time signal for an input: constant, steps (held), or a ramp.
#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    /// The same value at all times.
    Constant(f64),
    /// `(t_i, v_i)` sorted by time: v_i from t_i on (v_0 before t_0).
    Steps(Vec<(f64, f64)>),
    /// v0 until t0, linear to v1 at t1, v1 after.
    Ramp {
        /// Ramp start \[s\].
        t0: f64,
        /// Ramp end \[s\].
        t1: f64,
        /// Value before t0.
        v0: f64,
        /// Value after t1.
        v1: f64,
    },
}

impl Signal {
    /// The value at time `t` \[s\].
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Signal::Constant(v) => *v,
            Signal::Steps(steps) => {
                let i = steps.partition_point(|(ti, _)| *ti <= t);
                steps[i.saturating_sub(1)].1
            }
            Signal::Ramp { t0, t1, v0, v1 } => {
                if t <= *t0 {
                    *v0
                } else if t >= *t1 {
                    *v1
                } else {
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
        }
    }
}
