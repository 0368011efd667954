//! The projection basis Φ on the tied DOFs (the normal modes, then any
//! static corrections) kept as it was computed: explicitly, or as the
//! wheelset's Craig–Bampton map times vectors in its reduced coordinates,
//! Φ = T Y. The complex step reads only some rows of Φ (the contacts, the
//! dampers, the rails) and a few combinations Φ c (the mode shapes asked
//! for), so the reduced form is never expanded whole: that saves the n × k
//! product (0.9 s on the curved model) and its 313 MB.

use std::sync::Arc;

use faer::sparse::SparseColMat;
use faer::{Mat, MatRef};
use rayon::prelude::*;

use crate::solver::numerics::eigen::{CraigBampton, NormalModes};

/// Φ with its ω², M-orthonormal on the tied DOFs.
#[derive(Clone)]
pub struct ModalBasis {
    /// ω² and the vectors in the basis' own coordinates: the tied DOFs, or
    /// the reduced DOFs of `map`.
    pub modes: NormalModes,
    /// The Craig–Bampton map T from the reduced DOFs to the tied ones.
    pub map: Option<Arc<CraigBampton>>,
}

impl ModalBasis {
    /// Number of basis vectors.
    pub fn len(&self) -> usize {
        self.modes.eigenvalues.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The rows `dofs` (tied DOFs) of Φ, |dofs| × k.
    pub fn rows(&self, dofs: &[usize]) -> Mat<f64> {
        match &self.map {
            None => Mat::from_fn(dofs.len(), self.len(), |i, j| self.modes.vectors[(dofs[i], j)]),
            Some(map) => map.expand_rows(self.modes.vectors.as_ref(), dofs),
        }
    }

    /// Φ c on every tied DOF.
    pub fn combine(&self, c: MatRef<'_, f64>) -> Mat<f64> {
        let y = &self.modes.vectors * c;
        match &self.map {
            None => y,
            Some(map) => map.expand(y.as_ref()),
        }
    }

    /// Φᵀ A Φ for a sparse symmetric A on the tied DOFs, from the rows of Φ
    /// that A touches (a damper group or a rail's mass touches few of them).
    pub fn project(&self, a: &SparseColMat<usize, f64>) -> Mat<f64> {
        let (phi, columns) = self.touched_product(a);
        let a_phi = Mat::from_fn(phi.nrows(), self.len(), |i, j| columns[j][i]);
        phi.transpose() * &a_phi
    }

    /// The diagonal of Φᵀ A Φ: φⱼᵀ A φⱼ for every basis vector.
    pub fn quadratic_forms(&self, a: &SparseColMat<usize, f64>) -> Vec<f64> {
        let (phi, columns) = self.touched_product(a);
        columns
            .iter()
            .enumerate()
            .map(|(j, column)| column.iter().zip(phi.col(j).iter()).map(|(x, y)| x * y).sum())
            .collect()
    }

    /// Φ's rows where symmetric A has entries (Φ_s), and the columns of
    /// A_ss Φ_s, one per basis vector (formed in parallel, each a walk of A).
    fn touched_product(&self, a: &SparseColMat<usize, f64>) -> (Mat<f64>, Vec<Vec<f64>>) {
        let sym = a.symbolic();
        let touched: Vec<usize> = (0..a.ncols()).filter(|&c| sym.col_ptr()[c + 1] > sym.col_ptr()[c]).collect();
        let mut local = vec![usize::MAX; a.ncols()];
        for (i, &c) in touched.iter().enumerate() {
            local[c] = i;
        }
        let phi = self.rows(&touched);
        let columns = (0..self.len())
            .into_par_iter()
            .map(|j| {
                let mut column = vec![0.0; touched.len()];
                for (ci, &col) in touched.iter().enumerate() {
                    let x = phi[(ci, j)];
                    for p in sym.col_ptr()[col]..sym.col_ptr()[col + 1] {
                        column[local[sym.row_idx()[p]]] += a.val()[p] * x;
                    }
                }
                column
            })
            .collect();
        (phi, columns)
    }

    /// The modes with ω² ≤ `omega2` (the basis is in ascending order).
    pub fn below(&self, omega2: f64) -> ModalBasis {
        let k = self.modes.eigenvalues.partition_point(|&w| w <= omega2);
        ModalBasis {
            modes: NormalModes {
                eigenvalues: self.modes.eigenvalues[..k].to_vec(),
                vectors: self.modes.vectors.subcols(0, k).to_owned(),
            },
            map: self.map.clone(),
        }
    }

    /// Appends `extra`'s vectors, which must be in the same coordinates.
    pub fn extend(&mut self, extra: NormalModes) {
        self.modes.eigenvalues.extend(&extra.eigenvalues);
        self.modes.vectors = faer::concat![[self.modes.vectors, extra.vectors]];
    }
}
