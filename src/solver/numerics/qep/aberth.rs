//! The Ehrlich–Aberth iteration that both secular solvers share: all roots
//! of a function at once, from its logarithmic derivative f'/f at a point,
//! each point repelled by the others so that no two converge to one root.

use faer::c64;
use rayon::prelude::*;

/// Sweeps before the iteration counts as not converged (from first-order
/// start points a few sweeps suffice; coalescing pairs take longer).
const MAX_SWEEPS: usize = 100;
/// A root is converged when its correction is below this, relative to
/// |λ| + the floor...
const CONVERGED: f64 = 1e-14;
/// ... or below this relative to |λ| + the stagnation floor and no smaller
/// than the sweep before: the points of a cluster of nearly equal roots (the
/// two rails' twin modes) wander at the rounding level of the evaluation,
/// ~1e-12 relative...
const STAGNATED: f64 = 1e-10;
/// ... provided the step is below this fraction of the distance to the
/// nearest other point: two points still separating onto a close pair of
/// roots (on the curved model, a twin pair of rail modes at 444.56 Hz that
/// friction barely touches, 2e-9 apart) took steps of a third of their
/// distance, growing from below `STAGNATED`, and stopped 4e-5 off both.
const SETTLED: f64 = 1e-3;
/// Below this fraction of the largest |λ_j| a λ counts as zero (rigid-body
/// modes at round-off).
pub const FLOOR: f64 = 1e-6;
/// Start points leave their first-order estimates by this relative amount,
/// alternately up and down: start points with the symmetry of the roots
/// would keep the iteration on it, where it cannot reach a flutter pair...
pub const START_OFFSET: f64 = 1e-6;
/// ... but by no more than this fraction of the distance to the nearest
/// other estimate: two points much farther from their roots than the roots
/// are apart move as one towards a double root, a third closer per sweep,
/// before they separate.
pub const START_GAP: f64 = 0.1;

/// The absolute scales of a root-finding problem.
#[derive(Clone, Copy, Debug)]
pub struct Scales {
    /// |λ| below this counts as zero in the convergence test.
    pub floor: f64,
    /// The same for the stagnation test: wider where a near-double root at
    /// zero can only be found to a few 1e-8 (the damped base's free spin).
    pub stagnation_floor: f64,
}

/// The Aberth correction of point i: N / (1 − N Σ_{o≠i} 1/(z_i − z_o)),
/// N = f/f'. A non-finite f'/f (z_i on a pole, or where the function's
/// matrix is singular) is a root either way: correction 0, and the callers'
/// trace and residual checks judge it.
pub fn correction(log_derivative: c64, z: &[c64], i: usize) -> c64 {
    let one = c64::new(1.0, 0.0);
    let repulsion: c64 = z.iter().enumerate().filter(|&(o, _)| o != i).map(|(_, &zo)| one / (z[i] - zo)).sum();
    correction_from(log_derivative, repulsion)
}

/// The same with the repulsion Σ_{o≠i} 1/(z_i − z_o) given: a caller that
/// iterates on fewer points than there are roots (conjugates implied) sums it
/// over all of them.
pub fn correction_from(log_derivative: c64, repulsion: c64) -> c64 {
    if !log_derivative.is_finite() {
        return c64::new(0.0, 0.0);
    }
    let one = c64::new(1.0, 0.0);
    let newton = one / log_derivative;
    newton / (one - newton * repulsion)
}

/// Iterates the points `start` to the roots, with `step(z, i)` the Aberth
/// correction of point i (see [`correction`]); None if a correction is not
/// finite or the sweeps run out.
pub fn roots(mut z: Vec<c64>, scales: Scales, step: impl Fn(&[c64], usize) -> c64 + Sync) -> Option<Vec<c64>> {
    let n = z.len();
    let mut converged = vec![false; n];
    let mut previous = vec![f64::INFINITY; n];
    for _ in 0..MAX_SWEEPS {
        let corrections: Vec<Option<c64>> =
            (0..n).into_par_iter().map(|i| (!converged[i]).then(|| step(&z, i))).collect();
        for (i, correction) in corrections.into_iter().enumerate() {
            let Some(w) = correction else { continue };
            if !w.is_finite() {
                return None;
            }
            z[i] -= w;
            let size = w.norm();
            let settled = || {
                let nearest = (0..n).filter(|&o| o != i).map(|o| (z[o] - z[i]).norm()).fold(f64::INFINITY, f64::min);
                size <= SETTLED * nearest
            };
            converged[i] = size <= CONVERGED * (z[i].norm() + scales.floor)
                || (size <= STAGNATED * (z[i].norm() + scales.stagnation_floor) && size >= previous[i] && settled());
            previous[i] = size;
        }
        if converged.iter().all(|&c| c) {
            return Some(z);
        }
    }
    None
}
