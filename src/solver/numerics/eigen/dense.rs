//! Dense generalized symmetric eigenproblem K φ = ω² M φ for small models
//! (element tests, benchmarks, projected problems).

use faer::{Mat, MatRef, Side};

use super::EigenError;

/// All eigenpairs of K φ = λ M φ with M symmetric positive definite, by
/// Cholesky M = L Lᵀ and the standard problem L⁻¹ K L⁻ᵀ. Eigenvalues ascend;
/// eigenvectors are M-orthonormal (φᵀ M φ = I).
pub fn generalized_symmetric(k: &Mat<f64>, m: &Mat<f64>) -> Result<(Vec<f64>, Mat<f64>), EigenError> {
    let n = k.nrows();
    if k.ncols() != n || m.nrows() != n || m.ncols() != n {
        return Err(EigenError::Dimension(format!("K is {}x{}, M is {}x{}", n, k.ncols(), m.nrows(), m.ncols())));
    }
    let llt = m.llt(Side::Lower).map_err(|_| EigenError::MassNotPositive)?;
    let l = llt.L();
    // A = L⁻¹ K L⁻ᵀ: solve L X = K, then L Aᵀ = Xᵀ (A symmetric).
    let mut x = k.clone();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut a = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(a.as_mut());
    // faer's divide-and-conquer symmetric solver is not scale-invariant: on
    // raw FE matrices (‖A‖ ~ 1e12) its residuals reached 1e-4 ‖A‖ unscaled.
    let (values, mut phi) = symmetric_eigen(symmetric_part(a).as_ref())?;
    // φ = L⁻ᵀ y.
    l.transpose().solve_upper_triangular_in_place(phi.as_mut());
    Ok((values, phi))
}

/// Eigenvalues (ascending) and orthonormal eigenvectors of a small symmetric matrix. The matrix
/// is scaled to unit largest entry first: faer's dense solver converges to an absolute rather
/// than relative threshold, and the projected matrices here have entries of order 1/(λ − σ),
/// far below 1 (unscaled, T S − S Θ came out ~1e-9 ‖T‖), or far above it (raw FE matrices).
pub(crate) fn symmetric_eigen(a: MatRef<'_, f64>) -> Result<(Vec<f64>, Mat<f64>), EigenError> {
    let scale = a.norm_max();
    if !(scale > 0.0) {
        return Ok((vec![0.0; a.nrows()], Mat::identity(a.nrows(), a.ncols())));
    }
    let scaled = Mat::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] / scale);
    let evd = scaled
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::NotConverged(format!("dense symmetric eigenproblem: {e:?}")))?;
    Ok(((0..a.nrows()).map(|i| evd.S()[i] * scale).collect(), evd.U().to_owned()))
}

/// (A + Aᵀ)/2: a computed product that is symmetric in exact arithmetic, made so to round-off.
pub(crate) fn symmetric_part(a: Mat<f64>) -> Mat<f64> {
    Mat::from_fn(a.nrows(), a.ncols(), |i, j| 0.5 * (a[(i, j)] + a[(j, i)]))
}

#[cfg(test)]
mod tests {
    use super::super::lanczos::Random;
    use super::*;

    /// faer's dense symmetric solver loses relative accuracy on matrices with small entries (on a
    /// random 200×200 matrix scaled by 1e-8: ‖AU − US‖ ≈ 1e-8 ‖A‖); the scaled wrapper must not.
    /// Independent check: the eigen-equation residual itself.
    #[test]
    fn symmetric_eigen_is_accurate_for_tiny_entries() {
        let n = 120;
        let mut rng = Random::new(3);
        let b = Mat::from_fn(n, n, |_, _| rng.uniform() - 0.5);
        let a = Mat::from_fn(n, n, |i, j| 1e-10 * (b[(i, j)] + b[(j, i)]));
        let (values, vectors) = symmetric_eigen(a.as_ref()).unwrap();
        let lambda = Mat::from_fn(n, n, |i, j| if i == j { values[i] } else { 0.0 });
        let residual = &a * &vectors - &vectors * &lambda;
        assert!(residual.norm_max() < 1e-13 * a.norm_max(), "{:e}", residual.norm_max() / a.norm_max());
        assert!(values.windows(2).all(|w| w[0] <= w[1]));
    }

    /// Fixed–fixed chain of n equal masses and n+1 equal springs: closed form
    /// ω_j² = 4 k/m sin²(j π / (2 (n + 1))). The long stiff chain takes faer's
    /// divide-and-conquer path (n ≥ 128) at FE-like magnitudes.
    #[test]
    fn spring_mass_chain_matches_closed_form() {
        chain_matches_closed_form(12, 3.0e6, 2.5);
        chain_matches_closed_form(300, 2.0e12, 0.3);
    }

    fn chain_matches_closed_form(n: usize, ks: f64, ms: f64) {
        let k = Mat::from_fn(n, n, |i, j| {
            if i == j {
                2.0 * ks
            } else if i.abs_diff(j) == 1 {
                -ks
            } else {
                0.0
            }
        });
        let m = Mat::from_fn(n, n, |i, j| if i == j { ms } else { 0.0 });
        let (values, phi) = generalized_symmetric(&k, &m).unwrap();
        for (j, &v) in values.iter().enumerate() {
            let s = ((j + 1) as f64 * std::f64::consts::PI / (2.0 * (n + 1) as f64)).sin();
            let exact = 4.0 * ks / ms * s * s;
            assert!((v - exact).abs() < 1e-9 * exact, "mode {j}: {v} vs {exact}");
        }
        let gram = phi.transpose() * &m * &phi;
        for i in 0..n {
            for j in 0..n {
                let expect = if i == j { 1.0 } else { 0.0 };
                assert!((gram[(i, j)] - expect).abs() < 1e-9);
            }
        }
    }
}
