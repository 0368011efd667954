//! Spectrum slicing: all normal modes with ω² ≤ λ_max.
//!
//! 1. Sturm counts (LDLᵀ inertia) at a slightly negative lower bound σ₀ = −0.01 λ_max (below the
//!    rigid-body modes, where the count must be 0) and at λ_max give the number of modes N.
//! 2. The range is cut into slices of about `modes_per_slice` modes: cut points are placed on a
//!    local power law count ∝ λ^p through the counts known so far, counted (in parallel), and
//!    over-full slices cut again; light neighbours are then merged. Every slice boundary has an
//!    exact Sturm count, so every slice knows how many modes it owns.
//! 3. Each slice is solved by shift-invert block Lanczos (slices in parallel, one thread each),
//!    must deliver exactly its count of modes, and every pair passes an explicit residual check
//!    ‖Kφ − ω²Mφ‖ / (‖K‖₁ ‖φ‖) ≤ `residual_tolerance`.
//!
//! Small Krylov bases per slice are the point: the cost of Lanczos grows with the square of the
//! basis (reorthogonalisation), while an extra factorisation costs about as much as 100 solves.

use std::fmt;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use faer::sparse::SparseColMat;
use faer::{Mat, MatRef, Par};

pub use super::lanczos::SliceReport;
use super::lanczos::{lowest_eigenvalue_bound, solve_slice, LanczosParams, SliceSolution, SliceSpec};
use super::ldlt::ShiftInverter;
use super::pencil::Pencil;
use super::EigenError;

/// The lower bound of the searched range, as a fraction of λ_max below zero: low enough to lie
/// under numerically-zero rigid-body eigenvalues, so that K − σ₀M is positive definite.
const LOWER_MARGIN: f64 = 1e-2;
/// A slice holding more than this many times `modes_per_slice` modes is cut again.
const SPLIT_ABOVE: f64 = 1.5;
/// Neighbouring slices are merged while together they hold at most this many times the target.
const MERGE_UP_TO: f64 = 1.25;
/// Rounds of cutting and counting.
const PARTITION_ROUNDS: usize = 3;
/// Residuals are computed for this many vectors at a time.
const RESIDUAL_CHUNK: usize = 32;

/// Settings of [`modes_below`].
#[derive(Clone, Debug, PartialEq)]
pub struct LanczosOptions {
    /// Vectors per Lanczos block (also the multiplicity reached without a restart).
    pub block_size: usize,
    /// Target number of modes per slice (Krylov basis up to 3 × this + 2 blocks).
    pub modes_per_slice: usize,
    /// Convergence of a Ritz pair (θ, y) of Op = (K − σM)⁻¹M: ‖Op y − θ y‖_M ≤ tolerance · θ_edge,
    /// θ_edge = 1/(largest |λ − σ| in the slice).
    pub tolerance: f64,
    /// Largest accepted relative residual ‖Kφ − ω²Mφ‖ / (‖K‖₁ ‖φ‖) of a returned pair.
    pub residual_tolerance: f64,
    /// Restarts (with the converged pairs locked) before a slice's missing modes are an error.
    pub max_restarts: usize,
    /// Worker threads; 0 means all available cores.
    pub threads: usize,
    /// Seed of the random start blocks (results are reproducible for a given seed).
    pub seed: u64,
    /// K is known to be positive definite (a Craig–Bampton interior held by its boundary, which
    /// the constraint modes' factorisation checks): the Sturm count at the lower bound is 0
    /// without a factorisation of its own.
    pub definite: bool,
}

impl Default for LanczosOptions {
    fn default() -> Self {
        Self {
            block_size: 8,
            modes_per_slice: 160,
            tolerance: 1e-10,
            residual_tolerance: 1e-8,
            max_restarts: 3,
            threads: 0,
            seed: 0x5eed,
            definite: false,
        }
    }
}

/// Normal modes K φ = ω² M φ, ascending, vectors M-orthonormal (φᵀ M φ = I).
#[derive(Clone, Debug)]
pub struct NormalModes {
    /// ω² in (rad/s)², ascending; rigid-body modes come out as round-off around zero.
    pub eigenvalues: Vec<f64>,
    /// n × count, column j belongs to `eigenvalues[j]`.
    pub vectors: Mat<f64>,
}

/// Where the time of [`modes_below_with_report`] went.
#[derive(Clone, Debug, Default)]
pub struct SolveReport {
    pub dofs: usize,
    pub modes: usize,
    pub threads: usize,
    /// The searched range [lower, cutoff) of ω² (cutoff = λ_max unless nudged).
    pub lower: f64,
    pub cutoff: f64,
    /// Numeric LDLᵀ factorisations, counting and slice shifts together.
    pub factorizations: usize,
    /// Shifts moved off a (numerically) singular K − σM, or away from a too close eigenvalue.
    pub nudged_shifts: usize,
    pub symbolic_seconds: f64,
    pub partition_seconds: f64,
    pub slices_seconds: f64,
    pub assembly_seconds: f64,
    pub total_seconds: f64,
    pub slices: Vec<SliceReport>,
}

/// All modes with ω² ≤ `lambda_max`; see the module doc. Errors when a slice's Sturm count and the
/// modes found disagree, or a returned pair's residual is too large.
pub fn modes_below(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    lambda_max: f64,
    options: &LanczosOptions,
) -> Result<NormalModes, EigenError> {
    modes_below_with_report(k, m, lambda_max, options, &|_, _| {}).map(|(modes, _)| modes)
}

/// [`modes_below`] together with its work and timings; `on_slice(done, slices)` is called once the
/// spectrum is partitioned and after each slice is solved (from the worker threads), for progress.
pub fn modes_below_with_report(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    lambda_max: f64,
    options: &LanczosOptions,
    on_slice: &(dyn Fn(usize, usize) + Sync),
) -> Result<(NormalModes, SolveReport), EigenError> {
    let started = Instant::now();
    validate(lambda_max, options)?;
    let threads = if options.threads == 0 {
        std::thread::available_parallelism().map_or(1, |t| t.get())
    } else {
        options.threads
    };
    let pencil = Pencil::new(k, m)?;
    let n = pencil.dim();
    let inverter = ShiftInverter::new(&pencil)?;
    let mut report = SolveReport { dofs: n, threads, ..Default::default() };
    report.symbolic_seconds = started.elapsed().as_secs_f64();

    let clock = Instant::now();
    let slices = partition(&inverter, lambda_max, (options.modes_per_slice, options.definite), threads, &mut report)?;
    report.partition_seconds = clock.elapsed().as_secs_f64();
    on_slice(0, slices.len());

    let clock = Instant::now();
    let params = LanczosParams {
        block_size: options.block_size,
        tolerance: options.tolerance,
        max_restarts: options.max_restarts,
        seed: options.seed,
    };
    // Global index of each slice's first mode, for error messages.
    let offsets: Vec<usize> = slices.iter().scan(0, |acc, s| Some(std::mem::replace(acc, *acc + s.expected))).collect();
    // Largest slices first, for a balanced finish.
    let mut order: Vec<usize> = (0..slices.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(slices[i].expected));
    let finished = AtomicUsize::new(0);
    let solutions = parallel_map(&order, threads, |&i| {
        let slice_params = LanczosParams { seed: params.seed.wrapping_add(i as u64), ..params };
        let mut solution = solve_slice(&inverter, slices[i], slice_params, Par::Seq)?;
        let clock = Instant::now();
        check_residuals(&pencil, &solution, offsets[i], options.residual_tolerance)?;
        solution.report.residual_seconds = clock.elapsed().as_secs_f64();
        solution.report.total_seconds += solution.report.residual_seconds;
        on_slice(finished.fetch_add(1, Ordering::Relaxed) + 1, slices.len());
        Ok((i, solution))
    })?;
    report.slices_seconds = clock.elapsed().as_secs_f64();

    let clock = Instant::now();
    let mut by_slice: Vec<Option<SliceSolution>> = (0..slices.len()).map(|_| None).collect();
    for (i, solution) in solutions {
        by_slice[i] = Some(solution);
    }
    let total: usize = slices.iter().map(|s| s.expected).sum();
    let mut eigenvalues = Vec::with_capacity(total);
    let mut vectors = Mat::zeros(n, total);
    for solution in by_slice.into_iter().flatten() {
        let start = eigenvalues.len();
        vectors.as_mut().subcols_mut(start, solution.eigenvalues.len()).copy_from(solution.vectors.as_ref());
        eigenvalues.extend(&solution.eigenvalues);
        report.factorizations += 1;
        report.nudged_shifts += usize::from(solution.report.shift_moved);
        report.slices.push(solution.report);
    }
    report.modes = eigenvalues.len();
    report.assembly_seconds = clock.elapsed().as_secs_f64();
    report.total_seconds = started.elapsed().as_secs_f64();
    Ok((NormalModes { eigenvalues, vectors }, report))
}

/// Checks `modes` against the Sturm count at the cutoff: exactly as many modes with ω² below it as
/// K − λ_max M has negative pivots (λ_max nudged as in [`super::count_below`]). Catches a mode lost
/// or duplicated anywhere in the range.
pub fn verify_sturm(
    k: &SparseColMat<usize, f64>,
    m: &SparseColMat<usize, f64>,
    lambda_max: f64,
    modes: &NormalModes,
) -> Result<(), EigenError> {
    let pencil = Pencil::new(k, m)?;
    if modes.vectors.nrows() != pencil.dim() || modes.vectors.ncols() != modes.eigenvalues.len() {
        return Err(EigenError::Dimension(format!(
            "{} eigenvalues and {}x{} vectors for a pencil of {} DOFs",
            modes.eigenvalues.len(),
            modes.vectors.nrows(),
            modes.vectors.ncols(),
            pencil.dim()
        )));
    }
    let inverter = ShiftInverter::new(&pencil)?;
    let factor = inverter.factorize(lambda_max, Par::Seq)?;
    let found = modes.eigenvalues.iter().filter(|&&v| v < factor.shift).count();
    if found != factor.negative_pivots {
        return Err(EigenError::MissingModes {
            expected: factor.negative_pivots,
            found,
            interval: (f64::NEG_INFINITY, factor.shift),
        });
    }
    Ok(())
}

fn validate(lambda_max: f64, options: &LanczosOptions) -> Result<(), EigenError> {
    let problem = if !(lambda_max.is_finite() && lambda_max > 0.0) {
        format!("the cutoff λ_max = {lambda_max} must be finite and positive")
    } else if options.block_size == 0 || options.modes_per_slice == 0 {
        "block_size and modes_per_slice must be at least 1".to_string()
    } else if !(options.tolerance > 0.0 && options.tolerance < 1.0) {
        format!("tolerance {} must lie in (0, 1)", options.tolerance)
    } else if !(options.residual_tolerance > 0.0) {
        format!("residual_tolerance {} must be positive", options.residual_tolerance)
    } else {
        return Ok(());
    };
    Err(EigenError::InvalidInput(problem))
}

/// Cuts [σ₀, λ_max] into slices of about `target` modes, each with exact Sturm counts at its ends.
fn partition(
    inverter: &ShiftInverter<'_>,
    lambda_max: f64,
    (target, definite): (usize, bool),
    threads: usize,
    report: &mut SolveReport,
) -> Result<Vec<SliceSpec>, EigenError> {
    let mut count_at = |shifts: &[f64]| -> Result<Vec<(f64, usize)>, EigenError> {
        let counted = parallel_map(shifts, threads, |&sigma| {
            let factor = inverter.factorize(sigma, Par::Seq)?;
            Ok((factor.shift, factor.negative_pivots, factor.nudged))
        })?;
        report.factorizations += counted.len();
        report.nudged_shifts += counted.iter().filter(|c| c.2).count();
        Ok(counted.into_iter().map(|(shift, count, _)| (shift, count)).collect())
    };
    let lower = -LOWER_MARGIN * lambda_max;
    let ends = match definite {
        true => [vec![(lower, 0)], count_at(&[lambda_max])?].concat(),
        false => count_at(&[lower, lambda_max])?,
    };
    let (lowest, top) = (ends[0], ends[1]);
    if lowest.1 > 0 {
        return Err(EigenError::NotSemiDefinite { count: lowest.1, shift: lowest.0 });
    }
    report.lower = lowest.0;
    report.cutoff = top.0;
    let mut points = ends;
    for _ in 0..PARTITION_ROUNDS {
        let mut cuts = Vec::new();
        for i in 0..points.len() - 1 {
            let count = points[i + 1].1 - points[i].1;
            if count as f64 > SPLIT_ABOVE * target as f64 {
                let parts = count.div_ceil(target);
                let exponent = count_exponent(&points, i).or_else(|| count_exponent(&points, i + 1)).unwrap_or(1.0);
                cuts.extend((1..parts).map(|p| cut_point(points[i], points[i + 1], p as f64 / parts as f64, exponent)));
            }
        }
        if cuts.is_empty() {
            break;
        }
        points.extend(count_at(&cuts)?);
        points.sort_by(|x, y| x.0.total_cmp(&y.0));
        if let Some(pair) = points.windows(2).find(|pair| pair[1].1 < pair[0].1) {
            return Err(EigenError::NotConverged(format!(
                "Sturm counts decrease from {} at σ = {:e} to {} at σ = {:e}",
                pair[0].1, pair[0].0, pair[1].1, pair[1].0
            )));
        }
    }
    // Greedy merge from the bottom: each slice extends while it stays within MERGE_UP_TO × target.
    let limit = (MERGE_UP_TO * target as f64) as usize;
    let mut ranges = Vec::new();
    let mut start = 0;
    while start + 1 < points.len() {
        let mut end = start + 1;
        while end + 1 < points.len() && points[end + 1].1 - points[start].1 <= limit {
            end += 1;
        }
        ranges.push((points[start], points[end]));
        start = end;
    }
    let density = |range: &((f64, usize), (f64, usize))| (range.1 .1 - range.0 .1) as f64 / (range.1 .0 - range.0 .0);
    let slices = (0..ranges.len())
        .filter(|&i| ranges[i].1 .1 > ranges[i].0 .1)
        .map(|i| {
            let ((lower, count_lower), (upper, count_upper)) = ranges[i];
            // Nothing lies below the lowest slice; above the top one, assume its own density.
            let below = if i == 0 { 0.0 } else { density(&ranges[i - 1]) };
            let above = ranges.get(i + 1).map_or(density(&ranges[i]), density);
            let shift = balanced_shift(lowest_eigenvalue_bound(lower), upper, below, above);
            SliceSpec { lower, upper, shift, expected: count_upper - count_lower }
        })
        .collect();
    Ok(slices)
}

/// The exponent p of a local power law count ∝ λ^p through the ends of interval `i` of `points`,
/// if both ends are positive with positive counts.
fn count_exponent(points: &[(f64, usize)], i: usize) -> Option<f64> {
    let ((a, count_a), (b, count_b)) = (*points.get(i)?, *points.get(i + 1)?);
    (a > 0.0 && count_a > 0 && count_b > count_a).then(|| (count_b as f64 / count_a as f64).ln() / (b / a).ln())
}

/// Where the count reaches `fraction` of the way from `a` to `b`, on a power law count ∝ λ^p
/// through b (and a, when a > 0), kept strictly inside the interval.
fn cut_point((a, count_a): (f64, usize), (b, count_b): (f64, usize), fraction: f64, exponent: f64) -> f64 {
    let wanted = count_a as f64 + fraction * (count_b - count_a) as f64;
    let guess = if a > 0.0 && count_a > 0 {
        a * (wanted / count_a as f64).powf(1.0 / exponent)
    } else {
        b * (wanted / count_b as f64).powf(1.0 / exponent)
    };
    let margin = 1e-3 * (b - a);
    guess.clamp(a + margin, b - margin)
}

/// The shift for a slice [lower, upper): an edge eigenvalue converges at a rate set by its gap
/// to the nearest eigenvalue outside, relative to its distance from σ, so σ moves towards the
/// side with the denser neighbour, at (σ − lower)/(upper − σ) = √(ρ_above/ρ_below), within the
/// middle 40% of the slice.
fn balanced_shift(lower: f64, upper: f64, density_below: f64, density_above: f64) -> f64 {
    let (below, above) = (density_below.sqrt(), density_above.sqrt());
    let fraction = if below + above > 0.0 { above / (below + above) } else { 0.5 };
    lower + (upper - lower) * fraction.clamp(0.3, 0.7)
}

/// Every pair's relative residual ‖Kφ − ω²Mφ‖ / (‖K‖₁ ‖φ‖) against `tolerance`.
fn check_residuals(
    pencil: &Pencil<'_>,
    solution: &SliceSolution,
    first_index: usize,
    tolerance: f64,
) -> Result<(), EigenError> {
    let (n, count) = (pencil.dim(), solution.eigenvalues.len());
    for start in (0..count).step_by(RESIDUAL_CHUNK) {
        let width = RESIDUAL_CHUNK.min(count - start);
        let x: MatRef<'_, f64> = solution.vectors.as_ref().subcols(start, width);
        let (mut kx, mut mx) = (Mat::zeros(n, width), Mat::zeros(n, width));
        pencil.mul_k(x, kx.as_mut(), Par::Seq);
        pencil.mul_m(x, mx.as_mut(), Par::Seq);
        for j in 0..width {
            let lambda = solution.eigenvalues[start + j];
            let residual = (0..n).map(|i| (kx[(i, j)] - lambda * mx[(i, j)]).powi(2)).sum::<f64>().sqrt()
                / (pencil.k_norm() * x.col(j).norm_l2());
            if !(residual <= tolerance) {
                return Err(EigenError::Residual {
                    index: first_index + start + j,
                    eigenvalue: lambda,
                    residual,
                    tolerance,
                });
            }
        }
    }
    Ok(())
}

/// Maps `f` over `items` on up to `threads` scoped threads, each taking the next item in order,
/// and stops handing out items after the first error. Inside, faer runs sequentially: the threads
/// are the parallelism (on a loaded 2-core machine, faer's rayon parallelism inside the threads
/// made the tall-skinny products 5–20× slower).
fn parallel_map<T: Sync, R: Send>(
    items: &[T],
    threads: usize,
    f: impl Fn(&T) -> Result<R, EigenError> + Sync,
) -> Result<Vec<R>, EigenError> {
    let workers = threads.min(items.len()).max(1);
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let results = Mutex::new(Vec::with_capacity(items.len()));
    let first_error = Mutex::new(None);
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= items.len() || failed.load(Ordering::Relaxed) {
                    break;
                }
                match f(&items[i]) {
                    Ok(r) => results.lock().unwrap_or_else(|e| e.into_inner()).push((i, r)),
                    Err(e) => {
                        failed.store(true, Ordering::Relaxed);
                        first_error.lock().unwrap_or_else(|e| e.into_inner()).get_or_insert(e);
                    }
                }
            });
        }
    });
    if let Some(e) = first_error.into_inner().unwrap_or_else(|e| e.into_inner()) {
        return Err(e);
    }
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    results.sort_by_key(|(i, _)| *i);
    Ok(results.into_iter().map(|(_, r)| r).collect())
}

impl fmt::Display for SolveReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let hz = |lambda: f64| lambda.max(0.0).sqrt() / (2.0 * std::f64::consts::PI);
        writeln!(
            f,
            "sparse eigen solve: {} DOFs, {} modes below {:.1} Hz, {} slices on {} threads",
            self.dofs,
            self.modes,
            hz(self.cutoff),
            self.slices.len(),
            self.threads
        )?;
        writeln!(f, "  symbolic analysis   {:8.3} s", self.symbolic_seconds)?;
        writeln!(f, "  Sturm partition     {:8.3} s", self.partition_seconds)?;
        writeln!(f, "  slices (wall)       {:8.3} s", self.slices_seconds)?;
        writeln!(f, "  assembly            {:8.3} s", self.assembly_seconds)?;
        writeln!(
            f,
            "  total               {:8.3} s   ({} factorisations, {} nudged shifts)",
            self.total_seconds, self.factorizations, self.nudged_shifts
        )?;
        writeln!(
            f,
            "  {:>17}  {:>5} {:>5} {:>6} {:>5} {:>3}  {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
            "slice (Hz)",
            "modes",
            "steps",
            "solves",
            "basis",
            "rst",
            "factor",
            "solve",
            "orth",
            "ritz",
            "check",
            "total"
        )?;
        for s in &self.slices {
            writeln!(
                f,
                "  {:>8.1}–{:<8.1}  {:>5} {:>5} {:>6} {:>5} {:>3}  {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2} {:>6.2}",
                hz(s.lower),
                hz(s.upper),
                s.modes,
                s.block_steps,
                s.solves,
                s.largest_basis,
                s.restarts,
                s.factor_seconds,
                s.solve_seconds,
                s.orthogonalization_seconds,
                s.ritz_seconds,
                s.residual_seconds,
                s.total_seconds
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::dense::generalized_symmetric;
    use super::super::test_problems::{chain, random_pencil, spring_lattice, tensor_grid, ChainEnds, Problem};
    use super::*;

    /// max |ΦᵀMΦ − I|, with faer's own sparse product.
    fn orthonormality_error(m: &SparseColMat<usize, f64>, vectors: &Mat<f64>) -> f64 {
        let gram = vectors.transpose() * (m * vectors);
        (gram - Mat::<f64>::identity(vectors.ncols(), vectors.ncols())).norm_max()
    }

    /// Largest relative deviation from the closed-form eigenvalues below the cutoff.
    fn worst_relative_error(problem: &Problem, modes: &NormalModes) -> f64 {
        assert_eq!(modes.eigenvalues.len(), problem.eigenvalues.iter().filter(|&&v| v < modes_cutoff(modes)).count());
        modes
            .eigenvalues
            .iter()
            .zip(&problem.eigenvalues)
            .map(|(found, exact)| (found - exact).abs() / exact.abs().max(problem.eigenvalues[1]))
            .fold(0.0, f64::max)
    }

    fn modes_cutoff(modes: &NormalModes) -> f64 {
        modes.eigenvalues.last().copied().unwrap_or(0.0) * (1.0 + 1e-12)
    }

    /// Small slices (a Craig–Bampton interior's few modes): a fixed chain's 62 modes below the
    /// cutoff in slices of about 20 and 40, each to 1e-9 of the closed form. A slice of 18 modes
    /// used to stall with a basis of 8 blocks (found 2 of 18); the basis now has at least 16.
    #[test]
    fn small_slices_match_closed_form_chain() {
        let problem = chain(898, ChainEnds::Fixed);
        let cutoff = problem.cutoff_keeping(62);
        for modes_per_slice in [20, 40] {
            let options = LanczosOptions { modes_per_slice, ..Default::default() };
            let (modes, report) =
                modes_below_with_report(&problem.k, &problem.m, cutoff, &options, &|_, _| {}).unwrap();
            assert!(report.slices.len() > 1);
            assert_eq!(modes.eigenvalues.len(), 62);
            for (j, &l) in modes.eigenvalues.iter().enumerate() {
                assert!((l - problem.eigenvalue(j)).abs() <= 1e-9 * problem.eigenvalue(j), "mode {j}");
            }
        }
    }

    /// Fixed–fixed spring–mass chain, closed form ω_j² = 4 k/m sin²(jπ/(2(n+1))): 300 of 2000
    /// modes, each to 1e-9 relative, M-orthonormal. Progress is told once per slice, up to all.
    #[test]
    fn fixed_chain_matches_closed_form() {
        let problem = chain(2000, ChainEnds::Fixed);
        let cutoff = problem.cutoff_keeping(300);
        let told = Mutex::new(Vec::new());
        let on_slice = |done, slices| told.lock().unwrap().push((done, slices));
        let (modes, report) =
            modes_below_with_report(&problem.k, &problem.m, cutoff, &LanczosOptions::default(), &on_slice).unwrap();
        println!("{report}");
        // Slices finish on several threads: the counts arrive in any order.
        let mut told = told.into_inner().unwrap();
        told.sort();
        let slices = report.slices.len();
        assert!(slices > 1, "the test wants several slices");
        assert_eq!(told, (0..=slices).map(|d| (d, slices)).collect::<Vec<_>>());
        assert_eq!(modes.eigenvalues.len(), 300);
        let error = worst_relative_error(&problem, &modes);
        let orthonormality = orthonormality_error(&problem.m, &modes.vectors);
        println!("worst relative eigenvalue error {error:.2e}, M-orthonormality {orthonormality:.2e}");
        assert!(error < 1e-9);
        assert!(orthonormality < 1e-10);
        verify_sturm(&problem.k, &problem.m, cutoff, &modes).unwrap();
        // Told that K is definite (the fixed chain's is), the partition saves the factorisation
        // at the lower bound and the modes are the very same.
        let definite = LanczosOptions { definite: true, ..Default::default() };
        let (same, told_definite) =
            modes_below_with_report(&problem.k, &problem.m, cutoff, &definite, &|_, _| {}).unwrap();
        assert_eq!(told_definite.factorizations + 1, report.factorizations);
        assert_eq!(same.eigenvalues, modes.eigenvalues);
    }

    /// Bilinear-element square membrane, fixed edges: eigenvalues are sums of two closed-form 1D
    /// consistent-mass eigenvalues, so most are double, and near-coincident sums form clusters.
    #[test]
    fn membrane_multiplicities_match_closed_form() {
        let problem = tensor_grid(50, 2);
        let kept = problem.whole_multiplets(250);
        let cutoff = problem.cutoff_keeping(kept);
        let modes = modes_below(&problem.k, &problem.m, cutoff, &LanczosOptions::default()).unwrap();
        assert_eq!(modes.eigenvalues.len(), kept);
        assert_multiplicities(&problem, &modes);
        let error = worst_relative_error(&problem, &modes);
        println!("membrane: worst relative eigenvalue error {error:.2e}");
        assert!(error < 1e-9);
        assert!(orthonormality_error(&problem.m, &modes.vectors) < 1e-10);
    }

    /// Trilinear-element cube, fixed faces: sums of three closed-form 1D eigenvalues, many of them
    /// 6-fold — more than the block of 4 vectors used here reaches in exact arithmetic (the other
    /// copies come from rounding in the basis or, failing that, a fresh start against the locked
    /// pairs).
    #[test]
    fn cube_multiplicities_above_block_size_are_found() {
        let problem = tensor_grid(13, 3);
        let kept = problem.whole_multiplets(150);
        let cutoff = problem.cutoff_keeping(kept);
        let options = LanczosOptions { block_size: 4, ..Default::default() };
        let (modes, report) = modes_below_with_report(&problem.k, &problem.m, cutoff, &options, &|_, _| {}).unwrap();
        println!("{report}");
        assert_eq!(modes.eigenvalues.len(), kept);
        assert_multiplicities(&problem, &modes);
        assert!(worst_relative_error(&problem, &modes) < 1e-9);
        assert!(orthonormality_error(&problem.m, &modes.vectors) < 1e-10);
    }

    /// Each distinct closed-form eigenvalue below the cutoff is found exactly as often as it occurs.
    fn assert_multiplicities(problem: &Problem, modes: &NormalModes) {
        let wanted = &problem.eigenvalues[..modes.eigenvalues.len()];
        let mut distinct = wanted.to_vec();
        distinct.dedup();
        let mut largest = 1;
        for value in distinct {
            let exact = wanted.iter().filter(|&&v| v == value).count();
            let found = modes.eigenvalues.iter().filter(|&&v| (v - value).abs() <= 1e-9 * value).count();
            assert_eq!(found, exact, "multiplicity of {value}");
            largest = largest.max(exact);
        }
        println!("largest multiplicity {largest}");
        assert!(largest >= 2);
    }

    /// Free–free chain (closed form 4 k/m sin²(jπ/(2n)), j = 0 the rigid-body mode): K alone is
    /// singular, the zero mode comes back as round-off and the rest to 1e-9.
    #[test]
    fn free_chain_returns_its_rigid_body_mode() {
        let problem = chain(1500, ChainEnds::Free);
        let cutoff = problem.cutoff_keeping(120);
        let modes = modes_below(&problem.k, &problem.m, cutoff, &LanczosOptions::default()).unwrap();
        assert_eq!(modes.eigenvalues.len(), 120);
        assert!(modes.eigenvalues[0].abs() < 1e-9 * problem.eigenvalue(1));
        assert!(worst_relative_error(&problem, &modes) < 1e-9);
        // The rigid-body mode is the uniform translation.
        let mode = modes.vectors.col(0);
        let mean = mode.iter().sum::<f64>() / 1500.0;
        assert!(mode.iter().all(|v| (v - mean).abs() < 1e-8 * mean.abs()));
    }

    /// The Sturm check is independent of the solver: dropping any one mode is caught.
    #[test]
    fn verify_sturm_catches_a_removed_mode() {
        let problem = chain(600, ChainEnds::Fixed);
        let cutoff = problem.cutoff_keeping(90);
        let modes = modes_below(&problem.k, &problem.m, cutoff, &LanczosOptions::default()).unwrap();
        verify_sturm(&problem.k, &problem.m, cutoff, &modes).unwrap();
        let removed = 41;
        let keep: Vec<usize> = (0..modes.eigenvalues.len()).filter(|&j| j != removed).collect();
        let partial = NormalModes {
            eigenvalues: keep.iter().map(|&j| modes.eigenvalues[j]).collect(),
            vectors: Mat::from_fn(600, keep.len(), |i, c| modes.vectors[(i, keep[c])]),
        };
        match verify_sturm(&problem.k, &problem.m, cutoff, &partial) {
            Err(EigenError::MissingModes { expected: 90, found: 89, .. }) => {}
            other => panic!("removed mode not caught: {other:?}"),
        }
    }

    /// A random sparse SPD pencil with non-diagonal M, against the dense solver: eigenvalues and
    /// (simple-eigenvalue) eigenvectors agree.
    #[test]
    fn random_pencil_agrees_with_dense_solver() {
        let n = 300;
        let (k, m) = random_pencil(n, 7);
        let (values, phi) = generalized_symmetric(&k.to_dense(), &m.to_dense()).unwrap();
        let wanted = 80;
        let cutoff = 0.5 * (values[wanted - 1] + values[wanted]);
        let options = LanczosOptions { modes_per_slice: 30, ..Default::default() };
        let modes = modes_below(&k, &m, cutoff, &options).unwrap();
        assert_eq!(modes.eigenvalues.len(), wanted);
        let m_phi = &m * &phi;
        for (j, &value) in values.iter().enumerate().take(wanted) {
            assert!((modes.eigenvalues[j] - value).abs() < 1e-10 * value, "eigenvalue {j}");
            let overlap: f64 = modes.vectors.col(j).transpose() * m_phi.col(j);
            assert!((overlap.abs() - 1.0).abs() < 1e-8, "vector {j}: overlap {overlap}");
        }
    }

    /// Thin slices on the fixed chain (closed form as above), whose count grows like √λ at the
    /// bottom: the lowest slice ends far below |σ₀| = 0.01 λ_max, and its shift must still sit
    /// among its eigenvalues, not between σ₀ and them (there, none of its 39 modes converged).
    #[test]
    fn thin_lowest_slice_matches_closed_form() {
        let problem = chain(4000, ChainEnds::Fixed);
        let cutoff = problem.cutoff_keeping(1000);
        let options = LanczosOptions { modes_per_slice: 40, ..Default::default() };
        let (modes, report) = modes_below_with_report(&problem.k, &problem.m, cutoff, &options, &|_, _| {}).unwrap();
        // Thin enough that a shift placed from σ₀ (70% of the way up) would lie below zero.
        assert!(
            report.slices[0].upper < 0.4 * LOWER_MARGIN * cutoff,
            "lowest slice ends at {:e}",
            report.slices[0].upper
        );
        assert_eq!(modes.eigenvalues.len(), 1000);
        assert!(worst_relative_error(&problem, &modes) < 1e-9);
        assert!(orthonormality_error(&problem.m, &modes.vectors) < 1e-10);
    }

    /// A slice that cannot converge (a tolerance below rounding, no restart allowed) ends in a
    /// one-line `MissingModes` error naming the slice, never a panic or a partial result.
    #[test]
    fn unconverged_slice_is_a_one_line_error() {
        let problem = chain(400, ChainEnds::Fixed);
        let cutoff = problem.cutoff_keeping(40);
        let options = LanczosOptions { tolerance: 1e-300, max_restarts: 0, ..Default::default() };
        let error = modes_below(&problem.k, &problem.m, cutoff, &options).unwrap_err();
        let message = error.to_string();
        println!("{message}");
        assert!(matches!(error, EigenError::MissingModes { expected: 40, found: 0, .. }), "{message}");
        assert!(!message.contains('\n'));
    }

    #[test]
    fn invalid_cutoff_is_rejected() {
        let problem = chain(10, ChainEnds::Fixed);
        let result = modes_below(&problem.k, &problem.m, -1.0, &LanczosOptions::default());
        assert!(matches!(result, Err(EigenError::InvalidInput(_))));
    }

    /// Timing on a realistic size: a 60 × 14 × 14-node steel spring lattice (35 280 DOFs, the
    /// 27-point pattern of a hex8 mesh, consistent mass) with about 800 modes below the cutoff.
    /// Checked against the Sturm count and for M-orthonormality. Run with
    /// `cargo test --release --lib solver::numerics::eigen -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn timing_spring_lattice() {
        let (k, m) = spring_lattice(60, 14, 14, 0.05);
        let cutoff = (2.0 * std::f64::consts::PI * LATTICE_CUTOFF_HZ).powi(2);
        let (modes, report) = modes_below_with_report(&k, &m, cutoff, &LanczosOptions::default(), &|_, _| {}).unwrap();
        println!("{report}");
        let clock = Instant::now();
        verify_sturm(&k, &m, cutoff, &modes).unwrap();
        println!("verify_sturm {:.3} s", clock.elapsed().as_secs_f64());
        println!("M-orthonormality {:.2e}", orthonormality_error(&m, &modes.vectors));
    }

    /// The lattice is small and stiff: its 800th mode lies near 21 kHz.
    const LATTICE_CUTOFF_HZ: f64 = 21300.0;
}
