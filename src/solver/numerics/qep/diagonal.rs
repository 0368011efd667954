//! The damped friction pencil as a low-rank change of a base diagonalised
//! once: with dampers, a new μ or slope costs O(k² r) instead of the dense
//! QR's O(k³).
//!
//! ## The base
//! Without friction the projected pencil is symmetric,
//!   Q₀(λ) = λ² I + λ C₀ + Ω²  (C₀ the modal damping, symmetric),
//! and its companion matrix A₀ = [[0, γI], [−Ω²/γ, −C₀]] (state z = [γx; λx])
//! is diagonalised once by dense QR: A₀ = Z Λ Z⁻¹. The symmetry gives Z⁻¹
//! without an inverse: the left eigenvector of λ_j is
//! ℓ_j = [x_jᵀ (C₀ + λ_j I) / γ, x_jᵀ], with ℓ_j z_j = n_j = x_jᵀ (C₀ + 2λ_j I) x_j
//! (transposes, not conjugates). A small n_j against ‖ℓ_j‖ ‖z_j‖ is an
//! ill-conditioned eigenvalue (a near coalescence of an overdamped pair):
//! such a base is refused ([`BASE_CONDITION`]) and the caller solves densely.
//!
//! ## The change
//! With friction the pencil is M λ² + C λ + K with
//!   M = I − U R_M,  C = C₀ + F S Fᵀ − U R_C,  K = Ω² − U R_K,  U = F diag(g),
//! F the friction influence (k × m), R_X the contacts' rows (m × k), g the
//! gains μ G⁻¹ and S the slope terms per contact. By Woodbury, with
//! H = (I − R_M U)⁻¹, its companion matrix is A = A₀ + B Dᵀ,
//!   B = [0; [U H, F]],
//!   Dᵀ z = [−(R_M Ω² − R_K) z_u / γ − (R_M (C₀ + F S Fᵀ) − R_C) z_l; −S Fᵀ z_l],
//! of rank r = m (2m with a slope). In the base's eigenvectors
//! Z⁻¹ A Z = Λ + b̃ d̃ᵀ with b̃_j = x_jᵀ [U H, F] / n_j and d̃ᵀ_j = Dᵀ z_j, a
//! diagonal plus rank r: the eigenvalues are the 2k roots of
//!   f(λ) = Π_j (λ − λ_j) · det E(λ),  E(λ) = I − Σ_j d̃ᵀ_j b̃_j / (λ − λ_j),
//! found together by the Ehrlich–Aberth iteration as in `secular`, and the
//! eigenvector of a root is η = Σ_j x_j (b̃_j c) / (λ − λ_j) with E(λ) c = 0.
//! The roots are checked against the traces of Λ + b̃ d̃ᵀ and every pair by its
//! backward error on the pencil itself; a failed check returns `None`.
//!
//! ## Real arithmetic where the pencil is real
//! The companion matrix is real, so its poles and the base's vectors come in
//! conjugate pairs (made exact once per base), and so do the terms
//! d̃ᵀ_j ⊗ b̃_j. Each evaluation of E sums over one pole of each pair with
//! real coefficients (Re and Im of the term, `pair_weights`), all of a
//! sweep's points in one real matrix product (`pole_sums`); the vectors
//! X y and C₀ η are real products too. On the curved damped model
//! (k = 852) that took a μ re-solve from 4.2 to 1.7–2.1 times the undamped
//! one (`railmodes bench`).
//!
//! ## What the base's QR leaves to fix
//! Everything above assumes Z exact. faer's balanced QR gives the base's
//! eigenvalues to round-off, but on the curved damped model (k = 1036) two
//! kinds of its vectors are not good enough, and each is mended once per base:
//! - the vectors of a double or near-double eigenvalue (the wheel's
//!   nodal-diameter pairs, the rails' twins) are not biorthogonal
//!   (ℓ_a z_b ≠ 0, up to 1.7), so b̃ d̃ᵀ is wrong there: 271 of the 589 band
//!   vectors missed the pair check (up to 2e-7) and, with the
//!   friction–velocity slope, roots missed the dense QR's by up to 7e-4 1/s.
//!   `biorthogonalise` fixes the form within each cluster.
//! - 76 of the 2072 vectors (the rails' near-double pairs) have residuals
//!   above [`BASE_RESIDUAL`], up to 4e-8; `repair_vectors` recomputes them
//!   by inverse iteration (1.7 s for the 38 LUs, release, 2 cores).

use faer::linalg::solvers::Solve;
use faer::{c64, Col, Mat};
use rayon::prelude::*;

use super::aberth::{self, Repulsion, Scales, FLOOR, START_GAP, START_OFFSET};
use super::dense::{companion, inverse_iteration, Balanced};
use super::pole_sums::{PointSums, PoleSums, Weights};
use super::{check_traces, QepError, Spectrum};

/// The stagnation floor of the iteration, relative to the largest |λ_j|: the
/// wheelset's free spin leaves a pair of roots near 0 (±1e-3 1/s at μ 0.4,
/// ±5.2e-4 at μ 0.8), a near double root whose points wander at ~2e-9 (μ 0.4)
/// to ~2.8e-8 (μ 0.8) on the curved damped model, where a root of the band is
/// fixed to 1e-12 relative.
const STAGNATION_FLOOR: f64 = 1e-2;
/// The largest eigenvalue condition number ‖ℓ_j‖ ‖z_j‖ / |n_j| a base may
/// have: its eigenvalues carry errors of about this times the rounding unit
/// (2e-10 here), and at an exact coalescence it reaches 1/√ε ≈ 7e7.
pub const BASE_CONDITION: f64 = 1e6;

/// The backward error every returned pair must reach: the undamped secular
/// path's accuracy, not the dense solver's guard (`RESIDUAL_TOLERANCE`, 1e-8):
/// a fast path that misses it falls back to the dense QR.
const PAIR_TOLERANCE: f64 = 1e-10;

/// The base pencil Q₀, diagonalised.
struct DiagonalBase {
    omega2: Vec<f64>,
    /// C₀, k × k.
    damping: Mat<f64>,
    /// λ_j, 2k.
    lambda: Vec<c64>,
    /// x_j (unit 2-norm), k × 2k.
    x: Mat<c64>,
    /// C₀ x_j, k × 2k.
    damped_x: Mat<c64>,
    /// n_j = x_jᵀ (C₀ + 2λ_j I) x_j.
    norm: Vec<c64>,
    /// max_j ‖ℓ_j‖ ‖z_j‖ / |n_j|.
    condition: f64,
    /// One pole of each conjugate pair (Im λ > 0) with its partner, then
    /// the real ones: the companion matrix is real, and the base is made
    /// exactly closed under conjugation (x of λ̄_j = x̄_j).
    representatives: Vec<(usize, Option<usize>)>,
    /// [Re X_P, Im X_P] of the pairs' representatives P, k × 2|P|: with the
    /// conjugates, X y is a real product (see `Change::eigenvectors`).
    pair_parts: Mat<f64>,
    /// How many of the QR's vectors `repair_vectors` recomputed, in what time.
    repaired: (usize, std::time::Duration),
}

/// A damped pencil as its diagonalised base and the friction's factors (see
/// the module doc): F, R_M, R_C, R_K with their products with the base's
/// vectors, formed once; each set of gains and slope terms then costs a
/// secular solve.
pub struct DampedPencil {
    base: DiagonalBase,
    /// The caller's contacts m; the factors hold one more column or row per
    /// shifted rigid mode.
    contacts: usize,
    /// The shift that moved the rigid modes (0 without one).
    shift: f64,
    influence: Mat<f64>,
    rows_mass: Mat<f64>,
    rows_damping: Mat<f64>,
    rows_stiffness: Mat<f64>,
    /// x_jᵀ F, 2k × m.
    xf: Mat<c64>,
    /// (R_M Ω² − R_K) X and (R_M C₀ − R_C) X, m × 2k.
    stiff: Mat<c64>,
    damp: Mat<c64>,
    /// R_M F, m × m, and Fᵀ X, m × 2k.
    rmf: Mat<f64>,
    fx: Mat<c64>,
}

/// Λ + b̃ d̃ᵀ for one set of gains and slope terms, in the terms of E(λ).
struct Change<'c> {
    coupling: &'c DampedPencil,
    r: usize,
    m: usize,
    /// The sums that E and E' are made of, over the base's representatives
    /// (see [`pair_weights`]): per representative j the r × r term
    /// T_j = d̃ᵀ_j ⊗ b̃_j (row-major; a pair's other pole has T̄_j), then 1
    /// (for Σ_j 1/(λ − λ_j)); the columns Re T_j, then Im T_j.
    sums: PoleSums,
    /// The representatives' λ (real and imaginary parts) and whether each
    /// stands for a pair (1) or a real pole (0).
    poles_re: Vec<f64>,
    poles_im: Vec<f64>,
    paired: Vec<f64>,
    /// b̃, 2k × r, and d̃ᵀ, r × 2k (for the eigenvectors).
    b: Mat<c64>,
    d: Mat<c64>,
    /// The diagonal (b̃ d̃ᵀ)_jj and d̃ᵀ b̃ (r × r), for the start points and traces.
    diagonal: Vec<c64>,
    small: Mat<c64>,
    scale: f64,
    gain: Vec<f64>,
    slope: Vec<f64>,
}

impl DiagonalBase {
    /// Diagonalises the companion matrix of λ² I + λ C₀ + Ω².
    fn new(omega2: &[f64], damping: &Mat<f64>) -> Result<DiagonalBase, QepError> {
        let k = omega2.len();
        if damping.nrows() != k || damping.ncols() != k {
            return Err(QepError::Shape);
        }
        if omega2.iter().any(|w| !w.is_finite()) || (0..k).any(|j| (0..k).any(|i| !damping[(i, j)].is_finite())) {
            return Err(QepError::NonFinite);
        }
        let largest = omega2.iter().fold(0.0f64, |a, w| a.max(w.abs()));
        let diagonal = |i: usize, j: usize| if i == j { omega2[j] } else { 0.0 };
        let (companion, gamma) = companion(k, largest, diagonal, |i, j| damping[(i, j)]);
        let balanced = Balanced::new(companion);
        let evd = balanced.matrix.eigen().map_err(|e| QepError::NotConverged(format!("dense eigen solve: {e:?}")))?;
        let lambda: Vec<c64> = (0..2 * k).map(|j| evd.S()[j]).collect();
        let pairs = conjugate_pairs(&lambda)?;
        let mut x = Mat::<c64>::zeros(k, 2 * k);
        for j in 0..2 * k {
            let z = balanced.restore(evd.U().col(j).subrows(0, k));
            let norm = z.norm_l2();
            if !(norm > 0.0 && norm.is_finite()) {
                return Err(QepError::NotConverged(format!("base eigenvector {j} has no upper half")));
            }
            for i in 0..k {
                x[(i, j)] = z[i] / norm;
            }
        }
        let complex_damping = Mat::from_fn(k, k, |i, j| c64::new(damping[(i, j)], 0.0));
        let mut damped_x = &complex_damping * &x;
        let clock = std::time::Instant::now();
        let repaired =
            (repair_vectors(omega2, &complex_damping, &lambda, &pairs, &mut x, &mut damped_x)?, clock.elapsed());
        // The lower half plane's clusters are the conjugates of the upper's,
        // set below.
        for cluster in clusters(&lambda, CLUSTER * largest.sqrt()) {
            if cluster.iter().any(|&j| lambda[j].im >= 0.0) {
                biorthogonalise(&cluster, &lambda, &mut x, &mut damped_x)?;
            }
        }
        for &(j, partner) in &pairs {
            if let Some(o) = partner {
                for i in 0..k {
                    x[(i, o)] = x[(i, j)].conj();
                    damped_x[(i, o)] = damped_x[(i, j)].conj();
                }
            }
        }
        let paired: Vec<usize> = pairs.iter().filter(|(_, partner)| partner.is_some()).map(|&(j, _)| j).collect();
        let pair_parts = Mat::from_fn(k, 2 * paired.len(), |i, c| {
            let xi = x[(i, paired[c % paired.len()])];
            if c < paired.len() {
                xi.re
            } else {
                xi.im
            }
        });
        let mut norm = Vec::with_capacity(2 * k);
        let mut condition = 0.0f64;
        for j in 0..2 * k {
            let l = lambda[j];
            let (mut n, mut left, mut right) = (c64::new(0.0, 0.0), 0.0, 0.0);
            for i in 0..k {
                let (xi, cxi) = (x[(i, j)], damped_x[(i, j)]);
                n += xi * (cxi + 2.0 * l * xi);
                // ℓ = [xᵀ(C₀ + λ)/γ, xᵀ], z = [γ x, λ x].
                left += (cxi + l * xi).norm_sqr() / (gamma * gamma) + xi.norm_sqr();
                right += gamma * gamma * xi.norm_sqr() + (l * xi).norm_sqr();
            }
            condition = condition.max((left * right).sqrt() / n.norm());
            norm.push(n);
        }
        Ok(DiagonalBase {
            omega2: omega2.to_vec(),
            damping: damping.clone(),
            lambda,
            x,
            damped_x,
            norm,
            condition,
            representatives: pairs,
            pair_parts,
            repaired,
        })
    }

    fn size(&self) -> usize {
        self.omega2.len()
    }
}

/// Each eigenvalue with Im λ > 0 with the index of its conjugate, and each
/// real one alone; an error if the spectrum is not exactly closed under
/// conjugation (a real matrix's QR pairs its complex eigenvalues exactly).
fn conjugate_pairs(lambda: &[c64]) -> Result<Vec<(usize, Option<usize>)>, QepError> {
    let by_value = |a: &usize, b: &usize, sign: f64| {
        lambda[*a].re.total_cmp(&lambda[*b].re).then((sign * lambda[*a].im).total_cmp(&(sign * lambda[*b].im)))
    };
    let mut upper: Vec<usize> = (0..lambda.len()).filter(|&j| lambda[j].im > 0.0).collect();
    let mut lower: Vec<usize> = (0..lambda.len()).filter(|&j| lambda[j].im < 0.0).collect();
    upper.sort_by(|a, b| by_value(a, b, 1.0));
    lower.sort_by(|a, b| by_value(a, b, -1.0));
    if upper.len() != lower.len() || upper.iter().zip(&lower).any(|(&u, &l)| lambda[l] != lambda[u].conj()) {
        return Err(QepError::NotConverged("the base's eigenvalues are not closed under conjugation".into()));
    }
    let real = (0..lambda.len()).filter(|&j| lambda[j].im == 0.0).map(|j| (j, None));
    Ok(upper.into_iter().zip(lower).map(|(u, l)| (u, Some(l))).chain(real).collect())
}

/// A base vector whose residual ‖Q₀(λ_j) x_j‖ / (|λ_j|² + |λ_j| ‖C₀‖ + ω²_max)
/// is above this is recomputed by `repair_vectors`: a change's vectors
/// are sums of the base's and must reach the pair check's 1e-10.
pub const BASE_RESIDUAL: f64 = 1e-10;

/// Recomputes the base vectors that the balanced QR left with residuals
/// above [`BASE_RESIDUAL`] (on the curved damped model the rails'
/// near-double pairs, up to 4e-8: the QR's λ are right, Rayleigh quotients
/// do not move them, its vectors are not) by inverse iteration on
/// Q₀(λ_j) = λ_j² I + λ_j C₀ + Ω² (one complex LU each, from x_j, two
/// steps), for one pole of each conjugate pair of `pairs` (the caller sets
/// the other to the conjugate) and the real ones. Returns how many were
/// recomputed (a conjugate pair counts twice).
fn repair_vectors(
    omega2: &[f64],
    damping: &Mat<c64>,
    lambda: &[c64],
    pairs: &[(usize, Option<usize>)],
    x: &mut Mat<c64>,
    damped_x: &mut Mat<c64>,
) -> Result<usize, QepError> {
    let k = x.nrows();
    let largest = omega2.iter().fold(0.0f64, |a, w| a.max(w.abs()));
    let damping_norm = damping.norm_l2();
    let residual = |j: usize, x: &Mat<c64>, damped_x: &Mat<c64>| {
        let l = lambda[j];
        let r = (0..k).map(|i| ((l * l + omega2[i]) * x[(i, j)] + l * damped_x[(i, j)]).norm_sqr()).sum::<f64>().sqrt();
        r / ((l.norm_sqr() + l.norm() * damping_norm + largest) * x.col(j).norm_l2())
    };
    let chosen: Vec<(usize, Option<usize>)> =
        pairs.iter().copied().filter(|&(j, _)| !(residual(j, x, damped_x) <= BASE_RESIDUAL)).collect();
    let vectors: Vec<Result<Col<c64>, QepError>> = chosen
        .par_iter()
        .map(|&(j, _)| {
            let l = lambda[j];
            let pencil = Mat::from_fn(k, k, |a, b| {
                l * damping[(a, b)] + if a == b { l * l + omega2[a] } else { c64::new(0.0, 0.0) }
            });
            // From x_j, not a generic vector: the two of a double keep apart.
            inverse_iteration(&pencil, x.col(j).to_owned(), l)
        })
        .collect();
    let mut repaired = 0;
    for (&(j, partner), v) in chosen.iter().zip(vectors) {
        let v = v?;
        let cv = damping * &v;
        for i in 0..k {
            x[(i, j)] = v[i];
            damped_x[(i, j)] = cv[i];
        }
        repaired += 1 + usize::from(partner.is_some());
    }
    Ok(repaired)
}

/// Base eigenvalues closer than this (relative to ω_max) form one cluster
/// for `biorthogonalise`: the wheel's axisymmetry gives exact double
/// eigenvalues (its nodal-diameter pairs, 1e-15 apart on the curved model)
/// and the two rails near-double ones (1e-13 to 1e-9).
const CLUSTER: f64 = 1e-7;

/// The base eigenvalues as groups of indices whose λ lie within `tolerance`
/// of another in the group (chains included); singletons are left out.
fn clusters(lambda: &[c64], tolerance: f64) -> Vec<Vec<usize>> {
    let n = lambda.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| lambda[a].im.total_cmp(&lambda[b].im));
    // Union–find over the pairs within the tolerance (a window in Im λ).
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for (p, &a) in order.iter().enumerate() {
        for &b in order[p + 1..].iter().take_while(|&&b| lambda[b].im - lambda[a].im <= tolerance) {
            if (lambda[a] - lambda[b]).norm() <= tolerance {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra.max(rb)] = ra.min(rb);
            }
        }
    }
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = std::collections::BTreeMap::new();
    for i in 0..n {
        let r = root(&mut parent, i);
        groups.entry(r).or_default().push(i);
    }
    groups.into_values().filter(|g| g.len() > 1).collect()
}

/// Makes one cluster of the base biorthogonal in the bilinear form
/// ℓ_a z_b = x_aᵀ (C₀ + (λ_a + λ_b) I) x_b that the change assumes is 0 for
/// a ≠ b: the QR's vectors of a double eigenvalue (the wheel's
/// nodal-diameter pairs) are any two of its plane, and those of a
/// near-double one (the rails' twins) nearly so, with defects up to 1.7 on
/// the curved model. Gram–Schmidt in that form (a complex symmetric LDLᵀ
/// of the cluster's G_ab = ℓ_a z_b) mixes vectors whose λ differ by at most
/// [`CLUSTER`], adding residuals of about the defect times that gap
/// (5e-13 measured); the λ stay the QR's. A Rayleigh–Ritz θ instead moved
/// a rail twin at 752.98 Hz by 1e-9 relative: the QR's λ are backward
/// stable, its vectors of the twins are not (residuals up to 4e-8).
fn biorthogonalise(
    cluster: &[usize],
    lambda: &[c64],
    x: &mut Mat<c64>,
    damped_x: &mut Mat<c64>,
) -> Result<(), QepError> {
    let (k, p) = (x.nrows(), cluster.len());
    let xs = Mat::from_fn(k, p, |i, a| x[(i, cluster[a])]);
    let cxs = Mat::from_fn(k, p, |i, a| damped_x[(i, cluster[a])]);
    let (xtx, xtcx) = (xs.transpose() * &xs, xs.transpose() * &cxs);
    let l: Vec<c64> = cluster.iter().map(|&j| lambda[j]).collect();
    let g = Mat::from_fn(p, p, |a, b| 0.5 * (xtcx[(a, b)] + xtcx[(b, a)]) + (l[a] + l[b]) * xtx[(a, b)]);
    // Modified Gram–Schmidt on the coefficients W (X_C W), in the form wᵀ G v.
    let mut w = Mat::<c64>::identity(p, p);
    for a in 0..p {
        for b in 0..a {
            let (gw_a, gw_b) = (&g * w.col(a), &g * w.col(b));
            let along: c64 = (0..p).map(|i| w[(i, b)] * gw_a[i]).sum();
            let own: c64 = (0..p).map(|i| w[(i, b)] * gw_b[i]).sum();
            if !(own.norm() > 0.0) {
                return Err(QepError::NotConverged(
                    "a base cluster has a vector of zero norm in the bilinear form".into(),
                ));
            }
            let coefficient = along / own;
            for i in 0..p {
                let wb = w[(i, b)];
                w[(i, a)] -= coefficient * wb;
            }
        }
    }
    let (refined, refined_damped) = (&xs * &w, &cxs * &w);
    for a in 0..p {
        let norm = refined.col(a).norm_l2();
        if !(norm > 0.0 && norm.is_finite()) {
            return Err(QepError::NotConverged("a base cluster's vector vanished".into()));
        }
        let j = cluster[a];
        for i in 0..k {
            x[(i, j)] = refined[(i, a)] / norm;
            damped_x[(i, j)] = refined_damped[(i, a)] / norm;
        }
    }
    Ok(())
}

impl DampedPencil {
    /// Diagonalises the base λ² I + λ C₀ + Ω² (one dense QR with vectors of
    /// its 2k companion matrix) and forms the friction's factors on it: F
    /// (k × m) and the rows R_M, R_C, R_K (m × k).
    ///
    /// An undamped rigid mode (ω_j ≈ 0, the wheelset's free spin, its ω²
    /// a round-off ±1e-7) is a
    /// double eigenvalue 0 with one eigenvector, a coalescence no base can
    /// diagonalise: the base moves it to the lowest flexible ω² instead, and
    /// the change takes the shift back as one more low-rank term (a contact
    /// with gain 1, rows R_M = R_C = 0 and R_K = shift · e_jᵀ).
    pub fn new(
        omega2: &[f64],
        damping: &Mat<f64>,
        influence: &Mat<f64>,
        rows_mass: &Mat<f64>,
        rows_damping: &Mat<f64>,
        rows_stiffness: &Mat<f64>,
    ) -> Result<DampedPencil, QepError> {
        let k = omega2.len();
        let largest = omega2.iter().fold(0.0f64, |a, w| a.max(w.abs()));
        // Rigid: ω_j and its damping both zero to round-off (|ω_j|, |c_jj| ≤ FLOOR ω_max).
        let rigid: Vec<usize> = (0..k)
            .filter(|&j| omega2[j].abs() <= FLOOR * FLOOR * largest && damping[(j, j)].abs() <= FLOOR * largest.sqrt())
            .collect();
        let shift = omega2.iter().copied().filter(|&w| w > FLOOR * FLOOR * largest).fold(largest, f64::min);
        let mut shifted = omega2.to_vec();
        rigid.iter().for_each(|&j| shifted[j] += shift);
        let extended = |a: &Mat<f64>, extra: &dyn Fn(usize, usize) -> f64, rows: bool| {
            if rows {
                Mat::from_fn(a.nrows() + rigid.len(), k, |r, j| {
                    if r < a.nrows() {
                        a[(r, j)]
                    } else {
                        extra(r - a.nrows(), j)
                    }
                })
            } else {
                Mat::from_fn(k, a.ncols() + rigid.len(), |i, c| {
                    if c < a.ncols() {
                        a[(i, c)]
                    } else {
                        extra(c - a.ncols(), i)
                    }
                })
            }
        };
        let unit = |q: usize, j: usize| f64::from(rigid[q] == j);
        let influence = extended(influence, &unit, false);
        let rows_mass = extended(rows_mass, &|_, _| 0.0, true);
        let rows_damping = extended(rows_damping, &|_, _| 0.0, true);
        let rows_stiffness = extended(rows_stiffness, &|q, j| shift * unit(q, j), true);
        let (influence, rows_mass, rows_damping, rows_stiffness) =
            (&influence, &rows_mass, &rows_damping, &rows_stiffness);
        let base = DiagonalBase::new(&shifted, damping)?;
        let complex = |a: &Mat<f64>| Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0));
        let stiff_rows = Mat::from_fn(rows_mass.nrows(), k, |a, j| {
            c64::new(rows_mass[(a, j)] * base.omega2[j] - rows_stiffness[(a, j)], 0.0)
        });
        Ok(DampedPencil {
            xf: base.x.transpose() * complex(influence),
            stiff: &stiff_rows * &base.x,
            damp: complex(rows_mass) * &base.damped_x - complex(rows_damping) * &base.x,
            rmf: rows_mass * influence,
            fx: complex(&influence.transpose().to_owned()) * &base.x,
            influence: influence.clone(),
            rows_mass: rows_mass.clone(),
            rows_damping: rows_damping.clone(),
            rows_stiffness: rows_stiffness.clone(),
            contacts: influence.ncols() - rigid.len(),
            shift: if rigid.is_empty() { 0.0 } else { shift },
            base,
        })
    }

    /// How many of the base's 2k QR vectors were recomputed by inverse
    /// iteration (their residuals missed [`BASE_RESIDUAL`]), and the time it took.
    pub fn repaired_vectors(&self) -> (usize, std::time::Duration) {
        self.base.repaired
    }

    /// The base's size 2k.
    pub fn base_size(&self) -> usize {
        self.base.lambda.len()
    }

    /// max_j ‖ℓ_j‖ ‖z_j‖ / |n_j|: how well the base resolves a change; above
    /// [`BASE_CONDITION`] the solves return None.
    pub fn condition(&self) -> f64 {
        self.base.condition
    }

    /// All 2k eigenvalues of the pencil with gains g (μ G⁻¹ per contact) and
    /// slope terms S, or None if the iteration or its check failed.
    pub fn eigenvalues(&self, gain: &[f64], slope: &[f64]) -> Option<Vec<c64>> {
        self.change(gain, slope)?.roots()
    }

    /// All eigenvalues, and those `wanted` selects with their eigenvectors η
    /// (unit 2-norm) checked by their backward error on the pencil, with how
    /// many vectors `repair` gave: a vector that misses the check is
    /// replaced by `repair(λ)` (the caller's inverse iteration on the dense
    /// pencil) and checked again. None if a check still fails or a repair
    /// gives none.
    pub fn eigenpairs(
        &self,
        gain: &[f64],
        slope: &[f64],
        wanted: impl Fn(c64) -> bool,
        repair: impl Fn(c64) -> Option<Col<c64>> + Sync,
    ) -> Option<(Spectrum, usize)> {
        let change = self.change(gain, slope)?;
        let values = change.roots()?;
        let chosen: Vec<c64> = values.iter().copied().filter(|&l| wanted(l)).collect();
        let vectors = change.eigenvectors(&chosen)?;
        let mut pairs: Vec<(c64, Col<c64>)> = chosen.into_iter().zip(vectors).collect();
        let errors = change.backward_errors(&pairs);
        let failed: Vec<usize> = (0..pairs.len()).filter(|&i| !(errors[i] <= PAIR_TOLERANCE)).collect();
        let repaired: Vec<Option<Col<c64>>> = failed.par_iter().map(|&i| repair(pairs[i].0)).collect();
        for (&i, vector) in failed.iter().zip(repaired) {
            pairs[i].1 = vector?;
        }
        let again: Vec<(c64, Col<c64>)> = failed.iter().map(|&i| pairs[i].clone()).collect();
        let errors = change.backward_errors(&again);
        errors.iter().all(|&e| e <= PAIR_TOLERANCE).then_some((Spectrum { values, pairs }, failed.len()))
    }

    fn change(&self, gain: &[f64], slope: &[f64]) -> Option<Change<'_>> {
        if !(self.base.condition <= BASE_CONDITION) {
            return None;
        }
        let base = &self.base;
        let (k, m) = (base.size(), self.rmf.nrows());
        if gain.len() != self.contacts || slope.len() != self.contacts {
            return None;
        }
        // The shifted rigid modes' terms: gain 1, no slope.
        let gain: Vec<f64> = gain.iter().copied().chain(std::iter::repeat_n(1.0, m - self.contacts)).collect();
        let slope: Vec<f64> = slope.iter().copied().chain(std::iter::repeat_n(0.0, m - self.contacts)).collect();
        let (gain, slope) = (&gain[..], &slope[..]);
        let sloped = slope.iter().any(|&s| s != 0.0);
        let r = if sloped { 2 * m } else { m };
        // H = (I − R_M U)⁻¹, R_M U = (R_M F) diag(g).
        let e0 = Mat::from_fn(m, m, |a, b| if a == b { 1.0 } else { 0.0 } - self.rmf[(a, b)] * gain[b]);
        let lu = e0.partial_piv_lu();
        let pivots: Vec<f64> = (0..m).map(|i| lu.U()[(i, i)].abs()).collect();
        let top = pivots.iter().fold(0.0f64, |a, &b| a.max(b));
        if pivots.iter().any(|&p| !(p > 1e-12 * top)) {
            return None;
        }
        let h = lu.solve(Mat::<f64>::identity(m, m));
        // b̃_j = x_jᵀ [U H, F] / n_j,  x_jᵀ U = (x_jᵀ F) diag(g).
        let b = Mat::from_fn(2 * k, r, |j, c| {
            let value = if c < m {
                (0..m).map(|a| self.xf[(j, a)] * gain[a] * h[(a, c)]).sum::<c64>()
            } else {
                self.xf[(j, c - m)]
            };
            value / base.norm[j]
        });
        // d̃ᵀ_j = [−stiff_j − λ_j (damp_j + R_M F S Fᵀ x_j); −λ_j S Fᵀ x_j].
        let d = Mat::from_fn(r, 2 * k, |c, j| {
            let l = base.lambda[j];
            if c < m {
                let slope_part: c64 = (0..m).map(|a| self.rmf[(c, a)] * slope[a] * self.fx[(a, j)]).sum();
                -self.stiff[(c, j)] - l * (self.damp[(c, j)] + slope_part)
            } else {
                -l * slope[c - m] * self.fx[(c - m, j)]
            }
        });
        let diagonal: Vec<c64> = (0..2 * k).map(|j| (0..r).map(|a| b[(j, a)] * d[(a, j)]).sum()).collect();
        let representatives = &base.representatives;
        let groups = representatives.len();
        let coefficients = Mat::from_fn(r * r + 1, 2 * groups, |p, column| {
            let (g, imaginary) = (column % groups, column >= groups);
            let j = representatives[g].0;
            if p == r * r {
                return if imaginary { 0.0 } else { 1.0 };
            }
            let term = d[(p / r, j)] * b[(j, p % r)];
            if imaginary {
                term.im
            } else {
                term.re
            }
        });
        let small = &d * &b;
        let scale = base.lambda.iter().fold(0.0f64, |a, l| a.max(l.norm()));
        Some(Change {
            coupling: self,
            r,
            m,
            sums: PoleSums::new(coefficients),
            poles_re: representatives.iter().map(|&(j, _)| base.lambda[j].re).collect(),
            poles_im: representatives.iter().map(|&(j, _)| base.lambda[j].im).collect(),
            paired: representatives.iter().map(|&(_, partner)| f64::from(u8::from(partner.is_some()))).collect(),
            b,
            d,
            diagonal,
            small,
            scale,
            gain: gain.to_vec(),
            slope: slope.to_vec(),
        })
    }
}

impl Change<'_> {
    fn base(&self) -> &DiagonalBase {
        &self.coupling.base
    }

    /// E, E' and Σ_j 1/(λ − λ_j) at each of `points`.
    fn at(&self, points: &[c64]) -> Vec<(Mat<c64>, Mat<c64>, c64)> {
        let r = self.r;
        let weights = |l: c64, rows: Weights<'_>| pair_weights(l, &self.poles_re, &self.poles_im, &self.paired, rows);
        self.sums
            .at(points, weights)
            .into_iter()
            .map(|PointSums { first, second }| {
                let one = |a: usize, c: usize| c64::new(f64::from(u8::from(a == c)), 0.0);
                let e = Mat::from_fn(r, r, |a, c| one(a, c) - first[a * r + c]);
                let de = Mat::from_fn(r, r, |a, c| second[a * r + c]);
                (e, de, first[r * r])
            })
            .collect()
    }

    /// f'/f = Σ_j 1/(λ − λ_j) + tr(E⁻¹ E') at each of `points`.
    fn log_derivatives(&self, points: &[c64]) -> Vec<c64> {
        self.at(points)
            .into_par_iter()
            .map(|(e, de, poles)| {
                let x = e.partial_piv_lu().solve(&de);
                (0..self.r).map(|a| x[(a, a)]).sum::<c64>() + poles
            })
            .collect()
    }

    /// The Aberth corrections of the active roots.
    fn corrections(&self, z: &[c64], active: &[usize]) -> Vec<c64> {
        let points: Vec<c64> = active.iter().map(|&i| z[i]).collect();
        aberth::corrections(self.log_derivatives(&points), z, active)
    }

    /// First-order start points λ_j + (b̃ d̃ᵀ)_jj, nudged apart where they
    /// nearly coincide (twin modes would otherwise move as one).
    fn start_points(&self) -> Vec<c64> {
        let lambda = &self.base().lambda;
        let first: Vec<c64> = lambda.iter().zip(&self.diagonal).map(|(l, d)| l + d).collect();
        let floor = FLOOR * self.scale;
        let gaps = aberth::nearest_distances(&first);
        (0..first.len())
            .map(|j| {
                let gap = gaps[j];
                let mut offset = START_OFFSET * (first[j].norm() + floor);
                if gap > 0.0 {
                    offset = offset.min(START_GAP * gap);
                }
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                first[j] + c64::new(sign * offset, sign * offset)
            })
            .collect()
    }

    /// All 2k roots, or None if the iteration did not converge or the roots
    /// miss the traces.
    fn roots(&self) -> Option<Vec<c64>> {
        let scales = Scales { floor: FLOOR * self.scale, stagnation_floor: STAGNATION_FLOOR * self.scale };
        // A slope term puts real roots where no pole is (the growing
        // divergences of a node-sized mass on a negative damper): the
        // conjugate iteration would fail there, so it is not tried.
        let sloped = self.slope.iter().any(|&s| s != 0.0);
        if let Some(z) = (!sloped).then(|| self.conjugate_roots(scales)).flatten().filter(|z| self.matches_traces(z)) {
            return Some(z);
        }
        let z = aberth::roots(self.start_points(), scales, |z, active| self.corrections(z, active))?;
        self.matches_traces(&z).then_some(z)
    }

    /// The roots by the iteration on one point of each conjugate pair and on
    /// the real ones, half the evaluations: the companion matrix is real, so
    /// its roots are closed under conjugation, as the base's poles are. Real
    /// points stay on the axis, so this assumes the real roots: one per real
    /// pole, and two near 0 for each shifted rigid mode (the wheelset's free
    /// spin, whose pole pair the shift put at ±i√shift; its roots are a real
    /// pair, ±1e-3 1/s at μ 0.4 on the curved model). Where friction makes
    /// it otherwise, it does not converge or misses the traces, and
    /// [`Self::roots`] iterates on all 2k points.
    fn conjugate_roots(&self, scales: Scales) -> Option<Vec<c64>> {
        let lambda = &self.base().lambda;
        let start = self.start_points();
        let rigid = self.m - self.coupling.contacts;
        let mut upper: Vec<usize> = (0..lambda.len()).filter(|&j| lambda[j].im > 0.0).collect();
        let real: Vec<usize> = (0..lambda.len()).filter(|&j| lambda[j].im == 0.0).collect();
        if 2 * upper.len() + real.len() != lambda.len() {
            return None;
        }
        // The rigid modes' upper poles: those nearest i√shift.
        let spin = c64::new(0.0, self.coupling.shift.sqrt());
        upper.sort_by(|&a, &b| (lambda[b] - spin).norm().total_cmp(&(lambda[a] - spin).norm()));
        upper.truncate(upper.len() - rigid);
        let u = upper.len();
        let near_zero = FLOOR * self.scale;
        let points: Vec<c64> = upper
            .iter()
            .map(|&j| start[j])
            .chain(real.iter().map(|&j| c64::new(start[j].re, 0.0)))
            .chain((0..rigid).flat_map(|q| [1.0, -1.0].map(|sign| c64::new(sign * near_zero * (q + 1) as f64, 0.0))))
            .collect();
        let z = aberth::roots(points, scales, |z, active| {
            let points: Vec<c64> = active.iter().map(|&i| z[i]).collect();
            let repulsion = Repulsion::new(z);
            self.log_derivatives(&points)
                .into_par_iter()
                .zip(active)
                .map(|(log_derivative, &i)| {
                    let w = aberth::correction_from(log_derivative, repulsion.at(i) + repulsion.conjugates(i, u));
                    if i < u {
                        w
                    } else {
                        c64::new(w.re, 0.0)
                    }
                })
                .collect()
        })?;
        Some(z[..u].iter().flat_map(|&l| [l, l.conj()]).chain(z[u..].iter().copied()).collect())
    }

    /// Σλ against tr(Λ + b̃ d̃ᵀ) and Σλ² against
    /// tr((Λ + b̃ d̃ᵀ)²) = Σ λ_j² + 2 Σ λ_j (b̃ d̃ᵀ)_jj + tr((d̃ᵀ b̃)²).
    fn matches_traces(&self, roots: &[c64]) -> bool {
        let lambda = &self.base().lambda;
        let trace: c64 = lambda.iter().sum::<c64>() + self.diagonal.iter().sum::<c64>();
        let small2 = &self.small * &self.small;
        let trace2: c64 = lambda.iter().map(|l| l * l).sum::<c64>()
            + 2.0 * lambda.iter().zip(&self.diagonal).map(|(l, d)| l * d).sum::<c64>()
            + (0..self.r).map(|a| small2[(a, a)]).sum::<c64>();
        // The companion matrix is real: its traces are, up to round-off.
        let scale2: f64 = lambda.iter().map(|l| l.norm_sqr()).sum();
        check_traces(trace.re, trace2.re, scale2, roots).is_ok()
            && trace.im.abs() <= 1e-8 * lambda.iter().map(|l| l.norm()).sum::<f64>()
    }

    /// The eigenvector η of each root, from its coordinates y in the base's
    /// eigenvectors by two steps of inverse iteration on Λ + b̃ d̃ᵀ at σ = λ
    /// moved by 1e-13 |λ| (Woodbury: (D + b̃ d̃ᵀ)⁻¹ = D⁻¹ − D⁻¹ b̃ E(σ)⁻¹ d̃ᵀ D⁻¹,
    /// D = Λ − σ, O(k r) a step) from the nearest pole's e_j plus a generic
    /// vector: a root on a pole that friction does not touch (b̃_j = 0) has
    /// e_j itself, where the secular formula is 0/0. Then η = X y for all
    /// roots in one product. None where a vector is not finite.
    fn eigenvectors(&self, roots: &[c64]) -> Option<Vec<Col<c64>>> {
        let base = self.base();
        let n = 2 * base.size();
        let floor = FLOOR * self.scale;
        let weights: Vec<Option<Vec<c64>>> = roots
            .par_iter()
            .map(|&l| {
                let sigma = l + c64::new(0.0, 1e-13 * l.norm().max(floor));
                let distance = |j: usize| (base.lambda[j] - l).norm();
                let nearest = (0..n).min_by(|&a, &b| distance(a).total_cmp(&distance(b)))?;
                let d_inv: Vec<c64> = base.lambda.iter().map(|lj| c64::new(1.0, 0.0) / (lj - sigma)).collect();
                let lu = self.at(&[sigma]).swap_remove(0).0.partial_piv_lu();
                let mut y: Vec<c64> =
                    (0..n).map(|j| c64::new(f64::from(j == nearest) + 1e-3 / (1.0 + j as f64), 0.0)).collect();
                for _ in 0..2 {
                    let w: Vec<c64> = (0..n).map(|j| y[j] * d_inv[j]).collect();
                    let dw = Mat::from_fn(self.r, 1, |a, _| (0..n).map(|j| self.d[(a, j)] * w[j]).sum::<c64>());
                    let c = lu.solve(&dw);
                    y = (0..n)
                        .map(|j| w[j] - d_inv[j] * (0..self.r).map(|a| self.b[(j, a)] * c[(a, 0)]).sum::<c64>())
                        .collect();
                    let norm = y.iter().map(|v| v.norm_sqr()).sum::<f64>().sqrt();
                    if !(norm.is_finite() && norm > 0.0) {
                        return None;
                    }
                    y.iter_mut().for_each(|v| *v /= norm);
                }
                Some(y)
            })
            .collect();
        let weights: Vec<Vec<c64>> = weights.into_iter().collect::<Option<_>>()?;
        // X y with x_o = x̄_j for each pair (j, o): x_j y_j + x̄_j y_o =
        // Re x_j (y_j + y_o) + i Im x_j (y_j − y_o), one real product for
        // all roots (half the complex product's work); the real poles' terms
        // are added to it.
        let (pairs, singles): (Vec<_>, Vec<_>) = base.representatives.iter().partition(|(_, o)| o.is_some());
        let (p, count) = (pairs.len(), roots.len());
        let coordinates = Mat::from_fn(2 * p, 2 * count, |row, c| {
            let (j, o) = pairs[row % p];
            let (y_j, y_o) = (weights[c % count][j], weights[c % count][o.expect("a pair")]);
            match (row < p, c < count) {
                (true, true) => (y_j + y_o).re,
                (true, false) => (y_j + y_o).im,
                (false, true) => -(y_j - y_o).im,
                (false, false) => (y_j - y_o).re,
            }
        });
        let parts = &base.pair_parts * &coordinates;
        (0..count)
            .map(|v| {
                let eta = Col::from_fn(base.size(), |i| {
                    let single: c64 = singles.iter().map(|&(j, _)| base.x[(i, j)] * weights[v][j]).sum();
                    c64::new(parts[(i, v)], parts[(i, count + v)]) + single
                });
                let norm = eta.norm_l2();
                (norm.is_finite() && norm > 0.0).then(|| Col::from_fn(eta.nrows(), |i| eta[i] / norm))
            })
            .collect()
    }

    /// ‖P(λ)η‖ / ((|λ|² ‖M‖ + |λ| ‖C‖ + ‖K‖) ‖η‖) of each pair on the pencil
    /// itself, from its factors; C₀ applied to all vectors in one product.
    fn backward_errors(&self, pairs: &[(c64, Col<c64>)]) -> Vec<f64> {
        if pairs.is_empty() {
            return Vec::new();
        }
        let (base, c) = (self.base(), self.coupling);
        let (k, m) = (base.size(), self.m);
        let eta = Mat::from_fn(k, pairs.len(), |i, v| pairs[v].1[i]);
        let complex = |a: &Mat<f64>| Mat::from_fn(a.nrows(), a.ncols(), |i, j| c64::new(a[(i, j)], 0.0));
        // C₀ η as a real product on [Re η, Im η] (C₀ is real).
        let count = pairs.len();
        let parts = Mat::from_fn(k, 2 * count, |i, c| if c < count { eta[(i, c)].re } else { eta[(i, c - count)].im });
        let c0_parts = &base.damping * &parts;
        let c0_eta = Mat::from_fn(k, count, |i, v| c64::new(c0_parts[(i, v)], c0_parts[(i, count + v)]));
        let (rm, rc, rk) =
            (complex(&c.rows_mass) * &eta, complex(&c.rows_damping) * &eta, complex(&c.rows_stiffness) * &eta);
        let f_eta = complex(&c.influence.transpose().to_owned()) * &eta;
        let norms = self.frobenius_norms();
        pairs
            .par_iter()
            .enumerate()
            .map(|(v, (l, x))| {
                let l2 = l * l;
                // U (λ² R_M + λ R_C + R_K) η and F S Fᵀ η, per contact.
                let coupled: Vec<c64> =
                    (0..m).map(|a| self.gain[a] * (l2 * rm[(a, v)] + l * rc[(a, v)] + rk[(a, v)])).collect();
                let slipping: Vec<c64> = (0..m).map(|a| self.slope[a] * f_eta[(a, v)]).collect();
                let residual = (0..k)
                    .map(|i| {
                        let own = (l2 + base.omega2[i]) * x[i] + l * c0_eta[(i, v)];
                        let friction: c64 = (0..m).map(|a| c.influence[(i, a)] * (l * slipping[a] - coupled[a])).sum();
                        (own + friction).norm_sqr()
                    })
                    .sum::<f64>()
                    .sqrt();
                residual / ((l.norm_sqr() * norms[0] + l.norm() * norms[1] + norms[2]) * x.norm_l2())
            })
            .collect()
    }

    /// ‖M‖_F, ‖C‖_F, ‖K‖_F of the pencil, formed densely (O(k² m), as
    /// matrix products).
    fn frobenius_norms(&self) -> [f64; 3] {
        let (base, c) = (self.base(), self.coupling);
        let (k, m) = (base.size(), self.m);
        let u = Mat::from_fn(k, m, |i, a| c.influence[(i, a)] * self.gain[a]);
        let slipping = Mat::from_fn(k, m, |i, a| c.influence[(i, a)] * self.slope[a]);
        let diagonal = |d: &dyn Fn(usize) -> f64| Mat::from_fn(k, k, |i, j| if i == j { d(i) } else { 0.0 });
        let mass = diagonal(&|_| 1.0) - &u * &c.rows_mass;
        let damping = &base.damping + &slipping * c.influence.transpose() - &u * &c.rows_damping;
        let stiffness = diagonal(&|i| base.omega2[i]) - &u * &c.rows_stiffness;
        [mass.norm_l2(), damping.norm_l2(), stiffness.norm_l2()]
    }
}

/// A point λ's weights for the representatives' sums: with t = 1/(λ − λ_j)
/// and u = 1/(λ − λ̄_j), a pair's two terms T_j t + T̄_j u are
/// Re T_j (t + u) + Im T_j i(t − u), and a real pole's T_j t is
/// Re T_j t + Im T_j i t (`paired` 0); the same with t², u² for E'. The
/// weights of the Re T_j columns come first, then those of the Im T_j
/// columns; a plain loop over slices that the compiler vectorises.
fn pair_weights(l: c64, re: &[f64], im: &[f64], paired: &[f64], rows: Weights<'_>) {
    let g = re.len();
    let (im, paired) = (&im[..g], &paired[..g]);
    let [(on_re, on_im), (on_re_im, on_im_im), (on_re2, on_im2), (on_re2_im, on_im2_im)] = rows.map(|row| {
        let (on_re, on_im) = row.split_at_mut(g);
        (on_re, &mut on_im[..g])
    });
    let (on_re_im, on_re2, on_re2_im) = (&mut on_re_im[..g], &mut on_re2[..g], &mut on_re2_im[..g]);
    for j in 0..g {
        let (dr, di, ei) = (l.re - re[j], l.im - im[j], l.im + im[j]);
        let (it, iu) = (1.0 / (dr * dr + di * di), 1.0 / (dr * dr + ei * ei));
        let (tr, ti, ur, ui) = (dr * it, -di * it, dr * iu, -ei * iu);
        let (t2r, t2i, u2r, u2i) = (tr * tr - ti * ti, 2.0 * tr * ti, ur * ur - ui * ui, 2.0 * ur * ui);
        let s = paired[j];
        // Re and Im of t + s u (on Re T_j) and of i(t − s u) (on Im T_j).
        on_re[j] = tr + s * ur;
        on_re_im[j] = ti + s * ui;
        on_im[j] = s * ui - ti;
        on_im_im[j] = tr - s * ur;
        on_re2[j] = t2r + s * u2r;
        on_re2_im[j] = t2i + s * u2i;
        on_im2[j] = s * u2i - t2i;
        on_im2_im[j] = t2r - s * u2r;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::numerics::qep::test_numbers::{matched_one_for_one, numbers};
    use crate::solver::numerics::qep::{quadratic_eigenpairs, quadratic_eigenvalues, QuadraticPencil};

    /// A damped pencil like the model's: ascending ω² with a twin pair, a
    /// full symmetric modal damping of a few per cent, couplings strong
    /// enough for flutter, two contacts.
    struct Factors {
        omega2: Vec<f64>,
        damping: Mat<f64>,
        influence: Mat<f64>,
        rows_mass: Mat<f64>,
        rows_damping: Mat<f64>,
        rows_stiffness: Mat<f64>,
    }

    fn factors(k: usize) -> Factors {
        let m = 2;
        let mut next = numbers(11);
        let mut omega2: Vec<f64> = (0..k).map(|j| 1e4 * ((j + 1) as f64).powi(2)).collect();
        if k > 9 {
            omega2[9] = omega2[8] * (1.0 + 1e-12);
        }
        let g = Mat::from_fn(k, k, |_, _| next());
        let omega: Vec<f64> = omega2.iter().map(|w| w.sqrt()).collect();
        // C₀ = 0.04 Ω^½ (Gᵀ G / k) Ω^½: symmetric, positive semi-definite, a few per cent of critical.
        let gtg = g.transpose() * &g;
        let damping = Mat::from_fn(k, k, |i, j| 0.04 * omega[i].sqrt() * omega[j].sqrt() * gtg[(i, j)] / k as f64);
        Factors {
            damping,
            influence: Mat::from_fn(k, m, |_, _| next()),
            rows_mass: Mat::from_fn(m, k, |_, _| 0.2 * next()),
            rows_damping: Mat::from_fn(m, k, |_, j| 0.01 * omega[j] * next()),
            rows_stiffness: Mat::from_fn(m, k, |_, j| 0.3 * omega2[j] * next()),
            omega2,
        }
    }

    /// M, C, K formed densely from the factors at gains g and slope terms S.
    fn dense_pencil(f: &Factors, gain: &[f64], slope: &[f64]) -> QuadraticPencil {
        let (k, m) = (f.omega2.len(), gain.len());
        let u = |i: usize, a: usize| f.influence[(i, a)] * gain[a];
        let low = |rows: &Mat<f64>, i: usize, j: usize| (0..m).map(|a| u(i, a) * rows[(a, j)]).sum::<f64>();
        QuadraticPencil {
            mass: Mat::from_fn(k, k, |i, j| f64::from(i == j) - low(&f.rows_mass, i, j)),
            damping: Mat::from_fn(k, k, |i, j| {
                f.damping[(i, j)] - low(&f.rows_damping, i, j)
                    + (0..m).map(|a| f.influence[(i, a)] * slope[a] * f.influence[(j, a)]).sum::<f64>()
            }),
            stiffness: Mat::from_fn(k, k, |i, j| f64::from(i == j) * f.omega2[i] - low(&f.rows_stiffness, i, j)),
        }
    }

    fn pencil(f: &Factors) -> DampedPencil {
        DampedPencil::new(&f.omega2, &f.damping, &f.influence, &f.rows_mass, &f.rows_damping, &f.rows_stiffness)
            .unwrap()
    }

    /// Second solver on the same matrices: the roots of the change from the
    /// base equal faer's dense QR eigenvalues of the dense pencil one for one
    /// (1e-9 relative), with and without a slope, below and beyond flutter;
    /// and the returned pairs satisfy the dense pencil (backward error 1e-10).
    #[test]
    fn damped_secular_roots_equal_dense_qr_eigenvalues() {
        let f = factors(40);
        let p = pencil(&f);
        assert!(p.condition() < 1e4, "{}", p.condition());
        for (gain, slope) in [
            ([0.0, 0.0], [0.0, 0.0]),
            ([0.1, -0.05], [0.0, 0.0]),
            ([0.4, 0.3], [0.0, 0.0]),
            ([0.4, 0.3], [-3.0, 5.0]),
            ([0.9, 0.7], [-3.0, 0.0]),
        ] {
            assert_equals_dense(&f, &p, &gain, &slope);
        }
    }

    /// The roots one for one against the dense QR of the same pencil (a
    /// second solver) within 1e-9 of the largest, and the pairs with Im λ > 0
    /// by their backward error on it, within 1e-10, with no repair.
    fn assert_equals_dense(f: &Factors, p: &DampedPencil, gain: &[f64], slope: &[f64]) {
        let dense = quadratic_eigenvalues(&dense_pencil(f, gain, slope)).unwrap();
        let roots = p.eigenvalues(gain, slope).expect("converged and checked");
        let scale = dense.iter().fold(0.0f64, |a, l| a.max(l.norm()));
        for (r, d) in matched_one_for_one(&roots, &dense) {
            assert!(d <= 1e-9 * scale, "gain {gain:?}, slope {slope:?}: root {r} is {d:e} from the dense ones");
        }
        let flutter = roots.iter().filter(|l| l.re > 1e-9 * scale).count();
        println!("gain {gain:?}, slope {slope:?}: {} roots, {flutter} growing", roots.len());
        let spectrum = p.eigenpairs(gain, slope, |l| l.im > 0.0, |_| None).expect("pairs pass their check").0;
        let check = dense_pencil(f, gain, slope);
        let errors = crate::solver::numerics::qep::dense::residuals(&check, &spectrum.pairs);
        assert!(errors.iter().all(|&e| e <= 1e-10), "{:e}", errors.iter().fold(0.0f64, |a, &b| a.max(b)));
        let dense_pairs = quadratic_eigenpairs(&check, |l| l.im > 0.0).unwrap();
        assert_eq!(spectrum.pairs.len(), dense_pairs.pairs.len());
    }

    /// The iteration on one point per conjugate pair (and the real ones)
    /// finds the same roots as the dense QR of the same pencil (a second
    /// solver), one for one within 1e-9 of the largest, with and without a
    /// rigid mode (ω = 0, undamped and untouched by friction: its double root
    /// at 0 is found by two real points).
    #[test]
    fn conjugate_iteration_equals_dense_qr() {
        for rigid in [false, true] {
            let mut f = factors(20);
            if rigid {
                // Free and untouched by dampers and friction, as the
                // wheelset's spin nearly is.
                f.omega2[0] = 0.0;
                for i in 0..20 {
                    f.damping[(0, i)] = 0.0;
                    f.damping[(i, 0)] = 0.0;
                }
                for a in 0..2 {
                    f.influence[(0, a)] = 0.0;
                    f.rows_mass[(a, 0)] = 0.0;
                    f.rows_damping[(a, 0)] = 0.0;
                    f.rows_stiffness[(a, 0)] = 0.0;
                }
            }
            let p = pencil(&f);
            for gain in [[0.1, -0.05], [0.4, 0.3]] {
                let change = p.change(&gain, &[0.0, 0.0]).unwrap();
                let scales = Scales { floor: FLOOR * change.scale, stagnation_floor: STAGNATION_FLOOR * change.scale };
                let roots = change
                    .conjugate_roots(scales)
                    .unwrap_or_else(|| panic!("rigid {rigid}, gain {gain:?}: not converged"));
                assert!(change.matches_traces(&roots), "rigid {rigid}, gain {gain:?}");
                let dense = quadratic_eigenvalues(&dense_pencil(&f, &gain, &[0.0, 0.0])).unwrap();
                let scale = dense.iter().fold(0.0f64, |a, l| a.max(l.norm()));
                for (r, d) in matched_one_for_one(&roots, &dense) {
                    assert!(d <= 1e-9 * scale, "rigid {rigid}, gain {gain:?}: root {r} is {d:e} from the dense ones");
                }
            }
        }
    }

    /// A double eigenvalue of the base whose two vectors are mixed (any two
    /// of its plane are eigenvectors, as the QR's of the wheel's
    /// nodal-diameter pairs are): the bilinear form's defect is of order 1;
    /// `biorthogonalise` brings it to round-off and keeps both vectors
    /// eigenvectors (residual at round-off, by hand: Q₀(λ) x = 0).
    #[test]
    fn a_mixed_double_eigenvalue_is_made_biorthogonal() {
        // Modes 1 and 2: equal ω² and damping, coupled to nothing; the others coupled.
        let omega2 = [1e4, 4e4, 4e4, 9e4, 1.6e5];
        let damping = Mat::from_fn(5, 5, |i, j| match (i, j) {
            (1, 1) | (2, 2) => 3.0,
            (1, _) | (_, 1) | (2, _) | (_, 2) => 0.0,
            _ if i == j => 2.0 + i as f64,
            _ => 0.5,
        });
        let mut base = DiagonalBase::new(&omega2, &damping).unwrap();
        let cluster: Vec<usize> =
            (0..10).filter(|&j| (base.lambda[j] - c64::new(-1.5, (4e4f64 - 2.25).sqrt())).norm() < 1e-9).collect();
        assert_eq!(cluster.len(), 2, "{:?}", base.lambda);
        let (a, b) = (cluster[0], cluster[1]);
        let complex_damping = Mat::from_fn(5, 5, |i, j| c64::new(damping[(i, j)], 0.0));
        let (xa, xb) = (base.x.col(a).to_owned(), base.x.col(b).to_owned());
        for i in 0..5 {
            base.x[(i, a)] = xa[i] + 0.7 * xb[i];
            base.x[(i, b)] = 0.3 * xa[i] + xb[i];
        }
        base.damped_x = &complex_damping * &base.x;
        let defect = |base: &DiagonalBase| {
            let form = |p: usize, q: usize| {
                (0..5)
                    .map(|i| {
                        base.x[(i, p)] * (base.damped_x[(i, q)] + (base.lambda[p] + base.lambda[q]) * base.x[(i, q)])
                    })
                    .sum::<c64>()
            };
            form(a, b).norm() / (form(a, a).norm() * form(b, b).norm()).sqrt()
        };
        let residual = |base: &DiagonalBase, j: usize| {
            let l = base.lambda[j];
            (0..5)
                .map(|i| ((l * l + omega2[i]) * base.x[(i, j)] + l * base.damped_x[(i, j)]).norm())
                .fold(0.0, f64::max)
                / (l.norm_sqr() + 1.6e5)
        };
        assert!(defect(&base) > 0.1, "mixed: {:e}", defect(&base));
        biorthogonalise(&cluster, &base.lambda, &mut base.x, &mut base.damped_x).unwrap();
        assert!(defect(&base) < 1e-12, "after: {:e}", defect(&base));
        for j in [a, b] {
            assert!(residual(&base, j) < 1e-13, "residual {:e}", residual(&base, j));
            assert!((base.x.col(j).norm_l2() - 1.0).abs() < 1e-14);
        }
        // The double and its conjugate, nothing else.
        let groups = clusters(&base.lambda, CLUSTER * 400.0);
        assert_eq!(groups.len(), 2, "{groups:?}");
        assert!(groups.iter().all(|g| g.len() == 2) && groups.contains(&cluster), "{groups:?}");
    }

    /// A base at a coalescence: a mode damped at exactly its critical
    /// damping, c = 2ω, has a double eigenvalue −ω with one eigenvector, and
    /// n_j = 0: the condition guard refuses the base, so the caller solves
    /// densely, and nothing wrong is returned.
    #[test]
    fn a_base_at_a_coalescence_is_refused() {
        let mut f = factors(12);
        let w = f.omega2[3].sqrt();
        for i in 0..12 {
            f.damping[(3, i)] = 0.0;
            f.damping[(i, 3)] = 0.0;
        }
        f.damping[(3, 3)] = 2.0 * w;
        let p = pencil(&f);
        assert!(p.condition() > BASE_CONDITION, "condition {:e}", p.condition());
        assert!(p.eigenvalues(&[0.3, 0.2], &[0.0, 0.0]).is_none());
        assert!(p.eigenpairs(&[0.3, 0.2], &[0.0, 0.0], |_| true, |_| None).is_none());
    }

    /// Through a coalescence of the perturbed pencil as the gain grows (two
    /// modes merging into a flutter pair): at every gain the secular roots
    /// either equal the dense ones (1e-8) or are refused (`None`, the
    /// fallback), never wrong.
    #[test]
    fn through_a_flutter_coalescence_the_roots_are_right_or_refused() {
        let f = factors(8);
        let p = pencil(&f);
        let mut refused = 0;
        for step in 0..=60 {
            let g = 0.03 * step as f64;
            let gain = [g, 0.5 * g];
            let dense = quadratic_eigenvalues(&dense_pencil(&f, &gain, &[0.0, 0.0])).unwrap();
            match p.eigenvalues(&gain, &[0.0, 0.0]) {
                None => refused += 1,
                Some(roots) => {
                    let scale = dense.iter().fold(0.0f64, |a, l| a.max(l.norm()));
                    for r in &roots {
                        let d = dense.iter().map(|l| (l - r).norm()).fold(f64::INFINITY, f64::min);
                        assert!(d <= 1e-8 * scale, "gain {g}: root {r} is {d:e} off");
                    }
                }
            }
        }
        println!("refused at {refused} of 61 gains");
    }
}
