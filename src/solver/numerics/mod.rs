//! Linear algebra that knows nothing of railways: the eigen solvers of a symmetric pencil (K, M)
//! ([`eigen`]) and of a quadratic pencil M λ² + C λ + K ([`qep`]).
pub mod eigen;
pub mod qep;
