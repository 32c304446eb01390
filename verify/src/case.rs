//! A case of `twr verify`: parameters changed from their defaults, piecewise-constant
//! inputs and a horizon, each a pure function of (seed, case number), and its shrinking
//! toward the smallest case that still fails.

use std::fmt;

use crate::setup::{Setting, Setup};

/// SplitMix64: a stream of 64-bit numbers from a seed, no state beyond one word.
#[derive(Clone, Debug)]
pub struct Rng(u64);

/// One SplitMix64 output of `z`.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Rng {
    /// The stream of case `index` under `seed`.
    pub fn for_case(seed: u64, index: usize) -> Rng {
        Rng(mix(seed ^ mix(index as u64 + 1)))
    }

    /// The next 64 bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        mix(self.0)
    }

    /// Uniform in [0, 1) (53 random bits, exactly representable).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi].
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo + (hi - lo) * self.unit()).clamp(lo.min(hi), hi.max(lo))
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
}

/// A piecewise-constant signal on the communication grid: `(first step, value)` pieces,
/// the first at step 0, starts increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// The pieces.
    pub pieces: Vec<(usize, Setting)>,
}

impl Signal {
    /// A constant signal.
    pub fn constant(value: Setting) -> Signal {
        Signal {
            pieces: vec![(0, value)],
        }
    }

    /// The value over communication step `k`.
    pub fn at(&self, k: usize) -> Setting {
        let i = self.pieces.partition_point(|&(start, _)| start <= k);
        self.pieces[i.saturating_sub(1)].1
    }

    /// Whether the value changes at the start of step `k` (k > 0).
    pub fn changes_at(&self, k: usize) -> bool {
        self.pieces.iter().any(|&(start, _)| start == k && k > 0)
    }
}

/// One case: what differs from the FMU's defaults, and for how long it runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case number (0 = every parameter at its default, inputs at their start values).
    pub index: usize,
    /// Parameters set to other values than their start values: (variable index, value).
    pub params: Vec<(usize, Setting)>,
    /// One signal per input of [`Setup::inputs`], in that order.
    pub inputs: Vec<Signal>,
    /// Communication steps of the base step size.
    pub steps: usize,
}

impl Case {
    /// Case `index` of `seed`: case 0 is the FMU's defaults; the others change each
    /// varied parameter with probability 1/2 and draw each input's pieces.
    pub fn generate(setup: &Setup, seed: u64, index: usize) -> Case {
        let mut case = Case {
            index,
            params: Vec::new(),
            inputs: setup
                .inputs
                .iter()
                .map(|i| Signal::constant(i.start))
                .collect(),
            steps: setup.steps,
        };
        if index == 0 {
            return case;
        }
        let mut rng = Rng::for_case(seed, index);
        for p in &setup.varied {
            if rng.chance(0.5) {
                case.params.push((p.variable, p.range.draw(&mut rng)));
            }
        }
        let steps = setup.steps;
        for (signal, input) in case.inputs.iter_mut().zip(&setup.inputs) {
            if rng.chance(0.25) {
                continue; // held at its start value
            }
            let pieces = 1 + rng.below(setup.segments.min(steps).max(1));
            let mut starts: Vec<usize> = (1..pieces)
                .map(|_| 1 + rng.below(steps.max(2) - 1))
                .collect();
            starts.sort_unstable();
            starts.dedup();
            signal.pieces = std::iter::once(0)
                .chain(starts)
                .map(|start| (start, input.range.draw(&mut rng)))
                .collect();
        }
        case
    }

    /// The value of a parameter in this case, if changed.
    pub fn param(&self, variable: usize) -> Option<Setting> {
        self.params
            .iter()
            .find(|(v, _)| *v == variable)
            .map(|&(_, s)| s)
    }

    /// Sets (or changes) a parameter.
    pub fn set_param(&mut self, variable: usize, value: Setting) {
        match self.params.iter_mut().find(|(v, _)| *v == variable) {
            Some(p) => p.1 = value,
            None => self.params.push((variable, value)),
        }
    }

    /// The case cut to `steps` steps (pieces starting later dropped).
    pub fn with_steps(&self, steps: usize) -> Case {
        let mut c = self.clone();
        c.steps = steps;
        for s in &mut c.inputs {
            s.pieces.retain(|&(start, _)| start == 0 || start < steps);
        }
        c
    }
}

/// What a check of one law on one case found.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The law holds; its residual (how far from failing, in the law's own measure).
    Pass(f64),
    /// The law fails: the residual and what was seen.
    Fail(f64, String),
    /// The FMU refused the case (an impossible parameter combination): not evidence.
    Reject(String),
}

/// The smallest failing case found from a failing one, and how.
#[derive(Clone, Debug)]
pub struct Shrunk {
    /// The case.
    pub case: Case,
    /// Its residual and message.
    pub residual: f64,
    /// What was seen.
    pub message: String,
    /// Candidate cases tried.
    pub tries: usize,
}

/// Shrinks a failing case: fewest parameters changed from their defaults, then the
/// shortest input signals (constant at the start value, fewer pieces, pieces at the start
/// value), then the shortest horizon (at least `min_steps`), repeated while any helps;
/// at most `budget` candidates.
pub fn shrink(
    setup: &Setup,
    case: Case,
    residual: f64,
    message: String,
    min_steps: usize,
    budget: usize,
    mut check: impl FnMut(&Case) -> Outcome,
) -> Shrunk {
    let mut best = Shrunk {
        case,
        residual,
        message,
        tries: 0,
    };
    let mut attempt = |best: &mut Shrunk, candidate: Case| -> bool {
        if best.tries >= budget || candidate == best.case {
            return false;
        }
        best.tries += 1;
        match check(&candidate) {
            Outcome::Fail(r, m) => {
                *best = Shrunk {
                    case: candidate,
                    residual: r,
                    message: m,
                    tries: best.tries,
                };
                true
            }
            _ => false,
        }
    };
    loop {
        let mut progress = false;
        for i in (0..best.case.params.len()).rev() {
            let mut c = best.case.clone();
            c.params.remove(i);
            progress |= attempt(&mut best, c);
        }
        for (j, input) in setup.inputs.iter().enumerate() {
            let constant = Signal::constant(input.start);
            if best.case.inputs[j] != constant {
                let mut c = best.case.clone();
                c.inputs[j] = constant;
                if attempt(&mut best, c) {
                    progress = true;
                    continue;
                }
            }
            for p in (1..best.case.inputs[j].pieces.len()).rev() {
                let mut c = best.case.clone();
                c.inputs[j].pieces.remove(p);
                progress |= attempt(&mut best, c);
            }
            for p in 0..best.case.inputs[j].pieces.len() {
                if best.case.inputs[j].pieces[p].1 != input.start {
                    let mut c = best.case.clone();
                    c.inputs[j].pieces[p].1 = input.start;
                    progress |= attempt(&mut best, c);
                }
            }
        }
        // The shortest horizon, by bisection (a law that fails at n steps mostly fails
        // at every longer horizon).
        let (mut lo, mut hi) = (min_steps.max(1) - 1, best.case.steps);
        while hi - lo > 1 && best.tries < budget {
            let mid = lo + (hi - lo) / 2;
            let candidate = best.case.with_steps(mid);
            if attempt(&mut best, candidate) {
                hi = mid;
                progress = true;
            } else {
                lo = mid;
            }
        }
        if !progress || best.tries >= budget {
            return best;
        }
    }
}

/// A case in words, for a report: the parameters changed, the inputs, the horizon.
pub struct Described<'a> {
    /// The setup it belongs to.
    pub setup: &'a Setup,
    /// The case.
    pub case: &'a Case,
}

impl fmt::Display for Described<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (setup, case) = (self.setup, self.case);
        let md = &setup.md;
        let params: Vec<String> = case
            .params
            .iter()
            .map(|&(v, value)| {
                let default = setup.default_of(v);
                format!(
                    "{} = {} (default {})",
                    md.variables[v].name,
                    setup.show(v, value),
                    setup.show(v, default)
                )
            })
            .collect();
        writeln!(
            f,
            "parameters: {}",
            if params.is_empty() {
                "all at their defaults".to_owned()
            } else {
                params.join(", ")
            }
        )?;
        let inputs: Vec<String> = setup
            .inputs
            .iter()
            .zip(&case.inputs)
            .map(|(input, signal)| {
                let name = &md.variables[input.variable].name;
                if signal.pieces.len() == 1 {
                    format!(
                        "{name} = {} (constant)",
                        setup.show(input.variable, signal.pieces[0].1)
                    )
                } else {
                    let pieces: Vec<String> = signal
                        .pieces
                        .iter()
                        .map(|&(start, v)| {
                            format!(
                                "{} from {} s",
                                setup.show(input.variable, v),
                                setup.time_of(start) - setup.start_time
                            )
                        })
                        .collect();
                    format!("{name} = {}", pieces.join(", "))
                }
            })
            .collect();
        writeln!(
            f,
            "inputs: {}",
            if inputs.is_empty() {
                "none".to_owned()
            } else {
                inputs.join("; ")
            }
        )?;
        write!(
            f,
            "horizon: {} s ({} step{} of {} s)",
            case.steps as f64 * setup.h,
            case.steps,
            if case.steps == 1 { "" } else { "s" },
            setup.h
        )
    }
}
