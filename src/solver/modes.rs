//! The paper's step (3): normal modes of the tied, frictionless system (rail
//! ends hinged, normal displacements tied at each contact) up to the cutoff,
//! with each mode's share of kinetic energy in the high rail, the low rail and
//! the wheelset.

use faer::sparse::{SparseColMat, Triplet};
use faer::{ColRef, Mat};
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

    /// The mass matrix entries of one rail on the reduced DOFs. The mass
    /// matrix has no entries between parts (each element belongs to one
    /// part), and every rail DOF is either fixed or kept as it is by the tie
    /// reduction (the eliminated DOFs are the wheelset's), so the rail's
    /// kinetic energy is qᵀ M_rail q on the reduced vector q.
    pub fn rail_mass(&self, model: &Model, rail: Part) -> SparseColMat<usize, f64> {
        let parts = model.dof_parts();
        let m = &model.matrices.mass;
        let (col_ptr, row_idx, val) = (m.symbolic().col_ptr(), m.symbolic().row_idx(), m.val());
        let reduced = |d: usize| self.reduction.identity_index(d);
        let mut entries = Vec::new();
        for c in (0..model.ndof).filter(|&c| parts[c] == rail) {
            let Some(rc) = reduced(c) else { continue };
            for p in col_ptr[c]..col_ptr[c + 1] {
                if let Some(rr) = reduced(row_idx[p]) {
                    entries.push(Triplet::new(rr, rc, val[p]));
                }
            }
        }
        let n = self.reduction.reduced_len();
        SparseColMat::try_new_from_triplets(n, n, &entries).expect("reduced indices are below the reduced size")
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
        let observer = timings.observer();
        let on_slice = |done: usize, slices: usize| {
            if let Some(tell) = &observer {
                tell(&format!("normal modes: {done} of {slices} spectrum slices"));
            }
        };
        let (modes, report) = timings.time("normal modes", || {
            modes_below_with_report(&tied.stiffness, &tied.mass, model.scenario.cutoff_omega2(), &options, &on_slice)
        })?;
        let energy_shares = timings.time("energy shares", || energy_shares(model, tied, &modes.vectors));
        Ok(NormalModeAnalysis { modes, report, energy_shares })
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.eigenvalues.iter().map(|&w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }
}

/// Share of kinetic energy uᵀ M_p u per part p for u = T φ with
/// φᵀ (Tᵀ M T) φ = 1: each rail's share through its own (small, banded)
/// mass block (`TiedSystem::rail_mass`); the wheelset has the rest.
fn energy_shares(model: &Model, tied: &TiedSystem, vectors: &Mat<f64>) -> Vec<[f64; 3]> {
    let blocks = [Part::HighRail, Part::LowRail].map(|rail| tied.rail_mass(model, rail));
    (0..vectors.ncols())
        .into_par_iter()
        .map(|j| {
            let phi = vectors.col(j);
            let [high, low] = blocks.each_ref().map(|b| quadratic_form(b, phi));
            [high, low, (1.0 - high - low).max(0.0)]
        })
        .collect()
}

/// xᵀ P x for a sparse P, without forming P x.
fn quadratic_form(p: &SparseColMat<usize, f64>, x: ColRef<'_, f64>) -> f64 {
    let (col_ptr, row_idx, val) = (p.symbolic().col_ptr(), p.symbolic().row_idx(), p.val());
    (0..p.ncols()).map(|c| x[c] * (col_ptr[c]..col_ptr[c + 1]).map(|k| val[k] * x[row_idx[k]]).sum::<f64>()).sum()
}
