//! Element matrices: 3D Timoshenko beams for the rails ([`beam`]) and quadratic solids (20-node
//! hexahedra, 15-node wedges) for the wheelset ([`solid`]).
pub mod beam;
pub mod solid;
