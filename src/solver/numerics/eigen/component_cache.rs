//! Interior bases of Craig–Bampton reductions kept part by part (each connected part of an
//! interior: the wheelset, each solid rail segment) by what they were computed from, so that a
//! scenario that changes only what lies outside a part (the sleeper supports, the rail length, a
//! sleeper-bay offset for the wheelset; the wheel mesh for a solid rail segment) reuses that
//! part's fixed-interface modes, constraint modes and static corrections instead of solving them
//! again: on the curved scenario that is most of a normal-mode analysis. The inputs are compared
//! exactly, entry for entry (no hash), so a hit gives the very basis a new solve would.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use faer::sparse::SparseColMat;
use faer::Mat;

use super::slicing::{LanczosOptions, NormalModes, SolveReport};

/// Everything one connected part's interior basis is computed from: its blocks, its coupling to
/// the boundary DOFs it touches (in the component's boundary order, entries as (part position,
/// value)), its rows of the interior loads, the interior cutoff and the eigen solver's settings.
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

/// One connected part's interior basis, on the part's own positions: what [`super::CraigBampton`]
/// keeps of it beside the reduced pencil, whose blocks it assembles anew each time.
pub(super) struct PartBasis {
    /// M_II-orthonormal, diagonalising K_II: the fixed-interface modes, then the static
    /// corrections' Ritz vectors.
    pub modes: NormalModes,
    /// How many of `modes` are fixed-interface modes.
    pub fixed_interface_modes: usize,
    /// Ψ = −K_II⁻¹ K_IB and M_II Ψ, part positions × the boundary DOFs the part touches.
    pub psi: Mat<f64>,
    pub m_psi: Mat<f64>,
    /// The part's interior eigen solve.
    pub report: SolveReport,
}

/// A part's basis with the inputs it was computed from.
pub(super) struct KeptPart {
    pub inputs: ComponentInputs,
    pub basis: Arc<PartBasis>,
}

/// The parts of the two most recent reductions, by their inputs; shared between threads. Two: a
/// study's base model and its variant of the moment (the paper's curved wheelset and the one at
/// its threshold angles) both stay. A reduction with a new part drops the oldest reduction's
/// parts (those it does not reuse) before solving, so the cache never holds the parts of three
/// (a solid rail segment's basis is hundreds of MB).
#[derive(Default)]
pub struct ComponentCache {
    /// Newest last.
    kept: Mutex<VecDeque<Vec<Arc<KeptPart>>>>,
    hits: AtomicUsize,
}

/// How many reductions' parts a [`ComponentCache`] keeps.
const REDUCTIONS: usize = 2;

impl ComponentCache {
    /// How many reductions reused a kept basis for at least one of their parts.
    pub fn hits(&self) -> usize {
        self.hits.load(Ordering::Relaxed)
    }

    /// For each part's inputs, the kept part computed from equal inputs, if any. Where some part
    /// is new and the cache is full, the oldest reduction's parts are dropped now.
    pub(super) fn matching(&self, parts: &[&ComponentInputs]) -> Vec<Option<Arc<KeptPart>>> {
        let mut kept = self.kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        let found: Vec<Option<Arc<KeptPart>>> =
            parts.iter().map(|&inputs| kept.iter().flatten().find(|k| k.inputs == *inputs).cloned()).collect();
        if found.iter().any(Option::is_some) {
            self.hits.fetch_add(1, Ordering::Relaxed);
        }
        if found.iter().any(Option::is_none) && kept.len() == REDUCTIONS {
            kept.pop_front();
        }
        found
    }

    /// Keeps one reduction's parts as the newest, in place of a kept reduction made of some of
    /// the same parts, else of the oldest one if full.
    pub(super) fn keep(&self, parts: Vec<Arc<KeptPart>>) {
        let mut kept = self.kept.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        kept.retain(|reduction| !reduction.iter().all(|k| parts.iter().any(|p| Arc::ptr_eq(p, k))));
        if kept.len() == REDUCTIONS {
            kept.pop_front();
        }
        kept.push_back(parts);
    }
}
