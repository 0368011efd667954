//! Static step: the normal contact forces N_L, N_R that hold the wheelset in
//! equilibrium under the suspension loads with saturated creep (F = μ N).
//!
//! The suspension loads F_SV, F_SL are the steady forces that the bogie
//! transmits to the journals (paper 2.5); they are applied to the wheelset as
//! a rigid body. With the contact normal nᵢ and friction direction fᵢ on the
//! wheel (see `contact`), the wheelset's lateral (y) and vertical (z) force
//! balance
//!   Σᵢ Nᵢ (nᵢ + μ fᵢ) + F_journals = 0
//! is two linear equations in N_L and N_R. What these two equations leave
//! over (the longitudinal force and the roll moment about the track axis) is
//! reported, not hidden: it is carried by the suspension and the bogie.

use glam::DVec3;
use serde::Serialize;

use crate::solver::model::contact::ContactFrame;
use crate::solver::scenario::Scenario;

#[derive(Clone, Copy, Debug, Serialize)]
pub struct StaticContactForces {
    /// Normal forces N_L, N_R (compressive positive), N.
    pub normal: [f64; 2],
    /// Saturated creep forces μ N on the wheels, N.
    pub friction: [f64; 2],
    /// Longitudinal force left over by the y–z balance, N.
    pub unbalanced_longitudinal: f64,
    /// Roll moment about the track axis left over, N m (needs the contact
    /// and journal positions).
    pub unbalanced_roll_moment: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum StaticsError {
    #[error("static equilibrium is singular for these contact angles and friction (no unique N_L, N_R)")]
    Singular,
    #[error("static step gives a tensile normal force ({side}: {force:.0} N): the wheel would lift off")]
    LiftOff { side: &'static str, force: f64 },
}

/// The inputs of the static step, kept with the model so that N can be
/// solved again for another μ (the complex step's α N term needs it).
#[derive(Clone, Debug)]
pub struct StaticProblem {
    pub scenario: Scenario,
    pub frames: [ContactFrame; 2],
    pub contact_points: [DVec3; 2],
    pub journal_points: [DVec3; 2],
}

impl StaticProblem {
    pub fn solve(&self, mu: f64) -> Result<StaticContactForces, StaticsError> {
        contact_forces(&self.scenario, mu, &self.frames, &self.contact_points, &self.journal_points)
    }
}

/// Solves the y–z balance of the wheelset for friction coefficient μ.
/// `contact_points` and `journal_points` are used only for the roll-moment
/// residual.
pub fn contact_forces(
    scenario: &Scenario,
    mu: f64,
    frames: &[ContactFrame; 2],
    contact_points: &[DVec3; 2],
    journal_points: &[DVec3; 2],
) -> Result<StaticContactForces, StaticsError> {
    let s = &scenario.suspension;
    let journal_forces = [
        DVec3::new(0.0, s.force_lateral_left, -s.force_vertical_left),
        DVec3::new(0.0, s.force_lateral_right, -s.force_vertical_right),
    ];
    let external: DVec3 = journal_forces.iter().sum();
    let col = |f: &ContactFrame| f.normal + mu * f.friction;
    let (a, b) = (col(&frames[0]), col(&frames[1]));
    // [a.y b.y; a.z b.z] [N_L; N_R] = −[F.y; F.z]
    let det = a.y * b.z - b.y * a.z;
    if det.abs() < 1e-9 {
        return Err(StaticsError::Singular);
    }
    let n_left = (-external.y * b.z + b.y * external.z) / det;
    let n_right = (-a.y * external.z + a.z * external.y) / det;
    for (side, force) in [("N_L", n_left), ("N_R", n_right)] {
        if force <= 0.0 {
            return Err(StaticsError::LiftOff { side, force });
        }
    }
    let contact_forces = [n_left * a, n_right * b];
    let total = contact_forces[0] + contact_forces[1] + external;
    let moment = |p: DVec3, f: DVec3| p.cross(f).x;
    let roll = moment(contact_points[0], contact_forces[0])
        + moment(contact_points[1], contact_forces[1])
        + moment(journal_points[0], journal_forces[0])
        + moment(journal_points[1], journal_forces[1]);
    Ok(StaticContactForces {
        normal: [n_left, n_right],
        friction: [mu * n_left, mu * n_right],
        unbalanced_longitudinal: total.x,
        unbalanced_roll_moment: roll,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::model::contact::{contact_frame, Side};

    /// Hand calculation for the curved scenario (μ = 0.4, δ_L = 36.41°,
    /// δ_R = 1.52°, ψ ≈ 0, F_SV = 103.2 + 91.8 kN, F_SL = 2 × 7.64 kN):
    ///   y: N_L (−sin δ_L + μ cos δ_L) + N_R (sin δ_R + μ cos δ_R) = −15 280
    ///   z: N_L ( cos δ_L + μ sin δ_L) + N_R (cos δ_R − μ sin δ_R) = 195 000
    /// gives N_L ≈ 137.8 kN, N_R ≈ 52.0 kN (Cramer's rule, 4 digits).
    #[test]
    fn curved_normal_forces_match_hand_calculation() {
        let s = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml")),
            "c",
            &[],
        )
        .unwrap();
        let frames = [contact_frame(&s, Side::Left).unwrap(), contact_frame(&s, Side::Right).unwrap()];
        let p = [DVec3::new(0.0, 0.7, -0.42), DVec3::new(0.0, -0.75, -0.42)];
        let j = [DVec3::new(0.0, 0.875, 0.0), DVec3::new(0.0, -0.875, 0.0)];
        let f = contact_forces(&s, s.friction.mu, &frames, &p, &j).unwrap();
        assert!((f.normal[0] - 137.8e3).abs() < 0.2e3, "{:?}", f.normal);
        assert!((f.normal[1] - 51.96e3).abs() < 0.2e3, "{:?}", f.normal);
    }

    #[test]
    fn straight_symmetric_case_shares_the_load() {
        let s = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/straight.toml")),
            "s",
            &[],
        )
        .unwrap();
        let frames = [contact_frame(&s, Side::Left).unwrap(), contact_frame(&s, Side::Right).unwrap()];
        let p = [DVec3::new(0.0, 0.75, -0.42), DVec3::new(0.0, -0.75, -0.42)];
        let j = [DVec3::new(0.0, 0.875, 0.0), DVec3::new(0.0, -0.875, 0.0)];
        let f = contact_forces(&s, s.friction.mu, &frames, &p, &j).unwrap();
        // Symmetric: N cos δ = 100 kN on each side, friction purely longitudinal.
        let expect = 100e3 / 4.26f64.to_radians().cos();
        for n in f.normal {
            assert!((n - expect).abs() < 1e-6 * expect, "{n} vs {expect}");
        }
        assert!(f.unbalanced_roll_moment.abs() < 1e-6);
        assert!((f.unbalanced_longitudinal + 0.4 * 2.0 * expect).abs() < 1e-6 * expect);
    }
}
