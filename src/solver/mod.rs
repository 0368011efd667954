//! Finite element model of the wheelset–track system and its modes.
//!
//! The modules follow the data: the scenario (inputs) → material, rail
//! section and wheelset geometry → element matrices (Timoshenko beams for the
//! rails, quadratic solids for the wheelset) → contact directions and the
//! static contact forces → global assembly and the contact ties → the eigen
//! solvers → the normal modes of the tied system (`modes`, kept as a
//! projection basis by `basis`) → the friction
//! coupling and complex eigenvalues (`complex`, its undamped fast path
//! `secular`, and `stability`).
pub mod analysis;
pub mod assembly;
pub mod basis;
pub mod beam;
pub mod constraints;
pub mod complex;
pub mod contact;
pub mod eigen;
pub mod material;
pub mod model;
pub mod modes;
pub mod scenario;
pub mod secular;
pub mod section;
pub mod stability;
pub mod solid;
pub mod statics;
pub mod threshold;
pub mod timings;
pub mod track;
pub mod two_dof;
#[cfg(test)]
mod verification;
pub mod wheelset;
