//! The Hertz contact patch at a wheel–rail contact (Johnson, Contact
//! Mechanics, §3.5 and §4.2): the ellipse over which the tie and the friction
//! act, from the normal force and the principal curvatures of the two
//! surfaces at the contact point. Issue 16 spreads the tie over it; for now
//! it is computed and printed beside the static forces.
//!
//! Along the rail (x) the wheel is a cylinder of its rolling radius r and the
//! rail is straight; across it (y) the wheel profile and the rail head are
//! arcs. With relative curvatures A′ = 1/(2r) and B′ = ½(1/R_rail − 1/R_wheel)
//! (the running surface is concave: a wheel profile radius subtracts) the gap
//! is h = A′x² + B′y², and the semi-axes, the peak pressure and the
//! approach follow from the complete elliptic integrals K(e), E(e) of the
//! ellipse's eccentricity e.

use std::f64::consts::PI;

/// The surfaces' radii of curvature at a contact point, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactCurvatures {
    /// The wheel's rolling radius at the contact point.
    pub rolling_radius: f64,
    /// Curvature of the wheel profile across the rail, 1/m, positive where
    /// the profile is concave (flange root and tread arcs); 0 for a cone.
    pub wheel_profile_curvature: f64,
    /// Curvature of the rail head across the rail, 1/m (convex, positive).
    pub rail_head_curvature: f64,
}

/// The Hertz ellipse of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzPatch {
    /// Semi-axis along the rail (rolling direction), m.
    pub rolling_semi_axis: f64,
    /// Semi-axis across the rail, m.
    pub lateral_semi_axis: f64,
    /// Peak pressure p₀ = 3N / (2πab), Pa.
    pub max_pressure: f64,
    /// Approach δ of distant points of the two bodies, m.
    pub approach: f64,
    /// dN/dδ = 3N / (2δ) (δ ∝ N^(2/3)), N/m.
    pub normal_stiffness: f64,
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PatchError {
    #[error("Hertz patch: the normal force must be positive, got {0} N")]
    NoLoad(f64),
    #[error(
        "Hertz patch: the surfaces do not touch at a point (relative curvatures {rolling:.4} and {lateral:.4} 1/m must be positive: the wheel profile is tighter than the rail head)"
    )]
    Conformal { rolling: f64, lateral: f64 },
}

impl HertzPatch {
    /// The patch under `normal_force` (N) between bodies of the contact
    /// modulus `e_star` = 1 / ((1 − ν₁²)/E₁ + (1 − ν₂²)/E₂) (Pa).
    pub fn new(normal_force: f64, e_star: f64, c: &ContactCurvatures) -> Result<HertzPatch, PatchError> {
        if !(normal_force > 0.0) {
            return Err(PatchError::NoLoad(normal_force));
        }
        let rolling = 0.5 / c.rolling_radius;
        let lateral = 0.5 * (c.rail_head_curvature - c.wheel_profile_curvature);
        if !(rolling > 0.0 && lateral > 0.0) {
            return Err(PatchError::Conformal { rolling, lateral });
        }
        // The long semi-axis a lies along the direction of the smaller curvature A′.
        let (small, large) = (rolling.min(lateral), rolling.max(lateral));
        let m = eccentricity_squared(large / small);
        let (k, _) = complete_integrals(m);
        let a = (3.0 * normal_force * k_minus_e_over_m(m) / (2.0 * PI * e_star * small)).cbrt();
        let b = a * (1.0 - m).sqrt();
        let max_pressure = 3.0 * normal_force / (2.0 * PI * a * b);
        let approach = max_pressure * b * k / e_star;
        let (rolling_semi_axis, lateral_semi_axis) = if rolling <= lateral { (a, b) } else { (b, a) };
        Ok(HertzPatch {
            rolling_semi_axis,
            lateral_semi_axis,
            max_pressure,
            approach,
            normal_stiffness: 1.5 * normal_force / approach,
        })
    }
}

/// K(m), E(m) of the parameter m = e².
fn complete_integrals(m: f64) -> (f64, f64) {
    ellip::ellipke(m).expect("0 <= m < 1")
}

/// (K − E)/m, by its series below 1e-4 where the difference cancels:
/// K − E = (π/4) m (1 + 3m/8 + O(m²)).
fn k_minus_e_over_m(m: f64) -> f64 {
    if m < 1e-4 {
        0.25 * PI * (1.0 + 0.375 * m)
    } else {
        let (k, e) = complete_integrals(m);
        (k - e) / m
    }
}

/// The m = e² at which the curvature ratio B′/A′ ≥ 1 is
/// [(1/(1 − m)) E − K] / (K − E) (Johnson eq. 3.64 divided), by bisection:
/// the ratio rises monotonically from 1 at m = 0 to ∞ as m → 1.
fn eccentricity_squared(ratio: f64) -> f64 {
    let ratio_at = |m: f64| {
        let (k, e) = complete_integrals(m);
        (e / (1.0 - m) - k) / (m * k_minus_e_over_m(m))
    };
    let (mut lo, mut hi) = (0.0_f64, 1.0 - 1e-15);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid == lo || mid == hi {
            break;
        }
        if ratio_at(mid) < ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steel on steel: E = 2.1e11 Pa, ν = 0.3.
    const E_STAR: f64 = 2.1e11 / (2.0 * (1.0 - 0.09));

    /// Closed form, two crossed cylinders of equal radius R (a sphere on a
    /// plane of radius R): a = b = (3NR / 4E*)^(1/3), δ = a²/R.
    #[test]
    fn equal_curvatures_give_the_circular_closed_form() {
        let (n, r) = (1e5, 0.4);
        let c = ContactCurvatures { rolling_radius: r, wheel_profile_curvature: 0.0, rail_head_curvature: 1.0 / r };
        let p = HertzPatch::new(n, E_STAR, &c).unwrap();
        let a = (3.0 * n * r / (4.0 * E_STAR)).cbrt();
        for (got, want) in [(p.rolling_semi_axis, a), (p.lateral_semi_axis, a), (p.approach, a * a / r)] {
            assert!((got / want - 1.0).abs() < 1e-6, "{got} vs {want}");
        }
    }

    /// Greenwood's approximation of the axis ratio, b/a ≈ (A′/B′)^(2/3)
    /// (good to a few per cent), at a curvature ratio of 10; and swapping the
    /// two curvatures swaps the semi-axes.
    #[test]
    fn axis_ratio_follows_the_curvature_ratio() {
        let ratio = (1.0 - eccentricity_squared(10.0)).sqrt();
        assert!((ratio - 0.1_f64.powf(2.0 / 3.0)).abs() < 0.01, "b/a = {ratio}");
        let along = ContactCurvatures { rolling_radius: 0.5, wheel_profile_curvature: 0.0, rail_head_curvature: 10.0 };
        let across = ContactCurvatures { rolling_radius: 0.1, wheel_profile_curvature: 0.0, rail_head_curvature: 2.0 };
        let (p, q) = (HertzPatch::new(1e5, E_STAR, &along).unwrap(), HertzPatch::new(1e5, E_STAR, &across).unwrap());
        assert!(p.rolling_semi_axis > p.lateral_semi_axis, "the long axis lies along the flatter direction");
        assert!((p.rolling_semi_axis / q.lateral_semi_axis - 1.0).abs() < 1e-9);
        assert!((p.lateral_semi_axis / q.rolling_semi_axis - 1.0).abs() < 1e-9);
    }

    /// facts.md: the linearised Hertz normal stiffness of a 0.42 m wheel on
    /// a 0.30 m rail crown at 100 kN is about 1.4e9 N/m.
    #[test]
    fn wheel_on_rail_crown_stiffness_meets_the_published_value() {
        let c =
            ContactCurvatures { rolling_radius: 0.42, wheel_profile_curvature: 0.0, rail_head_curvature: 1.0 / 0.30 };
        let p = HertzPatch::new(1e5, E_STAR, &c).unwrap();
        assert!((p.normal_stiffness / 1.4e9 - 1.0).abs() < 0.1, "{:.3e} N/m", p.normal_stiffness);
    }

    #[test]
    fn a_conformal_or_unloaded_contact_is_refused() {
        let c = ContactCurvatures {
            rolling_radius: 0.42,
            wheel_profile_curvature: 1.0 / 0.01,
            rail_head_curvature: 1.0 / 0.013,
        };
        assert!(matches!(HertzPatch::new(1e5, E_STAR, &c), Err(PatchError::Conformal { .. })));
        assert_eq!(HertzPatch::new(0.0, E_STAR, &c), Err(PatchError::NoLoad(0.0)));
    }
}
