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
/// than [`STALLED`] times the sweep before: the points of a cluster of nearly
/// equal roots (the two rails' twin modes) wander at the rounding level of
/// the evaluation, ~1e-12 relative...
const STAGNATED: f64 = 1e-10;
/// ... (a point that drifts at a nearly constant step is not converging
/// either: the wheelset's free-spin root near 0 on the curved damped model
/// with its dampers × 1.02 moved 2.4757e-11 1/s a sweep, each step a few
/// 1e-6 shorter than the last, for 100 sweeps)...
const STALLED: f64 = 0.9;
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

/// The Aberth correction N / (1 − N R) from N = f/f' and the repulsion
/// R = Σ_{o≠i} 1/(z_i − z_o) (see [`Repulsion`]). A non-finite f'/f (z_i on
/// a pole, or where the function's matrix is singular) is a root either way:
/// correction 0, and the callers' trace and residual checks judge it.
pub fn correction_from(log_derivative: c64, repulsion: c64) -> c64 {
    if !log_derivative.is_finite() {
        return c64::new(0.0, 0.0);
    }
    let one = c64::new(1.0, 0.0);
    let newton = one / log_derivative;
    newton / (one - newton * repulsion)
}

/// The Aberth corrections of the `active` points from their f'/f, in
/// parallel.
pub fn corrections(log_derivatives: Vec<c64>, z: &[c64], active: &[usize]) -> Vec<c64> {
    let repulsion = Repulsion::new(z);
    log_derivatives.into_par_iter().zip(active).map(|(d, &i)| correction_from(d, repulsion.at(i))).collect()
}

/// One sweep's points in columns (Re, Im), for the repulsions: a sum over
/// all points per point, as many reciprocals as the pole sums.
pub struct Repulsion {
    re: Vec<f64>,
    im: Vec<f64>,
}

impl Repulsion {
    pub fn new(z: &[c64]) -> Repulsion {
        Repulsion { re: z.iter().map(|z| z.re).collect(), im: z.iter().map(|z| z.im).collect() }
    }

    /// Σ_{o≠i} 1/(z_i − z_o).
    pub fn at(&self, i: usize) -> c64 {
        let z = c64::new(self.re[i], self.im[i]);
        reciprocal_sum(z, &self.re[..i], &self.im[..i], 1.0)
            + reciprocal_sum(z, &self.re[i + 1..], &self.im[i + 1..], 1.0)
    }

    /// Σ_{o<count} 1/(z_i − z̄_o): the conjugates of the first `count`
    /// points, where those stand for conjugate pairs.
    pub fn conjugates(&self, i: usize, count: usize) -> c64 {
        reciprocal_sum(c64::new(self.re[i], self.im[i]), &self.re[..count], &self.im[..count], -1.0)
    }
}

/// Σ_o 1/(z − (re_o + i sign im_o)), in four lanes that the compiler
/// vectorises.
fn reciprocal_sum(z: c64, re: &[f64], im: &[f64], sign: f64) -> c64 {
    const LANES: usize = 4;
    let (mut sum_re, mut sum_im) = ([0.0; LANES], [0.0; LANES]);
    let term = |r: f64, i: f64| {
        let (dr, di) = (z.re - r, z.im - sign * i);
        let inverse = 1.0 / (dr * dr + di * di);
        (dr * inverse, -di * inverse)
    };
    let (re_chunks, im_chunks) = (re.chunks_exact(LANES), im.chunks_exact(LANES));
    let (re_rest, im_rest) = (re_chunks.remainder(), im_chunks.remainder());
    for (r, i) in re_chunks.zip(im_chunks) {
        for lane in 0..LANES {
            let (tr, ti) = term(r[lane], i[lane]);
            sum_re[lane] += tr;
            sum_im[lane] += ti;
        }
    }
    let rest = re_rest.iter().zip(im_rest).map(|(&r, &i)| term(r, i)).fold((0.0, 0.0), |a, t| (a.0 + t.0, a.1 + t.1));
    c64::new(sum_re.iter().sum::<f64>() + rest.0, sum_im.iter().sum::<f64>() + rest.1)
}

/// Iterates the points `start` to the roots, with `step(z, active)` the
/// Aberth corrections of the points not yet converged (one sweep's
/// evaluations together, see [`corrections`]); None if a correction is not
/// finite or the sweeps run out.
pub fn roots(mut z: Vec<c64>, scales: Scales, step: impl Fn(&[c64], &[usize]) -> Vec<c64>) -> Option<Vec<c64>> {
    let n = z.len();
    let mut converged = vec![false; n];
    let mut previous = vec![f64::INFINITY; n];
    for _ in 0..MAX_SWEEPS {
        let active: Vec<usize> = (0..n).filter(|&i| !converged[i]).collect();
        let corrections = step(&z, &active);
        for (&i, w) in active.iter().zip(corrections) {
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
                || (size <= STAGNATED * (z[i].norm() + scales.stagnation_floor)
                    && size >= STALLED * previous[i]
                    && settled());
            previous[i] = size;
        }
        if converged.iter().all(|&c| c) {
            return Some(z);
        }
    }
    None
}

/// The distance from each point to the nearest other one (0 for a repeated
/// point, infinite for a lone one), for spacing start points: in the order
/// of Im z each point looks up and down until the gap in Im alone exceeds
/// the nearest found, O(n log n) for points spread along the imaginary axis.
pub fn nearest_distances(points: &[c64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].im.total_cmp(&points[b].im));
    let mut nearest = vec![f64::INFINITY; points.len()];
    for (p, &a) in order.iter().enumerate() {
        let mut look = |b: usize| {
            let gap = (points[b].im - points[a].im).abs();
            if gap >= nearest[a] {
                return false;
            }
            nearest[a] = nearest[a].min((points[b] - points[a]).norm());
            true
        };
        for &b in &order[p + 1..] {
            if !look(b) {
                break;
            }
        }
        for &b in order[..p].iter().rev() {
            if !look(b) {
                break;
            }
        }
    }
    nearest
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points() -> Vec<c64> {
        // Spread along the imaginary axis as roots are, with a repeated
        // point, a conjugate pair, and two real points.
        let mut z: Vec<c64> = (0..40).map(|j| c64::new(-0.01 * j as f64 - (j % 3) as f64, 3.0 * j as f64)).collect();
        z.extend([z[7], z[12].conj(), c64::new(-2.0, 0.0), c64::new(-2.5, 0.0)]);
        z
    }

    /// Against the distances to every other point.
    #[test]
    fn nearest_distances_equal_the_brute_force_ones() {
        let z = points();
        let nearest = nearest_distances(&z);
        for (i, &d) in nearest.iter().enumerate() {
            let brute = (0..z.len()).filter(|&o| o != i).map(|o| (z[o] - z[i]).norm()).fold(f64::INFINITY, f64::min);
            assert_eq!(d, brute, "point {i}");
        }
        assert_eq!(nearest_distances(&z[..1]), vec![f64::INFINITY]);
    }

    /// Against the sums written out in complex arithmetic.
    #[test]
    fn repulsions_equal_the_direct_sums() {
        let mut z = points();
        z.remove(40);
        let repulsion = Repulsion::new(&z);
        let one = c64::new(1.0, 0.0);
        for i in 0..z.len() {
            let direct: c64 = (0..z.len()).filter(|&o| o != i).map(|o| one / (z[i] - z[o])).sum();
            assert!((repulsion.at(i) - direct).norm() <= 1e-14 * direct.norm().max(1.0), "point {i}");
            // Point 0 is real, its own conjugate: its sum is skipped.
            let conjugates: c64 = (0..10).map(|o| one / (z[i] - z[o].conj())).sum();
            if !conjugates.is_finite() {
                continue;
            }
            assert!((repulsion.conjugates(i, 10) - conjugates).norm() <= 1e-14 * conjugates.norm().max(1.0));
        }
    }
}
