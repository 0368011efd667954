//! The projection basis Φ on the tied DOFs (the normal modes, then any
//! static corrections) kept as it was computed: explicitly, or as the
//! wheelset's Craig–Bampton map times vectors in its reduced coordinates,
//! Φ = T Y. The complex step reads only some rows of Φ (the contacts, the
//! dampers, the rails) and a few combinations Φ c (the mode shapes asked
//! for), so the reduced form is never expanded whole: that saves the n × k
//! product (0.9 s on the curved model) and its 313 MB.

use std::borrow::Cow;
use std::sync::Arc;

use faer::linalg::matmul::triangular::{self, BlockStructure};
use faer::sparse::linalg::matmul::sparse_dense_matmul;
use faer::sparse::SparseColMat;
use faer::{Accum, Mat, MatRef, Par};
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
        self.on_tied((&self.modes.vectors * c).as_ref())
    }

    /// T y for vectors y in the basis' own coordinates.
    fn on_tied(&self, y: MatRef<'_, f64>) -> Mat<f64> {
        match &self.map {
            None => y.to_owned(),
            Some(map) => map.expand(y),
        }
    }

    /// A symmetric A on the tied DOFs in the basis' own coordinates: itself, or Tᵀ A T by the
    /// reduction's blocks (`CraigBampton::reduce`), so that the reduced vectors are never
    /// expanded: for a rail's mass on the 0.6 m solid rail segment that read only the segment's
    /// interior rows of the reduction's basis instead of expanding every mode on them.
    pub fn own<'a>(&self, a: &'a SparseColMat<usize, f64>) -> Cow<'a, SparseColMat<usize, f64>> {
        match &self.map {
            None => Cow::Borrowed(a),
            Some(map) => Cow::Owned(map.reduce(a)),
        }
    }

    /// Φᵀ A Φ for a sparse symmetric A on the tied DOFs, from the rows of the
    /// basis vectors that A (in their own coordinates) touches: a damper group
    /// or a rail's mass touches few of them. Only its lower triangle is
    /// multiplied out (half the product's work), then mirrored.
    pub fn project(&self, a: &SparseColMat<usize, f64>) -> Mat<f64> {
        self.project_own(&self.own(a))
    }

    /// [`project`](Self::project) for an A already in the basis' own
    /// coordinates ([`own`](Self::own)).
    pub fn project_own(&self, a: &SparseColMat<usize, f64>) -> Mat<f64> {
        let (phi_t, a_phi_t) = self.touched_product(a);
        let mut p = Mat::zeros(self.len(), self.len());
        triangular::matmul(
            p.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Replace,
            &phi_t,
            BlockStructure::Rectangular,
            a_phi_t.transpose(),
            BlockStructure::Rectangular,
            1.0,
            Par::rayon(0),
        );
        Mat::from_fn(p.nrows(), p.ncols(), |i, j| if i >= j { p[(i, j)] } else { p[(j, i)] })
    }

    /// Φᵀ A Φ for A in the basis' own coordinates ([`own`](Self::own)) when
    /// the block of the first `known.nrows()` vectors is known (the normal
    /// modes' projection, which the analysis keeps): only the later vectors'
    /// columns are formed, as A W for those few vectors W.
    pub fn project_extending(&self, a: &SparseColMat<usize, f64>, known: MatRef<'_, f64>) -> Mat<f64> {
        let (k, k0) = (self.len(), known.nrows());
        assert!(known.ncols() == k0 && k0 <= k, "a known block of {k0} x {} for {k} vectors", known.ncols());
        if k0 == k {
            return known.to_owned();
        }
        let mut aw = Mat::zeros(a.nrows(), k - k0);
        sparse_dense_matmul(
            aw.as_mut(),
            Accum::Replace,
            a.as_ref(),
            self.modes.vectors.subcols(k0, k - k0),
            1.0,
            Par::Seq,
        );
        let later = self.modes.vectors.transpose() * &aw;
        Mat::from_fn(k, k, |i, j| match (i < k0, j < k0) {
            (true, true) => known[(i, j)],
            (_, false) => later[(i, j - k0)],
            (false, true) => later[(j, i - k0)],
        })
    }

    /// Yᵀ_s and (A_ss Y_s)ᵀ, k × |s|, for the rows s of the vectors Y (own
    /// coordinates) where symmetric A (own coordinates) has entries: each
    /// touched row's k values contiguous, so a column of the product is a sum
    /// of contiguous axpys over that row's entries of A (the rows in
    /// parallel). A basis vector at a time, with A's entries walked per
    /// vector, took 2.9 s a rail on the solid rail segment.
    fn touched_product(&self, a: &SparseColMat<usize, f64>) -> (Mat<f64>, Mat<f64>) {
        let sym = a.symbolic();
        let touched: Vec<usize> = (0..a.ncols()).filter(|&c| sym.col_ptr()[c + 1] > sym.col_ptr()[c]).collect();
        let mut local = vec![usize::MAX; a.ncols()];
        for (i, &c) in touched.iter().enumerate() {
            local[c] = i;
        }
        let y = &self.modes.vectors;
        let phi_t = Mat::from_fn(self.len(), touched.len(), |j, i| y[(touched[i], j)]);
        let mut a_phi_t = Mat::zeros(self.len(), touched.len());
        a_phi_t.par_col_iter_mut().enumerate().for_each(|(ci, column)| {
            let col = touched[ci];
            let sum = column.try_as_col_major_mut().expect("an owned matrix's columns are contiguous").as_slice_mut();
            for p in sym.col_ptr()[col]..sym.col_ptr()[col + 1] {
                let v = a.val()[p];
                for (s, x) in sum.iter_mut().zip(phi_t.col_as_slice(local[sym.row_idx()[p]])) {
                    *s += v * x;
                }
            }
        });
        (phi_t, a_phi_t)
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

#[cfg(test)]
mod tests {
    use faer::sparse::Triplet;

    use super::*;

    /// `project` (the touched rows, the lower triangle mirrored) and
    /// `project_extending` (a known leading block, the later columns by A W)
    /// against the dense product Φᵀ A Φ, on a symmetric A that leaves some
    /// DOFs untouched.
    #[test]
    fn projections_equal_the_dense_product() {
        let (n, k) = (9, 5);
        let mut entries = Vec::new();
        for (i, j, v) in [(0, 0, 2.0), (0, 3, -0.5), (3, 3, 1.5), (4, 4, 3.0), (4, 7, 0.25), (7, 7, 1.0), (3, 7, 0.125)]
        {
            entries.push(Triplet::new(i, j, v));
            if i != j {
                entries.push(Triplet::new(j, i, v));
            }
        }
        let a = SparseColMat::try_new_from_triplets(n, n, &entries).unwrap();
        let vectors = Mat::from_fn(n, k, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * j as f64);
        let basis = ModalBasis { modes: NormalModes { eigenvalues: vec![1.0; k], vectors }, map: None };
        let dense = basis.modes.vectors.transpose() * a.to_dense() * &basis.modes.vectors;
        let apart = |p: &Mat<f64>| (p - &dense).norm_max() / dense.norm_max();
        let projected = basis.project(&a);
        assert!(apart(&projected) < 1e-14, "project: {:e}", apart(&projected));
        for known in 0..=k {
            let extended = basis.project_extending(&a, dense.submatrix(0, 0, known, known));
            assert!(apart(&extended) < 1e-14, "{known} known: {:e}", apart(&extended));
        }
    }
}
