//! Interior bases of Craig–Bampton reductions kept by what they were computed from, so that a
//! scenario that changes only what lies outside a component (the sleeper supports, the rail
//! length, a sleeper-bay offset) reuses the wheelset's fixed-interface modes, constraint modes
//! and static corrections instead of solving them again: on the curved scenario that is most of
//! a normal-mode analysis. The inputs are compared exactly, entry for entry (no hash), so a hit
//! gives the very basis a new solve would.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use faer::sparse::SparseColMat;
use faer::Mat;

use super::slicing::{LanczosOptions, NormalModes, SolveReport};

/// Everything a component's interior basis is computed from: the interior blocks, their
/// coupling to the boundary (boundary DOFs in order, entries as (interior position, value)),
/// the interior loads, the interior cutoff and the eigen solver's settings.
pub(super) struct ComponentInputs {
    pub k_ii: SparseColMat<usize, f64>,
    pub m_ii: SparseColMat<usize, f64>,
    pub k_ib: Vec<Vec<(usize, f64)>>,
    pub m_ib: Vec<Vec<(usize, f64)>>,
    pub loads: Mat<f64>,
    pub lambda_max: f64,
    pub options: LanczosOptions,
}

impl PartialEq for ComponentInputs {
    fn eq(&self, other: &Self) -> bool {
        fn same_sparse(a: &SparseColMat<usize, f64>, b: &SparseColMat<usize, f64>) -> bool {
            let (sa, sb) = (a.symbolic(), b.symbolic());
            a.nrows() == b.nrows()
                && a.ncols() == b.ncols()
                && sa.col_ptr() == sb.col_ptr()
                && sa.row_idx() == sb.row_idx()
                && a.val() == b.val()
        }
        self.lambda_max == other.lambda_max
            && self.options == other.options
            && self.k_ib == other.k_ib
            && self.m_ib == other.m_ib
            && self.loads == other.loads
            && same_sparse(&self.k_ii, &other.k_ii)
            && same_sparse(&self.m_ii, &other.m_ii)
    }
}

/// A component's interior basis: what [`super::CraigBampton`] keeps of the interior beside the
/// reduced pencil, whose retained blocks it assembles anew each time.
pub(super) struct ComponentBasis {
    /// M_II-orthonormal, diagonalising K_II: the fixed-interface modes, then the static
    /// corrections' Ritz vectors.
    pub interior_modes: NormalModes,
    /// How many of `interior_modes` are fixed-interface modes.
    pub fixed_interface_modes: usize,
    /// Ψ = −K_II⁻¹ K_IB and M_II Ψ, interior × boundary.
    pub psi: Mat<f64>,
    pub m_psi: Mat<f64>,
    /// The interior eigen solves, one per connected part of the interior.
    pub reports: Vec<SolveReport>,
}

/// The two most recently used interior bases, by their inputs; shared between threads. Two: a
/// study's base model and its variant of the moment (the paper's curved wheelset and the one at
/// its threshold angles) both stay, and a miss frees the least recently used basis before the
/// new one is solved, so the cache never holds three (a solid rail's is hundreds of MB).
#[derive(Default)]
pub struct ComponentCache {
    kept: Mutex<VecDeque<(ComponentInputs, Arc<ComponentBasis>)>>,
    hits: AtomicUsize,
}

/// How many bases a [`ComponentCache`] keeps.
const KEPT: usize = 2;

impl ComponentCache {
    /// How many reductions were served from the cache.
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::Relaxed)
    }

    /// A kept basis computed from inputs equal to `inputs`, now the most recently used;
    /// otherwise None, and the least recently used one is dropped if the cache is full.
    pub(super) fn take_matching(&self, inputs: &ComponentInputs) -> Option<Arc<ComponentBasis>> {
        let mut kept = self.kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        match kept.iter().position(|(k, _)| k == inputs) {
            Some(at) => {
                self.hits.fetch_add(1, Ordering::Relaxed);
                let entry = kept.remove(at).expect("a found position");
                let basis = Arc::clone(&entry.1);
                kept.push_back(entry);
                Some(basis)
            }
            None => {
                if kept.len() == KEPT {
                    kept.pop_front();
                }
                None
            }
        }
    }

    /// Keeps `basis` as the most recently used, in place of the least recently used one if the
    /// cache is full.
    pub(super) fn keep(&self, inputs: ComponentInputs, basis: Arc<ComponentBasis>) {
        let mut kept = self.kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        if kept.len() == KEPT {
            kept.pop_front();
        }
        kept.push_back((inputs, basis));
    }
}
