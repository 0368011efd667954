//! Shift-invert block Lanczos for the eigenpairs of one slice [lower, upper) of the spectrum.
//!
//! The operator is Op = (K − σM)⁻¹ M; it is self-adjoint in the M-inner product and maps an
//! eigenvalue λ to θ = 1/(λ − σ), so the eigenvalues nearest σ converge first and the slice edges
//! last. σ sits inside the slice, moved towards the side with the denser neighbour (see
//! `slicing`). The basis Q is kept M-orthonormal by full reorthogonalisation (classical
//! Gram–Schmidt, a second pass only for a block the first pass left short: see `orthonormalize`)
//! and stored together with MQ, so each block step costs one block solve, one or two products with
//! M and mostly two passes over the basis. The slice's Sturm count says how many pairs to
//! expect, so a run stops as soon as exactly that many Ritz pairs in the slice have converged.
//!
//! When the basis is full, pairs converged far below the tolerance are locked (kept out of the
//! basis, which stays M-orthogonal to them) and the run is thick-restarted from the most wanted
//! Ritz vectors, which keeps the basis — and the quadratic cost of orthogonalisation — bounded.
//! A block of b vectors only reaches b copies of a multiple eigenvalue in exact arithmetic; if a
//! whole basis brings no new pair, what has converged is locked and a fresh random block, kept
//! M-orthogonal to it, reaches the remaining copies.

use std::time::Instant;

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

use super::dense::symmetric_eigen;
use super::ldlt::{ShiftInverter, ShiftedLdlt};
use super::pencil::Pencil;
use super::EigenError;

/// A Krylov direction whose M-norm after reorthogonalisation fell below this fraction of its norm
/// before is numerically in the basis already; it is replaced by a random direction.
const DEFICIENT: f64 = 1e-12;
/// Below this fraction, orthogonality after two Gram–Schmidt passes may be lost to cancellation:
/// the normalised block is orthogonalised once more.
const WEAK: f64 = 1e-3;
/// Basis size per run: this many vectors per wanted pair (plus two blocks), before restarting.
const BASIS_PER_MODE: usize = 3;
/// ... but at least this many blocks: with fewer, the thick restarts of a slice of a few modes
/// among close neighbours stalled (a fixed chain's slice of 18 found 2 with 8 blocks).
const MIN_BASIS_BLOCKS: usize = 16;
/// An eigenvalue this much closer to σ than the slice edge (in θ = 1/(λ − σ)) would leave the
/// others below rounding level: σ is moved instead.
const SHIFT_TOO_CLOSE: f64 = 1e3;
/// The solves are exact only to the LDLᵀ's forward error (≈ 1e-12 relative, more for strongly
/// indefinite K − σM), which, amplified by θ_max/θ_edge, can hold the last pairs of a slice just
/// above the tolerance. When a whole basis brings no new pair, pairs within this factor of the
/// tolerance are accepted; the explicit residual check of every returned pair stays the judge.
const STALLED: f64 = 100.0;
/// Ritz values closer than this (relative) form a cluster, judged converged together.
const CLUSTER: f64 = 1e-8;
/// At a thick restart, only pairs this far below the tolerance leave the basis for the locked
/// set: a locked pair's residual bounds how far the others can converge.
const LOCK: f64 = 1e-3;

/// What one slice asks for: all eigenvalues in [lower, upper), `expected` of them by Sturm count.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SliceSpec {
    pub lower: f64,
    pub upper: f64,
    /// Where to factorise K − σM, inside the slice.
    pub shift: f64,
    pub expected: usize,
}

/// The lowest eigenvalue a slice starting at `lower` can hold. The searched range starts below
/// zero (σ₀ < 0, where the Sturm count must be 0) only so that rigid-body modes, at round-off
/// around zero, are inside it; K is positive semi-definite, so nothing lies further down. Placing
/// the lowest slice's shift and judging its edge from σ₀ instead would put σ far below the wanted
/// eigenvalues when that slice is narrow (seen with 32 modes below 82 Hz: none converged).
pub(crate) fn lowest_eigenvalue_bound(lower: f64) -> f64 {
    lower.max(0.0)
}

/// Knobs of the Lanczos runs (a subset of `LanczosOptions`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LanczosParams {
    pub block_size: usize,
    pub tolerance: f64,
    pub max_restarts: usize,
    pub seed: u64,
}

/// Work and wall time spent on one slice.
#[derive(Clone, Debug, Default)]
pub struct SliceReport {
    /// The slice [lower, upper) of ω² it owns.
    pub lower: f64,
    pub upper: f64,
    /// The shift σ of its factorisation.
    pub shift: f64,
    /// Whether σ had to be moved: off a singular K − σM, or away from an eigenvalue too close.
    pub shift_moved: bool,
    /// Modes in the slice (its Sturm count).
    pub modes: usize,
    /// Lanczos block steps, over all runs.
    pub block_steps: usize,
    /// Right-hand sides solved with the LDLᵀ of K − σM.
    pub solves: usize,
    /// Largest Krylov basis built.
    pub largest_basis: usize,
    /// Restarts with locking (needed only for multiplicities above the block size).
    pub restarts: usize,
    pub factor_seconds: f64,
    pub solve_seconds: f64,
    /// Reorthogonalisation, normalisation and products with M.
    pub orthogonalization_seconds: f64,
    /// Eigen-decompositions of the projected matrix and forming the Ritz vectors.
    pub ritz_seconds: f64,
    /// The explicit residual check of the returned pairs.
    pub residual_seconds: f64,
    pub total_seconds: f64,
}

/// The eigenpairs of one slice, ascending, vectors M-orthonormal.
pub(crate) struct SliceSolution {
    pub eigenvalues: Vec<f64>,
    pub vectors: Mat<f64>,
    pub report: SliceReport,
}

/// Deterministic pseudo-random numbers in [0, 1) (SplitMix64): start blocks are reproducible.
pub(crate) struct Random(u64);

impl Random {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// All eigenpairs of the slice, or `MissingModes` if Lanczos cannot find exactly `expected`.
pub(crate) fn solve_slice(
    inverter: &ShiftInverter<'_>,
    slice: SliceSpec,
    params: LanczosParams,
    par: Par,
) -> Result<SliceSolution, EigenError> {
    let started = Instant::now();
    let mut report =
        SliceReport { lower: slice.lower, upper: slice.upper, modes: slice.expected, ..Default::default() };
    let factor = inverter.factorize(slice.shift, par)?;
    report.shift = factor.shift;
    report.shift_moved = factor.nudged;
    report.factor_seconds = started.elapsed().as_secs_f64();

    let pencil = inverter.pencil();
    let n = pencil.dim();
    let mut solver = SliceSolver {
        pencil,
        factor,
        slice,
        params,
        par,
        rng: Random::new(params.seed),
        report: &mut report,
        locked: Locked { values: Vec::new(), x: Mat::zeros(n, 0), mx: Mat::zeros(n, 0) },
    };
    let mut attempts = 0;
    loop {
        match solver.run()? {
            Outcome::Complete => break,
            Outcome::Stalled => solver.report.restarts += 1,
            Outcome::ShiftTooClose => {
                // Move σ by 1% of the slice, far from that eigenvalue relative to the others.
                let moved = solver.factor.shift + 0.01 * (slice.upper - slice.lower);
                solver.factor = inverter.factorize(moved, par)?;
                solver.report.shift = solver.factor.shift;
                solver.report.shift_moved = true;
            }
        }
        attempts += 1;
        if attempts > params.max_restarts {
            return Err(EigenError::MissingModes {
                expected: slice.expected,
                found: solver.locked.values.len(),
                interval: (slice.lower, slice.upper),
            });
        }
    }
    let Locked { values, x, .. } = solver.locked;
    // Ascending order.
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let eigenvalues = order.iter().map(|&i| values[i]).collect();
    let vectors = Mat::from_fn(n, order.len(), |r, c| x[(r, order[c])]);
    report.total_seconds = started.elapsed().as_secs_f64();
    Ok(SliceSolution { eigenvalues, vectors, report })
}

/// Converged pairs, which the Krylov basis is kept M-orthogonal to.
struct Locked {
    values: Vec<f64>,
    x: Mat<f64>,
    mx: Mat<f64>,
}

struct SliceSolver<'a, 's> {
    pencil: &'a Pencil<'a>,
    factor: ShiftedLdlt<'s>,
    slice: SliceSpec,
    params: LanczosParams,
    par: Par,
    rng: Random,
    report: &'a mut SliceReport,
    locked: Locked,
}

/// The Krylov basis Q (M-orthonormal), MQ, and the projected matrix T = Qᵀ M Op Q.
struct Basis {
    q: Mat<f64>,
    mq: Mat<f64>,
    t: Mat<f64>,
    /// Columns in use.
    dim: usize,
    /// First column of the newest block, the next one to apply Op to.
    block: usize,
}

/// Ritz pairs of T in the basis: θ ascending and their coordinates S.
struct Ritz {
    theta: Vec<f64>,
    s: Mat<f64>,
    /// ‖Op y − θ y‖_M of each pair.
    residual: Vec<f64>,
}

/// An M-orthonormalised block Q_new, M Q_new, and R with w ≈ Q C + Q_new R.
type NewBlock = (Mat<f64>, Mat<f64>, Mat<f64>);

/// How a Lanczos run ended.
enum Outcome {
    /// All the slice's modes are locked.
    Complete,
    /// A whole basis passed without a new converged pair (a multiplicity above the block size):
    /// what converged is locked, and a fresh start must reach the rest.
    Stalled,
    /// An eigenvalue lies so close to σ that rounding would swamp the others (θ_max ≫ θ_edge).
    ShiftTooClose,
}

impl SliceSolver<'_, '_> {
    /// One Lanczos run from a random start block. When the basis is full, the converged pairs in
    /// the slice are locked and the run is thick-restarted from the most wanted remaining Ritz
    /// vectors.
    fn run(&mut self) -> Result<Outcome, EigenError> {
        let n = self.pencil.dim();
        let room = n - self.locked.values.len();
        let b = self.params.block_size.min(room);
        let needed = self.slice.expected - self.locked.values.len();
        let cap = room.min((BASIS_PER_MODE * needed + 2 * b).max(MIN_BASIS_BLOCKS * b)) / b * b;
        let mut basis =
            Basis { q: Mat::zeros(n, cap), mq: Mat::zeros(n, cap), t: Mat::zeros(cap, cap), dim: b, block: 0 };
        let none = basis.q.as_ref().subcols(0, 0);
        let start = Mat::from_fn(n, b, |_, _| self.rng.uniform() - 0.5);
        let (start, m_start, _) = self.orthonormalize(start, none, none, 0, None, true)?;
        basis.q.as_mut().subcols_mut(0, b).copy_from(start.as_ref());
        basis.mq.as_mut().subcols_mut(0, b).copy_from(m_start.as_ref());

        let mut next_check = needed;
        let mut converged_at_restart = 0;
        loop {
            let needed = self.slice.expected - self.locked.values.len();
            let (block, dim) = (basis.block, basis.dim);
            self.report.block_steps += 1;
            self.report.largest_basis = self.report.largest_basis.max(dim);
            // W = Op Q_block = (K − σM)⁻¹ M Q_block.
            let clock = Instant::now();
            let mut w = basis.mq.as_ref().subcols(block, b).to_owned();
            self.factor.solve_in_place(w.as_mut(), self.par);
            self.report.solves += b;
            self.report.solve_seconds += clock.elapsed().as_secs_f64();

            let can_extend = dim + self.locked.values.len() + b <= n;
            let clock = Instant::now();
            let mut coefficients = Mat::zeros(dim, b);
            let (q, mq) = (basis.q.as_ref().subcols(0, dim), basis.mq.as_ref().subcols(0, dim));
            // The block three-term recurrence couples W to its own block and the one before.
            let local = block.saturating_sub(b);
            let (w_next, mw_next, r) = self.orthonormalize(w, q, mq, local, Some(&mut coefficients), can_extend)?;
            // Column block of T from the projections, symmetrised within the diagonal block.
            for j in 0..b {
                for i in 0..dim {
                    let value = if i >= block {
                        0.5 * (coefficients[(i, j)] + coefficients[(block + j, i - block)])
                    } else {
                        coefficients[(i, j)]
                    };
                    basis.t[(i, block + j)] = value;
                    basis.t[(block + j, i)] = value;
                }
            }
            self.report.orthogonalization_seconds += clock.elapsed().as_secs_f64();

            let full = dim + b > cap;
            if dim >= next_check || full {
                let clock = Instant::now();
                let ritz = self.ritz(&basis, &r)?;
                self.report.ritz_seconds += clock.elapsed().as_secs_f64();
                let theta_max = ritz.theta.iter().fold(0.0f64, |acc, t| acc.max(t.abs()));
                if theta_max > SHIFT_TOO_CLOSE * self.theta_edge() {
                    return Ok(Outcome::ShiftTooClose);
                }
                let converged = self.converged_in_slice(&ritz, self.params.tolerance);
                if converged.len() > needed {
                    return Err(self.too_many(converged.len()));
                }
                if converged.len() == needed {
                    self.lock(&basis, &ritz, &converged, false);
                    return Ok(Outcome::Complete);
                }
                if full {
                    if converged.len() <= converged_at_restart || !can_extend {
                        // A whole basis without progress: the pairs left are held at the level
                        // of the solves' rounding (see STALLED), or need a fresh start (a
                        // multiplicity above the block size).
                        let accepted = self.converged_in_slice(&ritz, STALLED * self.params.tolerance);
                        if accepted.len() > needed {
                            return Err(self.too_many(accepted.len()));
                        }
                        let complete = accepted.len() == needed;
                        self.lock(&basis, &ritz, &accepted, !complete);
                        return Ok(if complete { Outcome::Complete } else { Outcome::Stalled });
                    }
                    let lockable = self.converged_in_slice(&ritz, LOCK * self.params.tolerance);
                    converged_at_restart = converged.len() - lockable.len();
                    self.lock(&basis, &ritz, &lockable, true);
                    self.thick_restart(&mut basis, &ritz, &lockable, &r, w_next, mw_next, cap);
                    next_check = basis.dim + b;
                    continue;
                }
                // Skip checks that cannot succeed yet: pairs converge at well under two per vector added.
                next_check = dim + b * ((needed - converged.len()) / (2 * b)).max(1);
            }
            basis.q.as_mut().subcols_mut(dim, b).copy_from(w_next.as_ref());
            basis.mq.as_mut().subcols_mut(dim, b).copy_from(mw_next.as_ref());
            for i in 0..b {
                for j in 0..b {
                    basis.t[(dim + i, block + j)] = r[(i, j)];
                    basis.t[(block + j, dim + i)] = r[(i, j)];
                }
            }
            basis.block = dim;
            basis.dim += b;
        }
    }

    /// More converged pairs in the slice than its Sturm count: an inconsistency, never ignored.
    fn too_many(&self, converged: usize) -> EigenError {
        EigenError::MissingModes {
            expected: self.slice.expected,
            found: converged + self.locked.values.len(),
            interval: (self.slice.lower, self.slice.upper),
        }
    }

    /// The smallest |θ| of an eigenvalue in the slice (at its farther edge from σ).
    fn theta_edge(&self) -> f64 {
        let sigma = self.factor.shift;
        1.0 / (self.slice.upper - sigma).max(sigma - lowest_eigenvalue_bound(self.slice.lower))
    }

    /// Eigen-decomposition of T and the residual norms ‖R sᵢ(newest block)‖ of the Ritz pairs.
    fn ritz(&self, basis: &Basis, r: &Mat<f64>) -> Result<Ritz, EigenError> {
        let (theta, s) = symmetric_eigen(basis.t.as_ref().submatrix(0, 0, basis.dim, basis.dim))?;
        let tail = mul(r.as_ref(), s.as_ref().subrows(basis.block, r.ncols()), self.par);
        // Within a cluster of (numerically) equal θ the Ritz vectors are any rotation of each
        // other, and so is the split of the residual among them: give each member the residual
        // of the whole cluster, which does not depend on the rotation.
        let mut residual = vec![0.0; basis.dim];
        let mut start = 0;
        for end in 1..=basis.dim {
            if end == basis.dim || theta[end] - theta[end - 1] > CLUSTER * theta[end].abs().max(theta[end - 1].abs()) {
                let norm = tail.as_ref().subcols(start, end - start).norm_l2();
                residual[start..end].fill(norm);
                start = end;
            }
        }
        Ok(Ritz { theta, residual, s })
    }

    /// The eigenvalue λ = σ + 1/θ of Ritz value θ.
    fn eigenvalue(&self, theta: f64) -> f64 {
        self.factor.shift + 1.0 / theta
    }

    /// Ritz pairs with λ in the slice and ‖Op y − θ y‖_M ≤ tolerance · θ_edge. The bound is the
    /// same for all pairs, so a pair locked early (near σ, large θ) disturbs the others by no
    /// more than the tolerance.
    fn converged_in_slice(&self, ritz: &Ritz, tolerance: f64) -> Vec<usize> {
        let bound = tolerance * self.theta_edge();
        (0..ritz.theta.len())
            .filter(|&i| {
                let (theta, lambda) = (ritz.theta[i], self.eigenvalue(ritz.theta[i]));
                theta != 0.0 && lambda >= self.slice.lower && lambda < self.slice.upper && ritz.residual[i] <= bound
            })
            .collect()
    }

    /// Moves the Ritz pairs `selected` into the locked set (with M times them if `keep_mx`).
    fn lock(&mut self, basis: &Basis, ritz: &Ritz, selected: &[usize], keep_mx: bool) {
        if selected.is_empty() {
            return;
        }
        let clock = Instant::now();
        let coordinates = Mat::from_fn(basis.dim, selected.len(), |row, c| ritz.s[(row, selected[c])]);
        let par = self.par;
        let append = |old: &Mat<f64>, from: &Mat<f64>| {
            let (n, before) = (from.nrows(), old.ncols());
            let mut joined = Mat::zeros(n, before + selected.len());
            joined.as_mut().subcols_mut(0, before).copy_from(old.as_ref());
            let new = mul(from.as_ref().subcols(0, basis.dim), coordinates.as_ref(), par);
            joined.as_mut().subcols_mut(before, selected.len()).copy_from(new.as_ref());
            joined
        };
        self.locked.x = append(&self.locked.x, &basis.q);
        if keep_mx {
            self.locked.mx = append(&self.locked.mx, &basis.mq);
        }
        let values: Vec<f64> = selected.iter().map(|&i| self.eigenvalue(ritz.theta[i])).collect();
        self.locked.values.extend(values);
        self.report.ritz_seconds += clock.elapsed().as_secs_f64();
    }

    /// Restarts a full basis from its most wanted unlocked Ritz vectors Y (those in the slice
    /// first, then the nearest outside it) and the newest block W: Op Y = Y Θ + W R S_tail keeps
    /// the Krylov relation, so T becomes [Θ, (R S_tail)ᵀ; R S_tail, ·].
    #[allow(clippy::too_many_arguments)]
    fn thick_restart(
        &mut self,
        basis: &mut Basis,
        ritz: &Ritz,
        locked_now: &[usize],
        r: &Mat<f64>,
        w_next: Mat<f64>,
        mw_next: Mat<f64>,
        cap: usize,
    ) {
        let clock = Instant::now();
        let (lower, upper) = (self.slice.lower, self.slice.upper);
        let distance = |i: usize| {
            let lambda = self.eigenvalue(ritz.theta[i]);
            if ritz.theta[i] == 0.0 {
                f64::INFINITY
            } else {
                (lower - lambda).max(lambda - upper).max(0.0)
            }
        };
        let mut candidates: Vec<usize> = (0..basis.dim).filter(|i| !locked_now.contains(i)).collect();
        candidates.sort_by(|&a, &c| {
            distance(a).total_cmp(&distance(c)).then(ritz.theta[c].abs().total_cmp(&ritz.theta[a].abs()))
        });
        let b = r.ncols();
        let in_slice = candidates.iter().take_while(|&&i| distance(i) == 0.0).count();
        let keep = candidates.len().min((in_slice + b).max(cap / 2)).min(cap - 2 * b);
        let kept = &candidates[..keep];
        let coordinates = Mat::from_fn(basis.dim, keep, |row, c| ritz.s[(row, kept[c])]);
        let y = mul(basis.q.as_ref().subcols(0, basis.dim), coordinates.as_ref(), self.par);
        let my = mul(basis.mq.as_ref().subcols(0, basis.dim), coordinates.as_ref(), self.par);
        basis.q.as_mut().subcols_mut(0, keep).copy_from(y.as_ref());
        basis.mq.as_mut().subcols_mut(0, keep).copy_from(my.as_ref());
        basis.q.as_mut().subcols_mut(keep, b).copy_from(w_next.as_ref());
        basis.mq.as_mut().subcols_mut(keep, b).copy_from(mw_next.as_ref());
        let coupling = mul(r.as_ref(), ritz.s.as_ref().subrows(basis.block, b), self.par);
        basis.t.fill(0.0);
        for (c, &i) in kept.iter().enumerate() {
            basis.t[(c, c)] = ritz.theta[i];
            for row in 0..b {
                basis.t[(keep + row, c)] = coupling[(row, i)];
                basis.t[(c, keep + row)] = coupling[(row, i)];
            }
        }
        basis.block = keep;
        basis.dim = keep + b;
        self.report.ritz_seconds += clock.elapsed().as_secs_f64();
    }

    /// M-orthonormalises the block `w` against the locked vectors and the basis `q` (with
    /// `mq` = M q), then within itself (eigen-decomposition of its Gram matrix). Returns
    /// (Q_new, M Q_new, R) with w ≈ q C + Q_new R; C is added to `coefficients`. Directions
    /// already in the basis get a zero row in R; when `extend` is set they are replaced by random
    /// directions, so that the block keeps its width.
    ///
    /// The basis columns from `local` on (the newest blocks, which hold most of w in the block
    /// three-term recurrence) are projected out first. Classical Gram–Schmidt over the locked
    /// vectors and the whole basis then runs once, and a second time only if it removed more of
    /// some column than it left: a pass that keeps at least 1/√2 of a column's norm leaves it
    /// orthogonal to working precision ("twice is enough", Kahan–Parlett), so the second pass over
    /// the basis — the costliest part of a step — is mostly skipped.
    fn orthonormalize(
        &mut self,
        mut w: Mat<f64>,
        q: MatRef<'_, f64>,
        mq: MatRef<'_, f64>,
        local: usize,
        mut coefficients: Option<&mut Mat<f64>>,
        extend: bool,
    ) -> Result<NewBlock, EigenError> {
        let bw = w.ncols();
        let mut r_total = Mat::<f64>::identity(bw, bw);
        let mut local = local.min(q.ncols());
        for _ in 0..3 {
            // Squared M-norm removed from each column, by all passes.
            let mut removed = vec![0.0; bw];
            if local < q.ncols() {
                let width = q.ncols() - local;
                let mut local_coefficients = Mat::zeros(width, bw);
                self.project_out(
                    &mut w,
                    q.subcols(local, width),
                    mq.subcols(local, width),
                    &mut removed,
                    Some(&mut local_coefficients),
                );
                if let Some(total) = coefficients.as_deref_mut() {
                    add_to(total.as_mut().subrows_mut(local, width), local_coefficients.as_ref());
                }
            }
            let (mut mw, mut gram) = (Mat::zeros(w.nrows(), bw), Mat::zeros(bw, bw));
            for pass in 0..2 {
                let mut removed_now = vec![0.0; bw];
                self.project_out(&mut w, self.locked.x.as_ref(), self.locked.mx.as_ref(), &mut removed_now, None);
                self.project_out(&mut w, q, mq, &mut removed_now, coefficients.as_deref_mut());
                self.pencil.mul_m(w.as_ref(), mw.as_mut(), Par::Seq);
                gram = mul_tn(w.as_ref(), mw.as_ref(), self.par);
                removed.iter_mut().zip(&removed_now).for_each(|(total, now)| *total += now);
                // What is left against what this pass removed (Pythagoras: together, the M-norm² before it).
                let kept_enough = (0..bw).all(|i| gram[(i, i)] >= removed_now[i]);
                if kept_enough || pass == 1 {
                    break;
                }
            }
            coefficients = None;
            local = q.ncols();
            // Each column's M-norm² before the projections (Pythagoras).
            let reference = (0..bw).map(|i| removed[i] + gram[(i, i)]).fold(0.0, f64::max);
            let (lam, v) = symmetric_eigen(gram.as_ref())?;
            if lam[0] < -1e-8 * reference {
                // wᵀMw has a clearly negative direction.
                return Err(EigenError::MassNotPositive);
            }
            let mut transform = Mat::zeros(bw, bw);
            let mut r = Mat::zeros(bw, bw);
            let mut deficient = Vec::new();
            let mut weakest = f64::INFINITY;
            for i in 0..bw {
                if lam[i] > DEFICIENT * DEFICIENT * reference {
                    let s = lam[i].sqrt();
                    for j in 0..bw {
                        transform[(j, i)] = v[(j, i)] / s;
                        r[(i, j)] = s * v[(j, i)];
                    }
                    weakest = weakest.min(lam[i] / reference);
                } else {
                    deficient.push(i);
                }
            }
            let mut w_new = mul(w.as_ref(), transform.as_ref(), self.par);
            let mw_new = mul(mw.as_ref(), transform.as_ref(), self.par);
            r_total = mul(r.as_ref(), r_total.as_ref(), self.par);
            if (deficient.is_empty() && weakest >= WEAK * WEAK) || !extend {
                return Ok((w_new, mw_new, r_total));
            }
            for &i in &deficient {
                for row in 0..w_new.nrows() {
                    w_new[(row, i)] = self.rng.uniform() - 0.5;
                }
            }
            w = w_new;
        }
        Err(EigenError::NotConverged("could not extend the Krylov basis with M-orthogonal directions".into()))
    }

    /// w ← w − Q (MQ)ᵀ w, the M-orthogonal projection off span(Q); adds the squared coefficients
    /// of each column to `removed` and the coefficients themselves to `coefficients`.
    fn project_out(
        &self,
        w: &mut Mat<f64>,
        q: MatRef<'_, f64>,
        mq: MatRef<'_, f64>,
        removed: &mut [f64],
        coefficients: Option<&mut Mat<f64>>,
    ) {
        if q.ncols() == 0 {
            return;
        }
        let c = mul_tn(mq, w.as_ref(), self.par);
        matmul(w.as_mut(), Accum::Add, q, c.as_ref(), -1.0, self.par);
        for (j, s) in removed.iter_mut().enumerate() {
            *s += c.col(j).squared_norm_l2();
        }
        if let Some(total) = coefficients {
            add_to(total.as_mut(), c.as_ref());
        }
    }
}

/// a b with the given parallelism (faer's `*` would use the global setting, i.e. all cores, which
/// fights the slice threads).
fn mul(a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let mut c = Mat::zeros(a.nrows(), b.ncols());
    matmul(c.as_mut(), Accum::Replace, a, b, 1.0, par);
    c
}

/// aᵀ b for tall a and b, formed as (bᵀ a)ᵀ: faer runs that orientation about twice as fast.
fn mul_tn(a: MatRef<'_, f64>, b: MatRef<'_, f64>, par: Par) -> Mat<f64> {
    let mut ct = Mat::zeros(b.ncols(), a.ncols());
    matmul(ct.as_mut(), Accum::Replace, b.transpose(), a, 1.0, par);
    ct.transpose().to_owned()
}

fn add_to(mut total: MatMut<'_, f64>, c: MatRef<'_, f64>) {
    for j in 0..c.ncols() {
        for i in 0..c.nrows() {
            total[(i, j)] += c[(i, j)];
        }
    }
}
