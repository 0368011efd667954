//! The sparse symmetric pencil (K, M) in the layouts the sparse eigen solver needs: both matrices
//! as given (both triangles) for products, and the lower triangle of the union of their patterns,
//! on which every K − σM is factorised with one symbolic analysis.

use faer::sparse::{SparseColMat, SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Mat, MatMut, MatRef, Par};
use rayon::prelude::*;

use super::EigenError;

/// Entries of K or M that differ from their transposed partner by more than this, relative to
/// the largest entry, are an input error (assembly round-off is far smaller).
const SYMMETRY_TOLERANCE: f64 = 1e-10;

/// K and M, checked square, equally sized and symmetric, with the shared lower pattern.
pub(crate) struct Pencil<'a> {
    k: SparseColMatRef<'a, usize, f64>,
    m: SparseColMatRef<'a, usize, f64>,
    /// Column pointers and row indices of the lower triangle of pattern(K) ∪ pattern(M).
    lower_col_ptr: Vec<usize>,
    lower_row_idx: Vec<usize>,
    /// K and M on that lower pattern (zero where one of them has no entry).
    k_lower: Vec<f64>,
    m_lower: Vec<f64>,
    /// |K_ii| and |M_ii|: the scale against which a pivot of K − σM counts as zero.
    k_diag: Vec<f64>,
    m_diag: Vec<f64>,
    k_norm: f64,
    m_norm: f64,
}

impl<'a> Pencil<'a> {
    pub fn new(k: &'a SparseColMat<usize, f64>, m: &'a SparseColMat<usize, f64>) -> Result<Self, EigenError> {
        let n = k.nrows();
        if k.ncols() != n || m.nrows() != n || m.ncols() != n {
            return Err(EigenError::Dimension(format!("K is {}x{}, M is {}x{}", n, k.ncols(), m.nrows(), m.ncols())));
        }
        if n == 0 {
            return Err(EigenError::InvalidInput("the pencil has no degrees of freedom".into()));
        }
        let (k, m) = (k.as_ref(), m.as_ref());
        check_symmetric(k, "K")?;
        check_symmetric(m, "M")?;

        // Union of the lower patterns, accumulated column by column through a dense scatter.
        let mut lower_col_ptr = Vec::with_capacity(n + 1);
        let (mut lower_row_idx, mut k_lower, mut m_lower) = (Vec::new(), Vec::new(), Vec::new());
        let mut slot = vec![usize::MAX; n];
        lower_col_ptr.push(0);
        for j in 0..n {
            let start = lower_row_idx.len();
            for (matrix, is_k) in [(k, true), (m, false)] {
                for (&i, &v) in matrix.row_idx_of_col_raw(j).iter().zip(matrix.val_of_col(j)) {
                    if i < j {
                        continue;
                    }
                    if slot[i] == usize::MAX || slot[i] < start {
                        slot[i] = lower_row_idx.len();
                        lower_row_idx.push(i);
                        k_lower.push(0.0);
                        m_lower.push(0.0);
                    }
                    let p = slot[i];
                    if is_k {
                        k_lower[p] += v;
                    } else {
                        m_lower[p] += v;
                    }
                }
            }
            // faer wants each column's rows sorted.
            let mut column: Vec<(usize, f64, f64)> =
                (start..lower_row_idx.len()).map(|p| (lower_row_idx[p], k_lower[p], m_lower[p])).collect();
            column.sort_unstable_by_key(|entry| entry.0);
            for (p, (i, kv, mv)) in (start..).zip(column) {
                (lower_row_idx[p], k_lower[p], m_lower[p]) = (i, kv, mv);
            }
            lower_col_ptr.push(lower_row_idx.len());
        }
        let mut k_diag = vec![0.0; n];
        let mut m_diag = vec![0.0; n];
        for j in 0..n {
            for p in lower_col_ptr[j]..lower_col_ptr[j + 1] {
                if lower_row_idx[p] == j {
                    k_diag[j] = k_lower[p].abs();
                    m_diag[j] = m_lower[p];
                }
            }
        }
        if let Some(j) = m_diag.iter().position(|&d| !(d > 0.0)) {
            return Err(EigenError::InvalidInput(format!(
                "M has a non-positive diagonal entry M[{j},{j}] = {}: the mass matrix must be positive definite",
                m_diag[j]
            )));
        }
        Ok(Self {
            k,
            m,
            lower_col_ptr,
            lower_row_idx,
            k_lower,
            m_lower,
            k_diag,
            m_diag,
            k_norm: one_norm(k),
            m_norm: one_norm(m),
        })
    }

    pub fn dim(&self) -> usize {
        self.k.nrows()
    }

    /// The lower triangle of pattern(K) ∪ pattern(M).
    pub fn lower_pattern(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.dim(), self.dim(), &self.lower_col_ptr, None, &self.lower_row_idx)
    }

    /// The values of K − σM on [`Self::lower_pattern`].
    pub fn shifted_lower_values(&self, sigma: f64) -> Vec<f64> {
        self.k_lower.iter().zip(&self.m_lower).map(|(k, m)| k - sigma * m).collect()
    }

    /// |K_ii| + |σ| M_ii: the magnitude of row i of K − σM before elimination.
    pub fn pivot_scale(&self, i: usize, sigma: f64) -> f64 {
        self.k_diag[i] + sigma.abs() * self.m_diag[i]
    }

    /// ‖K‖₁ (= ‖K‖∞, an upper bound of ‖K‖₂ for symmetric K).
    pub fn k_norm(&self) -> f64 {
        self.k_norm
    }

    /// ‖K‖₁ / ‖M‖₁: a scale of the pencil's eigenvalues (of the order of the largest).
    pub fn eigenvalue_scale(&self) -> f64 {
        self.k_norm / self.m_norm
    }

    /// y = K x; `par` splits the columns of x between threads.
    pub fn mul_k(&self, x: MatRef<'_, f64>, y: MatMut<'_, f64>, par: Par) {
        parallel_columns(self.k, x, y, par);
    }

    /// y = M x; `par` splits the columns of x between threads.
    pub fn mul_m(&self, x: MatRef<'_, f64>, y: MatMut<'_, f64>, par: Par) {
        parallel_columns(self.m, x, y, par);
    }
}

/// [`symmetric_mul`] on `par`'s threads, each taking a contiguous block of columns (the product
/// is a gather per row, sequential by nature; wide x, as static responses are, splits well).
fn parallel_columns(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>, par: Par) {
    let threads = par.degree().min(x.ncols());
    if threads <= 1 {
        return symmetric_mul(a, x, y);
    }
    let width = x.ncols().div_ceil(threads);
    let blocks: Vec<Mat<f64>> = (0..x.ncols())
        .step_by(width)
        .collect::<Vec<_>>()
        .into_par_iter()
        .map(|first| {
            let cols = width.min(x.ncols() - first);
            let mut block = Mat::zeros(x.nrows(), cols);
            symmetric_mul(a, x.subcols(first, cols), block.as_mut());
            block
        })
        .collect();
    for (i, block) in blocks.iter().enumerate() {
        y.as_mut().subcols_mut(i * width, block.ncols()).copy_from(block);
    }
}

/// y = A x for symmetric A stored with both triangles: column j of A is also its row j, so each
/// row of y gathers whole rows of x. x is copied row-major first so that every gather reads one
/// contiguous run (faer's generic sparse × dense product walks the matrix once per column of x).
fn symmetric_mul(a: SparseColMatRef<'_, usize, f64>, x: MatRef<'_, f64>, mut y: MatMut<'_, f64>) {
    let (n, b) = (x.nrows(), x.ncols());
    let mut x_rows = vec![0.0; n * b];
    for c in 0..b {
        for (i, v) in x.col(c).iter().enumerate() {
            x_rows[i * b + c] = *v;
        }
    }
    let mut acc = vec![0.0; b];
    for j in 0..n {
        acc.fill(0.0);
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            for (s, xv) in acc.iter_mut().zip(&x_rows[i * b..(i + 1) * b]) {
                *s += v * xv;
            }
        }
        for (c, s) in acc.iter().enumerate() {
            y[(j, c)] = *s;
        }
    }
}

fn one_norm(a: SparseColMatRef<'_, usize, f64>) -> f64 {
    (0..a.ncols()).map(|j| a.val_of_col(j).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max)
}

/// Compares A with Aᵀ entry by entry (O(nnz), through a transposed copy and a dense scatter).
fn check_symmetric(a: SparseColMatRef<'_, usize, f64>, matrix: &'static str) -> Result<(), EigenError> {
    let n = a.ncols();
    // Transpose by counting sort: column i of Aᵀ holds row i of A.
    let mut t_ptr = vec![0usize; n + 1];
    for j in 0..n {
        for &i in a.row_idx_of_col_raw(j) {
            t_ptr[i + 1] += 1;
        }
    }
    for i in 0..n {
        t_ptr[i + 1] += t_ptr[i];
    }
    let mut fill = t_ptr.clone();
    let mut t_idx = vec![0usize; t_ptr[n]];
    let mut t_val = vec![0.0; t_ptr[n]];
    for j in 0..n {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            t_idx[fill[i]] = j;
            t_val[fill[i]] = v;
            fill[i] += 1;
        }
    }
    let largest = a.val().iter().fold(0.0f64, |acc, v| acc.max(v.abs()));
    let mut diff = vec![0.0; n];
    let mut asymmetry = 0.0f64;
    for j in 0..n {
        for (&i, &v) in a.row_idx_of_col_raw(j).iter().zip(a.val_of_col(j)) {
            diff[i] += v;
        }
        for p in t_ptr[j]..t_ptr[j + 1] {
            diff[t_idx[p]] -= t_val[p];
        }
        for &i in a.row_idx_of_col_raw(j).iter().chain(&t_idx[t_ptr[j]..t_ptr[j + 1]]) {
            asymmetry = asymmetry.max(diff[i].abs());
            diff[i] = 0.0;
        }
    }
    if asymmetry > SYMMETRY_TOLERANCE * largest {
        return Err(EigenError::NotSymmetric { matrix, asymmetry, largest });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;
    use faer::Mat;

    fn sparse(n: usize, entries: &[(usize, usize, f64)]) -> SparseColMat<usize, f64> {
        let triplets: Vec<_> = entries.iter().map(|&(i, j, v)| Triplet::new(i, j, v)).collect();
        SparseColMat::try_new_from_triplets(n, n, &triplets).unwrap()
    }

    /// Products against the dense product of the same matrix (independent: faer's dense matmul).
    #[test]
    fn symmetric_product_matches_dense_product() {
        let k = sparse(
            4,
            &[(0, 0, 4.0), (1, 1, 5.0), (2, 2, 6.0), (3, 3, 7.0), (0, 2, -1.5), (2, 0, -1.5), (1, 3, 2.0), (3, 1, 2.0)],
        );
        let m = sparse(4, &[(0, 0, 1.0), (1, 1, 2.0), (2, 2, 3.0), (3, 3, 4.0), (0, 1, 0.25), (1, 0, 0.25)]);
        let pencil = Pencil::new(&k, &m).unwrap();
        let x = Mat::from_fn(4, 3, |i, j| (i * 3 + j) as f64 - 4.0);
        let mut y = Mat::zeros(4, 3);
        for par in [Par::Seq, Par::rayon(2)] {
            pencil.mul_k(x.as_ref(), y.as_mut(), par);
            let expected = k.to_dense() * &x;
            assert!((&y - &expected).norm_max() < 1e-14);
            pencil.mul_m(x.as_ref(), y.as_mut(), par);
            assert!((&y - m.to_dense() * &x).norm_max() < 1e-14);
        }
        // The shared lower pattern holds K − σM exactly.
        let sigma = 0.5;
        let values = pencil.shifted_lower_values(sigma);
        let shifted = k.to_dense() - m.to_dense() * faer::Scale(sigma);
        let pattern = pencil.lower_pattern();
        for j in 0..4 {
            for (p, &i) in pattern.row_idx_of_col_raw(j).iter().enumerate() {
                assert!(i >= j);
                assert_eq!(values[pattern.col_range(j).start + p], shifted[(i, j)]);
            }
        }
    }

    #[test]
    fn asymmetric_input_is_rejected() {
        let k = sparse(2, &[(0, 0, 2.0), (1, 1, 2.0), (0, 1, -1.0)]);
        let m = sparse(2, &[(0, 0, 1.0), (1, 1, 1.0)]);
        assert!(matches!(Pencil::new(&k, &m), Err(EigenError::NotSymmetric { matrix: "K", .. })));
    }
}
