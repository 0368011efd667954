//! The complex eigenvalue step on the whole model: the friction contacts of
//! the model handed to the projected Yuan elimination (`complex`), each
//! eigenvalue's frequency, effective damping ratio and corrugation
//! wavelength, and for chosen modes the complex shape, where its energy sits
//! and the normal contact force fluctuation.

use faer::{c64, Mat};
use serde::Serialize;

use super::complex::{
    damping_ratio, quadratic_eigenvalues, quadratic_eigenvector, ComplexError, Coupling, FrictionContact, FullMatrices,
    ModalFriction, QuadraticPencil, ReducedFriction, ReducedSystem,
};
use super::eigen::{residual_modes, EigenError, NormalModes};
use super::model::{Model, Part};
use super::modes::{NormalModeAnalysis, TiedSystem};
use super::scenario::Scenario;
use super::statics::StaticProblem;

/// The parameters a re-solve may change without new normal modes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SolveParameters {
    /// Friction coefficient at the sliding speed.
    pub mu: f64,
    /// Friction–velocity slope α = dμ/dV at the sliding speed, s/m.
    pub slope: f64,
    /// Every damper coefficient, N s/m, in `assembly::DamperGroup::ALL`
    /// order: sleeper C_V, C_L; suspension vertical, lateral, longitudinal.
    pub damping: [f64; 5],
}

impl SolveParameters {
    /// The scenario's values: μ and α from its friction law at ψ v.
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let friction = scenario.friction_at_slip();
        SolveParameters {
            mu: friction.mu,
            slope: friction.slope,
            damping: scenario.damping_coefficients(),
        }
    }

    fn coupling(&self, statics: &StaticProblem) -> Result<Coupling, ComplexError> {
        if !(0.0..=2.0).contains(&self.mu) {
            return Err(ComplexError::BadCoupling(format!("friction coefficient mu must lie in [0, 2], got {}", self.mu)));
        }
        if let Some(c) = self.damping.iter().find(|c| !(c.is_finite() && **c >= 0.0)) {
            return Err(ComplexError::BadCoupling(format!("damping coefficients must be finite and >= 0, got {c}")));
        }
        // N enters the linearised friction law only as α N (eq. 21): without
        // a slope the static step at this μ is not needed (and may have no
        // solution, e.g. lift-off at a large μ, without affecting the result).
        let normal_force = if self.slope == 0.0 {
            vec![0.0; 2]
        } else {
            statics.solve(self.mu).map_err(|e| ComplexError::BadCoupling(e.to_string()))?.normal.to_vec()
        };
        Ok(Coupling {
            mu: self.mu,
            slope: self.slope,
            damping: self.damping.to_vec(),
            normal_force,
        })
    }
}

/// One complex mode's eigenvalue and what the paper reads from it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ComplexEigenvalue {
    pub real: f64,
    pub imag: f64,
    /// f = |Im λ| / 2π, Hz.
    pub frequency_hz: f64,
    /// ζ = −2 Re λ / |Im λ|.
    pub damping_ratio: f64,
    /// Corrugation wavelength v / f, m.
    pub wavelength: f64,
}

impl ComplexEigenvalue {
    pub fn lambda(&self) -> c64 {
        c64::new(self.real, self.imag)
    }
}

/// A complex mode with its shape.
#[derive(Clone, Debug)]
pub struct ComplexMode {
    pub eigenvalue: ComplexEigenvalue,
    /// Share of the mode's kinetic energy in [high rail, low rail, wheelset]
    /// (`Part::ALL` order), summing to 1.
    pub location: [f64; 3],
    /// Normal contact force fluctuation ΔN at [left, right] contact for the
    /// shape as normalised below, N per metre of its largest displacement.
    pub normal_force: [c64; 2],
    /// The shape on every DOF of the model (full numbering, fixed DOFs zero),
    /// scaled so that its largest translation component is 1 + 0i (the
    /// ABAQUS convention; beam rotations, in radians, are left out of the
    /// search).
    pub shape: Vec<c64>,
}

/// The model's friction contacts in modal form, built once per set of normal
/// modes; each solve then costs one small dense eigenproblem.
pub struct Stability {
    modal: ModalFriction,
    /// The projection basis: the tied normal modes, then (if the scenario
    /// asks for it) the static-correction Ritz vectors of the friction
    /// directions.
    basis: NormalModes,
    statics: StaticProblem,
    speed: f64,
}

impl Stability {
    pub fn new(model: &Model, tied: &TiedSystem, analysis: &NormalModeAnalysis) -> Result<Self, EigenError> {
        let gaps = model.contact_ties();
        let slips: Vec<_> = model.contacts.iter().map(|c| model.relative_displacement(c, c.frame.friction)).collect();
        let contacts: Vec<FrictionContact> = (0..model.contacts.len())
            .map(|i| FrictionContact { gap: &gaps[i], slip: &slips[i] })
            .collect();
        let m = &model.matrices;
        let full = FullMatrices { stiffness: &m.stiffness, mass: &m.mass, damping_groups: &m.damping_groups };
        let reduced = ReducedFriction::new(&full, &tied.reduction, &contacts);
        let mut basis = analysis.modes.clone();
        if model.scenario.analysis.static_correction {
            // Below the lowest mode: the tied system keeps the wheelset's free spin at 0 Hz.
            let shift = -(2.0 * std::f64::consts::PI * 10.0f64).powi(2);
            let loads = reduced.directions(tied.reduction.reduced_len());
            let extra = residual_modes(&tied.stiffness, &tied.mass, &analysis.modes, &loads, shift)?;
            basis.eigenvalues.extend(&extra.eigenvalues);
            basis.vectors = faer::concat![[basis.vectors, extra.vectors]];
        }
        Ok(Stability {
            modal: ModalFriction::new(reduced, &tied.damping_groups, &basis),
            basis,
            statics: model.static_problem.clone(),
            speed: model.scenario.speed(),
        })
    }

    /// Size of the projection basis (normal modes plus static corrections).
    pub fn basis_size(&self) -> usize {
        self.basis.eigenvalues.len()
    }

    /// The projected pencil for a set of parameters.
    pub fn pencil(&self, params: &SolveParameters) -> Result<QuadraticPencil, ComplexError> {
        self.modal.pencil(&params.coupling(&self.statics)?)
    }

    /// The full reduced (n − m) system of eq. (25) for a set of parameters,
    /// for checks and exports (the projection never forms it).
    pub fn reduced_system(&self, tied: &TiedSystem, params: &SolveParameters) -> Result<ReducedSystem, ComplexError> {
        let coupling = params.coupling(&self.statics)?;
        self.modal.reduced().reduced_matrices(&tied.stiffness, &tied.mass, &tied.damping_groups, &coupling)
    }

    /// Eigenvalues with Im λ > 0 and f in `band` (Hz), most unstable first.
    pub fn eigenvalues(
        &self,
        params: &SolveParameters,
        band: (f64, f64),
    ) -> Result<Vec<ComplexEigenvalue>, ComplexError> {
        let lambdas = quadratic_eigenvalues(&self.pencil(params)?)?;
        Ok(self.in_band(&lambdas, band))
    }

    /// The eigenvalues of `lambdas` with Im λ > 0 and f in `band`, most
    /// unstable first.
    pub fn in_band(&self, lambdas: &[c64], band: (f64, f64)) -> Vec<ComplexEigenvalue> {
        let tau = 2.0 * std::f64::consts::PI;
        let mut out: Vec<ComplexEigenvalue> = lambdas
            .iter()
            .filter(|l| l.im > 0.0)
            .map(|&l| {
                let f = l.im / tau;
                ComplexEigenvalue { real: l.re, imag: l.im, frequency_hz: f, damping_ratio: damping_ratio(l), wavelength: self.speed / f }
            })
            .filter(|e| e.frequency_hz >= band.0 && e.frequency_hz <= band.1)
            .collect();
        out.sort_by(|a, b| a.damping_ratio.total_cmp(&b.damping_ratio));
        out
    }

    /// The complex mode of a computed eigenvalue: its eigenvector, expanded
    /// to every DOF of the model, its energy shares and ΔN.
    pub fn mode(
        &self,
        model: &Model,
        tied: &TiedSystem,
        params: &SolveParameters,
        pencil: &QuadraticPencil,
        eigenvalue: &ComplexEigenvalue,
    ) -> Result<ComplexMode, ComplexError> {
        let lambda = eigenvalue.lambda();
        let eta = quadratic_eigenvector(pencil, lambda)?;
        // u = T Φ η, real and imaginary parts expanded separately.
        let phi = &self.basis.vectors;
        let q = Mat::from_fn(phi.nrows(), 2, |r, part| {
            (0..eta.nrows()).map(|j| phi[(r, j)] * if part == 0 { eta[j].re } else { eta[j].im }).sum()
        });
        let u = tied.reduction.expand(q.as_ref());
        let mut shape: Vec<c64> = (0..model.ndof).map(|d| c64::new(u[(d, 0)], u[(d, 1)])).collect();
        let scale = largest_translation(model, &shape);
        let inverse = c64::new(1.0, 0.0) / scale;
        for z in &mut shape {
            *z *= inverse;
        }
        let normal = self.modal.normal_force_fluctuation(&params.coupling(&self.statics)?, lambda, &eta)?;
        Ok(ComplexMode {
            eigenvalue: *eigenvalue,
            location: kinetic_energy_shares(model, &shape),
            normal_force: [normal[0] * inverse, normal[1] * inverse],
            shape,
        })
    }
}

/// The translation component of largest modulus (solid DOFs and the first
/// three DOFs of each beam node).
fn largest_translation(model: &Model, shape: &[c64]) -> c64 {
    let mut best = c64::new(0.0, 0.0);
    for &first in &model.first_dof {
        for z in &shape[first..first + 3] {
            if z.norm() > best.norm() {
                best = *z;
            }
        }
    }
    best
}

/// Share of the kinetic energy u^H M_p u of each part p (the mass matrix has
/// no entries between parts: each element belongs to one).
fn kinetic_energy_shares(model: &Model, shape: &[c64]) -> [f64; 3] {
    let parts = model.dof_parts();
    let m = &model.matrices.mass;
    let (col_ptr, row_idx, val) = (m.symbolic().col_ptr(), m.symbolic().row_idx(), m.val());
    let mut energy = [0.0; 3];
    for c in 0..model.ndof {
        for p in col_ptr[c]..col_ptr[c + 1] {
            let r = row_idx[p];
            energy[parts[c].index()] += val[p] * (shape[r].conj() * shape[c]).re;
        }
    }
    let total: f64 = energy.iter().sum();
    let mut shares = [0.0; 3];
    for part in Part::ALL {
        shares[part.index()] = energy[part.index()] / total;
    }
    shares
}
