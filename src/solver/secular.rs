//! The complex eigenvalues of the friction pencil without damping, from its
//! secular equation: O(k²) work instead of the dense QR's O(k³).
//!
//! With no damper and no friction–velocity slope the projected pencil
//! (`complex` module doc) is (K_p − s M_p) η = 0, s = −λ², with
//!   M_p = I − U R_M,  K_p = Ω² − U R_K,  U = F μ G⁻¹ (k × m, m contacts):
//! diagonal plus rank m. By the matrix determinant lemma
//!   det(K_p − s M_p) = det(Ω² − s) · det E(s),
//!   E(s) = E₀ − Σ_j h_j / (ω_j² − s),  E₀ = I − R_M U,
//!   h_j = (R_K e_j − ω_j² R_M e_j)(e_jᵀ U)   (m × m each),
//! a rational function with exactly k roots (M_p is not singular). The
//! Ehrlich–Aberth iteration finds them all at once, each sweep O(k²), as
//! MPSolve does for secular equations (Bini and Robol, J. Comput. Appl.
//! Math. 272, 2014). The eigenvector of a root s is η = (Ω² − s)⁻¹ U c with
//! E(s) c = 0, O(k m).
//!
//! The result is checked as the dense solve's is: the roots' sum and sum of
//! squares against the traces of M_p⁻¹K_p and of its square, and every
//! returned pair by its backward error. A failed check or an iteration that
//! does not converge returns `None`, and the caller solves densely.

use faer::linalg::solvers::Solve;
use faer::{c64, Col, Mat};
use rayon::prelude::*;

use super::complex::{check_traces, square_roots, RESIDUAL_TOLERANCE};

/// Sweeps of the iteration before it counts as not converged (from the
/// first-order start points a few sweeps suffice; coalescing pairs take
/// longer).
const MAX_SWEEPS: usize = 100;
/// A root is converged when its Aberth correction is below this, relative to
/// |s| + `FLOOR` ω²_max...
const CONVERGED: f64 = 1e-14;
/// ... or below this and no smaller than the sweep before: the points of a
/// cluster of nearly equal roots (the two rails' twin modes) wander at the
/// rounding level of the evaluation, ~1e-12 relative.
const STAGNATED: f64 = 1e-10;
/// The scale below which |s| counts as zero (rigid-body modes at round-off).
const FLOOR: f64 = 1e-12;
/// Start points leave the real axis by this, relative to |s| + `FLOOR`
/// ω²_max, alternately up and down: real start points would keep the real
/// iteration of a real function on the axis, where it cannot reach a complex
/// (flutter) pair...
const START_OFFSET: f64 = 1e-6;
/// ... but by no more than this fraction of the distance to the nearest
/// other start point: two points much farther from their roots than the
/// roots are apart move as one towards a double root, a third closer per
/// sweep, before they separate.
const START_GAP: f64 = 0.1;
/// E₀ = I − R_M U with a pivot this small (relative) means a singular M_p;
/// the dense path reports it.
const SINGULAR_MASS: f64 = 1e-12;

/// The undamped projected pencil in factored form.
pub struct LowRankPencil {
    omega2: Vec<f64>,
    /// U = F μ G⁻¹, k × m.
    u: Mat<f64>,
    /// R_M and R_K, m × k.
    rows_mass: Mat<f64>,
    rows_stiffness: Mat<f64>,
}

/// E(s) = E₀ − Σ_j h_j / (ω_j² − s) in a form cheap to evaluate.
struct Secular<'p> {
    pencil: &'p LowRankPencil,
    m: usize,
    e0: Mat<f64>,
    /// h_j, row-major m × m blocks one after another.
    h: Vec<f64>,
    scale: f64,
}

impl LowRankPencil {
    pub(super) fn new(omega2: Vec<f64>, u: Mat<f64>, rows_mass: Mat<f64>, rows_stiffness: Mat<f64>) -> Self {
        LowRankPencil { omega2, u, rows_mass, rows_stiffness }
    }

    /// Size k of the pencil.
    pub fn size(&self) -> usize {
        self.omega2.len()
    }

    /// The eigenvalues λ = ±√(−s), or None if the iteration or its check
    /// failed.
    pub fn eigenvalues(&self) -> Option<Vec<c64>> {
        let roots = self.secular()?.roots()?;
        Some(roots.into_iter().flat_map(square_roots).collect())
    }

    /// The eigenvalues λ that `wanted` selects with their right eigenvectors
    /// (unit 2-norm), or None if a root or a vector failed its check.
    pub fn eigenpairs(&self, wanted: impl Fn(c64) -> bool + Sync) -> Option<Vec<(c64, Col<c64>)>> {
        let secular = self.secular();
        let secular = secular?;
        let roots = secular.roots();
        let roots = roots?;
        let chosen: Vec<(c64, c64)> =
            roots.iter().flat_map(|&s| square_roots(s).map(|l| (s, l))).filter(|&(_, l)| wanted(l)).collect();
        let (norm_m, norm_k) = self.frobenius_norms();
        let error = |s: c64, eta: &Col<c64>| self.backward_error(s, eta, norm_m, norm_k);
        let secular_vectors: Vec<Option<(Col<c64>, f64)>> = chosen
            .par_iter()
            .map(|&(s, _)| secular.eigenvector(s).map(|eta| {
                let e = error(s, &eta);
                (eta, e)
            }))
            .collect();
        // A mode that friction does not touch (its row of U zero to
        // round-off: a rail mode with a node at the contact) keeps its root on
        // its pole ω_j², where the secular vector is 0/0 or noise; its
        // eigenvector is e_j. Twin untouched modes share a root value, so each
        // root claims a pole of its own.
        let mut claimed = vec![false; self.size()];
        let mut pairs = Vec::with_capacity(chosen.len());
        for ((s, lambda), from_secular) in chosen.into_iter().zip(secular_vectors) {
            let pole = self.nearest_free_pole(s, &claimed);
            let from_pole = pole.map(|j| {
                let eta = unit_vector(self.size(), j);
                let e = error(s, &eta);
                (j, eta, e)
            });
            let (eta, e) = match (from_secular, from_pole) {
                (Some((_, e)), Some((j, eta, e_pole))) if e_pole < e => {
                    claimed[j] = true;
                    (eta, e_pole)
                }
                (Some((eta, e)), _) => (eta, e),
                (None, Some((j, eta, e))) => {
                    claimed[j] = true;
                    (eta, e)
                }
                (None, None) => return None,
            };
            if !(e <= RESIDUAL_TOLERANCE) {
                return None;
            }
            pairs.push((lambda, eta));
        }
        Some(pairs)
    }

    /// The unclaimed mode j with ω_j² nearest s.
    fn nearest_free_pole(&self, s: c64, claimed: &[bool]) -> Option<usize> {
        let distance = |j: usize| (self.omega2[j] - s).norm();
        (0..self.size()).filter(|&j| !claimed[j]).min_by(|&a, &b| distance(a).total_cmp(&distance(b)))
    }

    fn secular(&self) -> Option<Secular<'_>> {
        let (k, m) = (self.size(), self.u.ncols());
        let e0 = Mat::from_fn(m, m, |a, b| {
            let identity = if a == b { 1.0 } else { 0.0 };
            identity - (0..k).map(|j| self.rows_mass[(a, j)] * self.u[(j, b)]).sum::<f64>()
        });
        let lu = e0.partial_piv_lu();
        let pivots: Vec<f64> = (0..m).map(|i| lu.U()[(i, i)].abs()).collect();
        let largest = pivots.iter().fold(0.0f64, |a, &b| a.max(b));
        if pivots.iter().any(|&p| !(p > SINGULAR_MASS * largest)) {
            return None;
        }
        let mut h = Vec::with_capacity(k * m * m);
        for j in 0..k {
            for a in 0..m {
                let row = self.rows_stiffness[(a, j)] - self.omega2[j] * self.rows_mass[(a, j)];
                h.extend((0..m).map(|b| row * self.u[(j, b)]));
            }
        }
        let scale = self.omega2.iter().fold(0.0f64, |a, w| a.max(w.abs()));
        Some(Secular { pencil: self, m, e0, h, scale })
    }

    /// ‖M_p‖_F and ‖K_p‖_F from the factors, O(k m²):
    /// ‖D − U R‖²_F = Σ d_j² − 2 Σ_j d_j (U R)_jj + tr((UᵀU)(R Rᵀ)).
    fn frobenius_norms(&self) -> (f64, f64) {
        let (k, m) = (self.size(), self.u.ncols());
        let utu = self.u.transpose() * &self.u;
        let norm = |diagonal: &dyn Fn(usize) -> f64, rows: &Mat<f64>| {
            let rrt = rows * rows.transpose();
            let cross: f64 = (0..k).map(|j| diagonal(j) * (0..m).map(|a| self.u[(j, a)] * rows[(a, j)]).sum::<f64>()).sum();
            let low_rank: f64 = (0..m).flat_map(|a| (0..m).map(move |b| (a, b))).map(|(a, b)| utu[(a, b)] * rrt[(b, a)]).sum();
            let squares: f64 = (0..k).map(|j| diagonal(j).powi(2)).sum();
            (squares - 2.0 * cross + low_rank).max(0.0).sqrt()
        };
        (norm(&|_| 1.0, &self.rows_mass), norm(&|j| self.omega2[j], &self.rows_stiffness))
    }

    /// ‖(K_p − s M_p) η‖ / ((|s| ‖M_p‖ + ‖K_p‖) ‖η‖), the dense path's
    /// backward error (|λ|² = |s|), from the factors.
    fn backward_error(&self, s: c64, eta: &Col<c64>, norm_m: f64, norm_k: f64) -> f64 {
        let (k, m) = (self.size(), self.u.ncols());
        let coupled: Vec<c64> = (0..m)
            .map(|a| (0..k).map(|j| eta[j] * (self.rows_stiffness[(a, j)] - s * self.rows_mass[(a, j)])).sum())
            .collect();
        let residual = (0..k)
            .map(|j| {
                let low_rank: c64 = (0..m).map(|a| coupled[a] * self.u[(j, a)]).sum();
                ((self.omega2[j] - s) * eta[j] - low_rank).norm_sqr()
            })
            .sum::<f64>()
            .sqrt();
        residual / ((s.norm() * norm_m + norm_k) * eta.norm_l2())
    }
}

impl Secular<'_> {
    /// E(s), E'(s) and Σ_j 1/(ω_j² − s).
    fn at(&self, s: c64) -> (Mat<c64>, Mat<c64>, c64) {
        let m2 = self.m * self.m;
        let mut e: Vec<c64> = (0..m2).map(|p| c64::new(self.e0[(p / self.m, p % self.m)], 0.0)).collect();
        let mut de = vec![c64::new(0.0, 0.0); m2];
        let mut sum = c64::new(0.0, 0.0);
        for (w, h) in self.pencil.omega2.iter().zip(self.h.chunks_exact(m2)) {
            let t = c64::new(1.0, 0.0) / (w - s);
            let t2 = t * t;
            sum += t;
            for p in 0..m2 {
                e[p] -= t * h[p];
                de[p] -= t2 * h[p];
            }
        }
        let square = |v: &[c64]| Mat::from_fn(self.m, self.m, |a, b| v[a * self.m + b]);
        (square(&e), square(&de), sum)
    }

    /// The Aberth correction of root i: N / (1 − N Σ_{l≠i} 1/(z_i − z_l)),
    /// N = p/p' with p'/p = −Σ_j 1/(ω_j² − s) + tr(E⁻¹E') (Jacobi's formula).
    fn correction(&self, z: &[c64], i: usize) -> c64 {
        let s = z[i];
        let (e, de, sum) = self.at(s);
        let trace: c64 = {
            let x = e.partial_piv_lu().solve(&de);
            (0..self.m).map(|a| x[(a, a)]).sum()
        };
        let log_derivative = trace - sum;
        if !log_derivative.is_finite() {
            // s on a pole (an untouched mode's root, where Newton lands
            // exactly) or E(s) singular: a root either way; the traces and
            // the vectors' residuals check it.
            return c64::new(0.0, 0.0);
        }
        let newton = c64::new(1.0, 0.0) / log_derivative;
        let repulsion: c64 = z.iter().enumerate().filter(|&(l, _)| l != i).map(|(_, &zl)| c64::new(1.0, 0.0) / (s - zl)).sum();
        newton / (c64::new(1.0, 0.0) - newton * repulsion)
    }

    /// All k roots s, or None if the iteration did not converge or the
    /// roots miss the traces.
    fn roots(&self) -> Option<Vec<c64>> {
        let k = self.pencil.size();
        let floor = FLOOR * self.scale;
        let first_order = self.first_order();
        let gaps = nearest_gaps(&first_order);
        let mut z: Vec<c64> = (0..k)
            .map(|i| {
                let mut offset = START_OFFSET * (first_order[i].abs() + floor);
                if gaps[i] > 0.0 {
                    offset = offset.min(START_GAP * gaps[i]);
                }
                c64::new(first_order[i], if i % 2 == 0 { offset } else { -offset })
            })
            .collect();
        let mut converged = vec![false; k];
        let mut previous = vec![f64::INFINITY; k];
        for _ in 0..MAX_SWEEPS {
            let corrections: Vec<Option<c64>> =
                (0..k).into_par_iter().map(|i| (!converged[i]).then(|| self.correction(&z, i))).collect();
            for (i, correction) in corrections.into_iter().enumerate() {
                let Some(w) = correction else { continue };
                if !w.is_finite() {
                    return None;
                }
                z[i] -= w;
                let (size, scale) = (w.norm(), z[i].norm() + floor);
                converged[i] = size <= CONVERGED * scale || (size <= STAGNATED * scale && size >= previous[i]);
                previous[i] = size;
            }
            if converged.iter().all(|&c| c) {
                return self.matches_traces(&z).then_some(z);
            }
        }
        None
    }

    /// Start points: ω_j² + (U Yᵀ)_jj, the first-order shift of each mode by
    /// the rank-m term of M_p⁻¹K_p = Ω² + U Yᵀ (see `traces`).
    fn first_order(&self) -> Vec<f64> {
        let y = self.y_transposed();
        let p = self.pencil;
        (0..p.size()).map(|j| p.omega2[j] + (0..self.m).map(|a| p.u[(j, a)] * y[(a, j)]).sum::<f64>()).collect()
    }

    /// Yᵀ = E₀⁻¹ (R_M Ω² − R_K), m × k: M_p⁻¹K_p = Ω² + U Yᵀ by Woodbury.
    fn y_transposed(&self) -> Mat<f64> {
        let p = self.pencil;
        let rhs = Mat::from_fn(self.m, p.size(), |a, j| p.rows_mass[(a, j)] * p.omega2[j] - p.rows_stiffness[(a, j)]);
        self.e0.partial_piv_lu().solve(&rhs)
    }

    /// Σ s against tr(Ω² + U Yᵀ) and Σ s² against its square's trace.
    fn matches_traces(&self, roots: &[c64]) -> bool {
        let p = self.pencil;
        let y = self.y_transposed();
        let update_diagonal: Vec<f64> = (0..p.size()).map(|j| (0..self.m).map(|a| p.u[(j, a)] * y[(a, j)]).sum()).collect();
        let ytu = &y * &p.u;
        let trace = p.omega2.iter().sum::<f64>() + update_diagonal.iter().sum::<f64>();
        let trace2 = p.omega2.iter().map(|w| w * w).sum::<f64>()
            + 2.0 * p.omega2.iter().zip(&update_diagonal).map(|(w, d)| w * d).sum::<f64>()
            + (&ytu * &ytu).diagonal().column_vector().iter().sum::<f64>();
        check_traces(trace, trace2, 0.0, roots).is_ok()
    }

    /// η = (Ω² − s)⁻¹ U c with E(s) c = 0 (c the right singular vector of
    /// E's smallest singular value), unit 2-norm; None where it is not finite
    /// (s on a pole).
    fn eigenvector(&self, s: c64) -> Option<Col<c64>> {
        let p = self.pencil;
        let (e, _, _) = self.at(s);
        let svd = e.svd().ok()?;
        let c = svd.V().col(self.m - 1);
        let eta = Col::from_fn(p.size(), |j| (0..self.m).map(|a| c[a] * p.u[(j, a)]).sum::<c64>() / (p.omega2[j] - s));
        let norm = eta.norm_l2();
        (norm.is_finite() && norm > 0.0).then(|| Col::from_fn(eta.nrows(), |j| eta[j] / norm))
    }
}

fn unit_vector(k: usize, j: usize) -> Col<c64> {
    Col::from_fn(k, |i| c64::new(if i == j { 1.0 } else { 0.0 }, 0.0))
}

/// Distance from each value to the nearest other one (0 for a repeated
/// value; infinite for a single one).
fn nearest_gaps(values: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut gaps = vec![f64::INFINITY; values.len()];
    for pair in order.windows(2) {
        let gap = values[pair[1]] - values[pair[0]];
        gaps[pair[0]] = gaps[pair[0]].min(gap);
        gaps[pair[1]] = gaps[pair[1]].min(gap);
    }
    gaps
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic numbers in [−1, 1).
    fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    /// A pencil like the model's: ascending ω², a pair of twin modes 1e-13
    /// apart, a mode friction does not touch (its row of U and columns of R
    /// zero), couplings strong enough to make flutter pairs.
    fn pencil() -> LowRankPencil {
        let (k, m) = (60, 2);
        let mut next = numbers(7);
        let mut omega2: Vec<f64> = (0..k).map(|j| 1e4 * ((j + 1) as f64).powi(2)).collect();
        omega2[21] = omega2[20] * (1.0 + 1e-13);
        let untouched = 40;
        let mut u = Mat::from_fn(k, m, |_, _| 0.3 * next());
        let mut rows_mass = Mat::from_fn(m, k, |_, _| 0.2 * next());
        let mut rows_stiffness = Mat::from_fn(m, k, |_, j| 0.3 * omega2[j] * next());
        for a in 0..m {
            u[(untouched, a)] = 0.0;
            rows_mass[(a, untouched)] = 0.0;
            rows_stiffness[(a, untouched)] = 0.0;
        }
        LowRankPencil::new(omega2, u, rows_mass, rows_stiffness)
    }

    fn dense(p: &LowRankPencil) -> (Mat<f64>, Mat<f64>) {
        let k = p.size();
        let mass = Mat::from_fn(k, k, |i, j| f64::from(i == j) - (0..2).map(|a| p.u[(i, a)] * p.rows_mass[(a, j)]).sum::<f64>());
        let stiffness =
            Mat::from_fn(k, k, |i, j| if i == j { p.omega2[i] } else { 0.0 } - (0..2).map(|a| p.u[(i, a)] * p.rows_stiffness[(a, j)]).sum::<f64>());
        (mass, stiffness)
    }

    /// A second solver on the same matrices: the roots s are the eigenvalues
    /// of M_p⁻¹K_p formed densely and solved by faer's QR, one for one, to
    /// 1e-10 relative, complex (flutter) pairs included.
    #[test]
    fn secular_roots_equal_dense_qr_eigenvalues() {
        let p = pencil();
        let roots = p.secular().unwrap().roots().expect("converged");
        let (mass, stiffness) = dense(&p);
        let reference = mass.partial_piv_lu().solve(&stiffness).eigenvalues().unwrap();
        assert_eq!(roots.len(), reference.len());
        let flutter = roots.iter().filter(|s| s.im.abs() > 1e-6 * s.norm()).count();
        assert!(flutter >= 2, "the example should have a flutter pair: {roots:?}");
        let mut unmatched = reference.clone();
        for s in &roots {
            let (index, distance) = unmatched
                .iter()
                .enumerate()
                .map(|(i, r)| (i, (r - s).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(distance <= 1e-10 * s.norm(), "root {s}: nearest dense eigenvalue {} away", distance);
            unmatched.swap_remove(index);
        }
    }

    /// Every pair satisfies the dense pencil (K_p − s M_p) η = 0 to round-off,
    /// the untouched mode's vector is its unit vector, and the λ = ±√(−s)
    /// come in the numbers asked for.
    #[test]
    fn secular_eigenpairs_satisfy_the_dense_pencil() {
        let p = pencil();
        let (mass, stiffness) = dense(&p);
        let pairs = p.eigenpairs(|l| l.im > 0.0).expect("every pair passes");
        assert_eq!(pairs.len(), p.size());
        let norms = mass.norm_l2() + stiffness.norm_l2();
        for (lambda, eta) in &pairs {
            let s = -lambda * lambda;
            let residual = (0..p.size())
                .map(|i| (0..p.size()).map(|j| eta[j] * (stiffness[(i, j)] - s * mass[(i, j)])).sum::<c64>().norm_sqr())
                .sum::<f64>()
                .sqrt();
            assert!(residual <= 1e-12 * norms * (1.0 + s.norm()), "λ = {lambda}: residual {residual:e}");
        }
        let untouched = pairs.iter().find(|(l, _)| (-l * l - p.omega2[40]).norm() < 1e-9 * p.omega2[40]).expect("ω₄₀ stays");
        assert!((untouched.1[40].norm() - 1.0).abs() < 1e-12, "{:?}", untouched.1);
        assert_eq!(p.eigenvalues().unwrap().len(), 2 * p.size());
    }
}
