//! railmodes: friction-induced unstable vibration modes of a wheelset–track
//! system, after the finite element study of rail corrugation in
//! `../shared/reference/paper.txt`.
//!
//! Data flows scenario → [`solver::model`] (assembly) → [`solver::modes`]
//! (normal modes of the tied system) → command-line reports and exports.
pub mod cli;
pub mod export;
pub mod output;
pub mod render;
pub mod solver;
pub mod study;
#[cfg(feature = "viewer")]
pub mod viewer;
