//! The paper's step (4): friction coupling by Yuan's method, projected onto
//! the normal modes of the tied frictionless system (as ABAQUS's complex
//! frequency step does), and the complex eigenvalues of the projected
//! quadratic problem (M_p λ² + C_p λ + K_p) φ = 0.
//!
//! ## Elimination (eqs. 13–25)
//! The full equations are M ü + C u̇ + K u = B ΔN + D ΔF, where the columns of
//! B are the contacts' normal-gap functionals b_c (force on the wheel along
//! the normal, reaction on the rail point) and those of D the slip
//! functionals d_c along the friction direction. The ties keep bᵀu = 0, so
//! u = T q with Bᵀ T = 0. The friction law (eq. 21) is
//! ΔF = μ ΔN − α N ṡ with ṡ = Dᵀ T q̇. ΔN is read from the rows of the
//! eliminated (slave) DOFs s_c, as the paper reads it from the normal rows
//! (eq. 14):
//!   G ΔN = e_sᵀ(M T q̈ + C T q̇ + K T q) + diag(d\[s\]) α N Dᵀ T q̇,
//!   G = diag(b\[s\] + μ d\[s\]).
//! Substituted into Tᵀ(M T q̈ + C T q̇ + K T q) = Tᵀ D ΔF this gives the
//! non-symmetric reduced system of eq. (25).
//!
//! ## Projection
//! With q = Φ η over the tied normal modes (Φᵀ M_t Φ = I, Φᵀ K_t Φ = Ω²) and
//! the left basis Φᵀ, and F = Φᵀ Tᵀ D (modal friction influence),
//! R_X = e_sᵀ X T Φ (modal rows at the slave DOFs):
//!   M_p = I − F μ G⁻¹ R_M
//!   K_p = Ω² − F μ G⁻¹ R_K
//!   C_p = Φᵀ C_t Φ − F μ G⁻¹ R_C + F (I − μ G⁻¹ diag(d\[s\])) α N Fᵀ
//! Every friction term has rank ≤ the number of contacts, so a change of μ, α
//! or damping reuses the normal modes.

use faer::sparse::{SparseColMat, Triplet};
use faer::{c64, Col, Mat};

use crate::solver::analysis::basis::ModalBasis;
use crate::solver::model::constraints::{DofReduction, LinearConstraint};
use crate::solver::numerics::eigen::EigenError;
use crate::solver::numerics::qep::{DampedPencil, LowRankPencil, QepError, QuadraticPencil};

/// One friction contact: its normal-gap and slip functionals on the full
/// DOFs.
pub struct FrictionContact<'a> {
    pub gap: &'a LinearConstraint,
    pub slip: &'a LinearConstraint,
}

/// The full system's matrices the complex step reads (unconstrained DOFs).
pub struct FullMatrices<'a> {
    pub stiffness: &'a SparseColMat<usize, f64>,
    pub mass: &'a SparseColMat<usize, f64>,
    /// Damping per unit coefficient of each damper group: C = Σ_g c_g C_g.
    pub damping_groups: &'a [SparseColMat<usize, f64>],
}

/// What a re-solve may change without new normal modes.
#[derive(Clone, Debug, PartialEq)]
pub struct Coupling {
    /// Friction coefficient μ at every contact.
    pub mu: f64,
    /// Friction–velocity slope α = dμ/dV, s/m.
    pub slope: f64,
    /// Coefficient c_g of each damper group.
    pub damping: Vec<f64>,
    /// Static normal force N at each contact (it scales the slope term).
    pub normal_force: Vec<f64>,
}

/// Yuan's elimination on the tied DOFs q, before any projection: per
/// contact c the reduced slip functional Tᵀ d_c and the eliminated DOF's rows
/// e_sᵀ X T of X = M, K and each C_g, as sparse (index, value) lists. The
/// friction terms of eq. (25) are outer products of these.
#[derive(Clone)]
pub struct ReducedFriction {
    slip: Vec<SparseVector>,
    rows_mass: Vec<SparseVector>,
    rows_stiffness: Vec<SparseVector>,
    /// [group][contact].
    rows_damping: Vec<Vec<SparseVector>>,
    gap_at_slave: Vec<f64>,
    slip_at_slave: Vec<f64>,
}

type SparseVector = Vec<(usize, f64)>;

/// The full reduced system M_r q̈ + C_r q̇ + K_r q = 0 of eq. (25), n − m
/// DOFs, non-symmetric.
pub struct ReducedSystem {
    pub mass: SparseColMat<usize, f64>,
    pub damping: SparseColMat<usize, f64>,
    pub stiffness: SparseColMat<usize, f64>,
}

impl ReducedFriction {
    /// `contacts[c]` must belong to the c-th constraint of `reduction` (its
    /// tie).
    pub fn new(full: &FullMatrices, reduction: &DofReduction, contacts: &[FrictionContact]) -> Self {
        let sparse = |v: Vec<f64>| -> SparseVector { v.into_iter().enumerate().filter(|(_, x)| *x != 0.0).collect() };
        let row = |a: &SparseColMat<usize, f64>, s: usize| -> SparseVector {
            let sym = a.symbolic();
            let range = sym.col_ptr()[s]..sym.col_ptr()[s + 1];
            sparse(reduction.reduce_functional(&sym.row_idx()[range.clone()], &a.val()[range]))
        };
        // The reduction's first constraints are the contacts' ties (couplings may follow).
        let slaves = &reduction.slaves()[..contacts.len()];
        let weight_at = |g: &LinearConstraint, s: usize| -> f64 {
            g.dofs.iter().zip(&g.weights).filter(|(&d, _)| d == s).map(|(_, &w)| w).sum()
        };
        ReducedFriction {
            slip: contacts.iter().map(|c| sparse(reduction.reduce_functional(&c.slip.dofs, &c.slip.weights))).collect(),
            rows_mass: slaves.iter().map(|&s| row(full.mass, s)).collect(),
            rows_stiffness: slaves.iter().map(|&s| row(full.stiffness, s)).collect(),
            rows_damping: full.damping_groups.iter().map(|g| slaves.iter().map(|&s| row(g, s)).collect()).collect(),
            gap_at_slave: contacts.iter().zip(slaves).map(|(c, &s)| weight_at(c.gap, s)).collect(),
            slip_at_slave: contacts.iter().zip(slaves).map(|(c, &s)| weight_at(c.slip, s)).collect(),
        }
    }

    /// The friction's load and output directions on the tied DOFs, as the
    /// columns of an (n − m) × 3m matrix: per contact the slip functional
    /// Tᵀd_c and the eliminated DOF's stiffness and mass rows. A modal basis
    /// that also spans their static responses represents the friction terms
    /// far better than the truncated modes alone.
    pub fn directions(&self, reduced_dofs: usize) -> Mat<f64> {
        let columns: Vec<&SparseVector> = self.slip.iter().chain(&self.rows_stiffness).chain(&self.rows_mass).collect();
        let mut out = Mat::zeros(reduced_dofs, columns.len());
        for (j, column) in columns.iter().enumerate() {
            for &(i, v) in column.iter() {
                out[(i, j)] = v;
            }
        }
        out
    }

    /// The sparse reduced matrices for a coupling, from the tied system's
    /// symmetric matrices (`damping_groups` are Tᵀ C_g T):
    ///   M_r = M_t − Σ_c μ G_c⁻¹ (Tᵀd_c)(e_sᵀ M T)
    ///   K_r = K_t − Σ_c μ G_c⁻¹ (Tᵀd_c)(e_sᵀ K T)
    ///   C_r = Σ_g c_g C_g,t − Σ_c μ G_c⁻¹ (Tᵀd_c)(e_sᵀ C T) + Σ_c (1 − μ G_c⁻¹ d\[s\]) α N_c (Tᵀd_c)(Tᵀd_c)ᵀ.
    pub fn reduced_matrices(
        &self,
        stiffness: &SparseColMat<usize, f64>,
        mass: &SparseColMat<usize, f64>,
        damping_groups: &[SparseColMat<usize, f64>],
        p: &Coupling,
    ) -> Result<ReducedSystem, ComplexError> {
        let g_inv = self.g_inverse(p)?;
        let n = mass.nrows();
        let entries = |a: &SparseColMat<usize, f64>, scale: f64, out: &mut Vec<Triplet<usize, usize, f64>>| {
            if scale == 0.0 {
                return;
            }
            let sym = a.symbolic();
            for c in 0..a.ncols() {
                for k in sym.col_ptr()[c]..sym.col_ptr()[c + 1] {
                    out.push(Triplet::new(sym.row_idx()[k], c, scale * a.val()[k]));
                }
            }
        };
        let outer = |u: &SparseVector, v: &SparseVector, scale: f64, out: &mut Vec<Triplet<usize, usize, f64>>| {
            if scale == 0.0 {
                return;
            }
            for &(i, a) in u {
                for &(j, b) in v {
                    out.push(Triplet::new(i, j, scale * a * b));
                }
            }
        };
        let build = |t: Vec<Triplet<usize, usize, f64>>| {
            SparseColMat::try_new_from_triplets(n, n, &t).expect("reduced indices are below n − m")
        };
        let (mut m_r, mut k_r, mut c_r) = (Vec::new(), Vec::new(), Vec::new());
        entries(mass, 1.0, &mut m_r);
        entries(stiffness, 1.0, &mut k_r);
        for (g, &coefficient) in damping_groups.iter().zip(&p.damping) {
            entries(g, coefficient, &mut c_r);
        }
        let slope = self.slope_terms(p, &g_inv);
        for c in 0..self.slip.len() {
            let friction = -p.mu * g_inv[c];
            outer(&self.slip[c], &self.rows_mass[c], friction, &mut m_r);
            outer(&self.slip[c], &self.rows_stiffness[c], friction, &mut k_r);
            for (rows, &coefficient) in self.rows_damping.iter().zip(&p.damping) {
                outer(&self.slip[c], &rows[c], friction * coefficient, &mut c_r);
            }
            outer(&self.slip[c], &self.slip[c], slope[c], &mut c_r);
        }
        Ok(ReducedSystem { mass: build(m_r), damping: build(c_r), stiffness: build(k_r) })
    }

    /// The slip-velocity damping (1 − μ G_c⁻¹ d\[s\]) α N_c per contact: the
    /// friction–velocity term of C_r is Σ_c of it times (Tᵀd_c)(Tᵀd_c)ᵀ.
    fn slope_terms(&self, p: &Coupling, g_inv: &[f64]) -> Vec<f64> {
        (0..self.slip.len())
            .map(|c| (1.0 - p.mu * g_inv[c] * self.slip_at_slave[c]) * p.slope * p.normal_force[c])
            .collect()
    }

    /// 1 / G_c = 1 / (b\[s\] + μ d\[s\]) per contact.
    fn g_inverse(&self, p: &Coupling) -> Result<Vec<f64>, ComplexError> {
        if !(p.mu.is_finite() && p.slope.is_finite() && p.damping.iter().all(|c| c.is_finite())) {
            return Err(ComplexError::NonFiniteCoupling { mu: p.mu, slope: p.slope, damping: p.damping.clone() });
        }
        if p.damping.len() != self.rows_damping.len() || p.normal_force.len() != self.gap_at_slave.len() {
            return Err(ComplexError::CouplingShape {
                damping: p.damping.len(),
                forces: p.normal_force.len(),
                groups: self.rows_damping.len(),
                contacts: self.gap_at_slave.len(),
            });
        }
        (0..self.gap_at_slave.len())
            .map(|c| {
                let g = self.gap_at_slave[c] + p.mu * self.slip_at_slave[c];
                if g.abs() < 1e-12 {
                    Err(ComplexError::SingularContact)
                } else {
                    Ok(1.0 / g)
                }
            })
            .collect()
    }
}

/// How the projected friction terms read the normal force fluctuation ΔN.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrictionOperator {
    /// Yuan's elimination (eqs. 13–25): ΔN from the eliminated DOF's row at
    /// the motion's own λ, G ΔN = (λ² R_M + λ R_C + R_K) η + d\[s\] α N λ Fᵀ η,
    /// exact on a complete basis.
    Yuan,
    /// As ABAQUS's *COMPLEX FREQUENCY applies friction (the paper's tool): the
    /// mass and damping unchanged, and ΔN of each normal mode j its contact
    /// force at its own frequency, P_j = (R_K − ω_j² R_M)_j / b\[s\], so that
    /// friction is the unsymmetric stiffness −μ F P; the slope term is α N ṡ.
    Abaqus,
}

/// The elimination projected onto the tied normal modes Φ: computed once per
/// set of normal modes, after which a pencil costs O(k² m).
pub struct ModalFriction {
    operator: FrictionOperator,
    omega2: Vec<f64>,
    /// Φᵀ Tᵀ C_g T Φ per damper group.
    modal_damping: Vec<Mat<f64>>,
    /// F = Φᵀ Tᵀ D, modes × contacts.
    influence: Mat<f64>,
    /// e_sᵀ X T Φ for X = M, K and each C_g; contacts × modes.
    rows_mass: Mat<f64>,
    rows_stiffness: Mat<f64>,
    rows_damping: Vec<Mat<f64>>,
    reduced: ReducedFriction,
}

#[derive(Debug, thiserror::Error)]
pub enum ComplexError {
    #[error("a contact's normal gap has no weight on its eliminated DOF (G is singular)")]
    SingularContact,
    #[error("friction and damping must be finite numbers, got mu {mu}, slope {slope}, damping {damping:?}")]
    NonFiniteCoupling { mu: f64, slope: f64, damping: Vec<f64> },
    #[error("{damping} damping coefficients and {forces} normal forces given for {groups} damper groups and {contacts} contacts")]
    CouplingShape { damping: usize, forces: usize, groups: usize, contacts: usize },
    #[error("friction.mu: the friction coefficient must lie in [0, 2], got {0}")]
    FrictionOutOfRange(f64),
    #[error("{key}: a damping coefficient must be finite and >= 0, got {value}")]
    BadDamping { key: &'static str, value: f64 },
    #[error(transparent)]
    Statics(#[from] crate::solver::model::statics::StaticsError),
    #[error("a modal vector of {len} entries for a basis of {basis}")]
    ModalLength { len: usize, basis: usize },
    #[error("complex eigen solve: {0}")]
    Qep(#[from] QepError),
    #[error("complex eigen solve: {0}")]
    Eigen(#[from] EigenError),
}

impl ModalFriction {
    /// Projects the elimination onto `modes`; `damping_groups` are the tied
    /// Tᵀ C_g T.
    pub fn new(
        reduced: ReducedFriction,
        damping_groups: &[SparseColMat<usize, f64>],
        basis: &ModalBasis,
        operator: FrictionOperator,
    ) -> Self {
        // Every DOF the sparse rows touch, and Φ's rows there, formed once.
        let mut dofs: Vec<usize> = std::iter::once(&reduced.slip)
            .chain([&reduced.rows_mass, &reduced.rows_stiffness])
            .chain(&reduced.rows_damping)
            .flatten()
            .flatten()
            .map(|&(r, _)| r)
            .collect();
        dofs.sort_unstable();
        dofs.dedup();
        let phi = basis.rows(&dofs);
        let k = basis.len();
        let project = |v: &SparseVector| -> Vec<f64> {
            let at: Vec<(usize, f64)> =
                v.iter().map(|&(r, x)| (dofs.binary_search(&r).expect("every touched DOF has its row"), x)).collect();
            (0..k).map(|j| at.iter().map(|&(i, x)| x * phi[(i, j)]).sum()).collect()
        };
        let rows = |vectors: &[SparseVector]| {
            let projected: Vec<Vec<f64>> = vectors.iter().map(project).collect();
            Mat::from_fn(vectors.len(), k, |c, j| projected[c][j])
        };
        let slip = rows(&reduced.slip);
        let omega2 = basis.modes.eigenvalues.clone();
        let (mut rows_mass, mut rows_stiffness) = (rows(&reduced.rows_mass), rows(&reduced.rows_stiffness));
        let mut rows_damping: Vec<Mat<f64>> = reduced.rows_damping.iter().map(|g| rows(g)).collect();
        if operator == FrictionOperator::Abaqus {
            // P = (R_K − R_M Ω²) / b[s], held as the stiffness rows; no inertia or damper rows.
            rows_stiffness = Mat::from_fn(rows_mass.nrows(), k, |c, j| {
                (rows_stiffness[(c, j)] - omega2[j] * rows_mass[(c, j)]) / reduced.gap_at_slave[c]
            });
            rows_mass = Mat::zeros(rows_mass.nrows(), k);
            rows_damping.iter_mut().for_each(|r| *r = Mat::zeros(r.nrows(), k));
        }
        ModalFriction {
            operator,
            omega2,
            modal_damping: damping_groups.iter().map(|g| basis.project(g)).collect(),
            influence: slip.transpose().to_owned(),
            rows_mass,
            rows_stiffness,
            rows_damping,
            reduced,
        }
    }

    /// The gains of the friction terms per contact: G⁻¹ on the rows, and the
    /// G⁻¹ d[s] that corrects the slope term (Yuan's); 1 and 0 for ABAQUS's
    /// operator, whose rows are already the contact forces.
    fn gains(&self, p: &Coupling) -> Result<(Vec<f64>, Vec<f64>), ComplexError> {
        let g_inv = self.reduced.g_inverse(p)?;
        Ok(match self.operator {
            FrictionOperator::Yuan => (g_inv.clone(), g_inv),
            FrictionOperator::Abaqus => (vec![1.0; g_inv.len()], vec![0.0; g_inv.len()]),
        })
    }

    /// The elimination before projection.
    pub fn reduced(&self) -> &ReducedFriction {
        &self.reduced
    }

    /// e_sᵀ C T Φ for the coupling's damping coefficients.
    fn rows_damping(&self, damping: &[f64]) -> Mat<f64> {
        let mut out = Mat::zeros(self.rows_mass.nrows(), self.rows_mass.ncols());
        for (rows, &c) in self.rows_damping.iter().zip(damping) {
            out += c * rows;
        }
        out
    }

    /// The projected pencil for a coupling (μ, α and damping the same at
    /// every contact).
    pub fn pencil(&self, p: &Coupling) -> Result<QuadraticPencil, ComplexError> {
        let (k, m) = (self.omega2.len(), self.rows_mass.nrows());
        let (g_inv, slope_gain) = self.gains(p)?;
        let mu = p.mu;
        // F μ G⁻¹ R (k × k), and the slip-velocity term F (I − μ G⁻¹ d\[s\]) α N Fᵀ.
        let coupled = |rows: &Mat<f64>| {
            Mat::from_fn(k, k, |i, j| {
                (0..m).map(|c| self.influence[(i, c)] * mu * g_inv[c] * rows[(c, j)]).sum::<f64>()
            })
        };
        let identity = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let fm = coupled(&self.rows_mass);
        let fk = coupled(&self.rows_stiffness);
        let fc = coupled(&self.rows_damping(&p.damping));
        let slope = self.reduced.slope_terms(p, &slope_gain);
        let mut damping = Mat::from_fn(k, k, |i, j| {
            (0..m).map(|c| self.influence[(i, c)] * slope[c] * self.influence[(j, c)]).sum::<f64>() - fc[(i, j)]
        });
        for (modal, &c) in self.modal_damping.iter().zip(&p.damping) {
            if c != 0.0 {
                damping += c * modal;
            }
        }
        Ok(QuadraticPencil {
            mass: Mat::from_fn(k, k, |i, j| identity(i, j) - fm[(i, j)]),
            stiffness: Mat::from_fn(k, k, |i, j| identity(i, j) * self.omega2[i] - fk[(i, j)]),
            damping,
        })
    }

    /// Whether dampers with these coefficients (one per group) enter the
    /// pencil: a coefficient that is not zero on a group with entries.
    pub fn has_dampers(&self, damping: &[f64]) -> bool {
        self.modal_damping
            .iter()
            .zip(&self.rows_damping)
            .zip(damping)
            .any(|((modal, rows), &c)| c != 0.0 && (modal.norm_max() != 0.0 || rows.norm_max() != 0.0))
    }

    /// The pencil in the factored form of [`LowRankPencil`], when the
    /// coupling has no damper (none with a coefficient and entries); the
    /// friction–velocity slope term is low-rank and kept.
    pub fn low_rank(&self, p: &Coupling) -> Result<Option<LowRankPencil>, ComplexError> {
        let (g_inv, slope_gain) = self.gains(p)?;
        if self.has_dampers(&p.damping) {
            return Ok(None);
        }
        let u = Mat::from_fn(self.influence.nrows(), self.influence.ncols(), |i, c| {
            self.influence[(i, c)] * p.mu * g_inv[c]
        });
        let slope = self.reduced.slope_terms(p, &slope_gain);
        let slope = slope.iter().any(|&x| x != 0.0).then(|| (self.influence.clone(), slope));
        Ok(Some(LowRankPencil::new(self.omega2.clone(), u, self.rows_mass.clone(), self.rows_stiffness.clone(), slope)))
    }

    /// The damped pencil in the form of [`DampedPencil`]: its base at these
    /// damper coefficients (C₀ = Σ c_g Φᵀ C_g Φ, with the damper rows R_C)
    /// diagonalised once, after which a new μ or slope is a secular solve
    /// ([`ModalFriction::friction_terms`] gives its gains and slope terms).
    /// It depends on the damper coefficients (one per group) alone.
    pub fn damped_pencil(&self, damping: &[f64]) -> Result<DampedPencil, ComplexError> {
        let k = self.omega2.len();
        let mut base = Mat::zeros(k, k);
        for (modal, &c) in self.modal_damping.iter().zip(damping) {
            if c != 0.0 {
                base += c * modal;
            }
        }
        Ok(DampedPencil::new(
            &self.omega2,
            &base,
            &self.influence,
            &self.rows_mass,
            &self.rows_damping(damping),
            &self.rows_stiffness,
        )?)
    }

    /// The gains μ G⁻¹ (U = F diag(gain)) and the slope terms S per contact
    /// of a coupling.
    pub fn friction_terms(&self, p: &Coupling) -> Result<(Vec<f64>, Vec<f64>), ComplexError> {
        let (g_inv, slope_gain) = self.gains(p)?;
        Ok((g_inv.iter().map(|g| p.mu * g).collect(), self.reduced.slope_terms(p, &slope_gain)))
    }

    /// The normal contact force fluctuation ΔN at each contact for a mode
    /// (λ, η), read from the eliminated DOFs' rows as the elimination does:
    /// ΔN_c = G_c⁻¹ [(λ² R_M + λ R_C + R_K) η + d\[s\] α N λ Fᵀ η]_c
    /// (with ABAQUS's operator, ΔN_c = (P η)_c).
    pub fn normal_force_fluctuation(
        &self,
        p: &Coupling,
        lambda: c64,
        eta: &Col<c64>,
    ) -> Result<Vec<c64>, ComplexError> {
        let (g_inv, slope_gain) = self.gains(p)?;
        let rows_damping = self.rows_damping(&p.damping);
        let dot = |rows: &Mat<f64>, c: usize| -> c64 { (0..eta.nrows()).map(|j| eta[j] * rows[(c, j)]).sum() };
        Ok((0..self.rows_mass.nrows())
            .map(|c| {
                let inertia = lambda * lambda * dot(&self.rows_mass, c);
                let slip_rate = lambda * (0..eta.nrows()).map(|j| eta[j] * self.influence[(j, c)]).sum::<c64>();
                let rows = inertia + lambda * dot(&rows_damping, c) + dot(&self.rows_stiffness, c);
                rows * g_inv[c]
                    + slip_rate * (self.reduced.slip_at_slave[c] * p.slope * p.normal_force[c] * slope_gain[c])
            })
            .collect())
    }
}

#[cfg(test)]
mod tests {

    use super::*;
    use crate::solver::analysis::two_dof::TwoDofModel as TwoDof;
    use crate::solver::numerics::eigen::dense::generalized_symmetric;
    use crate::solver::numerics::eigen::NormalModes;
    use crate::solver::numerics::qep::{quadratic_eigenpairs, quadratic_eigenvalues, quadratic_eigenvector};

    /// The minimal friction-tied model worked out by hand (closed form in
    /// `two_dof`), here run through the code path.
    const SYSTEM: TwoDof = TwoDof { mw: 2.0, mr: 3.0, k11: 4.0e6, k12: 1.5e6, k22: 2.0e6, kr: 1.0e6 };

    impl TwoDof {
        /// The same system through the code path: sparse full matrices, the
        /// tie eliminated by DofReduction, all normal modes, projection, eigen.
        fn solved(&self, mu: f64) -> Vec<c64> {
            self.solved_with_mass_damping(mu, 0.0)
        }

        /// The same undamped system through the secular equation.
        fn solved_secular(&self, mu: f64) -> Vec<c64> {
            let (modal, _, _) = self.projected(0.0, FrictionOperator::Yuan);
            modal.low_rank(&Self::coupling(mu)).unwrap().expect("undamped").eigenvalues().expect("converged")
        }

        /// With C = a M on the full DOFs.
        fn solved_with_mass_damping(&self, mu: f64, a: f64) -> Vec<c64> {
            let (modal, _, _) = self.projected(a, FrictionOperator::Yuan);
            quadratic_eigenvalues(&modal.pencil(&Self::coupling(mu)).unwrap()).unwrap()
        }

        fn coupling(mu: f64) -> Coupling {
            Coupling { mu, slope: 0.0, damping: vec![1.0], normal_force: vec![1.0e3] }
        }

        /// The code path up to the projection: sparse full matrices, the tie
        /// eliminated by DofReduction, all normal modes, the modal friction.
        fn projected(&self, a: f64, operator: FrictionOperator) -> (ModalFriction, ModalBasis, DofReduction) {
            let sparse = |entries: &[(usize, usize, f64)]| {
                let t: Vec<_> = entries.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
                SparseColMat::try_new_from_triplets(3, 3, &t).unwrap()
            };
            // DOFs: 0 = u_x, 1 = u_z (wheel), 2 = v_z (rail).
            let k = sparse(&[(0, 0, self.k11), (0, 1, self.k12), (1, 0, self.k12), (1, 1, self.k22), (2, 2, self.kr)]);
            let m = sparse(&[(0, 0, self.mw), (1, 1, self.mw), (2, 2, self.mr)]);
            let c = sparse(&[(0, 0, a * self.mw), (1, 1, a * self.mw), (2, 2, a * self.mr)]);
            let gap = LinearConstraint { dofs: vec![1, 2], weights: vec![1.0, -1.0] };
            let slip = LinearConstraint { dofs: vec![0], weights: vec![1.0] };
            let reduction = DofReduction::new(3, &[], std::slice::from_ref(&gap), |d| d < 2).unwrap();
            assert_eq!(reduction.slaves(), &[1]);
            let (kt, mt) = (reduction.reduce(&k), reduction.reduce(&m));
            let dense = |a: &SparseColMat<usize, f64>| a.to_dense();
            let (values, vectors) = generalized_symmetric(&dense(&kt), &dense(&mt)).unwrap();
            let modes = ModalBasis { modes: NormalModes { eigenvalues: values, vectors }, map: None };
            let full = FullMatrices { stiffness: &k, mass: &m, damping_groups: std::slice::from_ref(&c) };
            let contacts = [FrictionContact { gap: &gap, slip: &slip }];
            let reduced = ReducedFriction::new(&full, &reduction, &contacts);
            (ModalFriction::new(reduced, &[reduction.reduce(&c)], &modes, operator), modes, reduction)
        }
    }

    /// The eigenvector, from inverse iteration and from the eigen solve's
    /// eigenpairs, carried back to the physical DOFs, must satisfy the rail's
    /// own equation: the rail mass sees only
    /// the reaction, so ΔN = −(λ² m_r + k_r) v_z, while the code reads ΔN
    /// from the wheel's eliminated row. Below and above flutter, with and
    /// without damping.
    #[test]
    fn two_dof_normal_force_balances_the_rail_reaction() {
        for (mu, a) in [(0.5, 0.0), (2.5, 0.0), (2.5, 40.0)] {
            let (modal, modes, reduction) = SYSTEM.projected(a, FrictionOperator::Yuan);
            let coupling = TwoDof::coupling(mu);
            let pencil = modal.pencil(&coupling).unwrap();
            let by_inverse_iteration = quadratic_eigenvalues(&pencil)
                .unwrap()
                .into_iter()
                .map(|l| (l, quadratic_eigenvector(&pencil, l).unwrap()));
            let from_eigen_solve = quadratic_eigenpairs(&pencil, |_| true).unwrap().pairs;
            assert_eq!(from_eigen_solve.len(), 4);
            for (lambda, eta) in by_inverse_iteration.chain(from_eigen_solve) {
                let dn = modal.normal_force_fluctuation(&coupling, lambda, &eta).unwrap()[0];
                let q: Vec<c64> = (0..2).map(|r| (0..2).map(|j| eta[j] * modes.modes.vectors[(r, j)]).sum()).collect();
                let expand = |part: fn(&c64) -> f64| {
                    let v = Mat::from_fn(2, 1, |r, _| part(&q[r]));
                    reduction.expand(v.as_ref())
                };
                let (re, im) = (expand(|z| z.re), expand(|z| z.im));
                let rail = c64::new(re[(2, 0)], im[(2, 0)]);
                let reaction = -(lambda * lambda * (SYSTEM.mr + a * SYSTEM.mr / lambda) + SYSTEM.kr) * rail;
                assert!(
                    (dn - reaction).norm() < 1e-9 * reaction.norm().max(1.0),
                    "μ {mu}, a {a}, λ {lambda}: {dn} vs {reaction}"
                );
            }
        }
    }

    #[test]
    fn two_dof_friction_tie_eigenvalues_match_closed_form() {
        // Below and above the flutter threshold (μ_c ≈ 2.21 for this system).
        // Dense QR and the secular equation alike.
        for mu in [0.0, 0.2, 0.9, 1.5, 2.5] {
            let exact = SYSTEM.eigenvalues(mu);
            for ours in [SYSTEM.solved(mu), SYSTEM.solved_secular(mu)] {
                assert_eq!(ours.len(), exact.len());
                for b in &exact {
                    let nearest = ours.iter().map(|a| (a - b).norm()).fold(f64::INFINITY, f64::min);
                    assert!(nearest <= 1e-9 * b.norm(), "μ = {mu}: no computed eigenvalue near {b}: {ours:?}");
                }
            }
        }
    }

    /// ABAQUS's operator on the complete modal basis against its own closed
    /// form (`TwoDofModel::abaqus_eigenvalues`), through the dense QR and the
    /// secular equation. On this model it also equals Yuan's elimination (see
    /// `two_dof`: the two differ by μ r_Mᵀ M_t⁻¹ d det(K_t − s M_t), zero when
    /// the slave row's mass and the slip direction are M-orthogonal, as here).
    #[test]
    fn two_dof_abaqus_operator_matches_its_closed_form() {
        let (modal, _, _) = SYSTEM.projected(0.0, FrictionOperator::Abaqus);
        for mu in [0.0, 0.2, 0.9, 1.5, 2.5] {
            let exact = SYSTEM.abaqus_eigenvalues(mu);
            let coupling = TwoDof::coupling(mu);
            let dense = quadratic_eigenvalues(&modal.pencil(&coupling).unwrap()).unwrap();
            let secular = modal.low_rank(&coupling).unwrap().expect("undamped").eigenvalues().expect("converged");
            for ours in [dense, secular] {
                for b in &exact {
                    let nearest = ours.iter().map(|a| (a - b).norm()).fold(f64::INFINITY, f64::min);
                    assert!(nearest <= 1e-9 * b.norm(), "μ = {mu}: no computed eigenvalue near {b}: {ours:?}");
                }
            }
            let yuan = SYSTEM.eigenvalues(mu);
            let apart = exact
                .iter()
                .map(|a| yuan.iter().map(|b| (a - b).norm() / b.norm()).fold(f64::INFINITY, f64::min))
                .fold(0.0, f64::max);
            assert!(apart < 1e-9, "μ = {mu}: {apart:e}");
        }
    }

    /// ABAQUS's verification case: with mass-proportional damping C = a M and
    /// μ = 0, every λ has Re λ = −a/2 and |Im λ| = √(ω² − a²/4), ω the
    /// undamped tied frequencies (closed form from A s² + B s + C = 0).
    #[test]
    fn mass_proportional_damping_shifts_every_eigenvalue_by_half_a() {
        let a = 40.0;
        let (qa, qb, qc) = SYSTEM.coefficients(0.0);
        let root = (qb * qb - 4.0 * qa * qc).sqrt();
        let omega2 = [(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)];
        let lambdas = SYSTEM.solved_with_mass_damping(0.0, a);
        assert_eq!(lambdas.len(), 4);
        for l in &lambdas {
            assert!((l.re + a / 2.0).abs() < 1e-9 * l.norm(), "{l}");
            let im = omega2.map(|w2| (w2 - a * a / 4.0).sqrt());
            let nearest = im.iter().map(|&i| (l.im.abs() - i).abs() / i).fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-9, "{l} vs {im:?}");
        }
    }

    /// Bisection on the code path's largest Re λ brackets the closed-form μ_c
    /// to 1e-6, by dense QR and by the secular equation.
    #[test]
    fn two_dof_flutter_threshold_matches_closed_form() {
        let exact = SYSTEM.flutter_threshold();
        assert!(exact.is_finite() && exact > 0.0 && exact < 3.0, "{exact}");
        let paths: [fn(&TwoDof, f64) -> Vec<c64>; 2] = [TwoDof::solved, TwoDof::solved_secular];
        for solved in paths {
            let growth = |mu: f64| solved(&SYSTEM, mu).iter().map(|l| l.re).fold(f64::NEG_INFINITY, f64::max);
            let scale = solved(&SYSTEM, 0.0).iter().map(|l| l.norm()).fold(0.0, f64::max);
            let (mut lo, mut hi) = (0.0, 3.0);
            assert!(growth(hi) > 1e-6 * scale);
            while hi - lo > 1e-8 {
                let mid = 0.5 * (lo + hi);
                if growth(mid) > 1e-6 * scale {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            println!("flutter threshold: bisection {hi:.9}, closed form {exact:.9}");
            assert!((hi - exact).abs() < 1e-6, "{hi} vs {exact}");
        }
    }

    /// The eigenpairs' eigenvalues are the closed-form ones (as
    /// `quadratic_eigenvalues`), through both linearisations and the secular
    /// equation.
    #[test]
    fn two_dof_eigenpairs_match_closed_form() {
        for mu in [0.2, 2.5] {
            let (modal, _, _) = SYSTEM.projected(0.0, FrictionOperator::Yuan);
            let pencil = modal.pencil(&TwoDof::coupling(mu)).unwrap();
            let dense = quadratic_eigenpairs(&pencil, |_| true).unwrap().pairs;
            let secular = modal.low_rank(&TwoDof::coupling(mu)).unwrap().unwrap().eigenpairs(|_| true).unwrap().pairs;
            // The secular path's vectors satisfy the dense pencil.
            assert!(
                crate::solver::numerics::qep::dense::residuals(&pencil, &secular).iter().all(|&r| r < 1e-12),
                "{:?}",
                crate::solver::numerics::qep::dense::residuals(&pencil, &secular)
            );
            for pairs in [dense, secular] {
                assert_eq!(pairs.len(), 4);
                for b in SYSTEM.eigenvalues(mu) {
                    let nearest = pairs.iter().map(|(a, _)| (a - b).norm()).fold(f64::INFINITY, f64::min);
                    assert!(nearest <= 1e-9 * b.norm(), "μ = {mu}: no eigenpair near {b}");
                }
            }
        }
        // Damped: the same values as the eigenvalue-only solve.
        let pencil = SYSTEM.projected(40.0, FrictionOperator::Yuan).0.pencil(&TwoDof::coupling(2.5)).unwrap();
        let values = quadratic_eigenvalues(&pencil).unwrap();
        let pairs = quadratic_eigenpairs(&pencil, |l| l.im > 0.0).unwrap().pairs;
        assert_eq!(pairs.len(), 2);
        for (l, _) in &pairs {
            assert!(values.iter().any(|v| (v - l).norm() <= 1e-12 * l.norm()), "{l} not in {values:?}");
        }
    }

    /// A pair whose vector is not an eigenvector shows a large backward
    /// error, the true pairs round-off; inverse iteration at a λ that is not
    /// an eigenvalue is a one-line error, not a wrong vector.
    #[test]
    fn residual_check_rejects_a_wrong_eigenvector() {
        let pencil = SYSTEM.projected(40.0, FrictionOperator::Yuan).0.pencil(&TwoDof::coupling(0.9)).unwrap();
        let mut pairs = quadratic_eigenpairs(&pencil, |_| true).unwrap().pairs;
        assert!(
            crate::solver::numerics::qep::dense::residuals(&pencil, &pairs).iter().all(|&r| r < 1e-12),
            "{:?}",
            crate::solver::numerics::qep::dense::residuals(&pencil, &pairs)
        );
        pairs[0].1 = pairs[2].1.clone();
        assert!(crate::solver::numerics::qep::dense::residuals(&pencil, &pairs)[0] > 1e-3);
        let e = quadratic_eigenvector(&pencil, pairs[0].0 * 1.01).unwrap_err().to_string();
        assert!(e.contains("relative residual") && !e.contains('\n'), "{e}");
    }
}
