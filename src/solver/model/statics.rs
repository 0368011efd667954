//! Static step: the normal contact forces N_L, N_R that hold the wheelset in
//! equilibrium under the suspension loads with saturated creep (F = μ N), at
//! the μ of the solve that needs them.
//!
//! The suspension loads F_SV, F_SL are the steady forces that the bogie
//! transmits to the journals (paper 2.5, at ±journal_span/2 on the axle
//! axis); they act on the wheelset as a rigid body. With the contact normal
//! nᵢ and friction direction fᵢ on the wheel (see `contact`), the unknowns
//! are N_L and N_R, and there are three equations:
//!   ΣF_y = 0 and ΣF_z = 0, two linear equations in N_L, N_R, solved here;
//!   ΣM_x = 0 about the axle centre, left over as the roll residual.
//! The third equation is a check of the published data: the paper's loads,
//! angles and μ close all three only for one μ (the closure μ, a root of a
//! quadratic, see [`StaticProblem::closures`]). The residual is reported as a
//! fraction of (F_SVL + F_SVR) · journal_span / 2, and above
//! [`ROLL_TOLERANCE`] it is a warning, never silence.

use glam::DVec3;
use serde::Serialize;

use crate::solver::model::contact::{ContactFrame, Side};
use crate::solver::scenario::Scenario;

/// Roll residual, as a fraction of (F_SVL + F_SVR) · journal_span / 2, above
/// which the static state is reported as not closing: the published curved
/// state (μ 0.4, δ 36.41°/1.52°) leaves 3 %, a wrong sign of F_SL 27 %.
pub const ROLL_TOLERANCE: f64 = 0.05;

/// The suspension's steady loads on the journals (paper 2.5): F_SV downwards,
/// F_SL along y, positive towards the high rail. They enter the static step
/// alone, not the stiffness: a new load is a new solve, not a new model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct JournalLoads {
    /// F_SVL, F_SVR, N.
    pub vertical: [f64; 2],
    /// F_SLL, F_SLR, N.
    pub lateral: [f64; 2],
}

impl JournalLoads {
    pub fn from_scenario(scenario: &Scenario) -> Self {
        let s = &scenario.suspension;
        JournalLoads {
            vertical: [s.force_vertical_left, s.force_vertical_right],
            lateral: [s.force_lateral_left, s.force_lateral_right],
        }
    }

    /// The force on each journal, global axes.
    fn forces(&self) -> [DVec3; 2] {
        [0, 1].map(|i| DVec3::new(0.0, self.lateral[i], -self.vertical[i]))
    }
}

/// The static contact forces at one μ.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StaticContactForces {
    /// The friction coefficient they hold at.
    pub mu: f64,
    /// Normal forces N_L, N_R (compressive positive), N.
    pub normal: [f64; 2],
    /// Saturated creep forces μ N on the wheels, N.
    pub friction: [f64; 2],
    /// Longitudinal force left over by the y–z balance, N (carried by the
    /// suspension: the wheelset is held in x by its longitudinal springs).
    pub unbalanced_longitudinal: f64,
    /// Roll moment about the axle centre left over, N m ...
    pub unbalanced_roll_moment: f64,
    /// ... and as a fraction of (F_SVL + F_SVR) · journal_span / 2.
    pub roll_residual: f64,
}

impl StaticContactForces {
    /// A one-line warning when the roll balance does not close within
    /// [`ROLL_TOLERANCE`].
    pub fn roll_warning(&self) -> Option<String> {
        (self.roll_residual.abs() > ROLL_TOLERANCE).then(|| {
            format!(
                "warning: the static state does not close: the roll moment left over by the y-z balance is {:.1} kN m, \
                 {:.1} % of (F_SVL + F_SVR) journal_span/2 (tolerance {:.0} %); `railmodes statics` finds the mu that closes it",
                self.unbalanced_roll_moment / 1e3,
                100.0 * self.roll_residual,
                100.0 * ROLL_TOLERANCE
            )
        })
    }
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StaticsError {
    #[error("static step at mu = {mu}: the y-z balance is singular for these contact angles (no unique N_L, N_R)")]
    Singular { mu: f64 },
    #[error(
        "static step at mu = {mu}: the {} wheel would lift off (N_{} = {force:.0} N < 0)",
        match side { Side::Left => "high-rail (left)", Side::Right => "low-rail (right)" },
        match side { Side::Left => "L", Side::Right => "R" }
    )]
    LiftOff { mu: f64, side: Side, force: f64 },
}

/// The geometry of the static step, kept with the model: the forces are
/// solved for the μ and the journal loads of each solve.
#[derive(Clone, Debug)]
pub struct StaticProblem {
    pub frames: [ContactFrame; 2],
    pub contact_points: [DVec3; 2],
    /// The journal centres, (0, ±journal_span/2, 0).
    pub journal_points: [DVec3; 2],
}

impl StaticProblem {
    /// The static problem of `scenario` with its contact frames and the wheel
    /// contact points.
    pub fn new(scenario: &Scenario, frames: [ContactFrame; 2], contact_points: [DVec3; 2]) -> Self {
        let half = scenario.suspension.journal_span / 2.0;
        StaticProblem {
            frames,
            contact_points,
            journal_points: [DVec3::new(0.0, half, 0.0), DVec3::new(0.0, -half, 0.0)],
        }
    }

    /// The y–z balance at μ under `loads`; the roll and longitudinal
    /// residuals reported.
    pub fn solve(&self, mu: f64, loads: &JournalLoads) -> Result<StaticContactForces, StaticsError> {
        let journal = loads.forces();
        let (n, det) = self.normal_forces(mu, &journal);
        if det.abs() < 1e-9 {
            return Err(StaticsError::Singular { mu });
        }
        for side in Side::BOTH {
            let force = n[side.index()];
            if force <= 0.0 {
                return Err(StaticsError::LiftOff { mu, side, force });
            }
        }
        let forces = [n[0] * self.column(0, mu), n[1] * self.column(1, mu)];
        let total = forces[0] + forces[1] + journal[0] + journal[1];
        let roll = self.roll_moment(&forces, &journal);
        Ok(StaticContactForces {
            mu,
            normal: n,
            friction: [mu * n[0], mu * n[1]],
            unbalanced_longitudinal: total.x,
            unbalanced_roll_moment: roll,
            roll_residual: roll / self.reference_moment(&journal),
        })
    }

    /// The μ in [low, high] at which all three equations close: the roots of
    /// roll(μ) · det(μ), a quadratic in μ (N = adj(A) b / det, adj(A) and the
    /// contact forces' directions linear in μ), found from its values at three
    /// points, in closed form.
    pub fn closures(&self, loads: &JournalLoads, low: f64, high: f64) -> Vec<f64> {
        let journal = loads.forces();
        let scaled_roll = |mu: f64| {
            let (n, det) = self.normal_forces(mu, &journal);
            let forces = [n[0] * self.column(0, mu), n[1] * self.column(1, mu)];
            self.roll_moment(&forces, &journal) * det
        };
        quadratic_roots([scaled_roll(0.0), scaled_roll(1.0), scaled_roll(2.0)])
            .into_iter()
            .filter(|&mu| mu >= low && mu <= high)
            .collect()
    }

    /// The intervals of μ within [low, high] where the static state exists
    /// (both normal forces compressive). Each N is linear in μ over det(μ),
    /// a quadratic, so the state can only begin or end at a root of one of
    /// them: the roots cut [low, high], and each piece is tried at its middle.
    pub fn admissible(&self, loads: &JournalLoads, low: f64, high: f64) -> Vec<(f64, f64)> {
        let journal = loads.forces();
        let numerators = |mu: f64| {
            let (n, det) = self.normal_forces(mu, &journal);
            [n[0] * det, n[1] * det]
        };
        let (at0, at1) = (numerators(0.0), numerators(1.0));
        let mut cuts: Vec<f64> = (0..2)
            .filter_map(|i| {
                let slope = at1[i] - at0[i];
                (slope != 0.0).then(|| -at0[i] / slope)
            })
            .chain(quadratic_roots([0.0, 1.0, 2.0].map(|mu| self.normal_forces(mu, &journal).1)))
            .filter(|&mu| mu > low && mu < high)
            .collect();
        cuts.extend([low, high]);
        cuts.sort_by(f64::total_cmp);
        let mut intervals: Vec<(f64, f64)> = Vec::new();
        for w in cuts.windows(2).filter(|w| w[1] > w[0]) {
            if self.solve(0.5 * (w[0] + w[1]), loads).is_err() {
                continue;
            }
            match intervals.last_mut() {
                Some(last) if last.1 == w[0] => last.1 = w[1],
                _ => intervals.push((w[0], w[1])),
            }
        }
        intervals
    }

    /// nᵢ + μ fᵢ: the direction of contact i's total force per unit N.
    fn column(&self, i: usize, mu: f64) -> DVec3 {
        self.frames[i].normal + mu * self.frames[i].friction
    }

    /// N_L, N_R from the y–z balance (Cramer's rule) and the determinant.
    fn normal_forces(&self, mu: f64, journal: &[DVec3; 2]) -> ([f64; 2], f64) {
        let (a, b) = (self.column(0, mu), self.column(1, mu));
        let external = journal[0] + journal[1];
        // [a.y b.y; a.z b.z] [N_L; N_R] = −[F.y; F.z]
        let det = a.y * b.z - b.y * a.z;
        let n_left = (-external.y * b.z + b.y * external.z) / det;
        let n_right = (-a.y * external.z + a.z * external.y) / det;
        ([n_left, n_right], det)
    }

    /// ΣM_x about the axle centre of the contact forces and the journal loads.
    fn roll_moment(&self, contact_forces: &[DVec3; 2], journal: &[DVec3; 2]) -> f64 {
        let moment = |p: DVec3, f: DVec3| p.cross(f).x;
        (0..2)
            .map(|i| moment(self.contact_points[i], contact_forces[i]) + moment(self.journal_points[i], journal[i]))
            .sum()
    }

    /// (F_SVL + F_SVR) · journal_span / 2, the scale of the roll residual.
    fn reference_moment(&self, journal: &[DVec3; 2]) -> f64 {
        let vertical = -(journal[0].z + journal[1].z);
        (vertical * self.journal_points[0].y).abs().max(f64::MIN_POSITIVE)
    }
}

/// The real roots of the quadratic through (0, v₀), (1, v₁), (2, v₂).
fn quadratic_roots([v0, v1, v2]: [f64; 3]) -> Vec<f64> {
    let a = (v2 - 2.0 * v1 + v0) / 2.0;
    let b = v1 - v0 - a;
    let c = v0;
    let scale = v0.abs().max(v1.abs()).max(v2.abs());
    if a.abs() <= 1e-12 * scale {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    // The numerically stable pair of roots.
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    let mut roots = vec![q / a, if q != 0.0 { c / q } else { 0.0 }];
    roots.sort_by(f64::total_cmp);
    roots
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::model::contact::contact_frame;

    fn scenario(file: &str, sets: &[&str]) -> Scenario {
        let path = format!("{}/assets/{file}", env!("CARGO_MANIFEST_DIR"));
        Scenario::load(&path, &sets.iter().map(|s| s.to_string()).collect::<Vec<_>>()).unwrap()
    }

    fn problem(s: &Scenario, points: [DVec3; 2]) -> StaticProblem {
        let frames = [contact_frame(s, Side::Left).unwrap(), contact_frame(s, Side::Right).unwrap()];
        StaticProblem::new(s, frames, points)
    }

    fn loads(s: &Scenario) -> JournalLoads {
        JournalLoads::from_scenario(s)
    }

    /// Hand calculation for the curved scenario (μ = 0.4, δ_L = 36.41°,
    /// δ_R = 1.52°, ψ ≈ 0, F_SV = 103.2 + 91.8 kN, F_SL = 2 × 7.64 kN towards
    /// the low rail, −y):
    ///   y: N_L (−sin δ_L + μ cos δ_L) + N_R (sin δ_R + μ cos δ_R) = +15 280
    ///   z: N_L ( cos δ_L + μ sin δ_L) + N_R (cos δ_R − μ sin δ_R) = 195 000
    /// gives N_L ≈ 95.4 kN, N_R ≈ 96.6 kN (Cramer's rule, 4 digits).
    #[test]
    fn curved_normal_forces_match_hand_calculation() {
        let s = scenario("curved-r300.toml", &[]);
        let p = problem(&s, [DVec3::new(0.0, 0.712, -0.425), DVec3::new(0.0, -0.758, -0.420)]);
        let f = p.solve(s.friction.mu, &loads(&s)).unwrap();
        assert!((f.normal[0] - 95.4e3).abs() < 0.2e3, "{:?}", f.normal);
        assert!((f.normal[1] - 96.6e3).abs() < 0.2e3, "{:?}", f.normal);
        assert!(f.roll_warning().is_none(), "{f:?}");
    }

    /// The closure μ of the two published states (paper 2.5 and 3.3) by this
    /// static step, against the hand values of the issue: a bisection of the
    /// roll residual written apart from this code (0.413 for δ 36.41°/1.52°,
    /// 0.206 for δ 15.28°/1.69°), with the contact points of the model's own
    /// wheel profile. With F_SL towards the high rail instead they would be
    /// 0.287 and 0.064, far from the paper's 0.4 and 0.21.
    #[test]
    fn published_states_close_at_the_papers_friction() {
        for (sets, expected, paper) in
            [(&[][..], 0.413, 0.4), (&["contact.left_deg=15.28", "contact.right_deg=1.69"][..], 0.206, 0.21)]
        {
            let s = scenario("curved-r300-damped.toml", sets);
            let model_points = crate::solver::model::wheel_contact_points(&s).unwrap();
            let closures = problem(&s, model_points).closures(&loads(&s), 0.0, 1.0);
            assert_eq!(closures.len(), 1, "{sets:?}: {closures:?}");
            assert!((closures[0] - expected).abs() < 0.003, "{sets:?}: {} vs {expected} (paper {paper})", closures[0]);
            let at = problem(&s, model_points).solve(closures[0], &loads(&s)).unwrap();
            assert!(at.roll_residual.abs() < 1e-9, "{at:?}");
            let flipped: Vec<String> =
                ["suspension.force_lateral_left=7640", "suspension.force_lateral_right=7640"].map(String::from).into();
            let wrong = Scenario::load(
                &format!("{}/assets/curved-r300-damped.toml", env!("CARGO_MANIFEST_DIR")),
                &sets.iter().map(|s| s.to_string()).chain(flipped).collect::<Vec<_>>(),
            )
            .unwrap();
            let wrong = problem(&wrong, model_points).closures(&loads(&wrong), 0.0, 1.0);
            assert!(wrong.iter().all(|m| (m - paper).abs() > 0.1), "{wrong:?}");
        }
    }

    /// At the threshold angles the static state exists only for μ in about
    /// (0.05, 0.36) (a hand scan of N_L, N_R over μ): below, F_SL lifts the
    /// high wheel; above, the flange's friction lifts the low one. The errors
    /// name the wheel and the force, and `admissible` finds the window's ends
    /// where N crosses zero.
    #[test]
    fn lift_off_is_a_clear_error_outside_the_admissible_window() {
        let s = scenario("curved-r300-damped.toml", &["contact.left_deg=15.28", "contact.right_deg=1.69"]);
        let p = problem(&s, crate::solver::model::wheel_contact_points(&s).unwrap());
        let l = loads(&s);
        let e = p.solve(0.4, &l).unwrap_err();
        assert!(matches!(e, StaticsError::LiftOff { side: Side::Right, .. }), "{e:?}");
        assert!(e.to_string().contains("low-rail (right) wheel would lift off (N_R = -"), "{e}");
        let e = p.solve(0.02, &l).unwrap_err();
        assert!(matches!(e, StaticsError::LiftOff { side: Side::Left, .. }), "{e:?}");
        let window = p.admissible(&l, 0.0, 1.0);
        assert_eq!(window.len(), 1, "{window:?}");
        let (a, b) = window[0];
        assert!((a - 0.05).abs() < 0.01 && (b - 0.36).abs() < 0.01, "{window:?}");
        for (mu, ok) in [(a - 1e-6, false), (a + 1e-6, true), (b - 1e-6, true), (b + 1e-6, false)] {
            assert_eq!(p.solve(mu, &l).is_ok(), ok, "μ = {mu}");
        }
        // At the Fig. 5 angles friction must hold the flange against the high
        // rail too: the state exists from μ ≈ 0.052 to beyond the paper's 0.8.
        let nominal = scenario("curved-r300-damped.toml", &[]);
        let p = problem(&nominal, crate::solver::model::wheel_contact_points(&nominal).unwrap());
        let whole = p.admissible(&loads(&nominal), 0.0, 1.0);
        assert!(whole.len() == 1 && (whole[0].0 - 0.052).abs() < 0.005 && whole[0].1 > 0.8, "{whole:?}");
    }

    #[test]
    fn straight_symmetric_case_shares_the_load() {
        let s = scenario("straight.toml", &[]);
        let p = problem(&s, [DVec3::new(0.0, 0.75, -0.42), DVec3::new(0.0, -0.75, -0.42)]);
        let f = p.solve(s.friction.mu, &loads(&s)).unwrap();
        // Symmetric: N cos δ = 100 kN on each side, friction purely longitudinal.
        let expect = 100e3 / 4.26f64.to_radians().cos();
        for n in f.normal {
            assert!((n - expect).abs() < 1e-6 * expect, "{n} vs {expect}");
        }
        assert!(f.unbalanced_roll_moment.abs() < 1e-6);
        assert!((f.unbalanced_longitudinal + 0.4 * 2.0 * expect).abs() < 1e-6 * expect);
    }

    #[test]
    fn quadratic_roots_are_exact_for_a_known_quadratic() {
        let q = |x: f64| 3.0 * (x - 0.25) * (x - 1.5);
        let r = quadratic_roots([q(0.0), q(1.0), q(2.0)]);
        assert!((r[0] - 0.25).abs() < 1e-14 && (r[1] - 1.5).abs() < 1e-14, "{r:?}");
        let line = |x: f64| 2.0 * x - 1.0;
        assert_eq!(quadratic_roots([line(0.0), line(1.0), line(2.0)]), vec![0.5]);
    }
}
