//! Dense QR of the balanced linearisation of a quadratic pencil: exact for any pencil, O(k³) (or
//! O((2k)³) with damping).

use faer::linalg::solvers::Solve;
use faer::{c64, Col, Mat};

use super::{check_traces, QepError, QuadraticPencil, Spectrum, RESIDUAL_TOLERANCE};

/// The pencil as a standard eigenproblem. Without damping the k × k M⁻¹K,
/// whose eigenvalues are s = −λ² with the same eigenvectors η; otherwise the
/// 2k × 2k companion matrix [[0, γI], [−M⁻¹K/γ, −M⁻¹C]] of the state
/// z = [γη; λη]. γ balances the two off-diagonal blocks, so that the QR
/// backward error ε‖A‖ stays near ε|λ|max instead of ε ω²max. Either is
/// then balanced (see [`Balanced`]).
enum Linearized {
    Undamped(Balanced),
    Damped { companion: Balanced, k: usize },
}

/// A matrix balanced by a diagonal similarity, B = D⁻¹ A D with D a power
/// of 2 per row (Parlett–Reinsch, the scaling of LAPACK's dgebal, without
/// its permutations): exact in floating point, same eigenvalues, and the
/// eigenvectors x = D y. faer's QR does not balance, and on the damped
/// curved model's companion matrix (scales from 0.25 to 2.7e8) its
/// iteration stalled: μ = 0.7 did not finish in 26 min; balanced, 22 s.
pub(super) struct Balanced {
    pub(super) matrix: Mat<f64>,
    scale: Vec<f64>,
}

impl Balanced {
    pub(super) fn new(mut a: Mat<f64>) -> Balanced {
        let n = a.nrows();
        let mut scale = vec![1.0; n];
        let mut changed = true;
        while changed {
            changed = false;
            for i in 0..n {
                let column = (0..n).filter(|&r| r != i).map(|r| a[(r, i)].powi(2)).sum::<f64>().sqrt();
                let row = (0..n).filter(|&c| c != i).map(|c| a[(i, c)].powi(2)).sum::<f64>().sqrt();
                if column == 0.0 || row == 0.0 || !(column + row).is_finite() {
                    continue;
                }
                let (mut f, mut c, mut r) = (1.0, column, row);
                while c < r / 2.0 {
                    (f, c, r) = (f * 2.0, c * 2.0, r / 2.0);
                }
                while c >= 2.0 * r {
                    (f, c, r) = (f / 2.0, c / 2.0, r * 2.0);
                }
                // Only a clear gain, so that the sweeps end.
                if c + r < 0.95 * (column + row) {
                    changed = true;
                    scale[i] *= f;
                    for j in 0..n {
                        a[(i, j)] /= f;
                        a[(j, i)] *= f;
                    }
                }
            }
        }
        Balanced { matrix: a, scale }
    }

    /// The eigenvector x = D y of the original matrix, first `y.nrows()` entries.
    pub(super) fn restore(&self, y: faer::ColRef<'_, c64>) -> Col<c64> {
        Col::from_fn(y.nrows(), |i| y[i] * self.scale[i])
    }
}

fn linearize(p: &QuadraticPencil) -> Result<Linearized, QepError> {
    let k = p.mass.nrows();
    let matrices = [&p.mass, &p.damping, &p.stiffness];
    if matrices.iter().any(|m| m.nrows() != k || m.ncols() != k) {
        return Err(QepError::Shape);
    }
    if matrices.iter().any(|m| (0..k).any(|j| (0..k).any(|i| !m[(i, j)].is_finite()))) {
        return Err(QepError::NonFinite);
    }
    let lu = p.mass.partial_piv_lu();
    let u = lu.U();
    let (lo, hi) = (0..k).map(|i| u[(i, i)].abs()).fold((f64::INFINITY, 0.0f64), |(lo, hi), d| (lo.min(d), hi.max(d)));
    if k > 0 && !(lo > 1e-12 * hi) {
        return Err(QepError::SingularMass);
    }
    let mk = lu.solve(&p.stiffness);
    if (0..k).all(|j| (0..k).all(|i| p.damping[(i, j)] == 0.0)) {
        return Ok(Linearized::Undamped(Balanced::new(mk)));
    }
    let mc = lu.solve(&p.damping);
    let (companion, _) = companion(k, mk.norm_l2(), |i, j| mk[(i, j)], |i, j| mc[(i, j)]);
    Ok(Linearized::Damped { companion: Balanced::new(companion), k })
}

/// The companion matrix [[0, γI], [−K̂/γ, −Ĉ]] (state [γx; λx]) of the monic
/// pencil λ² I + λ Ĉ + K̂, and γ = √(size / √k), from a norm of K̂ so that
/// its two block rows have like scales (γ = 1 where that is not finite or zero).
pub(super) fn companion(
    k: usize,
    size: f64,
    stiffness: impl Fn(usize, usize) -> f64,
    damping: impl Fn(usize, usize) -> f64,
) -> (Mat<f64>, f64) {
    let gamma = match (size / (k as f64).sqrt().max(1.0)).sqrt() {
        g if g.is_finite() && g > 0.0 => g,
        _ => 1.0,
    };
    let matrix = Mat::from_fn(2 * k, 2 * k, |i, j| match (i < k, j < k) {
        (true, true) => 0.0,
        (true, false) => f64::from(j - k == i) * gamma,
        (false, true) => -stiffness(i - k, j) / gamma,
        (false, false) => -damping(i - k, j - k),
    });
    (matrix, gamma)
}

/// Eigenvalues λ of (M λ² + C λ + K) φ = 0: without damping from the k × k
/// problem M⁻¹K φ = −λ² φ; otherwise from the 2k companion form (about eight
/// times the work). The spectrum is checked against the traces.
pub fn quadratic_eigenvalues(p: &QuadraticPencil) -> Result<Vec<c64>, QepError> {
    match linearize(p)? {
        Linearized::Undamped(mk) => {
            let squares = mk.matrix.eigenvalues().map_err(not_converged)?;
            check_spectrum(&mk.matrix, &squares)?;
            Ok(squares.into_iter().flat_map(square_roots).collect())
        }
        Linearized::Damped { companion, .. } => {
            let values = companion.matrix.eigenvalues().map_err(not_converged)?;
            check_spectrum(&companion.matrix, &values)?;
            Ok(values)
        }
    }
}

/// All eigenvalues, and those that `wanted` selects each with its right
/// eigenvector η (unit 2-norm), from one dense eigendecomposition of the linearisation
/// (values and vectors cost about 1.5–2 times the values alone). The
/// spectrum is checked against the traces and every returned pair by its
/// residual; a pair that fails it gets its vector by inverse iteration.
pub fn quadratic_eigenpairs(p: &QuadraticPencil, wanted: impl Fn(c64) -> bool) -> Result<Spectrum, QepError> {
    let unit = |v: Col<c64>| {
        let norm = v.norm_l2();
        Col::from_fn(v.nrows(), |i| v[i] / norm)
    };
    let (values, pairs): (Vec<c64>, Vec<(c64, Col<c64>)>) = match linearize(p)? {
        Linearized::Undamped(mk) => {
            let evd = mk.matrix.eigen().map_err(not_converged)?;
            let squares: Vec<c64> = (0..mk.matrix.nrows()).map(|j| evd.S()[j]).collect();
            check_spectrum(&mk.matrix, &squares)?;
            let roots: Vec<(usize, c64)> =
                squares.iter().enumerate().flat_map(|(j, &s)| square_roots(s).map(|l| (j, l))).collect();
            let pairs = roots
                .iter()
                .filter(|&&(_, l)| wanted(l))
                .map(|&(j, l)| (l, unit(mk.restore(evd.U().col(j)))))
                .collect();
            (roots.into_iter().map(|(_, l)| l).collect(), pairs)
        }
        Linearized::Damped { companion, k } => {
            let evd = companion.matrix.eigen().map_err(not_converged)?;
            let values: Vec<c64> = (0..2 * k).map(|j| evd.S()[j]).collect();
            check_spectrum(&companion.matrix, &values)?;
            // z = [γη; λη]: the upper half is η up to scale.
            let pairs = (0..2 * k)
                .filter(|&j| wanted(values[j]))
                .map(|j| (values[j], unit(companion.restore(evd.U().col(j).subrows(0, k)))))
                .collect();
            (values, pairs)
        }
    };
    // A vector of a close pair (the two rails' twin modes) can come out of
    // the back-substitution with a backward error far above round-off; it
    // is recomputed by inverse iteration, which checks its own residual.
    let residual = residuals(p, &pairs);
    let pairs = pairs
        .into_iter()
        .zip(residual)
        .map(|((lambda, eta), r)| {
            if r <= RESIDUAL_TOLERANCE {
                Ok((lambda, eta))
            } else {
                quadratic_eigenvector(p, lambda).map(|eta| (lambda, eta))
            }
        })
        .collect::<Result<_, _>>()?;
    Ok(Spectrum { values, pairs })
}

/// ±√(−s): the two λ of one eigenvalue s of M⁻¹K.
fn square_roots(s: c64) -> [c64; 2] {
    let l = (-s).sqrt();
    [l, -l]
}

fn not_converged(e: faer::linalg::evd::EvdError) -> QepError {
    QepError::NotConverged(format!("dense eigen solve: {e:?}"))
}

/// Σλ = tr A and Σλ² = tr A² hold for any square A. faer reports only
/// non-finite input as a failure; an unconverged QR iteration would leave
/// unreduced blocks whose diagonal still sums to tr A but whose squares miss
/// tr A², so both sums are checked (O(n²), against the size of their terms).
fn check_spectrum(a: &Mat<f64>, values: &[c64]) -> Result<(), QepError> {
    let n = a.nrows();
    let trace: f64 = (0..n).map(|i| a[(i, i)]).sum();
    let (mut trace2, mut trace2_scale) = (0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            trace2 += a[(i, j)] * a[(j, i)];
            trace2_scale += (a[(i, j)] * a[(j, i)]).abs();
        }
    }
    if values.len() != n {
        return Err(QepError::NotConverged(format!(
            "dense eigen solve: {} eigenvalues of a {n} × {n} matrix",
            values.len()
        )));
    }
    check_traces(trace, trace2, trace2_scale, values)
}

/// The relative backward error of each pair (see `RESIDUAL_TOLERANCE`), with
/// the pencil applied to all vectors at once (three real matrix products).
pub(crate) fn residuals(p: &QuadraticPencil, pairs: &[(c64, Col<c64>)]) -> Vec<f64> {
    let (k, w) = (p.mass.nrows(), pairs.len());
    // [Re V, Im V]
    let v = Mat::from_fn(k, 2 * w, |i, j| if j < w { pairs[j].1[i].re } else { pairs[j - w].1[i].im });
    let (mv, cv, kv) = (&p.mass * &v, &p.damping * &v, &p.stiffness * &v);
    let (norm_m, norm_c, norm_k) = (p.mass.norm_l2(), p.damping.norm_l2(), p.stiffness.norm_l2());
    pairs
        .iter()
        .enumerate()
        .map(|(j, (lambda, eta))| {
            let at = |x: &Mat<f64>, i: usize| c64::new(x[(i, j)], x[(i, j + w)]);
            let residual = (0..k)
                .map(|i| (lambda * lambda * at(&mv, i) + lambda * at(&cv, i) + at(&kv, i)).norm_sqr())
                .sum::<f64>()
                .sqrt();
            residual / ((lambda.norm_sqr() * norm_m + lambda.norm() * norm_c + norm_k) * eta.norm_l2())
        })
        .collect()
}

/// The right eigenvector η of P(λ) = M λ² + C λ + K for a computed
/// eigenvalue λ, by inverse iteration (one LU of P(λ), two solves), with a
/// relative residual check.
pub fn quadratic_eigenvector(p: &QuadraticPencil, lambda: c64) -> Result<Col<c64>, QepError> {
    let k = p.mass.nrows();
    let pencil = Mat::from_fn(k, k, |i, j| {
        lambda * lambda * p.mass[(i, j)] + lambda * p.damping[(i, j)] + c64::new(p.stiffness[(i, j)], 0.0)
    });
    // A start vector with no special relation to the modes.
    let start = Col::from_fn(k, |i| c64::new(1.0 + (i as f64 * 0.618).fract(), 0.0));
    let x = inverse_iteration(&pencil, start, lambda)?;
    let residual = (&pencil * &x).norm_l2() / pencil.norm_l2();
    if !(residual < 1e-8) {
        return Err(QepError::NotConverged(format!("eigenvector at λ = {lambda}: relative residual {residual:.1e}")));
    }
    Ok(x)
}

/// Two steps of inverse iteration with the matrix P(λ) from `start` (one LU),
/// unit 2-norm; an error where a step is not finite.
pub(super) fn inverse_iteration(pencil: &Mat<c64>, start: Col<c64>, lambda: c64) -> Result<Col<c64>, QepError> {
    let lu = pencil.partial_piv_lu();
    let mut x = start;
    for _ in 0..2 {
        x = lu.solve(&x);
        let norm = x.norm_l2();
        if !(norm.is_finite() && norm > 0.0) {
            return Err(QepError::NotConverged(format!("inverse iteration at λ = {lambda}")));
        }
        x *= faer::Scale(c64::new(1.0 / norm, 0.0));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A = [[1, 1e8], [1e-8, 1]]: eigenvalues 0 and 2 by hand, (1 − λ)² = 1.
    /// Balancing evens the off-diagonal pair (to within the factor 4 that
    /// powers of 2 allow), keeps the eigenvalues, and `restore` maps B's
    /// eigenvectors back to A's.
    #[test]
    fn balancing_keeps_the_closed_form_spectrum_and_restores_vectors() {
        let a = Mat::from_fn(2, 2, |i, j| [[1.0, 1e8], [1e-8, 1.0]][i][j]);
        let b = Balanced::new(a.clone());
        let (upper, lower) = (b.matrix[(0, 1)].abs(), b.matrix[(1, 0)].abs());
        assert!(upper.max(lower) / upper.min(lower) <= 4.0, "off-diagonals {upper:e}, {lower:e}");
        assert!(b.scale.iter().all(|d| d.log2().fract() == 0.0), "powers of 2: {:?}", b.scale);
        let evd = b.matrix.eigen().unwrap();
        let mut values: Vec<f64> = (0..2).map(|j| evd.S()[j].re).collect();
        values.sort_by(f64::total_cmp);
        assert!(values[0].abs() < 1e-12 && (values[1] - 2.0).abs() < 1e-12, "{values:?}");
        for j in 0..2 {
            let x = b.restore(evd.U().col(j));
            let lambda = evd.S()[j];
            let residual = (0..2)
                .map(|i| ((0..2).map(|c| x[c] * a[(i, c)]).sum::<c64>() - lambda * x[i]).norm())
                .fold(0.0, f64::max);
            assert!(residual <= 1e-12 * x.norm_l2() * 1e8, "A x - λ x = {residual:e}");
        }
    }

    fn pencil_2x2(mass: [[f64; 2]; 2], damping: f64) -> QuadraticPencil {
        QuadraticPencil {
            mass: Mat::from_fn(2, 2, |i, j| mass[i][j]),
            damping: Mat::from_fn(2, 2, |i, j| if i == j { damping } else { 0.0 }),
            stiffness: Mat::from_fn(2, 2, |i, j| [[4.0e6, -1.0e6], [-1.0e6, 2.0e6]][i][j]),
        }
    }

    /// A projected mass matrix of rank 1 (two equal rows) is the one-line
    /// `SingularMass` error of both solves, damped or not.
    #[test]
    fn singular_projected_mass_is_a_clear_error() {
        for damping in [0.0, 10.0] {
            let pencil = pencil_2x2([[1.0, 2.0], [1.0, 2.0]], damping);
            for e in [quadratic_eigenvalues(&pencil).unwrap_err(), quadratic_eigenpairs(&pencil, |_| true).unwrap_err()]
            {
                assert!(matches!(e, QepError::SingularMass), "{e:?}");
                assert!(!e.to_string().contains('\n') && e.to_string().contains("singular"), "{e}");
            }
        }
    }

    #[test]
    fn non_finite_pencil_is_a_clear_error() {
        let mut pencil = pencil_2x2([[1.0, 0.0], [0.0, 1.0]], 0.0);
        pencil.stiffness[(1, 0)] = f64::NAN;
        let e = quadratic_eigenvalues(&pencil).unwrap_err().to_string();
        assert!(e.contains("non-finite"), "{e}");
    }

    /// What a QR iteration that stopped early reports: the diagonal of an
    /// unreduced block as its eigenvalues. Their sum is still tr A, their
    /// squares are not tr A²: the check must fail, and pass on the true ones.
    #[test]
    fn spectrum_check_rejects_an_unconverged_block() {
        let a = Mat::from_fn(3, 3, |i, j| [[2.0, 3.0, 0.5], [-4.0, 1.0, 0.25], [0.0, 0.0, 5.0]][i][j]);
        // The upper 2 × 2 block has eigenvalues (3 ± i√47)/2.
        let root = 47f64.sqrt() / 2.0;
        let exact = [c64::new(1.5, root), c64::new(1.5, -root), c64::new(5.0, 0.0)];
        check_spectrum(&a, &exact).unwrap();
        let diagonal = [c64::new(2.0, 0.0), c64::new(1.0, 0.0), c64::new(5.0, 0.0)];
        let e = check_spectrum(&a, &diagonal).unwrap_err();
        assert!(matches!(e, QepError::NotConverged(_)), "{e:?}");
        assert!(e.to_string().contains("trace"), "{e}");
        let missing = check_spectrum(&a, &exact[..2]).unwrap_err();
        assert!(matches!(missing, QepError::NotConverged(_)), "{missing:?}");
    }
}
