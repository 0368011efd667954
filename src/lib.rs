//! railmodes: friction-induced unstable vibration modes of a wheelset–track
//! system, after the finite element study of rail corrugation by Chen et al.
//! (saturated creep forces F = μN coupling a wheelset to its rails).
//!
//! The data flows through the modules in this order:
//!
//! - [`solver`]: scenario (inputs) → finite element model (rails, sleeper
//!   supports, wheelset, contacts, static contact forces) → numerics (symmetric
//!   and quadratic eigen solvers) → the paper's analysis steps (tied normal
//!   modes, Yuan's friction elimination projected on them, complex eigenvalues,
//!   stability, threshold).
//! - [`render`]: the model made drawable ([`render::surface`]) and the wgpu
//!   renderer that animates a complex mode on it, on screen or off-screen.
//! - [`study`]: sweeps over scenario keys, the threshold search, and the
//!   paper's report.
//! - [`export`]: what leaves the program as files: matrices, the solution as
//!   JSON/CSV, ABAQUS/CalculiX decks, ParaView files, animation frames.
//! - [`output`]: atomic files and staged directories that every writer uses.
//! - [`cli`] and [`viewer`]: the command line and the interactive viewer, both
//!   thin layers over the library.
// `!(x > tol)` is the house guard against NaN: unlike `x <= tol` it is true
// for a NaN, so a non-finite value fails the check instead of passing it.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
pub mod cli;
pub mod export;
pub mod output;
pub mod render;
pub mod solver;
pub mod study;
#[cfg(feature = "viewer")]
pub mod viewer;
