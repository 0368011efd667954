//! Wheel–rail contact directions: the normal from the contact angle δ, and
//! the direction of the saturated creep (friction) force from the slip
//! velocity of the wheelset.
//!
//! ## Normals
//! With y towards the high (left) rail and z up, the rail's outward normal at
//! the contact, pointing from the rail into the wheel, is
//! n_L = (0, −sin δ_L, cos δ_L) on the left rail (contact on its gauge side,
//! which faces −y) and n_R = (0, sin δ_R, cos δ_R) on the right rail.
//!
//! ## Creep force directions (saturated, F = μ N)
//! A wheelset yawed by the angle of attack ψ rolls, without slip, along its
//! heading h = (cos ψ, sin ψ, 0), but is forced to run along the track at
//! velocity v x̂. The part of v x̂ along h is taken by rolling; what is left is
//! the slip of the wheel over the rail,
//!   v_s = v x̂ − (v x̂ · h) h = v sin ψ (sin ψ, −cos ψ, 0),
//! of magnitude v sin ψ ≈ ψ v (the paper's sliding speed), towards −y for a
//! positive angle of attack. The friction force on the wheel opposes the slip
//! component in the contact's tangent plane, so it points towards the high
//! rail at both wheels, and the rails are pushed towards the low-rail side.
//! Under braking on straight track the wheel turns slower than it rolls: its
//! contact point slips forwards (+x) and the friction on the wheel points
//! backwards (−x); under traction the opposite.

use glam::DVec3;
use serde::Serialize;

use crate::solver::scenario::{CreepMode, Scenario};

/// Which wheel–rail pair: left = high rail (flange root), right = low rail.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    Left,
    Right,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Left, Side::Right];

    /// +1 for the left rail (y > 0), −1 for the right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }

    /// The side as a reader names it.
    pub fn name(self) -> &'static str {
        match self {
            Side::Left => "left (high rail)",
            Side::Right => "right (low rail)",
        }
    }
}

/// The directions at one contact, in global axes.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ContactFrame {
    /// Unit normal, from the rail into the wheel.
    pub normal: DVec3,
    /// Unit direction of the friction force acting on the wheel (the force on
    /// the rail is opposite).
    pub friction: DVec3,
    /// Magnitude of the slip velocity of the wheel over the rail, m/s (the
    /// sliding speed V of the friction law).
    pub slip_speed: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum ContactError {
    #[error("vehicle.yaw_angle_deg must be positive when vehicle.creep = \"yaw\" (no lateral slip otherwise)")]
    NoSlip,
}

/// Contact normal from the contact angle δ (radians).
pub fn contact_normal(side: Side, delta: f64) -> DVec3 {
    DVec3::new(0.0, -side.sign() * delta.sin(), delta.cos())
}

/// The normal and friction directions of one contact of a scenario.
pub fn contact_frame(scenario: &Scenario, side: Side) -> Result<ContactFrame, ContactError> {
    let delta = match side {
        Side::Left => scenario.contact.left_deg,
        Side::Right => scenario.contact.right_deg,
    }
    .to_radians();
    let normal = contact_normal(side, delta);
    let v = scenario.speed();
    let slip = match scenario.vehicle.creep {
        CreepMode::Yaw => {
            let psi = scenario.vehicle.yaw_angle_deg.to_radians();
            v * psi.sin() * DVec3::new(psi.sin(), -psi.cos(), 0.0)
        }
        // The slip speed under braking/traction is not given by the paper; the
        // direction is all that the saturated force needs.
        CreepMode::Braking => DVec3::X,
        CreepMode::Traction => -DVec3::X,
    };
    let tangential = slip - slip.dot(normal) * normal;
    if tangential.length() < 1e-12 {
        return Err(ContactError::NoSlip);
    }
    // The sliding speed is the paper's V = ψ v (section 3.5), the whole slip
    // v sin ψ: on the flange the lateral slip is not wholly in the tangent
    // plane of the unyawed geometry, and only its direction is projected.
    let slip_speed = match scenario.vehicle.creep {
        CreepMode::Yaw => slip.length(),
        CreepMode::Braking | CreepMode::Traction => 0.0,
    };
    Ok(ContactFrame { normal, friction: -tangential.normalize(), slip_speed })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curved() -> Scenario {
        Scenario::from_toml_str(include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml")), "c", &[])
            .unwrap()
    }

    #[test]
    fn curving_friction_points_to_high_rail_and_slip_speed_is_psi_v() {
        let s = curved();
        // Expected by hand: the in-plane tangent towards +y, (0, cos δ, ± sin δ),
        // tilted out of the y–z plane by about ψ / cos δ.
        let expected = [
            DVec3::new(0.0, 36.41f64.to_radians().cos(), 36.41f64.to_radians().sin()),
            DVec3::new(0.0, 1.52f64.to_radians().cos(), -1.52f64.to_radians().sin()),
        ];
        for side in Side::BOTH {
            let f = contact_frame(&s, side).unwrap();
            assert!(
                (f.friction - expected[side.index()]).length()
                    < 0.3f64.to_radians() / 36.41f64.to_radians().cos() * 1.01,
                "{side:?}: {:?}",
                f.friction
            );
            assert!(f.friction.dot(f.normal).abs() < 1e-12);
            assert!((f.normal.length() - 1.0).abs() < 1e-12);
        }
        // facts.md: V = ψ v = 0.30° × π/180 × 70/3.6 m/s = 0.102 m/s.
        for side in Side::BOTH {
            let v = contact_frame(&s, side).unwrap().slip_speed;
            assert!((v - 0.102).abs() < 5e-4, "{v}");
        }
    }

    #[test]
    fn braking_friction_points_backwards() {
        let s = Scenario::from_toml_str(
            include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/straight.toml")),
            "s",
            &[],
        )
        .unwrap();
        for side in Side::BOTH {
            let f = contact_frame(&s, side).unwrap();
            assert!((f.friction - DVec3::NEG_X).length() < 1e-12);
        }
    }
}
