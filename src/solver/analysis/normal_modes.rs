//! The paper's step (3): normal modes of the tied, frictionless system (rail
//! ends hinged, normal displacements tied at each contact) up to the cutoff,
//! with each mode's share of kinetic energy in the high rail, the low rail and
//! the wheelset.

use std::sync::Arc;

use faer::sparse::{SparseColMat, Triplet};
use faer::Mat;

use crate::solver::analysis::basis::ModalBasis;
use crate::solver::analysis::friction::{FrictionContact, FullMatrices, ReducedFriction};
use crate::solver::analysis::timings::Timings;
use crate::solver::model::constraints::{ConstraintError, DofReduction};
use crate::solver::model::{EnergyShares, Model, Part};
use crate::solver::numerics::eigen::{
    modes_below_with_report, residual_modes, ComponentCache, CraigBampton, EigenError, LanczosOptions, NormalModes,
    SolveReport,
};

/// The tied system's symmetric pencil on the reduced DOFs.
pub struct TiedSystem {
    pub reduction: DofReduction,
    pub stiffness: SparseColMat<usize, f64>,
    pub mass: SparseColMat<usize, f64>,
    /// Tᵀ C_g T per damper group (`assembly::DamperGroup::ALL` order).
    pub damping_groups: Vec<SparseColMat<usize, f64>>,
    /// Yuan's elimination of the contacts' normal forces on these DOFs (the
    /// friction terms before any projection).
    pub friction: ReducedFriction,
}

impl TiedSystem {
    /// Eliminates the fixed DOFs and one wheel DOF per contact tie, and reads
    /// the friction contacts' rows off the eliminated DOFs (`friction`).
    pub fn new(model: &Model) -> Result<Self, ConstraintError> {
        let parts = model.dof_parts();
        let gaps = model.contact_ties();
        // The ties eliminate a wheel DOF each, the couplings their beam node's DOF (each row's first).
        let coupled: std::collections::HashSet<usize> = model.couplings.iter().map(|c| c.dofs[0]).collect();
        let constraints: Vec<_> = gaps.iter().chain(&model.couplings).cloned().collect();
        let reduction = DofReduction::new(model.ndof, &model.fixed_dofs, &constraints, |d| {
            parts[d] == Part::Wheelset || coupled.contains(&d)
        })?;
        let m = &model.matrices;
        let ((stiffness, mass), damping_groups) = rayon::join(
            || rayon::join(|| reduction.reduce(&m.stiffness), || reduction.reduce(&m.mass)),
            || m.damping_groups.iter().map(|g| reduction.reduce(g)).collect(),
        );
        let slips: Vec<_> = model.contacts.iter().map(|c| model.relative_displacement(c, c.frame.friction)).collect();
        let contacts: Vec<FrictionContact> =
            gaps.iter().zip(&slips).map(|(gap, slip)| FrictionContact { gap, slip }).collect();
        let full = FullMatrices { stiffness: &m.stiffness, mass: &m.mass, damping_groups: &m.damping_groups };
        let friction = ReducedFriction::new(&full, &reduction, &contacts);
        Ok(TiedSystem { stiffness, mass, damping_groups, friction, reduction })
    }

    /// Per reduced DOF: whether the Craig–Bampton reduction condenses it,
    /// i.e. it belongs to a solid (the wheelset, or a rail's solid segment)
    /// and no contact tie names it. The solids touch the rest only through
    /// the ties and, for a rail's solid, through the couplings to its beams
    /// (whose eliminated beam node joins the face to the next beam node), so
    /// the reduction's boundary is the DOFs of the tie expressions (the
    /// contact nodes' kept DOFs, which also hold the wheelset's spin) and the
    /// beam nodes next to the joints.
    pub fn solid_interior(&self, model: &Model) -> Vec<bool> {
        let mut interior = vec![false; self.reduction.reduced_len()];
        for n in 0..model.positions.len() {
            if model.node_dofs(n) != 3 {
                continue;
            }
            let first = model.first_dof[n];
            for r in (first..first + 3).filter_map(|d| self.reduction.identity_index(d)) {
                interior[r] = true;
            }
        }
        for tie in model.contact_ties() {
            for r in tie.dofs.iter().filter_map(|&d| self.reduction.identity_index(d)) {
                interior[r] = false;
            }
        }
        interior
    }

    /// The mass matrix of one rail on the reduced DOFs, Tᵀ M_rail T: the
    /// mass matrix has no entries between parts (each element belongs to
    /// one part), so the rail's kinetic energy is qᵀ (Tᵀ M_rail T) q.
    pub fn rail_mass(&self, model: &Model, rail: Part) -> SparseColMat<usize, f64> {
        let parts = model.dof_parts();
        let m = &model.matrices.mass;
        let (col_ptr, row_idx, val) = (m.symbolic().col_ptr(), m.symbolic().row_idx(), m.val());
        let mut entries = Vec::new();
        for c in (0..model.ndof).filter(|&c| parts[c] == rail) {
            for p in col_ptr[c]..col_ptr[c + 1] {
                entries.push(Triplet::new(row_idx[p], c, val[p]));
            }
        }
        let block = SparseColMat::try_new_from_triplets(model.ndof, model.ndof, &entries)
            .expect("full indices are below the model's size");
        self.reduction.reduce(&block)
    }
}

/// The reduced pencils' slices: a Craig–Bampton pencil factorises in milliseconds, so smaller
/// slices than the default (cheaper reorthogonalisation per mode) win: on the curved scenario
/// 64 took 2.6 s against 3.3 s for 160.
const REDUCED_MODES_PER_SLICE: usize = 64;

/// Normal modes with their kinetic-energy shares.
pub struct NormalModeAnalysis {
    /// The modes, M-orthonormal on the tied DOFs; in the wheelset's
    /// Craig–Bampton coordinates when the scenario reduces it (`modes.map`).
    pub modes: ModalBasis,
    /// Where the eigen solver's time went (slices, factorisations).
    pub report: SolveReport,
    /// Per mode: share of kinetic energy in [high rail, low rail, wheelset]
    /// (sums to 1).
    pub energy_shares: Vec<EnergyShares>,
    /// Φᵀ M_p Φ over these modes for the high and the low rail (`Part::ALL`
    /// order): with M-orthonormal modes its diagonal is each rail's energy
    /// share (the wheelset has the rest), and every projection of
    /// these modes (`Stability::with_projection`) starts from it.
    pub rail_mass: [Mat<f64>; 2],
    /// Each rail's mass matrix in the modes' own coordinates
    /// (`ModalBasis::own`: Tᵀ M_p T on the reduced DOFs), kept for the
    /// projections that extend these modes by static corrections.
    pub rail_mass_own: [SparseColMat<usize, f64>; 2],
}

#[derive(Debug, thiserror::Error)]
pub enum ModesError {
    #[error("contact ties: {0}")]
    Constraint(#[from] ConstraintError),
    #[error("normal modes: {0}")]
    Eigen(#[from] EigenError),
    #[error("wheelset reduction: {0}")]
    Reduction(EigenError),
}

impl NormalModeAnalysis {
    /// The modes of `tied`; a wheelset (or solid-rail) reduction whose interior `components`
    /// already holds is not solved again.
    pub fn run(
        model: &Model,
        tied: &TiedSystem,
        components: Option<&ComponentCache>,
        timings: &mut Timings,
    ) -> Result<Self, ModesError> {
        let options = LanczosOptions::default();
        let observer = timings.observer();
        let progress = |stage: &'static str| {
            let observer = observer.clone();
            move |done: usize, slices: usize| {
                if let Some(tell) = &observer {
                    tell(&format!("{stage}: {done} of {slices} spectrum slices"));
                }
            }
        };
        let cutoff = model.scenario.cutoff_omega2();
        let (modes, report) = match model.scenario.wheelset_cutoff_omega2() {
            None => {
                let (modes, report) = timings.time("normal modes", || {
                    modes_below_with_report(&tied.stiffness, &tied.mass, cutoff, &options, &progress("normal modes"))
                })?;
                (ModalBasis { modes, map: None }, report)
            }
            Some(interior_cutoff) => {
                let interior = tied.solid_interior(model);
                let reduction = timings
                    .time("wheelset reduction", || {
                        let on_slice = progress("wheelset reduction");
                        // The complex step reads the slave DOFs' rows, which reach into the
                        // interior: their static responses join the reduction's basis.
                        let loads = tied.friction.directions(tied.reduction.reduced_len());
                        CraigBampton::new(
                            &tied.stiffness,
                            &tied.mass,
                            &interior,
                            loads.as_ref(),
                            interior_cutoff,
                            &options,
                            components,
                            &on_slice,
                        )
                    })
                    .map_err(ModesError::Reduction)?;
                let reduced_options = LanczosOptions { modes_per_slice: REDUCED_MODES_PER_SLICE, ..options };
                let (modes, report) = timings.time("normal modes", || {
                    let on_slice = progress("normal modes");
                    modes_below_with_report(&reduction.stiffness, &reduction.mass, cutoff, &reduced_options, &on_slice)
                })?;
                (ModalBasis { modes, map: Some(Arc::new(reduction)) }, report)
            }
        };
        let (rail_mass_own, rail_mass) = timings.time("rail mass blocks", || {
            let own = [Part::HighRail, Part::LowRail].map(|rail| modes.own(&tied.rail_mass(model, rail)).into_owned());
            let projected = own.each_ref().map(|a| modes.project_own(a));
            (own, projected)
        });
        let energy_shares =
            (0..modes.len()).map(|j| EnergyShares::from_rails(rail_mass[0][(j, j)], rail_mass[1][(j, j)])).collect();
        Ok(NormalModeAnalysis { modes, report, energy_shares, rail_mass, rail_mass_own })
    }

    /// The residual-flexibility Ritz pairs of `loads` (columns on the tied
    /// DOFs) that complete `basis` (these modes, or some of them:
    /// `eigen::residual_modes`), in the modes' coordinates: found on the
    /// reduced pencil when the wheelset is reduced, whose constraint modes
    /// carry the static response to loads at the contacts exactly.
    pub fn static_corrections(
        &self,
        tied: &TiedSystem,
        basis: &ModalBasis,
        loads: &Mat<f64>,
        shift: f64,
    ) -> Result<NormalModes, EigenError> {
        match &self.modes.map {
            None => residual_modes(&tied.stiffness, &tied.mass, &basis.modes, loads, shift),
            Some(map) => residual_modes(&map.stiffness, &map.mass, &basis.modes, &map.project(loads.as_ref()), shift),
        }
    }

    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.modes.eigenvalues.iter().map(|&w2| w2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)).collect()
    }
}
