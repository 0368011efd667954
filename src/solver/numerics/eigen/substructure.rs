//! Craig–Bampton reduction (fixed-interface component mode synthesis) of one component of a
//! sparse symmetric pencil, the substructuring that ABAQUS's AMS eigensolver generalises.
//!
//! The caller names the interior I (DOFs of the component); every other DOF is retained, and
//! the boundary B is the retained DOFs with a K or M entry to the interior, whether they belong
//! to the component or not. An interior in several connected parts (the wheelset and the solid
//! rail segments) has its basis solved, and cached, part by part. The interior is represented
//! by its fixed-interface modes Φ_I (K_II Φ_I = M_II Φ_I Ω_I², boundary held, up to a cutoff
//! above the system's), completed by the residual-flexibility Ritz vectors of the boundary's
//! inertia loads M_II Ψ (an "enhanced" Craig–Bampton: on the curved model they took the
//! frequency error below 1200 Hz at an interior cutoff of twice the system's from 7.3e-5 to
//! 1.4e-7), and by the static constraint modes Ψ = −K_II⁻¹ K_IB; every retained DOF stays as it
//! is:
//!
//! ```text
//! u_I = Φ_I q + Ψ u_B,   u_R = u_R   (R: every DOF outside I, B among them)
//! ```
//!
//! The reduced pencil Tᵀ K T, Tᵀ M T is sparse again (Ω_I² on the modal block, the boundary's
//! dense Guyan block, the modal–boundary mass coupling Φ_Iᵀ(M_II Ψ + M_IB)), so the spectrum
//! slicing solver takes it as it takes the full one, at a fraction of the factorisation cost when
//! the component is a meshed solid. The smaller the boundary, the cheaper the constraint modes
//! and corrections (one column each): a component joined to the rest through a few tie
//! constraints has a boundary of just the other side's tied DOFs. Why it is accurate: with all
//! interior modes kept T spans the whole space and the reduction is exact; truncated, the
//! reduced eigenvalues are Rayleigh–Ritz upper bounds that converge as the interior cutoff rises,
//! and loads on retained DOFs have their exact static responses in the span of T (constraint
//! modes).

use std::sync::Arc;
use std::time::Instant;

use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::{SparseColMat, SymbolicSparseColMat, Triplet};
use faer::{Accum, Mat, MatRef, Par};

use super::component_cache::{ComponentCache, ComponentInputs, KeptPart, PartBasis};
use super::dense::{generalized_symmetric, symmetric_part};
use super::ldlt::ShiftInverter;
use super::pencil::Pencil;
use super::residual::ritz_completion;
use super::slicing::{modes_below_with_report, LanczosOptions, NormalModes, SolveReport};
use super::EigenError;

/// Interiors up to this size are solved densely (block Lanczos needs n well above its basis).
const DENSE_INTERIOR: usize = 400;

/// A pencil reduced by [`CraigBampton::new`], with the map back to the full DOFs.
pub struct CraigBampton {
    /// Full index of each retained DOF: the reduced pencil's first DOFs, in this order.
    retained: Vec<usize>,
    /// Full index of each interior DOF (the rows of Φ_I and Ψ).
    interior: Vec<usize>,
    /// Position in `retained` of each boundary DOF (the columns of Ψ).
    boundary: Vec<usize>,
    /// Where each full DOF went.
    slot: Vec<Slot>,
    /// The interior's connected parts with their bases: their modes are the reduced pencil's
    /// last DOFs, part after part.
    parts: Vec<InteriorPart>,
    /// Part and position in it of each interior position.
    part_of: Vec<(usize, usize)>,
    /// How many parts' bases came from a [`ComponentCache`] instead of a new solve.
    pub reused_parts: usize,
    /// Tᵀ K T and Tᵀ M T on [retained DOFs, modal coordinates].
    pub stiffness: SparseColMat<usize, f64>,
    pub mass: SparseColMat<usize, f64>,
    /// Wall seconds of the reduction's steps.
    pub seconds: ReductionSeconds,
}

/// Where a full DOF lives in the reduction.
#[derive(Clone, Copy, Debug)]
enum Slot {
    /// Position in the retained DOFs.
    Retained(usize),
    /// Position in the interior (a row of Φ_I and Ψ).
    Interior(usize),
}

/// A connected part of the interior (the wheelset, a solid rail segment) in the reduction.
struct InteriorPart {
    /// Its interior positions, ascending: the rows of its basis.
    rows: Vec<usize>,
    /// Position in the component's boundary of each column of its Ψ, ascending.
    boundary: Vec<usize>,
    /// Its first modal coordinate among the interior modes.
    offset: usize,
    basis: Arc<PartBasis>,
    /// Whether `basis` came from a [`ComponentCache`].
    reused: bool,
}

impl InteriorPart {
    /// Ψ's entry at the part's position `local` and the component's boundary column `column`:
    /// zero where the part does not touch that boundary DOF.
    fn psi(&self, local: usize, column: usize) -> f64 {
        self.boundary.binary_search(&column).map_or(0.0, |c| self.basis.psi[(local, c)])
    }
}

/// Where [`CraigBampton::new`]'s time went, wall seconds.
#[derive(Clone, Debug, Default)]
pub struct ReductionSeconds {
    /// Finding the interior and boundary, extracting the interior blocks.
    pub split: f64,
    /// The interior modes and, beside them, the constraint modes and static corrections.
    pub interior: f64,
    /// The static corrections' Ritz vectors.
    pub completion: f64,
    /// The reduced pencil's blocks and assembly.
    pub assembly: f64,
}

impl CraigBampton {
    /// Reduces the DOFs with `is_interior[d]` to the interior modes with ω² ≤
    /// `interior_lambda_max` and the constraint modes of the boundary they touch. The static
    /// responses of the interior to the columns of `loads` (interior rows) join the corrections,
    /// so that a later static solve of the reduced pencil under those loads is exact. Each
    /// connected part of the interior has its own basis: one that `cache` holds for the same
    /// part blocks, boundary coupling, loads and settings is reused (the reduced pencil is
    /// assembled anew), and the reduction's parts are kept there. `on_slice` reports the
    /// interior solves' progress.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        k: &SparseColMat<usize, f64>,
        m: &SparseColMat<usize, f64>,
        is_interior: &[bool],
        loads: MatRef<'_, f64>,
        interior_lambda_max: f64,
        options: &LanczosOptions,
        cache: Option<&ComponentCache>,
        on_slice: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Self, EigenError> {
        let mut clock = Instant::now();
        let mut seconds = ReductionSeconds::default();
        let lap = |clock: &mut Instant| std::mem::replace(clock, Instant::now()).elapsed().as_secs_f64();
        let n = k.nrows();
        if k.ncols() != n || m.nrows() != n || m.ncols() != n {
            return Err(EigenError::Dimension(format!("K is {}x{}, M is {}x{}", n, k.ncols(), m.nrows(), m.ncols())));
        }
        if is_interior.len() != n || loads.nrows() != n {
            return Err(EigenError::Dimension(format!(
                "an interior mask of {} and loads of {} rows for {n} DOFs",
                is_interior.len(),
                loads.nrows()
            )));
        }
        let pattern = |j: usize| k.row_idx_of_col_raw(j).iter().chain(m.row_idx_of_col_raw(j));
        let interior: Vec<usize> = (0..n).filter(|&d| is_interior[d]).collect();
        let retained: Vec<usize> = (0..n).filter(|&d| !is_interior[d]).collect();
        if interior.is_empty() {
            return Err(EigenError::InvalidInput("the component has no interior DOFs to reduce".into()));
        }
        let mut position = vec![usize::MAX; n];
        for list in [&interior, &retained] {
            for (p, &d) in list.iter().enumerate() {
                position[d] = p;
            }
        }
        let boundary: Vec<usize> =
            (0..retained.len()).filter(|&r| pattern(retained[r]).any(|&i| is_interior[i])).collect();

        let interior_local: Vec<usize> =
            (0..n).map(|d| if is_interior[d] { position[d] } else { usize::MAX }).collect();
        let (k_ii, m_ii) =
            (principal_block(k, &interior_local, interior.len()), principal_block(m, &interior_local, interior.len()));
        // The entries of boundary DOF c's column of `a` in interior rows: K_IB, M_IB.
        let coupling = |a: &'_ SparseColMat<usize, f64>, c: usize| {
            let j = retained[boundary[c]];
            let rows = a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j));
            rows.filter(|(&i, _)| is_interior[i]).map(|(&i, &v)| (position[i], v)).collect::<Vec<_>>()
        };
        let (k_ib, m_ib): (Vec<_>, Vec<_>) = (0..boundary.len()).map(|c| (coupling(k, c), coupling(m, c))).unzip();
        let inputs = ComponentInputs {
            k_ii,
            m_ii,
            k_ib,
            m_ib,
            loads: Mat::from_fn(interior.len(), loads.ncols(), |p, c| loads[(interior[p], c)]),
            lambda_max: interior_lambda_max,
            options: options.clone(),
        };
        let rows_of_parts = connected_parts(&inputs.k_ii, &inputs.m_ii);
        let (k_ib, m_ib) = (inputs.k_ib.clone(), inputs.m_ib.clone());
        // One part (the beams-only wheelset) touches every boundary DOF: its inputs are the
        // interior's.
        let split: Vec<(Vec<usize>, ComponentInputs)> = match rows_of_parts.len() {
            1 => vec![((0..boundary.len()).collect(), inputs)],
            _ => rows_of_parts.iter().map(|rows| part_inputs(&inputs, rows)).collect(),
        };
        seconds.split = lap(&mut clock);
        let found = match cache {
            Some(cache) => cache.matching(&split.iter().map(|(_, i)| i).collect::<Vec<_>>()),
            None => vec![None; split.len()],
        };
        let (mut parts, mut kept_parts, mut offset) = (Vec::new(), Vec::new(), 0);
        for ((rows, (columns, part_inputs)), found) in rows_of_parts.into_iter().zip(split).zip(found) {
            let (kept, reused) = match found {
                Some(kept) => (kept, true),
                None => {
                    let basis = Arc::new(part_basis(&part_inputs, on_slice, &mut seconds)?);
                    (Arc::new(KeptPart { inputs: part_inputs, basis }), false)
                }
            };
            let basis = Arc::clone(&kept.basis);
            kept_parts.push(kept);
            let modes = basis.modes.eigenvalues.len();
            parts.push(InteriorPart { rows, boundary: columns, offset, basis, reused });
            offset += modes;
        }
        if let Some(cache) = cache {
            cache.keep(kept_parts);
        }
        clock = Instant::now();
        let mut part_of = vec![(0, 0); interior.len()];
        for (i, part) in parts.iter().enumerate() {
            for (local, &p) in part.rows.iter().enumerate() {
                part_of[p] = (i, local);
            }
        }
        let psi = |p: usize, c: usize| {
            let (i, local) = part_of[p];
            parts[i].psi(local, c)
        };

        // The boundary block of Tᵀ A T adds to A_BB: K_BI Ψ for K (Ψᵀ(K_II Ψ + K_IB) = 0), and
        // M_BI Ψ + Ψᵀ M_IB + Ψᵀ M_II Ψ for M; Ψᵀ M_II Ψ part by part (M_II does not join them).
        let nb = boundary.len();
        let times_psi = |entries: &[Vec<(usize, f64)>]| {
            Mat::from_fn(nb, nb, |b, c| entries[b].iter().map(|&(p, v)| v * psi(p, c)).sum::<f64>())
        };
        let k_bb = symmetric_part(times_psi(&k_ib));
        let m_bi_psi = times_psi(&m_ib);
        let mut psi_m_psi = Mat::<f64>::zeros(nb, nb);
        for part in &parts {
            let own = part.basis.psi.transpose() * &part.basis.m_psi;
            for (b, &cb) in part.boundary.iter().enumerate() {
                for (a, &ca) in part.boundary.iter().enumerate() {
                    psi_m_psi[(ca, cb)] += own[(a, b)];
                }
            }
        }
        let m_bb = symmetric_part(&m_bi_psi + m_bi_psi.transpose() + psi_m_psi);
        // The modal–boundary mass coupling Φ_Iᵀ(M_II Ψ + M_IB), each part's modes on its rows.
        let nq = offset;
        let mut m_qb = Mat::<f64>::zeros(nq, nb);
        for part in &parts {
            let own = part.basis.modes.vectors.transpose() * &part.basis.m_psi;
            for (b, &cb) in part.boundary.iter().enumerate() {
                for q in 0..own.nrows() {
                    m_qb[(part.offset + q, cb)] = own[(q, b)];
                }
            }
        }
        for (c, entries) in m_ib.iter().enumerate() {
            for &(p, v) in entries {
                let (i, local) = part_of[p];
                let (phi, offset) = (&parts[i].basis.modes.vectors, parts[i].offset);
                for q in 0..phi.ncols() {
                    m_qb[(offset + q, c)] += v * phi[(local, q)];
                }
            }
        }
        let omega2: Vec<f64> = parts.iter().flat_map(|p| p.basis.modes.eigenvalues.iter().copied()).collect();

        let nr = retained.len();
        let reduced = |a: &SparseColMat<usize, f64>, boundary_terms: &Mat<f64>, modal: &dyn Fn(usize) -> f64| {
            let mut entries = Vec::new();
            for (rc, &j) in retained.iter().enumerate() {
                for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if !is_interior[i] {
                        entries.push(Triplet::new(position[i], rc, v));
                    }
                }
            }
            for (c, &rc) in boundary.iter().enumerate() {
                for (b, &rb) in boundary.iter().enumerate() {
                    entries.push(Triplet::new(rb, rc, boundary_terms[(b, c)]));
                }
            }
            for q in 0..nq {
                entries.push(Triplet::new(nr + q, nr + q, modal(q)));
            }
            entries
        };
        let stiffness_entries = reduced(k, &k_bb, &|q| omega2[q]);
        let mut mass_entries = reduced(m, &m_bb, &|_| 1.0);
        for (c, &rc) in boundary.iter().enumerate() {
            for q in 0..nq {
                mass_entries.push(Triplet::new(nr + q, rc, m_qb[(q, c)]));
                mass_entries.push(Triplet::new(rc, nr + q, m_qb[(q, c)]));
            }
        }
        // The stiffness coupling Φ_Iᵀ(K_II Ψ + K_IB) is zero by the definition of Ψ; duplicate
        // triplets (A_BB and its additions) are summed.
        let assemble = |entries: &[Triplet<usize, usize, f64>]| {
            SparseColMat::try_new_from_triplets(nr + nq, nr + nq, entries)
                .map_err(|e| EigenError::InvalidInput(format!("reduced pencil: {e:?}")))
        };
        let (stiffness, mass) = (assemble(&stiffness_entries)?, assemble(&mass_entries)?);
        seconds.assembly = lap(&mut clock);
        let slot = (0..n)
            .map(|d| if is_interior[d] { Slot::Interior(position[d]) } else { Slot::Retained(position[d]) })
            .collect();
        let reused_parts = parts.iter().filter(|p| p.reused).count();
        Ok(CraigBampton { stiffness, mass, slot, seconds, retained, interior, boundary, parts, part_of, reused_parts })
    }

    /// Size of the reduced pencil.
    pub fn dim(&self) -> usize {
        self.retained.len() + self.modal_len()
    }

    /// Number of interior modes (fixed-interface modes and static corrections) over all parts.
    fn modal_len(&self) -> usize {
        self.parts.iter().map(|p| p.basis.modes.eigenvalues.len()).sum()
    }

    /// Number of boundary DOFs (constraint modes).
    pub fn boundary_len(&self) -> usize {
        self.boundary.len()
    }

    /// u = T y: reduced vectors (columns of `y`) on the full DOFs.
    pub fn expand(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        let values = self.interior_rows(y, None);
        let mut u = Mat::zeros(self.slot.len(), y.ncols());
        for c in 0..y.ncols() {
            for (r, &d) in self.retained.iter().enumerate() {
                u[(d, c)] = y[(r, c)];
            }
            for (p, &d) in self.interior.iter().enumerate() {
                u[(d, c)] = values[(p, c)];
            }
        }
        u
    }

    /// Rows `dofs` (full DOFs) of T y, |dofs| × columns of y: the retained ones copied, the
    /// interior ones from their rows of Φ_I and Ψ.
    pub fn expand_rows(&self, y: MatRef<'_, f64>, dofs: &[usize]) -> Mat<f64> {
        let (at, rows): (Vec<usize>, Vec<usize>) = dofs
            .iter()
            .enumerate()
            .filter_map(|(i, &d)| match self.slot[d] {
                Slot::Interior(p) => Some((i, p)),
                Slot::Retained(_) => None,
            })
            .unzip();
        let mut out = Mat::from_fn(dofs.len(), y.ncols(), |i, c| match self.slot[dofs[i]] {
            Slot::Retained(r) => y[(r, c)],
            Slot::Interior(_) => 0.0,
        });
        if !rows.is_empty() {
            let values = self.interior_rows(y, Some(&rows));
            for (k, &i) in at.iter().enumerate() {
                for c in 0..y.ncols() {
                    out[(i, c)] = values[(k, c)];
                }
            }
        }
        out
    }

    /// Φ_I y_q + Ψ y_B on the interior positions `rows` (all of them for None), part by part.
    fn interior_rows(&self, y: MatRef<'_, f64>, rows: Option<&[usize]>) -> Mat<f64> {
        let nr = self.retained.len();
        let mut out = Mat::zeros(rows.map_or(self.interior.len(), <[usize]>::len), y.ncols());
        for (i, part) in self.parts.iter().enumerate() {
            let (phi, psi) = (&part.basis.modes.vectors, &part.basis.psi);
            let y_modal = y.subrows(nr + part.offset, phi.ncols());
            let y_boundary =
                Mat::from_fn(part.boundary.len(), y.ncols(), |b, c| y[(self.boundary[part.boundary[b]], c)]);
            match rows {
                None => {
                    let values = phi * y_modal + psi * &y_boundary;
                    for c in 0..y.ncols() {
                        for (local, &p) in part.rows.iter().enumerate() {
                            out[(p, c)] = values[(local, c)];
                        }
                    }
                }
                Some(rows) => {
                    let (at, local): (Vec<usize>, Vec<usize>) = rows
                        .iter()
                        .enumerate()
                        .filter_map(|(k, &p)| (self.part_of[p].0 == i).then_some((k, self.part_of[p].1)))
                        .unzip();
                    if at.is_empty() {
                        continue;
                    }
                    let phi_rows = Mat::from_fn(local.len(), phi.ncols(), |r, q| phi[(local[r], q)]);
                    let psi_rows = Mat::from_fn(local.len(), psi.ncols(), |r, b| psi[(local[r], b)]);
                    let values = phi_rows * y_modal + psi_rows * &y_boundary;
                    for c in 0..y.ncols() {
                        for (r, &k) in at.iter().enumerate() {
                            out[(k, c)] = values[(r, c)];
                        }
                    }
                }
            }
        }
        out
    }

    /// Tᵀ A T: a symmetric matrix on the full DOFs (a rail's mass, a damper group) in the
    /// reduced coordinates, sparse, by the blocks the reduced pencil is made of, so that Yᵀ (Tᵀ A
    /// T) Y needs no expansion of Y: only the interior rows s where A has entries are read
    /// (the solid rail segment's, none on the wheelset). With u_I = Φ q + Ψ u_B and V = [Φ_s Ψ_s]:
    /// A_RR as it is, Vᵀ A_ss V on the modal and boundary coordinates, Vᵀ A_sR on their
    /// coupling to the retained DOFs C that A joins to the interior. The columns of V that are
    /// zero on s (another part's modes) are left out.
    pub fn reduce(&self, a: &SparseColMat<usize, f64>) -> SparseColMat<usize, f64> {
        assert!(a.nrows() == self.slot.len() && a.ncols() == self.slot.len(), "A is not on the full DOFs");
        let (nr, nq) = (self.retained.len(), self.modal_len());
        let interior = |d: usize| match self.slot[d] {
            Slot::Interior(p) => Some(p),
            Slot::Retained(_) => None,
        };
        // The retained block as it is; the touched interior DOFs s (rows of A's entries, in
        // ascending order) and the retained DOFs C that A joins to them.
        let mut entries = Vec::new();
        let (mut is_touched, mut coupled_of, mut coupled) =
            (vec![false; a.ncols()], vec![usize::MAX; a.ncols()], Vec::new());
        for (j, (&slot_j, coupled_j)) in self.slot.iter().zip(coupled_of.iter_mut()).enumerate() {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                match (self.slot[i], slot_j) {
                    (Slot::Retained(ri), Slot::Retained(rj)) => entries.push(Triplet::new(ri, rj, v)),
                    (Slot::Interior(_), other) => {
                        is_touched[i] = true;
                        if matches!(other, Slot::Retained(_)) && *coupled_j == usize::MAX {
                            *coupled_j = coupled.len();
                            coupled.push(j);
                        }
                    }
                    (Slot::Retained(_), Slot::Interior(_)) => {}
                }
            }
        }
        let touched: Vec<usize> = (0..a.ncols()).filter(|&d| is_touched[d]).collect();
        if !touched.is_empty() {
            let mut local = vec![usize::MAX; a.ncols()];
            for (l, &d) in touched.iter().enumerate() {
                local[d] = l;
            }
            // V's columns of the parts that s reaches (on a solid rail segment's rows, that
            // segment's own modes and constraint modes, not the wheelset's modes).
            let mut reached = vec![false; self.parts.len()];
            for &d in &touched {
                reached[self.part_of[interior(d).expect("a touched DOF is interior")].0] = true;
            }
            let mut columns: Vec<usize> = Vec::new();
            let mut boundary_columns: Vec<usize> = Vec::new();
            for (part, _) in self.parts.iter().zip(&reached).filter(|(_, &r)| r) {
                columns.extend(part.offset..part.offset + part.basis.modes.eigenvalues.len());
                boundary_columns.extend(&part.boundary);
            }
            boundary_columns.sort_unstable();
            boundary_columns.dedup();
            columns.extend(boundary_columns.iter().map(|&b| nq + b));
            let value = |d: usize, c: usize| {
                let (i, local) = self.part_of[interior(d).expect("a touched DOF is interior")];
                let part = &self.parts[i];
                match c.checked_sub(nq) {
                    Some(b) => part.psi(local, b),
                    None => match c.checked_sub(part.offset) {
                        Some(q) if q < part.basis.modes.eigenvalues.len() => part.basis.modes.vectors[(local, q)],
                        _ => 0.0,
                    },
                }
            };
            let v = Mat::from_fn(touched.len(), columns.len(), |i, c| value(touched[i], columns[c]));
            // A_ss on the local numbering, and A_sC.
            let a_ss = principal_block(a, &local, touched.len());
            let mut a_sc = Mat::<f64>::zeros(touched.len(), coupled.len());
            for &j in &touched {
                for (&i, &x) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                    if interior(i).is_none() {
                        a_sc[(local[j], coupled_of[i])] += x;
                    }
                }
            }
            let mut a_v = Mat::zeros(touched.len(), columns.len());
            sparse_dense_matmul(a_v.as_mut(), Accum::Replace, a_ss.as_ref(), v.as_ref(), 1.0, Par::rayon(0));
            let g = symmetric_part(v.transpose() * &a_v);
            let h = v.transpose() * &a_sc;
            // Reduced position of column c of V: a modal coordinate, then a boundary DOF.
            let at = |c: usize| if columns[c] < nq { nr + columns[c] } else { self.boundary[columns[c] - nq] };
            for c in 0..columns.len() {
                for r in 0..columns.len() {
                    entries.push(Triplet::new(at(r), at(c), g[(r, c)]));
                }
                for (k, &d) in coupled.iter().enumerate() {
                    let rc = match self.slot[d] {
                        Slot::Retained(rc) => rc,
                        Slot::Interior(_) => unreachable!("a coupled DOF is retained"),
                    };
                    entries.push(Triplet::new(at(c), rc, h[(c, k)]));
                    entries.push(Triplet::new(rc, at(c), h[(c, k)]));
                }
            }
        }
        SparseColMat::try_new_from_triplets(nr + nq, nr + nq, &entries).expect("the reduced entries lie in the pencil")
    }

    /// Tᵀ b: loads (columns of `b`, on the full DOFs) on the reduced DOFs.
    pub fn project(&self, b: MatRef<'_, f64>) -> Mat<f64> {
        let nr = self.retained.len();
        let mut out = Mat::from_fn(self.dim(), b.ncols(), |r, c| if r < nr { b[(self.retained[r], c)] } else { 0.0 });
        for part in &self.parts {
            let b_part = Mat::from_fn(part.rows.len(), b.ncols(), |l, c| b[(self.interior[part.rows[l]], c)]);
            let modal = part.basis.modes.vectors.transpose() * &b_part;
            let boundary = part.basis.psi.transpose() * &b_part;
            for c in 0..b.ncols() {
                for q in 0..modal.nrows() {
                    out[(nr + part.offset + q, c)] = modal[(q, c)];
                }
                for (i, &column) in part.boundary.iter().enumerate() {
                    out[(self.boundary[column], c)] += boundary[(i, c)];
                }
            }
        }
        out
    }
}

/// The fixed-interface modes of a connected part of the interior and, on a thread beside them,
/// its constraint modes and static responses, whose Ritz vectors then complete the modes. Adds
/// to the interior and completion seconds. The wheelset and each solid rail segment meet only at
/// retained DOFs, so their blocks of K_II and M_II are uncoupled and the parts' bases together
/// are a basis of the whole interior; each part's eigen solve is smaller and seeks only its own
/// modes (the two 0.6 m solid segments have 38 of the 156 below the interior cutoff, but solved
/// with the wheelset they cost 14 s of its 18 s Lanczos slice).
fn part_basis(
    inputs: &ComponentInputs,
    on_slice: &(dyn Fn(usize, usize) + Sync),
    seconds: &mut ReductionSeconds,
) -> Result<PartBasis, EigenError> {
    let clock = Instant::now();
    let interior_pencil = Pencil::new(&inputs.k_ii, &inputs.m_ii)?;
    // The interior's modes and its static solves are independent: one core each. On threads
    // of their own, not rayon's: the Lanczos slices wait on threads of theirs, and a rayon
    // worker blocked in such a wait cannot run the jobs faer hands the pool meanwhile (two
    // reductions at once, one per worker, deadlocked the pool).
    let (solved, statics) = std::thread::scope(|scope| {
        let statics = scope.spawn(|| static_modes(&interior_pencil, &inputs.k_ib, inputs.loads.clone()));
        let solved = if inputs.k_ii.nrows() <= DENSE_INTERIOR {
            let report = SolveReport { dofs: inputs.k_ii.nrows(), ..Default::default() };
            dense_modes_below(&inputs.k_ii, &inputs.m_ii, inputs.lambda_max).map(|modes| (modes, report))
        } else {
            // Held by the boundary, K_II is definite: `static_modes` fails otherwise.
            let options = LanczosOptions { definite: true, ..inputs.options.clone() };
            modes_below_with_report(&inputs.k_ii, &inputs.m_ii, inputs.lambda_max, &options, on_slice)
        };
        (solved, statics.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)))
    });
    let (mut modes, report) = solved?;
    let StaticModes { psi, m_psi, corrections } = statics?;
    let solved_at = clock.elapsed().as_secs_f64();
    seconds.interior += solved_at;
    let extra = ritz_completion(&interior_pencil, &modes, corrections)?;
    seconds.completion += clock.elapsed().as_secs_f64() - solved_at;
    let fixed_interface_modes = modes.eigenvalues.len();
    modes.eigenvalues.extend(&extra.eigenvalues);
    modes.vectors = faer::concat![[modes.vectors, extra.vectors]];
    Ok(PartBasis { modes, fixed_interface_modes, psi, m_psi, report })
}

/// The connected parts of the interior (joined where K_II or M_II has an entry), each as its
/// ascending interior positions, in the order of their first position.
fn connected_parts(k: &SparseColMat<usize, f64>, m: &SparseColMat<usize, f64>) -> Vec<Vec<usize>> {
    let n = k.nrows();
    let mut part = vec![usize::MAX; n];
    let mut parts = Vec::new();
    for start in 0..n {
        if part[start] != usize::MAX {
            continue;
        }
        let id = parts.len();
        part[start] = id;
        let mut members = vec![start];
        let mut next = 0;
        while let Some(&j) = members.get(next) {
            next += 1;
            for &i in k.row_idx_of_col_raw(j).iter().chain(m.row_idx_of_col_raw(j)) {
                if part[i] == usize::MAX {
                    part[i] = id;
                    members.push(i);
                }
            }
        }
        members.sort_unstable();
        parts.push(members);
    }
    parts
}

/// The block of `a` on the rows and columns d with `local[d]` set (not `usize::MAX`), numbered
/// `local[d]`, a numbering that rises with d, so that each column's rows stay sorted and the
/// block is copied column by column without a triplet sort.
fn principal_block(a: &SparseColMat<usize, f64>, local: &[usize], size: usize) -> SparseColMat<usize, f64> {
    let (mut col_ptr, mut row_idx, mut values) = (Vec::with_capacity(size + 1), Vec::new(), Vec::new());
    col_ptr.push(0);
    for j in (0..a.ncols()).filter(|&j| local[j] != usize::MAX) {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            if local[i] != usize::MAX {
                row_idx.push(local[i]);
                values.push(v);
            }
        }
        col_ptr.push(row_idx.len());
    }
    SparseColMat::new(SymbolicSparseColMat::new_checked(size, size, col_ptr, None, row_idx), values)
}

/// The inputs restricted to one connected part (`rows`, ascending interior positions): its
/// blocks, its rows of the loads, and its coupling to the boundary DOFs it touches, whose
/// positions in the component's boundary come first. So a part's inputs do not change with
/// another part's boundary.
fn part_inputs(inputs: &ComponentInputs, rows: &[usize]) -> (Vec<usize>, ComponentInputs) {
    let mut local = vec![usize::MAX; inputs.k_ii.nrows()];
    for (i, &r) in rows.iter().enumerate() {
        local[r] = i;
    }
    let within = |entries: &[(usize, f64)]| -> Vec<(usize, f64)> {
        entries.iter().filter(|&&(p, _)| local[p] != usize::MAX).map(|&(p, v)| (local[p], v)).collect()
    };
    let (mut columns, mut k_ib, mut m_ib) = (Vec::new(), Vec::new(), Vec::new());
    for (c, (k, m)) in inputs.k_ib.iter().zip(&inputs.m_ib).enumerate() {
        let (k, m) = (within(k), within(m));
        if !k.is_empty() || !m.is_empty() {
            columns.push(c);
            k_ib.push(k);
            m_ib.push(m);
        }
    }
    let part = ComponentInputs {
        k_ii: principal_block(&inputs.k_ii, &local, rows.len()),
        m_ii: principal_block(&inputs.m_ii, &local, rows.len()),
        k_ib,
        m_ib,
        loads: Mat::from_fn(rows.len(), inputs.loads.ncols(), |i, c| inputs.loads[(rows[i], c)]),
        lambda_max: inputs.lambda_max,
        options: inputs.options.clone(),
    };
    (columns, part)
}

/// Ψ = −K_II⁻¹ K_IB, M_II Ψ, and the static responses K_II⁻¹ M_II Ψ to the boundary's inertia
/// loads on the interior (which the truncated modes miss: their Ritz vectors complete the basis),
/// followed by those to the caller's interior loads.
struct StaticModes {
    psi: Mat<f64>,
    m_psi: Mat<f64>,
    corrections: Mat<f64>,
}

/// [`StaticModes`] by one factorisation of K_II (definite: the boundary holds the interior).
/// `k_ib[c]` holds boundary column c of K_IB as (interior position, value); `loads` are further
/// interior loads whose responses join the corrections.
fn static_modes(pencil: &Pencil<'_>, k_ib: &[Vec<(usize, f64)>], loads: Mat<f64>) -> Result<StaticModes, EigenError> {
    let inverter = ShiftInverter::new(pencil)?;
    let par = Par::rayon(0);
    let factor = inverter.factorize(0.0, par)?;
    if factor.nudged || factor.negative_pivots > 0 {
        return Err(EigenError::InvalidInput(
            "the component's interior is not held by its boundary (K_II is not positive definite)".into(),
        ));
    }
    let mut psi = Mat::zeros(pencil.dim(), k_ib.len());
    for (c, entries) in k_ib.iter().enumerate() {
        for &(p, v) in entries {
            psi[(p, c)] = -v;
        }
    }
    factor.solve_in_place(psi.as_mut(), par);
    let mut m_psi = Mat::zeros(pencil.dim(), k_ib.len());
    pencil.mul_m(psi.as_ref(), m_psi.as_mut(), par);
    let mut corrections = faer::concat![[m_psi, loads]];
    factor.solve_in_place(corrections.as_mut(), par);
    Ok(StaticModes { psi, m_psi, corrections })
}

/// The pairs of a small sparse pencil with ω² ≤ `lambda_max`, by the dense solver.
fn dense_modes_below(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    lambda_max: f64,
) -> Result<NormalModes, EigenError> {
    let (values, vectors) = generalized_symmetric(&k.to_dense(), &m.to_dense())?;
    let kept = values.iter().take_while(|&&v| v <= lambda_max).count();
    Ok(NormalModes { eigenvalues: values[..kept].to_vec(), vectors: vectors.subcols(0, kept).to_owned() })
}

impl std::fmt::Display for CraigBampton {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.seconds;
        let fixed: usize = self.parts.iter().map(|p| p.basis.fixed_interface_modes).sum();
        let cutoff = self.parts.iter().map(|p| p.basis.report.cutoff).fold(0.0, f64::max);
        writeln!(
            f,
            "Craig-Bampton reduction: {} interior DOFs -> {fixed} fixed-interface modes below {:.0} Hz + {} static corrections; {} boundary DOFs kept; reduced pencil {} DOFs",
            self.interior.len(),
            cutoff.sqrt() / (2.0 * std::f64::consts::PI),
            self.modal_len() - fixed,
            self.boundary.len(),
            self.dim()
        )?;
        let timings = format!(
            "split {:.3} s, interior modes beside the static solves {:.3} s, corrections {:.3} s, reduced pencil {:.3} s",
            s.split, s.interior, s.completion, s.assembly
        );
        match (self.reused_parts, self.parts.len()) {
            (r, n) if r == n => writeln!(f, "  interior basis reused (same interior, boundary coupling and loads as a kept one)")?,
            (0, _) => writeln!(f, "  {timings}")?,
            (r, n) => writeln!(f, "  {r} of {n} interior parts reused (same blocks, boundary coupling and loads as a kept one); {timings}")?,
        }
        for (i, part) in self.parts.iter().enumerate() {
            let reused = if part.reused { " (reused)" } else { "" };
            match self.parts.len() {
                1 => write!(f, "interior{reused} {}", part.basis.report)?,
                n => write!(f, "interior part {} of {n}{reused} {}", i + 1, part.basis.report)?,
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::slicing::modes_below;
    use super::super::test_problems::{chain, ChainEnds};
    use super::*;
    use faer::prelude::Solve;

    /// The reduction of (k, m) with `interior`, with no progress report; it must succeed.
    fn reduction(
        k: &SparseColMat<usize, f64>,
        m: &SparseColMat<usize, f64>,
        interior: &[bool],
        loads: MatRef<'_, f64>,
        interior_lambda_max: f64,
        options: &LanczosOptions,
        cache: Option<&ComponentCache>,
    ) -> CraigBampton {
        CraigBampton::new(k, m, interior, loads, interior_lambda_max, options, cache, &|_, _| {}).unwrap()
    }

    /// Two reductions' pencils are equal to 1e-12 of their largest entries.
    fn assert_same_reduced_pencil(a: &CraigBampton, b: &CraigBampton) {
        for (x, y) in [(&a.stiffness, &b.stiffness), (&a.mass, &b.mass)] {
            let (x, y) = (x.to_dense(), y.to_dense());
            assert!((&x - &y).norm_max() <= 1e-12 * y.norm_max(), "{:e}", (&x - &y).norm_max());
        }
    }

    /// Two separate stretches of a chain of `n`: an interior in two parts.
    fn two_stretches(n: usize) -> Vec<bool> {
        (0..n).map(|i| (150..300).contains(&i) || (500..800).contains(&i)).collect()
    }

    /// The middle `parts` of `of` equal parts of a chain as the interior (so it has a boundary
    /// on both sides that holds it).
    fn middle(n: usize, parts: usize, of: usize) -> Vec<bool> {
        let (start, end) = ((of - parts) * n / (2 * of), (of + parts) * n / (2 * of));
        (0..n).map(|i| i >= start && i < end).collect()
    }

    /// With every interior mode kept, T spans the whole space: the reduced pencil's eigenvalues
    /// are the chain's closed-form ones, and the expanded vectors are eigenvectors of the full
    /// pencil, M-orthonormal.
    #[test]
    fn complete_interior_basis_reproduces_the_closed_form_chain() {
        let n = 600;
        let problem = chain(n, ChainEnds::Fixed);
        let top = problem.eigenvalues[n - 1];
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let cb =
            reduction(&problem.k, &problem.m, &middle(n, 1, 3), Mat::zeros(n, 0).as_ref(), 2.0 * top, &options, None);
        assert_eq!(cb.dim(), n);
        assert_eq!(cb.boundary_len(), 2);
        let count = 40;
        let cutoff = problem.cutoff_keeping(count);
        let reduced = modes_below(&cb.stiffness, &cb.mass, cutoff, &options).unwrap();
        assert_eq!(reduced.eigenvalues.len(), count);
        for (j, &l) in reduced.eigenvalues.iter().enumerate() {
            assert!(
                (l - problem.eigenvalue(j)).abs() <= 1e-9 * problem.eigenvalue(j),
                "mode {j}: {l} vs {}",
                problem.eigenvalue(j)
            );
        }
        let u = cb.expand(reduced.vectors.as_ref());
        let (k, m) = (problem.k.to_dense(), problem.m.to_dense());
        let gram = u.transpose() * &m * &u;
        assert!((&gram - Mat::<f64>::identity(count, count)).norm_max() < 1e-10);
        // The slicing solver's own measure, ‖Kφ − ω²Mφ‖ / (‖K‖ ‖φ‖), against its tolerance 1e-8.
        let k_norm = k.norm_max() * 3.0;
        for j in 0..count {
            let r = &k * u.col(j) - &m * u.col(j) * faer::Scale(reduced.eigenvalues[j]);
            let relative = r.norm_l2() / (k_norm * u.col(j).norm_l2());
            assert!(relative < 1e-8, "mode {j}: relative residual {relative:e}");
        }
    }

    /// Truncated, the reduced eigenvalues are Rayleigh–Ritz upper bounds of the closed-form ones
    /// (to the solver's tolerance), and their error falls as the interior cutoff rises from 1 to
    /// 3 times the system's.
    #[test]
    fn truncated_interior_basis_gives_upper_bounds_that_converge() {
        let n = 1500;
        let problem = chain(n, ChainEnds::Fixed);
        let count = 60;
        let cutoff = problem.cutoff_keeping(count);
        let options = LanczosOptions { modes_per_slice: 40, ..Default::default() };
        let mut errors = Vec::new();
        for factor in [1.0, 1.5, 2.0, 3.0] {
            let cb = reduction(
                &problem.k,
                &problem.m,
                &middle(n, 3, 5),
                Mat::zeros(n, 0).as_ref(),
                factor * cutoff,
                &options,
                None,
            );
            assert!(cb.dim() < n);
            let reduced = modes_below(&cb.stiffness, &cb.mass, cutoff, &options).unwrap();
            let mut worst = 0.0f64;
            for (j, &l) in reduced.eigenvalues.iter().enumerate() {
                let exact = problem.eigenvalue(j);
                assert!(l >= exact * (1.0 - 1e-9), "mode {j}: {l} below the exact {exact}");
                worst = worst.max((l - exact) / exact);
            }
            errors.push(worst);
        }
        // Measured: 3.1e-3, 1.9e-4, 5.3e-5, 8.1e-6.
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "errors {errors:?}");
        assert!(errors[3] < 1e-4, "errors {errors:?}");
    }

    /// Tᵀ b and the reduced pencil agree: the reduced static response to boundary loads, and to
    /// interior loads handed to the reduction, expanded, is the full static response (constraint
    /// modes and load corrections carry it exactly).
    #[test]
    fn boundary_and_named_loads_have_their_exact_static_response() {
        let n = 600;
        let problem = chain(n, ChainEnds::Fixed);
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let interior = middle(n, 1, 3);
        // A load on the boundary DOF just left of the interior, one on the chain's end, and one
        // inside the interior that the reduction is told about.
        let mut b = Mat::zeros(n, 3);
        b[(n / 3 - 1, 0)] = 1.0;
        b[(n - 1, 1)] = -2.0;
        b[(n / 2 + 7, 2)] = 3.0;
        let named = b.subcols(2, 1);
        let cb = reduction(&problem.k, &problem.m, &interior, named, problem.eigenvalue(3), &options, None);
        let reduced = cb.stiffness.to_dense().partial_piv_lu().solve(cb.project(b.as_ref()));
        let u = cb.expand(reduced.as_ref());
        let exact = problem.k.to_dense().partial_piv_lu().solve(&b);
        assert!((&u - &exact).norm_max() <= 1e-10 * exact.norm_max());
        // Without being told, the interior load's response is only approximated.
        let untold = reduction(
            &problem.k,
            &problem.m,
            &interior,
            Mat::zeros(n, 0).as_ref(),
            problem.eigenvalue(3),
            &options,
            None,
        );
        let reduced = untold.stiffness.to_dense().partial_piv_lu().solve(untold.project(named));
        let error = (untold.expand(reduced.as_ref()) - exact.subcols(2, 1)).norm_max();
        assert!(error > 1e-6 * exact.subcols(2, 1).norm_max(), "error {error:e}");
    }

    /// An interior in two separate stretches of the chain is solved part by part: with every
    /// interior mode kept the reduced eigenvalues are the closed-form ones, and the static
    /// responses to boundary loads and to loads named in each part are exact (each part's
    /// constraint modes and corrections in their own rows).
    #[test]
    fn an_interior_in_two_parts_is_reduced_part_by_part_exactly() {
        let n = 900;
        let problem = chain(n, ChainEnds::Fixed);
        let interior = two_stretches(n);
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let complete = reduction(
            &problem.k,
            &problem.m,
            &interior,
            Mat::zeros(n, 0).as_ref(),
            2.0 * problem.eigenvalues[n - 1],
            &options,
            None,
        );
        assert_eq!(complete.parts.len(), 2);
        assert_eq!((complete.dim(), complete.boundary_len()), (n, 4));
        let count = 40;
        let reduced =
            modes_below(&complete.stiffness, &complete.mass, problem.cutoff_keeping(count), &options).unwrap();
        assert_eq!(reduced.eigenvalues.len(), count);
        for (j, &l) in reduced.eigenvalues.iter().enumerate() {
            let exact = problem.eigenvalue(j);
            assert!((l - exact).abs() <= 1e-9 * exact, "mode {j}: {l} vs {exact}");
        }
        // Loads beside each part, at the chain's end, and inside each part (named).
        let mut b = Mat::zeros(n, 5);
        b[(149, 0)] = 1.0;
        b[(800, 1)] = -1.5;
        b[(n - 1, 2)] = 2.0;
        b[(200, 3)] = 3.0;
        b[(650, 4)] = -0.5;
        let truncated =
            reduction(&problem.k, &problem.m, &interior, b.subcols(3, 2), problem.eigenvalue(3), &options, None);
        assert_eq!(truncated.parts.len(), 2);
        let solved = truncated.stiffness.to_dense().partial_piv_lu().solve(truncated.project(b.as_ref()));
        let u = truncated.expand(solved.as_ref());
        let exact = problem.k.to_dense().partial_piv_lu().solve(&b);
        assert!((&u - &exact).norm_max() <= 1e-10 * exact.norm_max(), "{:e}", (&u - &exact).norm_max());
    }

    /// `a` with `add` on the diagonal entry `d`.
    fn with_diagonal(a: &SparseColMat<usize, f64>, d: usize, add: f64) -> SparseColMat<usize, f64> {
        let mut entries = vec![Triplet::new(d, d, add)];
        for j in 0..a.ncols() {
            for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
                entries.push(Triplet::new(i, j, v));
            }
        }
        SparseColMat::try_new_from_triplets(a.nrows(), a.ncols(), &entries).unwrap()
    }

    /// A change inside one part of a two-part interior solves that part alone again: the other
    /// part's basis is served from the cache, and the reduced pencil and the expansion equal an
    /// uncached reduction of the changed pencil's; a change outside both serves both.
    #[test]
    fn a_changed_part_alone_is_solved_again() {
        let n = 900;
        let problem = chain(n, ChainEnds::Fixed);
        let interior = two_stretches(n);
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let cache = ComponentCache::default();
        let reduce = |k: &SparseColMat<usize, f64>, cache: Option<&ComponentCache>| {
            let loads = Mat::zeros(n, 0);
            reduction(k, &problem.m, &interior, loads.as_ref(), problem.eigenvalue(6), &options, cache)
        };
        assert_eq!(reduce(&problem.k, Some(&cache)).reused_parts, 0);
        let changed = with_diagonal(&problem.k, 650, 5.0);
        let served = reduce(&changed, Some(&cache));
        assert_eq!((served.parts.len(), served.reused_parts), (2, 1));
        assert!(served.parts[0].reused && !served.parts[1].reused);
        let fresh = reduce(&changed, None);
        assert_same_reduced_pencil(&served, &fresh);
        let y = Mat::from_fn(served.dim(), 3, |i, c| ((i * 5 + c * 3) % 7) as f64 - 3.0);
        let (a, b) = (served.expand(y.as_ref()), fresh.expand(y.as_ref()));
        assert!((&a - &b).norm_max() <= 1e-12 * b.norm_max(), "{:e}", (&a - &b).norm_max());
        let outside = with_diagonal(&changed, 0, 5.0);
        assert_eq!(reduce(&outside, Some(&cache)).reused_parts, 2);
        assert_eq!(cache.hits(), 2);
    }

    /// `reduce` (the blocks, only the touched interior rows read) equals the dense Tᵀ A T, T
    /// formed by expanding the identity, for a symmetric A with entries inside the interior,
    /// across its boundary, from the interior to a retained DOF beyond the boundary and among
    /// retained DOFs alone; an A with no interior entries stays A_RR, entry for entry.
    #[test]
    fn a_matrix_reduced_by_blocks_equals_the_dense_product() {
        let n = 120;
        let problem = chain(n, ChainEnds::Fixed);
        let interior = middle(n, 1, 3);
        let (first, last) = (n / 3, 2 * n / 3 - 1);
        assert!(interior[first] && interior[last] && !interior[first - 1] && !interior[last + 1]);
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let loads = Mat::zeros(n, 0);
        let cb = reduction(&problem.k, &problem.m, &interior, loads.as_ref(), problem.eigenvalue(8), &options, None);
        let symmetric = |pairs: &[(usize, usize, f64)]| {
            let mut entries = Vec::new();
            for &(i, j, v) in pairs {
                entries.push(Triplet::new(i, j, v));
                if i != j {
                    entries.push(Triplet::new(j, i, v));
                }
            }
            SparseColMat::try_new_from_triplets(n, n, &entries).unwrap()
        };
        let a = symmetric(&[
            (first + 2, first + 2, 2.0),
            (first + 2, first + 5, -0.5),
            (first, first - 1, 0.3),
            (first + 3, 0, 0.7),
            (last, last + 1, 0.4),
            (last, last, 1.25),
            (1, 1, 1.5),
            (0, 2, 0.2),
        ]);
        let t = cb.expand(Mat::<f64>::identity(cb.dim(), cb.dim()).as_ref());
        let dense = t.transpose() * a.to_dense() * &t;
        let apart = (cb.reduce(&a).to_dense() - &dense).norm_max() / dense.norm_max();
        assert!(apart < 1e-13, "{apart:e}");
        let outside = symmetric(&[(1, 1, 1.5), (0, 2, 0.2), (last + 3, last + 4, -0.25)]);
        let reduced = cb.reduce(&outside);
        assert_eq!(reduced.compute_nnz(), outside.compute_nnz());
        let dense = t.transpose() * outside.to_dense() * &t;
        assert_eq!((reduced.to_dense() - &dense).norm_max(), 0.0);
    }

    /// A cached interior basis serves a pencil changed only outside the component, and the
    /// reduced pencil is then the one a new reduction gives (against an uncached reduction of
    /// the changed pencil); a change inside the interior is not served, and the two most
    /// recently used bases are kept.
    #[test]
    fn a_cached_interior_basis_serves_only_an_unchanged_component() {
        let n = 600;
        let problem = chain(n, ChainEnds::Fixed);
        let options = LanczosOptions { modes_per_slice: 20, ..Default::default() };
        let interior = middle(n, 1, 3);
        let cache = ComponentCache::default();
        let reduce = |k: &SparseColMat<usize, f64>, cache: Option<&ComponentCache>| {
            let loads = Mat::zeros(n, 0);
            reduction(k, &problem.m, &interior, loads.as_ref(), problem.eigenvalue(20), &options, cache)
        };
        let first = reduce(&problem.k, Some(&cache));
        assert_eq!(first.reused_parts, 0);
        // A spring to ground at the chain's first DOF, outside the interior and its boundary.
        let outside = with_diagonal(&problem.k, 0, 5.0);
        let served = reduce(&outside, Some(&cache));
        assert_eq!(served.reused_parts, 1);
        assert_eq!(cache.hits(), 1);
        let fresh = reduce(&outside, None);
        assert_same_reduced_pencil(&served, &fresh);
        assert!((served.stiffness.to_dense() - first.stiffness.to_dense()).norm_max() > 1.0, "the change is seen");
        let inside = with_diagonal(&problem.k, n / 2, 5.0);
        assert_eq!(reduce(&inside, Some(&cache)).reused_parts, 0);
        assert_eq!(cache.hits(), 1);
        // Two bases are kept: the first component's is still served beside the changed one's.
        assert_eq!(reduce(&outside, Some(&cache)).reused_parts, 1);
        assert_eq!(cache.hits(), 2);
        // A third interior drops the least recently used (the changed one's), not the first.
        let elsewhere = with_diagonal(&problem.k, n / 2 + 1, 5.0);
        assert_eq!(reduce(&elsewhere, Some(&cache)).reused_parts, 0);
        assert_eq!(reduce(&problem.k, Some(&cache)).reused_parts, 1);
        assert_eq!(reduce(&inside, Some(&cache)).reused_parts, 0);
        assert_eq!(cache.hits(), 3);
    }
}
