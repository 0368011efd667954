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

use faer::sparse::SparseColMat;
use faer::{Mat, Par};

use super::dense::{symmetric_eigen, symmetric_part};
use super::ldlt::ShiftInverter;
use super::pencil::Pencil;
use super::{EigenError, NormalModes};

/// A combination of the correction vectors whose M-norm falls below this
/// fraction of its norm before orthogonalisation lies in the span of the
/// modes (or of the other corrections) and is dropped.
const DROP: f64 = 1e-6;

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
    ritz_completion(&pencil, modes, s)
}

/// The Ritz pairs of the pencil in span(`s`) M-orthogonal to `modes`: the
/// columns of `s` (the solved static responses) M-orthogonalised against the
/// modes, M-orthonormalised among themselves (dropping the dependent
/// combinations), then diagonalised on K. Dense blocks throughout, so that
/// hundreds of columns cost a few matrix products.
pub(crate) fn ritz_completion(
    pencil: &Pencil<'_>,
    modes: &NormalModes,
    mut s: Mat<f64>,
) -> Result<NormalModes, EigenError> {
    let par = Par::rayon(0);
    let n = s.nrows();
    let phi = &modes.vectors;
    let mut ms = Mat::zeros(n, s.ncols());
    pencil.mul_m(s.as_ref(), ms.as_mut(), par);
    // With fewer modes than corrections, MΦ is formed once and M S is kept up to date by dense
    // updates; otherwise M S is recomputed after each projection (the cheaper of the two).
    let m_phi = (phi.ncols() <= s.ncols()).then(|| {
        let mut m_phi = Mat::zeros(n, phi.ncols());
        pencil.mul_m(phi.as_ref(), m_phi.as_mut(), par);
        m_phi
    });
    // Unit M-norm columns, so that the Gram matrix below measures what survives the projection.
    for j in 0..s.ncols() {
        let norm = s.col(j).transpose() * ms.col(j);
        if norm > 0.0 {
            let scale = 1.0 / norm.sqrt();
            s.col_mut(j).iter_mut().for_each(|x| *x *= scale);
            ms.col_mut(j).iter_mut().for_each(|x| *x *= scale);
        }
    }
    // Project out Φ, then M-orthonormalise by the Gram matrix's eigenvectors; the second round
    // restores orthogonality to Φ and among the columns to round-off (classical Gram–Schmidt
    // needs two passes).
    for round in 0..2 {
        let c = phi.transpose() * &ms;
        s -= phi * &c;
        match &m_phi {
            Some(m_phi) => ms -= m_phi * &c,
            None => pencil.mul_m(s.as_ref(), ms.as_mut(), par),
        }
        let (gram, vectors) = symmetric_eigen((symmetric_part(s.transpose() * &ms)).as_ref())?;
        let floor = if round == 0 { DROP * DROP } else { 0.0 };
        let kept: Vec<usize> = (0..gram.len()).filter(|&i| gram[i] > floor).collect();
        let scaled = Mat::from_fn(gram.len(), kept.len(), |i, c| vectors[(i, kept[c])] / gram[kept[c]].sqrt());
        s = &s * &scaled;
        ms = &ms * &scaled;
    }
    let mut ks = Mat::zeros(n, s.ncols());
    pencil.mul_k(s.as_ref(), ks.as_mut(), par);
    let (eigenvalues, vectors) = symmetric_eigen(symmetric_part(s.transpose() * &ks).as_ref())?;
    Ok(NormalModes { eigenvalues, vectors: &s * &vectors })
}
