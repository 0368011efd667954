//! Static correction of a truncated modal basis ("residual flexibility"):
//! Ritz pairs of (K, M) in the span of (K − σM)⁻¹ B for a few load vectors
//! B, made M-orthogonal to the given modes. A response to the loads B at a
//! frequency well below the cutoff is the modal sum plus, to first order, the
//! static part the truncated modes miss; these vectors carry that part.
//!
//! After M-orthogonalisation the coupling Φᵀ K S vanishes exactly (with
//! S = (K − σM)⁻¹ B: Φᵀ(K − σM)S = ΦᵀB and ΦᵀMS = (Ω² − σ)⁻¹ΦᵀB), so the
//! augmented basis [Φ, S Y] still diagonalises K and M: everything built on
//! normal modes takes it unchanged.

use faer::{Mat, Par, Side};
use faer::sparse::SparseColMat;

use super::ldlt::ShiftInverter;
use super::pencil::Pencil;
use super::{EigenError, NormalModes};

/// A correction vector whose M-norm falls below this fraction of its norm
/// before orthogonalisation lies in the span of the modes and is dropped.
const DROP: f64 = 1e-8;

/// The residual-flexibility Ritz pairs for the columns of `loads`, shift
/// `sigma` below the lowest eigenvalue (K may be singular). Returns at most
/// `loads.ncols()` pairs, eigenvalues ascending.
pub fn residual_modes(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    modes: &NormalModes,
    loads: &Mat<f64>,
    sigma: f64,
) -> Result<NormalModes, EigenError> {
    let pencil = Pencil::new(k, m)?;
    let inverter = ShiftInverter::new(&pencil)?;
    let par = Par::rayon(0);
    let mut s = loads.clone();
    inverter.factorize(sigma, par)?.solve_in_place(s.as_mut(), par);
    let phi = &modes.vectors;
    let mut ms = Mat::zeros(s.nrows(), s.ncols());
    // Twice, as classical Gram–Schmidt needs for orthogonality to round-off.
    for _ in 0..2 {
        pencil.mul_m(s.as_ref(), ms.as_mut());
        let c = phi.transpose() * &ms;
        s -= phi * &c;
    }
    pencil.mul_m(s.as_ref(), ms.as_mut());
    let mut kept: Vec<Vec<f64>> = Vec::new();
    let mut kept_m: Vec<Vec<f64>> = Vec::new();
    for j in 0..s.ncols() {
        let mut v: Vec<f64> = s.col(j).iter().copied().collect();
        let mut mv: Vec<f64> = ms.col(j).iter().copied().collect();
        let before = dot(&v, &mv).max(0.0).sqrt();
        for (u, mu) in kept.iter().zip(&kept_m) {
            let c = dot(&v, mu);
            v.iter_mut().zip(u).for_each(|(x, y)| *x -= c * y);
            mv.iter_mut().zip(mu).for_each(|(x, y)| *x -= c * y);
        }
        let norm = dot(&v, &mv).max(0.0).sqrt();
        if norm > DROP * before && norm > 0.0 {
            v.iter_mut().for_each(|x| *x /= norm);
            mv.iter_mut().for_each(|x| *x /= norm);
            kept.push(v);
            kept_m.push(mv);
        }
    }
    let n = s.nrows();
    let basis = Mat::from_fn(n, kept.len(), |i, j| kept[j][i]);
    let mut kb = Mat::zeros(n, kept.len());
    pencil.mul_k(basis.as_ref(), kb.as_mut());
    let reduced = basis.transpose() * &kb;
    let reduced = Mat::from_fn(reduced.nrows(), reduced.ncols(), |i, j| 0.5 * (reduced[(i, j)] + reduced[(j, i)]));
    let evd = reduced
        .self_adjoint_eigen(Side::Lower)
        .map_err(|e| EigenError::NotConverged(format!("residual-flexibility Ritz problem: {e:?}")))?;
    let eigenvalues: Vec<f64> = (0..kept.len()).map(|i| evd.S()[i]).collect();
    Ok(NormalModes { eigenvalues, vectors: &basis * evd.U() })
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
