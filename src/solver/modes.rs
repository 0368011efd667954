//! The paper's step (3): normal modes of the tied, frictionless system (rail
//! ends hinged, normal displacements tied at each contact) up to the cutoff,
//! with each mode's share of kinetic energy in the high rail, the low rail and
//! the wheelset.

use faer::sparse::SparseColMat;
use faer::Mat;
use rayon::prelude::*;

use super::constraints::{ConstraintError, DofReduction};
use super::eigen::{modes_below_with_report, EigenError, LanczosOptions, NormalModes, SolveReport};
use super::model::{Model, Part};
use super::timings::Timings;

/// The tied system's symmetric pencil on the reduced DOFs.
pub struct TiedSystem {
    pub reduction: DofReduction,
    pub stiffness: SparseColMat<usize, f64>,
    pub mass: SparseColMat<usize, f64>,
    /// Tᵀ C_g T per damper group (`assembly::DamperGroup::ALL` order).
    pub damping_groups: Vec<SparseColMat<usize, f64>>,
}

impl TiedSystem {
    /// Eliminates the fixed DOFs and one wheel DOF per contact tie.
    pub fn new(model: &Model) -> Result<Self, ConstraintError> {
        let parts = model.dof_parts();
        let reduction = DofReduction::new(model.ndof, &model.fixed_dofs, &model.contact_ties(), |d| {
            parts[d] == Part::Wheelset
        })?;
        Ok(TiedSystem {
            stiffness: reduction.reduce(&model.matrices.stiffness),
            mass: reduction.reduce(&model.matrices.mass),
            damping_groups: model.matrices.damping_groups.iter().map(|g| reduction.reduce(g)).collect(),
            reduction,
        })
    }
}

/// Normal modes with their kinetic-energy shares.
pub struct NormalModeAnalysis {
    pub modes: NormalModes,
    /// Where the eigen solver's time went (slices, factorisations).
    pub report: SolveReport,
    /// Per mode: share of kinetic energy in [high rail, low rail, wheelset]
    /// (sums to 1).
    pub energy_shares: Vec<[f64; 3]>,
}

#[derive(Debug, thiserror::Error)]
pub enum ModesError {
    #[error("contact ties: {0}")]
    Constraint(#[from] ConstraintError),
    #[error("normal modes: {0}")]
    Eigen(#[from] EigenError),
}

impl NormalModeAnalysis {
    pub fn run(model: &Model, tied: &TiedSystem, timings: &mut Timings) -> Result<Self, ModesError> {
        let options = LanczosOptions::default();
        let (modes, report) = timings.time("normal modes", || {
            modes_below_with_report(&tied.stiffness, &tied.mass, model.scenario.cutoff_omega2(), &options)
        })?;
        let energy_shares = timings.time("energy shares", || energy_shares(model, tied, &modes.vectors));
        Ok(NormalModeAnalysis { modes, report, energy_shares })
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.eigenvalues.iter().map(|&w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }
}

/// Share of kinetic energy uᵀ M_p u per part p for u = T φ with
/// φᵀ (Tᵀ M T) φ = 1. The mass matrix has no entries between parts (each
/// element belongs to one part), and every rail DOF is either fixed or kept as
/// it is by T, so each rail's share is read off the reduced vector through
/// the rail's own (small, banded) mass block; the wheelset has the rest.
fn energy_shares(model: &Model, tied: &TiedSystem, vectors: &Mat<f64>) -> Vec<[f64; 3]> {
    let parts = model.dof_parts();
    let m = &model.matrices.mass;
    let (col_ptr, row_idx, val) = (m.symbolic().col_ptr(), m.symbolic().row_idx(), m.val());
    // Rail mass entries (i, j, value) on reduced indices, with their part.
    let reduced_index = |d: usize| tied.reduction.identity_index(d);
    let mut entries: Vec<(usize, usize, f64, usize)> = Vec::new();
    for c in 0..model.ndof {
        if parts[c] == Part::Wheelset {
            continue;
        }
        let Some(rc) = reduced_index(c) else { continue };
        for p in col_ptr[c]..col_ptr[c + 1] {
            if let Some(rr) = reduced_index(row_idx[p]) {
                entries.push((rr, rc, val[p], parts[c].index()));
            }
        }
    }
    (0..vectors.ncols())
        .into_par_iter()
        .map(|j| {
            let phi = vectors.col(j);
            let mut shares = [0.0; 3];
            for &(r, c, v, part) in &entries {
                shares[part] += phi[r] * v * phi[c];
            }
            shares[Part::Wheelset.index()] = (1.0 - shares[0] - shares[1]).max(0.0);
            shares
        })
        .collect()
}
