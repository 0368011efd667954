//! The quadratic eigenvalue problem (M λ² + C λ + K) φ = 0 of a projected friction pencil, with the
//! checks every solver of it applies: the eigenvalues against the traces of the linearisation and each
//! returned pair by its backward error.
//!
//! - [`dense`]: any pencil, by faer's QR of the balanced linearisation (M⁻¹K without damping, the
//!   companion form with it).
//! - [`secular`]: a pencil that is diagonal plus low rank (no dampers), by the roots of its secular
//!   equation.
//! - [`diagonal`]: a damped pencil as a low-rank change of a symmetric base diagonalised once, by
//!   the roots of the secular equation in the base's eigenvectors.
mod aberth;
pub mod dense;
pub mod diagonal;
mod pole_sums;
pub mod secular;

use faer::{c64, Col, Mat};

pub use dense::{quadratic_eigenpairs, quadratic_eigenvalues, quadratic_eigenvector};
pub use diagonal::DampedPencil;
pub use secular::LowRankPencil;

/// The projected quadratic eigenproblem (M λ² + C λ + K) φ = 0.
pub struct QuadraticPencil {
    pub mass: Mat<f64>,
    pub damping: Mat<f64>,
    pub stiffness: Mat<f64>,
}

/// Every eigenvalue of a pencil, and the eigenpairs a selection asked for
/// (η of unit 2-norm): a solver that filters keeps what it left out in view.
#[derive(Clone, Debug)]
pub struct Spectrum {
    pub values: Vec<c64>,
    pub pairs: Vec<(c64, Col<c64>)>,
}

/// Why a quadratic eigen solve could not deliver its result.
#[derive(Debug, thiserror::Error)]
pub enum QepError {
    #[error("the projected M, C and K must be square and of one size")]
    Shape,
    #[error("the projected pencil has non-finite entries")]
    NonFinite,
    #[error("the projected mass matrix is singular (friction coefficient too large for this contact geometry?)")]
    SingularMass,
    #[error("eigen solve did not converge: {0}")]
    NotConverged(String),
}

/// Relative backward error ‖P(λ)η‖ / ((|λ|²‖M‖ + |λ|‖C‖ + ‖K‖) ‖η‖) above
/// which a computed eigenpair is rejected. A backward-stable dense solve of
/// the balanced linearisation gives ~1e-13; this flags a wrong pair, not
/// round-off.
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// Relative mismatch of Σλ and Σλ² against tr A and tr A² above which the
/// computed spectrum is rejected (see `check_spectrum`).
const TRACE_TOLERANCE: f64 = 1e-8;

/// Σλ against `trace` and Σλ² against `trace2`, relative to Σ|λ| and
/// max(Σ|λ|², `trace2_scale`) (the size of the terms of tr A²).
pub fn check_traces(trace: f64, trace2: f64, trace2_scale: f64, values: &[c64]) -> Result<(), QepError> {
    let sum: c64 = values.iter().sum();
    let sum2: c64 = values.iter().map(|l| l * l).sum();
    let scale: f64 = values.iter().map(|l| l.norm()).sum();
    let scale2: f64 = values.iter().map(|l| l.norm_sqr()).sum::<f64>().max(trace2_scale);
    let (miss, miss2) = ((sum - trace).norm(), (sum2 - trace2).norm());
    if !(miss <= TRACE_TOLERANCE * scale && miss2 <= TRACE_TOLERANCE * scale2) {
        return Err(QepError::NotConverged(format!(
            "eigen solve: {} eigenvalues miss the trace by {:.1e} and the trace of the square by {:.1e} (relative)",
            values.len(),
            miss / scale.max(f64::MIN_POSITIVE),
            miss2 / scale2.max(f64::MIN_POSITIVE)
        )));
    }
    Ok(())
}

/// Test pencils' entries, the same in every run, and the comparison of
/// two spectra.
#[cfg(test)]
pub(crate) mod test_numbers {
    use faer::c64;

    /// Each of `roots` matched to the nearest not yet matched value of
    /// `reference` (one for one), with its distance to it.
    pub fn matched_one_for_one(roots: &[c64], reference: &[c64]) -> Vec<(c64, f64)> {
        assert_eq!(roots.len(), reference.len(), "spectra of different sizes");
        let mut unmatched = reference.to_vec();
        roots
            .iter()
            .map(|&r| {
                let (i, d) = unmatched
                    .iter()
                    .enumerate()
                    .map(|(i, l)| (i, (l - r).norm()))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .expect("as many reference values as roots");
                unmatched.swap_remove(i);
                (r, d)
            })
            .collect()
    }

    /// Deterministic numbers in [−1, 1).
    pub fn numbers(seed: u64) -> impl FnMut() -> f64 {
        let mut state = seed;
        move || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }
}
