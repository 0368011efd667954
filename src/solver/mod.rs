//! The solver, in the order the data flows through it:
//!
//! - [`scenario`]: the inputs (a TOML file and `--set` overrides), validated, and
//!   [`scenario::keys`], which says which keys change the structure and which only the complex step.
//! - [`model`]: the finite element model: rail section (its outline, triangle mesh and warping) and
//!   track layout, the solid rail segment and its couplings to the beams, the wheelset's geometry and
//!   mesh, element matrices ([`model::elements`]: Timoshenko beams, quadratic solids), contacts, the
//!   static contact forces, global assembly and the contact ties.
//! - [`numerics`]: railway-free linear algebra: the symmetric eigen solvers ([`numerics::eigen`]) and
//!   the quadratic eigenvalue problem ([`numerics::qep`]: dense QR of the balanced linearisation and the
//!   secular equation of a diagonal-plus-low-rank pencil).
//! - [`analysis`]: the paper's steps 3 and 4 on a model: the tied normal modes, the projection basis,
//!   Yuan's friction elimination, the complex eigenvalues and what is read from them, the threshold
//!   search, and a two-degree-of-freedom reference model.
pub mod analysis;
pub mod model;
pub mod numerics;
pub mod scenario;
