//! The complex eigenvalues of the friction pencil without dampers, from its
//! secular equation: O(k²) work instead of the dense QR's O(k³).
//!
//! With no damper the projected pencil (`complex` module doc) is
//!   P(λ) = λ² M_p + λ C_p + K_p,  M_p = I − U R_M,  K_p = Ω² − U R_K,
//!   C_p = F S Fᵀ,  U = F μ G⁻¹ (k × m, m contacts),
//! S the friction–velocity slope terms (zero without a slope): diagonal plus
//! rank r = m, or 2m with a slope. Written P(λ) = Q(λ) − V W(λ) with
//! Q = λ² + Ω², V = [U, F] and W(λ) = [λ² R_M + R_K; −λ S Fᵀ], the matrix
//! determinant lemma gives
//!   det P(λ) = Π_j (λ² + ω_j²) · det E(λ),
//!   E(λ) = I − W Q⁻¹ V = E₀ − Σ_j (G_j + λ B_j) / (λ² + ω_j²),
//! E₀ = I − [R_M; 0] V, G_j = [R_K e_j − ω_j² R_M e_j; 0] V_jᵀ and
//! B_j = [0; −S F_jᵀ] V_jᵀ (r × r each, V_j row j of V): a rational function
//! with exactly 2k roots (M_p is not singular). The Ehrlich–Aberth iteration
//! finds them all at once, each sweep O(k²), as MPSolve does for secular
//! equations (Bini and Robol, J. Comput. Appl. Math. 272, 2014). The
//! eigenvector of a root λ is η = Q(λ)⁻¹ V c with E(λ) c = 0, O(k r).
//!
//! The result is checked as the dense solve's is: the roots' sum and sum of
//! squares against the traces of the companion matrix and of its square,
//! and every returned pair by its backward error. A failed check or an
//! iteration that does not converge returns `None`, and the caller solves
//! densely.

use faer::linalg::solvers::Solve;
use faer::{c64, Col, Mat};
use rayon::prelude::*;

use super::aberth::{self, Scales, FLOOR, START_GAP, START_OFFSET};
use super::pole_sums::{reciprocals, PointSums, PoleSums};
use super::{check_traces, Spectrum, RESIDUAL_TOLERANCE};

/// A vector with a backward error above this is refined by inverse iteration
/// (a backward-stable dense solve gives ~1e-13).
const ACCURATE: f64 = 1e-12;
/// E₀ with a pivot this small (relative) means a singular M_p; the dense
/// path reports it.
const SINGULAR_MASS: f64 = 1e-12;

/// The projected pencil without dampers, in factored form.
pub struct LowRankPencil {
    omega2: Vec<f64>,
    /// U = F μ G⁻¹, k × m.
    u: Mat<f64>,
    /// R_M and R_K, m × k.
    rows_mass: Mat<f64>,
    rows_stiffness: Mat<f64>,
    /// F (k × m) and S (m) of the slope term C_p = F S Fᵀ, if any.
    slope: Option<(Mat<f64>, Vec<f64>)>,
}

/// E(λ) in a form cheap to evaluate.
struct Secular<'p> {
    pencil: &'p LowRankPencil,
    m: usize,
    /// r = m, or 2m with a slope term.
    r: usize,
    /// V = [U, F], k × r.
    v: Mat<f64>,
    e0: Mat<f64>,
    /// The sums over the modes that E and E' are made of: per mode j the
    /// m × r top block of G_j, then (with a slope) the m × r bottom block of
    /// B_j, row-major, then 1 (for Σ_j t_j), against t_j = 1/(s + ω_j²).
    sums: PoleSums,
    /// The poles −ω_j² of t_j, and their imaginary parts (zero).
    poles: Vec<f64>,
    poles_im: Vec<f64>,
    scale: f64,
}

/// The sums over the modes at one s: Σ_j X_j t_j and Σ_j X_j t_j² for the G
/// and B blocks (row-major m × r), and Σ_j t_j.
struct Sums {
    g1: Vec<c64>,
    g2: Vec<c64>,
    b1: Vec<c64>,
    b2: Vec<c64>,
    log_q: c64,
}

impl LowRankPencil {
    pub fn new(
        omega2: Vec<f64>,
        u: Mat<f64>,
        rows_mass: Mat<f64>,
        rows_stiffness: Mat<f64>,
        slope: Option<(Mat<f64>, Vec<f64>)>,
    ) -> Self {
        LowRankPencil { omega2, u, rows_mass, rows_stiffness, slope }
    }

    /// Size k of the pencil.
    pub fn size(&self) -> usize {
        self.omega2.len()
    }

    /// The 2k eigenvalues λ, or None if the iteration or its check failed.
    pub fn eigenvalues(&self) -> Option<Vec<c64>> {
        self.secular()?.roots()
    }

    /// All 2k eigenvalues, and those that `wanted` selects with their right
    /// eigenvectors (unit 2-norm), or None if a root or a vector failed its
    /// check.
    pub fn eigenpairs(&self, wanted: impl Fn(c64) -> bool + Sync) -> Option<Spectrum> {
        let secular = self.secular()?;
        let values = secular.roots()?;
        let chosen: Vec<c64> = values.iter().copied().filter(|&l| wanted(l)).collect();
        let norms = self.frobenius_norms();
        let error = |l: c64, eta: &Col<c64>| self.backward_error(l, eta, norms);
        let secular_vectors: Vec<Option<(Col<c64>, f64)>> = chosen
            .par_iter()
            .map(|&l| {
                secular.eigenvector(l).map(|eta| {
                    let e = error(l, &eta);
                    (eta, e)
                })
            })
            .collect();
        // A mode that friction does not touch (its row of U zero to
        // round-off: a rail mode with a node at the contact) keeps its root on
        // its pole ±iω_j, where the secular vector is 0/0 or noise; its
        // eigenvector is e_j. Twin untouched modes share a root value, so each
        // root claims a pole (and sign) of its own.
        let mut claimed = vec![[false; 2]; self.size()];
        let mut pairs = Vec::with_capacity(chosen.len());
        for (l, from_secular) in chosen.into_iter().zip(secular_vectors) {
            let side = usize::from(l.im < 0.0);
            let pole = self.nearest_free_pole(l, side, &claimed);
            let from_pole = pole.map(|j| {
                let eta = unit_vector(self.size(), j);
                let e = error(l, &eta);
                (j, eta, e)
            });
            let (eta, e) = match (from_secular, from_pole) {
                (Some((_, e)), Some((j, eta, e_pole))) if e_pole < e => {
                    claimed[j][side] = true;
                    (eta, e_pole)
                }
                (Some((eta, e)), _) => (eta, e),
                (None, Some((j, eta, e))) => {
                    claimed[j][side] = true;
                    (eta, e)
                }
                (None, None) => return None,
            };
            // A mode friction barely touches has its root near a pole, where
            // neither the secular vector (noise from the near-pole term) nor
            // e_j (it misses the small coupling) may be accurate enough; inverse
            // iteration on the factored P(λ) is.
            let (eta, e) = if e <= ACCURATE {
                (eta, e)
            } else {
                let refined = secular.inverse_iteration(l, &eta)?;
                let e_refined = error(l, &refined);
                if e_refined < e {
                    (refined, e_refined)
                } else {
                    (eta, e)
                }
            };
            if !(e <= RESIDUAL_TOLERANCE) {
                return None;
            }
            pairs.push((l, eta));
        }
        Some(Spectrum { values, pairs })
    }

    /// The mode j, unclaimed on this side, with ω_j² nearest −λ².
    fn nearest_free_pole(&self, l: c64, side: usize, claimed: &[[bool; 2]]) -> Option<usize> {
        let s = -l * l;
        let distance = |j: usize| (self.omega2[j] - s).norm();
        (0..self.size()).filter(|&j| !claimed[j][side]).min_by(|&a, &b| distance(a).total_cmp(&distance(b)))
    }

    fn secular(&self) -> Option<Secular<'_>> {
        let (k, m) = (self.size(), self.u.ncols());
        let v = match &self.slope {
            Some((f, _)) => faer::concat![[self.u, f]],
            None => self.u.clone(),
        };
        let r = v.ncols();
        let e0 = Mat::from_fn(r, r, |a, b| {
            let identity = if a == b { 1.0 } else { 0.0 };
            let low_rank = if a < m { (0..k).map(|j| self.rows_mass[(a, j)] * v[(j, b)]).sum::<f64>() } else { 0.0 };
            identity - low_rank
        });
        let lu = e0.partial_piv_lu();
        let pivots: Vec<f64> = (0..r).map(|i| lu.U()[(i, i)].abs()).collect();
        let largest = pivots.iter().fold(0.0f64, |a, &b| a.max(b));
        if pivots.iter().any(|&p| !(p > SINGULAR_MASS * largest)) {
            return None;
        }
        let per_mode = if self.slope.is_some() { 2 * m * r } else { m * r };
        let coefficients = Mat::from_fn(per_mode + 1, k, |p, j| {
            if p == per_mode {
                return 1.0;
            }
            let (a, b) = (p / r, p % r);
            let row = match &self.slope {
                Some((f, slope)) if a >= m => -slope[a - m] * f[(j, a - m)],
                _ => self.rows_stiffness[(a, j)] - self.omega2[j] * self.rows_mass[(a, j)],
            };
            row * v[(j, b)]
        });
        let scale = self.omega2.iter().fold(0.0f64, |a, w| a.max(w.abs())).sqrt();
        Some(Secular {
            pencil: self,
            m,
            r,
            v,
            e0,
            sums: PoleSums::new(coefficients),
            poles: self.omega2.iter().map(|w| -w).collect(),
            poles_im: vec![0.0; k],
            scale,
        })
    }

    /// ‖M_p‖_F, ‖C_p‖_F and ‖K_p‖_F from the factors, O(k m²):
    /// ‖D − U R‖²_F = Σ d_j² − 2 Σ_j d_j (U R)_jj + tr((UᵀU)(R Rᵀ)) and
    /// ‖F S Fᵀ‖²_F = tr((S FᵀF)²).
    fn frobenius_norms(&self) -> [f64; 3] {
        let (k, m) = (self.size(), self.u.ncols());
        let utu = self.u.transpose() * &self.u;
        let norm = |diagonal: &dyn Fn(usize) -> f64, rows: &Mat<f64>| {
            let rrt = rows * rows.transpose();
            let cross: f64 =
                (0..k).map(|j| diagonal(j) * (0..m).map(|a| self.u[(j, a)] * rows[(a, j)]).sum::<f64>()).sum();
            let low_rank: f64 =
                (0..m).flat_map(|a| (0..m).map(move |b| (a, b))).map(|(a, b)| utu[(a, b)] * rrt[(b, a)]).sum();
            let squares: f64 = (0..k).map(|j| diagonal(j).powi(2)).sum();
            (squares - 2.0 * cross + low_rank).max(0.0).sqrt()
        };
        let damping = self.slope.as_ref().map_or(0.0, |(f, slope)| {
            let sftf = Mat::from_fn(m, m, |a, b| slope[a] * (0..k).map(|j| f[(j, a)] * f[(j, b)]).sum::<f64>());
            (&sftf * &sftf).diagonal().column_vector().iter().sum::<f64>().max(0.0).sqrt()
        });
        [norm(&|_| 1.0, &self.rows_mass), damping, norm(&|j| self.omega2[j], &self.rows_stiffness)]
    }

    /// ‖P(λ) η‖ / ((|λ|² ‖M_p‖ + |λ| ‖C_p‖ + ‖K_p‖) ‖η‖), the dense path's
    /// backward error, from the factors: P(λ)η = Q η − U (λ² R_M + R_K) η + λ F S Fᵀ η.
    fn backward_error(&self, l: c64, eta: &Col<c64>, [norm_m, norm_c, norm_k]: [f64; 3]) -> f64 {
        let (k, m) = (self.size(), self.u.ncols());
        let l2 = l * l;
        let coupled: Vec<c64> = (0..m)
            .map(|a| (0..k).map(|j| eta[j] * (l2 * self.rows_mass[(a, j)] + self.rows_stiffness[(a, j)])).sum())
            .collect();
        let slipping: Vec<c64> = match &self.slope {
            Some((f, slope)) => {
                (0..m).map(|a| l * slope[a] * (0..k).map(|j| eta[j] * f[(j, a)]).sum::<c64>()).collect()
            }
            None => Vec::new(),
        };
        let residual = (0..k)
            .map(|j| {
                let mut row = (l2 + self.omega2[j]) * eta[j] - (0..m).map(|a| coupled[a] * self.u[(j, a)]).sum::<c64>();
                if let Some((f, _)) = &self.slope {
                    row += (0..m).map(|a| slipping[a] * f[(j, a)]).sum::<c64>();
                }
                row.norm_sqr()
            })
            .sum::<f64>()
            .sqrt();
        residual / ((l.norm_sqr() * norm_m + l.norm() * norm_c + norm_k) * eta.norm_l2())
    }
}

impl Secular<'_> {
    /// The sums at each s = λ² of `points` (t_j = 1/(s + ω_j²)): the O(k)
    /// part of every evaluation.
    fn sums(&self, points: &[c64]) -> Vec<Sums> {
        let block = self.m * self.r;
        self.sums
            .at(points, |s, rows| reciprocals(s, &self.poles, &self.poles_im, rows))
            .into_iter()
            .map(|PointSums { mut first, mut second }| {
                let log_q = first.pop().expect("the sums end with Σ t_j");
                second.pop();
                let (b1, b2) = (first.split_off(block), second.split_off(block));
                Sums { g1: first, g2: second, b1, b2, log_q }
            })
            .collect()
    }

    /// E(λ), E'(λ) and Σ_j 2λ/(λ² + ω_j²).
    fn at(&self, l: c64) -> (Mat<c64>, Mat<c64>, c64) {
        let sums = self.sums(&[l * l]).pop().expect("one sum per point");
        self.assembled(l, sums)
    }

    /// E(λ), E'(λ) and Σ_j 2λ/(λ² + ω_j²) from the sums at s = λ².
    fn assembled(&self, l: c64, Sums { g1, g2, b1, b2, log_q }: Sums) -> (Mat<c64>, Mat<c64>, c64) {
        let (m, r) = (self.m, self.r);
        let l2 = l * l;
        // E = E₀ − Σ (G_j + λB_j) t_j;  E' = −Σ B_j t_j + 2λ Σ (G_j + λB_j) t_j².
        let e = Mat::from_fn(r, r, |a, b| {
            let base = c64::new(self.e0[(a, b)], 0.0);
            if a < m {
                base - g1[a * r + b]
            } else {
                base - l * b1[(a - m) * r + b]
            }
        });
        let de = Mat::from_fn(r, r, |a, b| {
            if a < m {
                2.0 * l * g2[a * r + b]
            } else {
                let p = (a - m) * r + b;
                -b1[p] + 2.0 * l2 * b2[p]
            }
        });
        (e, de, 2.0 * l * log_q)
    }

    /// The Aberth corrections of the active roots (see [`aberth::corrections`]),
    /// with p'/p = Σ_j 2λ/(λ² + ω_j²) + tr(E⁻¹E') (Jacobi's formula).
    fn corrections(&self, z: &[c64], active: &[usize]) -> Vec<c64> {
        let points: Vec<c64> = active.iter().map(|&i| z[i] * z[i]).collect();
        let logs = self
            .sums(&points)
            .into_par_iter()
            .zip(active)
            .map(|(sums, &i)| {
                let (e, de, log_q) = self.assembled(z[i], sums);
                let x = e.partial_piv_lu().solve(&de);
                (0..self.r).map(|a| x[(a, a)]).sum::<c64>() + log_q
            })
            .collect();
        aberth::corrections(logs, z, active)
    }

    /// The same for roots s = λ² of the secular function without a slope
    /// term, where E depends on λ² only: p'/p = Σ_j 1/(s + ω_j²) + tr(E⁻¹ dE/ds),
    /// E = E₀ − Σ G_j t_j, dE/ds = Σ G_j t_j².
    fn corrections_squared(&self, z: &[c64], active: &[usize]) -> Vec<c64> {
        let r = self.r;
        let points: Vec<c64> = active.iter().map(|&i| z[i]).collect();
        let logs = self
            .sums(&points)
            .into_par_iter()
            .map(|Sums { g1, g2, log_q, .. }| {
                let e = Mat::from_fn(r, r, |a, b| c64::new(self.e0[(a, b)], 0.0) - g1[a * r + b]);
                let de = Mat::from_fn(r, r, |a, b| g2[a * r + b]);
                let x = e.partial_piv_lu().solve(&de);
                (0..r).map(|a| x[(a, a)]).sum::<c64>() + log_q
            })
            .collect();
        aberth::corrections(logs, z, active)
    }

    /// All 2k roots λ, or None if the iteration did not converge or the
    /// roots miss the traces.
    fn roots(&self) -> Option<Vec<c64>> {
        let floor = FLOOR * self.scale;
        let start = self.start_points();
        let z = if self.pencil.slope.is_none() {
            // Even in λ without a slope term: the 2k roots are ±√s of k roots
            // s = λ², found in s at half the evaluations (the start points
            // come in ± pairs).
            let squares: Vec<c64> = start.iter().step_by(2).map(|l| l * l).collect();
            let floor = FLOOR * self.scale * self.scale;
            let s = aberth::roots(squares, Scales { floor, stagnation_floor: floor }, |z, active| {
                self.corrections_squared(z, active)
            })?;
            s.iter()
                .flat_map(|s| {
                    let l = s.sqrt();
                    [l, -l]
                })
                .collect()
        } else {
            aberth::roots(start, Scales { floor, stagnation_floor: floor }, |z, active| self.corrections(z, active))?
        };
        self.matches_traces(&z).then_some(z)
    }

    /// Two start points per mode from first-order estimates: s_j = ω_j² +
    /// (M_p⁻¹K_p − Ω²)_jj and c_j = (M_p⁻¹C_p)_jj give λ = −c_j/2 ± i√(s_j − c_j²/4),
    /// s_j moved off its estimate (`START_OFFSET`, `START_GAP`).
    fn start_points(&self) -> Vec<c64> {
        let p = self.pencil;
        let k = p.size();
        let y = self.y_transposed();
        let s: Vec<f64> =
            (0..k).map(|j| p.omega2[j] + (0..self.m).map(|a| p.u[(j, a)] * y[(a, j)]).sum::<f64>()).collect();
        let x = self.damping_factor();
        let c: Vec<f64> = match (&x, &p.slope) {
            (Some(x), Some((f, _))) => (0..k).map(|j| (0..self.m).map(|a| x[(j, a)] * f[(j, a)]).sum()).collect(),
            _ => vec![0.0; k],
        };
        // The nearest other s_j, as points on an axis.
        let gaps = aberth::nearest_distances(&s.iter().map(|&s| c64::new(0.0, s)).collect::<Vec<_>>());
        let floor = (FLOOR * self.scale).powi(2);
        (0..k)
            .flat_map(|j| {
                let mut offset = START_OFFSET * (s[j].abs() + floor);
                if gaps[j] > 0.0 {
                    offset = offset.min(START_GAP * gaps[j]);
                }
                let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
                let root = c64::new(s[j] - c[j] * c[j] / 4.0, sign * offset).sqrt();
                let i_root = c64::new(-root.im, root.re);
                [c64::new(-c[j] / 2.0, 0.0) + i_root, c64::new(-c[j] / 2.0, 0.0) - i_root]
            })
            .collect()
    }

    /// Yᵀ = E₀ₘ⁻¹ (R_M Ω² − R_K), m × k, E₀ₘ = I − R_M U: M_p⁻¹K_p = Ω² + U Yᵀ
    /// by Woodbury.
    fn y_transposed(&self) -> Mat<f64> {
        let p = self.pencil;
        let rhs = Mat::from_fn(self.m, p.size(), |a, j| p.rows_mass[(a, j)] * p.omega2[j] - p.rows_stiffness[(a, j)]);
        self.mass_block().partial_piv_lu().solve(&rhs)
    }

    /// X = (F + U E₀ₘ⁻¹ R_M F) S, k × m: M_p⁻¹C_p = X Fᵀ by Woodbury.
    fn damping_factor(&self) -> Option<Mat<f64>> {
        let p = self.pencil;
        let (f, slope) = p.slope.as_ref()?;
        let rf = &p.rows_mass * f;
        let correction = &p.u * self.mass_block().partial_piv_lu().solve(&rf);
        Some(Mat::from_fn(p.size(), self.m, |j, a| (f[(j, a)] + correction[(j, a)]) * slope[a]))
    }

    /// E₀ₘ = I − R_M U, the upper left block of E₀.
    fn mass_block(&self) -> Mat<f64> {
        Mat::from_fn(self.m, self.m, |a, b| self.e0[(a, b)])
    }

    /// Σλ against tr A = −tr(M_p⁻¹C_p) and Σλ² against tr A² =
    /// tr((M_p⁻¹C_p)²) − 2 tr(M_p⁻¹K_p), A the companion matrix.
    fn matches_traces(&self, roots: &[c64]) -> bool {
        let p = self.pencil;
        let y = self.y_transposed();
        let stiffness_trace = p.omega2.iter().sum::<f64>()
            + (0..p.size()).map(|j| (0..self.m).map(|a| p.u[(j, a)] * y[(a, j)]).sum::<f64>()).sum::<f64>();
        let (damping_trace, damping_trace2) = match (self.damping_factor(), &p.slope) {
            (Some(x), Some((f, _))) => {
                let ftx = f.transpose() * &x;
                (
                    ftx.diagonal().column_vector().iter().sum::<f64>(),
                    (&ftx * &ftx).diagonal().column_vector().iter().sum::<f64>(),
                )
            }
            _ => (0.0, 0.0),
        };
        check_traces(-damping_trace, damping_trace2 - 2.0 * stiffness_trace, 0.0, roots).is_ok()
    }

    /// η = Q(λ)⁻¹ V c with E(λ) c = 0 (c the right singular vector of E's
    /// smallest singular value), unit 2-norm; None where it is not finite
    /// (λ on a pole).
    fn eigenvector(&self, l: c64) -> Option<Col<c64>> {
        let p = self.pencil;
        let (e, _, _) = self.at(l);
        let svd = e.svd().ok()?;
        let c = svd.V().col(self.r - 1);
        let l2 = l * l;
        let eta =
            Col::from_fn(p.size(), |j| (0..self.r).map(|a| c[a] * self.v[(j, a)]).sum::<c64>() / (l2 + p.omega2[j]));
        let norm = eta.norm_l2();
        (norm.is_finite() && norm > 0.0).then(|| Col::from_fn(eta.nrows(), |j| eta[j] / norm))
    }
}

impl Secular<'_> {
    /// Two steps of inverse iteration x ← P(σ)⁻¹ x from `start`, σ = λ moved
    /// by 1e-13 |λ| off a possible pole, with P(σ)⁻¹ = Q⁻¹ + Q⁻¹ V E(σ)⁻¹ W(σ) Q⁻¹
    /// (Woodbury, O(k r)); unit 2-norm.
    fn inverse_iteration(&self, l: c64, start: &Col<c64>) -> Option<Col<c64>> {
        let p = self.pencil;
        let (k, m) = (p.size(), self.m);
        let sigma = l + c64::new(0.0, 1e-13 * l.norm().max(FLOOR * self.scale));
        let s2 = sigma * sigma;
        let q_inv: Vec<c64> = p.omega2.iter().map(|w| c64::new(1.0, 0.0) / (s2 + w)).collect();
        let lu = self.at(sigma).0.partial_piv_lu();
        let mut x = start.clone();
        for _ in 0..2 {
            let y = Col::from_fn(k, |j| x[j] * q_inv[j]);
            // W(σ) y = [σ² R_M y + R_K y; −σ S Fᵀ y].
            let wy = Mat::from_fn(self.r, 1, |a, _| {
                if a < m {
                    (0..k).map(|j| y[j] * (s2 * p.rows_mass[(a, j)] + p.rows_stiffness[(a, j)])).sum::<c64>()
                } else {
                    let (f, slope) = p.slope.as_ref().expect("r > m only with a slope term");
                    -sigma * slope[a - m] * (0..k).map(|j| y[j] * f[(j, a - m)]).sum::<c64>()
                }
            });
            let c = lu.solve(&wy);
            x = Col::from_fn(k, |j| y[j] + q_inv[j] * (0..self.r).map(|a| self.v[(j, a)] * c[(a, 0)]).sum::<c64>());
            let norm = x.norm_l2();
            if !(norm.is_finite() && norm > 0.0) {
                return None;
            }
            x = Col::from_fn(k, |j| x[j] / norm);
        }
        Some(x)
    }
}

fn unit_vector(k: usize, j: usize) -> Col<c64> {
    Col::from_fn(k, |i| c64::new(if i == j { 1.0 } else { 0.0 }, 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::numerics::qep::test_numbers::{matched_one_for_one, numbers};

    const UNTOUCHED: usize = 40;

    /// A pencil like the model's: ascending ω², a pair of twin modes 1e-13
    /// apart, a mode friction does not touch (its row of U and of F, its
    /// columns of R zero), couplings strong enough to make flutter pairs;
    /// with or without a slope term.
    fn pencil(with_slope: bool) -> LowRankPencil {
        let (k, m) = (60, 2);
        let mut next = numbers(7);
        let mut omega2: Vec<f64> = (0..k).map(|j| 1e4 * ((j + 1) as f64).powi(2)).collect();
        omega2[21] = omega2[20] * (1.0 + 1e-13);
        let mut u = Mat::from_fn(k, m, |_, _| 0.3 * next());
        let mut rows_mass = Mat::from_fn(m, k, |_, _| 0.2 * next());
        let mut rows_stiffness = Mat::from_fn(m, k, |_, j| 0.3 * omega2[j] * next());
        let mut f = Mat::from_fn(k, m, |_, _| next());
        for a in 0..m {
            u[(UNTOUCHED, a)] = 0.0;
            f[(UNTOUCHED, a)] = 0.0;
            rows_mass[(a, UNTOUCHED)] = 0.0;
            rows_stiffness[(a, UNTOUCHED)] = 0.0;
        }
        let slope = with_slope.then(|| (f, vec![-3.0, 5.0]));
        LowRankPencil::new(omega2, u, rows_mass, rows_stiffness, slope)
    }

    /// The example with a second close pair, 4e-9 apart in ω² and touched by
    /// friction a thousand times more weakly than the other modes.
    fn pencil_with_weak_twins(with_slope: bool) -> LowRankPencil {
        let mut p = pencil(with_slope);
        p.omega2[31] = p.omega2[30] * (1.0 + 4e-9);
        for j in [30, 31] {
            for a in 0..p.u.ncols() {
                p.u[(j, a)] *= 1e-3;
                p.rows_mass[(a, j)] *= 1e-3;
                p.rows_stiffness[(a, j)] *= 1e-3;
                if let Some((f, _)) = &mut p.slope {
                    f[(j, a)] *= 1e-3;
                }
            }
        }
        p
    }

    /// M_p, C_p, K_p formed densely.
    fn dense(p: &LowRankPencil) -> [Mat<f64>; 3] {
        let (k, m) = (p.size(), p.u.ncols());
        let low_rank = |rows: &Mat<f64>, i: usize, j: usize| (0..m).map(|a| p.u[(i, a)] * rows[(a, j)]).sum::<f64>();
        let mass = Mat::from_fn(k, k, |i, j| f64::from(i == j) - low_rank(&p.rows_mass, i, j));
        let stiffness =
            Mat::from_fn(k, k, |i, j| if i == j { p.omega2[i] } else { 0.0 } - low_rank(&p.rows_stiffness, i, j));
        let damping = Mat::from_fn(k, k, |i, j| {
            p.slope.as_ref().map_or(0.0, |(f, slope)| (0..m).map(|a| f[(i, a)] * slope[a] * f[(j, a)]).sum())
        });
        [mass, damping, stiffness]
    }

    /// A second solver on the same matrices: the roots λ are the eigenvalues
    /// of the companion matrix [[0, γI], [−M_p⁻¹K_p/γ, −M_p⁻¹C_p]] formed
    /// densely and solved by faer's QR, one for one, to 1e-10 relative,
    /// flutter pairs included; without and with a slope term (γ ≈ ω as in
    /// `complex`, without which the QR's error ε ω²_max swamps the low roots),
    /// and with a close, weakly touched pair. (The pair here converges with or
    /// without `SETTLED`; the case that needed it, on the curved model, is
    /// `tests/it/mechanism.rs::secular_equation_equals_dense_qr_on_the_curved_model`.)
    #[test]
    fn secular_roots_equal_dense_qr_eigenvalues() {
        for (with_slope, weak_twins) in [(false, false), (true, false), (false, true), (true, true)] {
            let p = if weak_twins { pencil_with_weak_twins(with_slope) } else { pencil(with_slope) };
            let roots = p.eigenvalues().expect("converged");
            let [mass, damping, stiffness] = dense(&p);
            let k = p.size();
            let lu = mass.partial_piv_lu();
            let (mk, mc) = (lu.solve(&stiffness), lu.solve(&damping));
            let gamma = (mk.norm_l2() / (k as f64).sqrt()).sqrt();
            let companion = Mat::from_fn(2 * k, 2 * k, |i, j| match (i < k, j < k) {
                (true, true) => 0.0,
                (true, false) => gamma * f64::from(j - k == i),
                (false, true) => -mk[(i - k, j)] / gamma,
                (false, false) => -mc[(i - k, j - k)],
            });
            let reference = companion.eigenvalues().unwrap();
            let flutter = roots.iter().filter(|l| l.re > 1e-3 * l.norm()).count();
            assert!(flutter >= 1, "the example should have a flutter mode: {roots:?}");
            for (l, distance) in matched_one_for_one(&roots, &reference) {
                assert!(
                    distance <= 1e-10 * l.norm(),
                    "slope {with_slope}, weak twins {weak_twins}, root {l}: nearest dense eigenvalue {distance:e} away"
                );
            }
        }
    }

    /// Every pair satisfies the dense pencil (λ² M_p + λ C_p + K_p) η = 0 to
    /// round-off, the untouched mode's vector is its unit vector, and the
    /// pairs come in the number asked for.
    #[test]
    fn secular_eigenpairs_satisfy_the_dense_pencil() {
        for with_slope in [false, true] {
            let p = pencil(with_slope);
            let [mass, damping, stiffness] = dense(&p);
            let pairs = p.eigenpairs(|l| l.im > 0.0).expect("every pair passes").pairs;
            assert_eq!(pairs.len(), p.size());
            let norms = [&mass, &damping, &stiffness].map(|a| a.norm_l2());
            for (l, eta) in &pairs {
                let residual = (0..p.size())
                    .map(|i| {
                        (0..p.size())
                            .map(|j| eta[j] * (l * l * mass[(i, j)] + l * damping[(i, j)] + stiffness[(i, j)]))
                            .sum::<c64>()
                            .norm_sqr()
                    })
                    .sum::<f64>()
                    .sqrt();
                let scale = l.norm_sqr() * norms[0] + l.norm() * norms[1] + norms[2];
                assert!(residual <= 1e-12 * scale, "slope {with_slope}, λ = {l}: residual {:e}", residual / scale);
            }
            let untouched = pairs
                .iter()
                .find(|(l, _)| (-l * l - p.omega2[UNTOUCHED]).norm() < 1e-9 * p.omega2[UNTOUCHED])
                .expect("the untouched mode keeps its frequency");
            assert!((untouched.1[UNTOUCHED].norm() - 1.0).abs() < 1e-12, "{:?}", untouched.1);
        }
    }
}
