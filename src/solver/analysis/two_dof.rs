//! The minimal friction-tied model, in closed form: the teaching preset's
//! picture of mode coupling (two frequencies merging as μ passes μ_c) and
//! the hand-worked reference of the complex solver's tests (`complex.rs`).
//!
//! Wheel point mass m_w with DOFs (u_x, u_z) on a coupled spring
//! [[k11, k12], [k12, k22]]; rail point mass m_r with DOF v_z on spring k_r;
//! tie u_z = v_z = w; friction along x on the wheel, ΔF = μ ΔN. Eliminating
//! ΔN with the wheel's z row gives, in q = (u_x, w),
//!   M = [[m_w, −μ m_w], [0, m_w + m_r]],
//!   K = [[k11 − μ k12, k12 − μ k22], [k12, k22 + k_r]],
//! so s = −λ² solves A s² + B s + C = 0 with A = m_w (m_w + m_r),
//! B = −[(k11 − μ k12)(m_w + m_r) + m_w (k22 + k_r) + μ m_w k12],
//! C = (k11 − μ k12)(k22 + k_r) − k12 (k12 − μ k22).
//! Flutter (complex s) sets in where B² = 4 A C, a quadratic in μ.
//!
//! ABAQUS's operator (`friction::FrictionOperator::Abaqus`) on the complete
//! modal basis keeps M_t = diag(m_w, m_w + m_r) and reads ΔN of each mode at
//! its own frequency: with Φ Ω² Φᵀ M_t = M_t⁻¹ K_t, the friction row becomes
//! R_K − R_M M_t⁻¹ K_t = [k12 (1 − ρ), k22 − ρ (k22 + k_r)], ρ = m_w / (m_w + m_r),
//! so K = [[k11 − μ k12 (1 − ρ), k12 − μ (k22 − ρ (k22 + k_r))], [k12, k22 + k_r]]
//! and det(K − s M_t) = 0 is again a quadratic in s. It equals Yuan's: in
//! general the two characteristic polynomials differ by
//! μ (r_Mᵀ M_t⁻¹ d) det(K_t − s M_t) (matrix determinant lemma, with r_M the
//! slave row's mass and d the slip direction), and here r_M = (0, m_w) is
//! M-orthogonal to d = (1, 0). On the full model it is not.

use faer::c64;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwoDofModel {
    pub mw: f64,
    pub mr: f64,
    pub k11: f64,
    pub k12: f64,
    pub k22: f64,
    pub kr: f64,
}

impl TwoDofModel {
    /// The values the teaching preset shows (kg, N/m): chosen so that the
    /// modes merge at a friction coefficient inside the viewer's range.
    pub const CLASSROOM: TwoDofModel = TwoDofModel { mw: 2.0, mr: 3.0, k11: 2.0e6, k12: 1.0e6, k22: 4.0e6, kr: 0.5e6 };

    /// (A, B, C) of the characteristic polynomial in s = −λ².
    pub fn coefficients(&self, mu: f64) -> (f64, f64, f64) {
        let mt = self.mw + self.mr;
        let a = self.mw * mt;
        let b = -((self.k11 - mu * self.k12) * mt + self.mw * (self.k22 + self.kr) + mu * self.mw * self.k12);
        let c = (self.k11 - mu * self.k12) * (self.k22 + self.kr) - self.k12 * (self.k12 - mu * self.k22);
        (a, b, c)
    }

    /// (A, B, C) in s = −λ² with ABAQUS's operator (module doc).
    pub fn abaqus_coefficients(&self, mu: f64) -> (f64, f64, f64) {
        let mt = self.mw + self.mr;
        let rho = self.mw / mt;
        let k11 = self.k11 - mu * self.k12 * (1.0 - rho);
        let k12 = self.k12 - mu * (self.k22 - rho * (self.k22 + self.kr));
        let k22 = self.k22 + self.kr;
        (self.mw * mt, -(k11 * mt + k22 * self.mw), k11 * k22 - k12 * self.k12)
    }

    /// The four λ, as ± pairs.
    pub fn eigenvalues(&self, mu: f64) -> [c64; 4] {
        roots(self.coefficients(mu))
    }

    /// The four λ with ABAQUS's operator.
    pub fn abaqus_eigenvalues(&self, mu: f64) -> [c64; 4] {
        roots(self.abaqus_coefficients(mu))
    }

    /// Smallest μ > 0 with B(μ)² − 4 A C(μ) = 0: B = b0 + b1 μ and
    /// C = c0 + c1 μ are linear in μ, so the condition is a quadratic.
    pub fn flutter_threshold(&self) -> f64 {
        let (a, b0, c0) = self.coefficients(0.0);
        let (_, b1, c1) = self.coefficients(1.0);
        let (b1, c1) = (b1 - b0, c1 - c0);
        let (qa, qb, qc) = (b1 * b1, 2.0 * b0 * b1 - 4.0 * a * c1, b0 * b0 - 4.0 * a * c0);
        let root = (qb * qb - 4.0 * qa * qc).sqrt();
        [(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)]
            .into_iter()
            .filter(|&m| m > 0.0)
            .fold(f64::INFINITY, f64::min)
    }
}

/// λ = ±√(−s) for the two roots s of A s² + B s + C = 0.
fn roots((a, b, c): (f64, f64, f64)) -> [c64; 4] {
    let disc = c64::new(b * b - 4.0 * a * c, 0.0).sqrt();
    let s = [(c64::new(-b, 0.0) + disc) / (2.0 * a), (c64::new(-b, 0.0) - disc) / (2.0 * a)];
    let l = s.map(|s| (-s).sqrt());
    [l[0], -l[0], l[1], -l[1]]
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::prelude::Solve;
    use faer::Mat;

    /// Independent check of the closed form: the eigenvalues of the 2 × 2
    /// M⁻¹K built from the matrices of the module doc, by faer's dense solver,
    /// below and above μ_c; and at μ_c the two frequencies coincide.
    #[test]
    fn closed_form_matches_a_dense_eigen_solve_of_the_two_by_two_system() {
        let m = TwoDofModel::CLASSROOM;
        let mu_c = m.flutter_threshold();
        assert!(mu_c > 0.0 && mu_c < 1.0, "{mu_c}");
        for mu in [0.0, 0.5 * mu_c, 1.5 * mu_c] {
            let mass = Mat::from_fn(2, 2, |i, j| [[m.mw, -mu * m.mw], [0.0, m.mw + m.mr]][i][j]);
            let stiffness =
                Mat::from_fn(2, 2, |i, j| [[m.k11 - mu * m.k12, m.k12 - mu * m.k22], [m.k12, m.k22 + m.kr]][i][j]);
            let a = mass.partial_piv_lu().solve(&stiffness);
            let s: Vec<c64> = a.eigenvalues().unwrap();
            for l in m.eigenvalues(mu) {
                let closest = s.iter().map(|s| (-(l * l) - s).norm() / s.norm()).fold(f64::INFINITY, f64::min);
                assert!(closest < 1e-12, "μ = {mu}: λ = {l}, distance {closest:e}");
            }
        }
        let at = m.eigenvalues(mu_c);
        assert!((at[0].im.abs() - at[2].im.abs()).abs() < 1e-3 * at[0].im.abs(), "{at:?}");
    }

    /// The ABAQUS-operator closed form against a dense eigen solve of its
    /// 2 × 2 matrices built by hand: M_t⁻¹ K with K's friction row from the
    /// modes' contact forces.
    #[test]
    fn abaqus_closed_form_matches_a_dense_eigen_solve() {
        let m = TwoDofModel::CLASSROOM;
        let rho = m.mw / (m.mw + m.mr);
        for mu in [0.0, 0.3, 0.9] {
            let mass = Mat::from_fn(2, 2, |i, j| [[m.mw, 0.0], [0.0, m.mw + m.mr]][i][j]);
            let stiffness = Mat::from_fn(2, 2, |i, j| {
                [[m.k11 - mu * m.k12 * (1.0 - rho), m.k12 - mu * (m.k22 - rho * (m.k22 + m.kr))], [m.k12, m.k22 + m.kr]]
                    [i][j]
            });
            let s: Vec<c64> = mass.partial_piv_lu().solve(&stiffness).eigenvalues().unwrap();
            for l in m.abaqus_eigenvalues(mu) {
                let closest = s.iter().map(|s| (-(l * l) - s).norm() / s.norm()).fold(f64::INFINITY, f64::min);
                assert!(closest < 1e-12, "μ = {mu}: λ = {l}, distance {closest:e}");
            }
        }
    }
}
