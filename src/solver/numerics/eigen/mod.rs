//! Eigen solvers for the model's symmetric pencil (K, M).
//!
//! - [`dense`]: all pairs of a small dense pencil.
//! - [`modes_below`]: all normal modes with ω² ≤ λ_max of a large sparse pencil, by spectrum slicing:
//!   the range is cut into slices whose mode counts are known from Sturm counts ([`count_below`]), and
//!   each slice is solved by shift-invert block Lanczos about a shift inside it, slices in parallel.
//!   A slice whose Lanczos run does not find exactly its Sturm count is an error, never a warning;
//!   [`verify_sturm`] repeats the global check on any result.
//! - [`CraigBampton`]: a component (the meshed wheelset) reduced to its boundary and its
//!   fixed-interface modes, so that [`modes_below`] solves a much smaller pencil; a
//!   [`ComponentCache`] keeps its interior basis for the next model with the same component.
//! - [`residual_modes`]: static-correction Ritz vectors that complete a truncated modal basis for
//!   given loads.
mod component_cache;
pub mod dense;
mod lanczos;
mod ldlt;
mod pencil;
mod residual;
mod slicing;
mod substructure;
#[cfg(test)]
mod test_problems;

pub use component_cache::ComponentCache;
pub use ldlt::count_below;
pub use residual::residual_modes;
pub use slicing::{
    modes_below, modes_below_with_report, verify_sturm, LanczosOptions, NormalModes, SliceReport, SolveReport,
};
pub use substructure::CraigBampton;

/// Why an eigen solve could not deliver its result.
#[derive(Debug, thiserror::Error)]
pub enum EigenError {
    #[error("matrix dimensions disagree: {0}")]
    Dimension(String),
    #[error("mass matrix is not positive definite")]
    MassNotPositive,
    #[error("eigen solver did not converge: {0}")]
    NotConverged(String),
    #[error("invalid input: {0}")]
    InvalidInput(String),
    #[error("{matrix} is not symmetric: |a_ij - a_ji| reaches {asymmetry:e} (largest entry {largest:e})")]
    NotSymmetric { matrix: &'static str, asymmetry: f64, largest: f64 },
    #[error("K - σM is singular at σ = {shift:e} and stayed singular after nudging σ")]
    SingularShift { shift: f64 },
    #[error(
        "{count} eigenvalues lie below σ = {shift:e} < 0: K is not positive semi-definite (or M not positive definite)"
    )]
    NotSemiDefinite { count: usize, shift: f64 },
    #[error("Sturm count expects {expected} modes in [{:e}, {:e}) but {found} were found", interval.0, interval.1)]
    MissingModes { expected: usize, found: usize, interval: (f64, f64) },
    #[error("mode {index} (ω² = {eigenvalue:e}) has relative residual {residual:e} > {tolerance:e}")]
    Residual { index: usize, eigenvalue: f64, residual: f64, tolerance: f64 },
    #[error("sparse factorisation failed: {0}")]
    Factorization(String),
}
