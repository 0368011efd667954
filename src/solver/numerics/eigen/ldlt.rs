//! Sparse LDLᵀ of K − σM: the shift-invert operator's solves and, by Sylvester's law of inertia,
//! the Sturm count — the number of negative pivots equals the number of eigenvalues below σ.
//!
//! One symbolic analysis (AMD ordering, elimination tree, supernodes) serves every shift, since
//! the pattern of K − σM does not depend on σ.
//!
//! **Singular shifts.** When σ is (numerically) an eigenvalue, K − σM is singular: a pivot comes out
//! zero or rounding noise and its sign — hence the count — means nothing. A pivot counts as zero when
//! |dᵢ| ≤ 1e-12 (|Kᵢᵢ| + |σ| Mᵢᵢ). σ is then moved *up* by a relative 1e-8 (then 1e-6, 1e-4)
//! of max(|σ|, 1e-6 ‖K‖₁/‖M‖₁) and factorised again; the shift actually used is reported. Moving
//! up means an eigenvalue sitting on σ is counted as below it, matching the cutoff ω² ≤ λ_max.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef, SymbolicCholesky,
    SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::{SparseColMat, SparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

use super::pencil::Pencil;
use super::EigenError;

/// A pivot this small relative to its row's scale is treated as zero (see the module doc).
const ZERO_PIVOT: f64 = 1e-12;
/// Successive relative nudges of a singular shift.
const NUDGES: [f64; 3] = [1e-8, 1e-6, 1e-4];

/// Number of eigenvalues of K φ = λ M φ below σ (K, M symmetric with both triangles stored, M
/// positive definite), from the inertia of an LDLᵀ of K − σM. If σ is numerically an eigenvalue it
/// is nudged upwards (module doc), so an eigenvalue at σ counts as below.
pub fn count_below(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    sigma: f64,
) -> Result<usize, EigenError> {
    let pencil = Pencil::new(k, m)?;
    let inverter = ShiftInverter::new(&pencil)?;
    Ok(inverter.factorize(sigma, Par::Seq)?.negative_pivots)
}

/// The symbolic LDLᵀ of the pencil's shared pattern, reused for every shift.
pub(crate) struct ShiftInverter<'p> {
    pencil: &'p Pencil<'p>,
    symbolic: SymbolicCholesky<usize>,
}

/// LDLᵀ of K − σM at one shift.
pub(crate) struct ShiftedLdlt<'s> {
    inverter: &'s ShiftInverter<'s>,
    /// The shift actually factorised (the requested one unless it had to be nudged).
    pub shift: f64,
    /// Negative pivots: the number of eigenvalues below `shift`.
    pub negative_pivots: usize,
    /// Whether `shift` differs from the requested shift.
    pub nudged: bool,
    values: Vec<f64>,
}

impl<'p> ShiftInverter<'p> {
    pub fn new(pencil: &'p Pencil<'p>) -> Result<Self, EigenError> {
        let symbolic = factorize_symbolic_cholesky(
            pencil.lower_pattern(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| EigenError::Factorization(format!("symbolic analysis: {e:?}")))?;
        Ok(Self { pencil, symbolic })
    }

    pub fn pencil(&self) -> &'p Pencil<'p> {
        self.pencil
    }

    /// Factorises K − σM, nudging σ upwards while it is numerically singular.
    pub fn factorize(&self, sigma: f64, par: Par) -> Result<ShiftedLdlt<'_>, EigenError> {
        if !sigma.is_finite() {
            return Err(EigenError::InvalidInput(format!("shift σ = {sigma} is not finite")));
        }
        let base = sigma.abs().max(1e-6 * self.pencil.eigenvalue_scale());
        let shifts = std::iter::once(sigma).chain(NUDGES.iter().map(|r| sigma + r * base));
        for shift in shifts {
            if let Some((values, negative_pivots)) = self.try_factorize(shift, par)? {
                return Ok(ShiftedLdlt { inverter: self, shift, negative_pivots, nudged: shift != sigma, values });
            }
        }
        Err(EigenError::SingularShift { shift: sigma })
    }

    /// The factor values and negative pivot count, or None if K − σM is numerically singular.
    fn try_factorize(&self, sigma: f64, par: Par) -> Result<Option<(Vec<f64>, usize)>, EigenError> {
        let n = self.pencil.dim();
        let a_values = self.pencil.shifted_lower_values(sigma);
        let a = SparseColMatRef::new(self.pencil.lower_pattern(), &a_values);
        let mut values = vec![0.0; self.symbolic.len_val()];
        let mut mem = MemBuffer::try_new(self.symbolic.factorize_numeric_ldlt_scratch::<f64>(par, Default::default()))
            .map_err(|_| EigenError::Factorization("out of memory for the numeric factorisation".into()))?;
        let factored = self.symbolic.factorize_numeric_ldlt(
            &mut values,
            a,
            Side::Lower,
            LdltRegularization::default(),
            par,
            MemStack::new(&mut mem),
            Default::default(),
        );
        if factored.is_err() {
            // faer reports an exactly zero pivot; that is the singular case.
            return Ok(None);
        }
        let pivots = pivots(&self.symbolic, &values);
        debug_assert_eq!(pivots.len(), n);
        let original = |i: usize| self.symbolic.perm().map_or(i, |p| p.arrays().0[i]);
        let mut negative = 0;
        for (i, &d) in pivots.iter().enumerate() {
            if !(d.abs() > ZERO_PIVOT * self.pencil.pivot_scale(original(i), sigma)) {
                return Ok(None);
            }
            negative += usize::from(d < 0.0);
        }
        Ok(Some((values, negative)))
    }
}

impl ShiftedLdlt<'_> {
    /// rhs ← (K − σM)⁻¹ rhs.
    pub fn solve_in_place(&self, rhs: MatMut<'_, f64>, par: Par) {
        let symbolic = &self.inverter.symbolic;
        let mut mem = MemBuffer::new(symbolic.solve_in_place_scratch::<f64>(rhs.ncols(), par));
        LdltRef::new(symbolic, &self.values).solve_in_place_with_conj(Conj::No, rhs, par, MemStack::new(&mut mem));
    }
}

/// The diagonal D of an LDLᵀ factor, in elimination (permuted) order.
fn pivots(symbolic: &SymbolicCholesky<usize>, values: &[f64]) -> Vec<f64> {
    match symbolic.raw() {
        // Simplicial columns are sorted, so each starts with its diagonal, which holds dⱼ.
        SymbolicCholeskyRaw::Simplicial(s) => s.col_ptr()[..s.ncols()].iter().map(|&p| values[p]).collect(),
        // Supernodal: D sits on the diagonal of each supernode's leading block.
        SymbolicCholeskyRaw::Supernodal(s) => {
            let factor = SupernodalLdltRef::new(s, values);
            (0..s.n_supernodes())
                .flat_map(|node| {
                    let block = factor.supernode(node).val();
                    (0..block.ncols()).map(move |c| block[(c, c)])
                })
                .collect()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_problems::{chain, ChainEnds};
    use super::*;

    /// Fixed–fixed chain, closed form ω_j² = 4 k/m sin²(jπ/(2(n+1))): the count below a shift
    /// placed between consecutive closed-form eigenvalues is exactly j.
    #[test]
    fn sturm_count_matches_closed_form_chain() {
        let problem = chain(400, ChainEnds::Fixed);
        assert_eq!(count_below(&problem.k, &problem.m, 0.5 * problem.eigenvalue(0)).unwrap(), 0);
        for j in [0usize, 1, 7, 150, 398] {
            let sigma = 0.5 * (problem.eigenvalue(j) + problem.eigenvalue(j + 1));
            assert_eq!(count_below(&problem.k, &problem.m, sigma).unwrap(), j + 1, "shift {sigma}");
        }
    }

    /// Free–free chain (closed form: one zero eigenvalue): K alone is singular, so the count at
    /// σ = 0 needs the nudge, which counts the rigid-body mode as below.
    #[test]
    fn singular_shift_is_nudged_and_counts_the_zero_mode() {
        let problem = chain(300, ChainEnds::Free);
        let pencil = Pencil::new(&problem.k, &problem.m).unwrap();
        let inverter = ShiftInverter::new(&pencil).unwrap();
        let factor = inverter.factorize(0.0, Par::Seq).unwrap();
        assert!(factor.nudged && factor.shift > 0.0 && factor.shift < problem.eigenvalue(1));
        assert_eq!(factor.negative_pivots, 1);
        assert_eq!(count_below(&problem.k, &problem.m, -1e-3 * problem.eigenvalue(1)).unwrap(), 0);
    }
}
