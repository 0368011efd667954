//! The stability threshold: the value of a parameter (the friction
//! coefficient, in the paper's Fig. 9 study) at which the first mode in the
//! band becomes unstable, found by bisection between a stable and an
//! unstable solve. Each step reuses the normal modes.

use serde::Serialize;

use super::complex::ComplexError;
use super::stability::{ComplexEigenvalue, SolveParameters, Stability};

/// A bracketed threshold: stable at `below`, unstable at `above`.
#[derive(Clone, Debug, Serialize)]
pub struct Threshold {
    pub below: f64,
    pub above: f64,
    /// The most unstable mode at `above`.
    pub mode: ComplexEigenvalue,
    /// Complex solves the bisection took.
    pub solves: usize,
}

#[derive(Debug, thiserror::Error)]
pub enum ThresholdError {
    #[error("already unstable at the lower end {0} of the search interval")]
    UnstableAtStart(f64),
    #[error("still stable at the upper end {0} of the search interval")]
    StableAtEnd(f64),
    #[error("{0}")]
    Complex(#[from] ComplexError),
}

/// Bisects `x` in `interval` until the bracket is narrower than `tolerance`.
/// `at(x)` gives the parameters for x; a solve is unstable when a mode in
/// `band` has ζ below `zeta`. Assumes a single crossing inside the
/// interval (bisection finds one crossing, not all).
pub fn bisect(
    stability: &Stability,
    at: impl Fn(f64) -> SolveParameters,
    interval: (f64, f64),
    band: (f64, f64),
    zeta: f64,
    tolerance: f64,
) -> Result<Threshold, ThresholdError> {
    let mut solves = 0;
    let mut worst = |x: f64| -> Result<Option<ComplexEigenvalue>, ComplexError> {
        solves += 1;
        let modes = stability.eigenvalues(&at(x), band)?;
        Ok(modes.into_iter().next().filter(|m| m.damping_ratio < zeta))
    };
    let (mut below, mut above) = interval;
    if worst(below)?.is_some() {
        return Err(ThresholdError::UnstableAtStart(below));
    }
    let mut mode = worst(above)?.ok_or(ThresholdError::StableAtEnd(above))?;
    while above - below > tolerance {
        let mid = 0.5 * (below + above);
        match worst(mid)? {
            Some(m) => {
                above = mid;
                mode = m;
            }
            None => below = mid,
        }
    }
    Ok(Threshold { below, above, mode, solves })
}
