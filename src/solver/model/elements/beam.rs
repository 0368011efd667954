//! Two-node, 12-DOF Timoshenko beam element for the rails.
//!
//! Rails are stocky at the wavelengths of interest (supports every 0.6 m, modes
//! up to a few kHz), so shear deformation and rotary inertia both matter: the
//! pinned–pinned frequency of a 60 kg/m rail is about 25 % below its
//! Euler–Bernoulli value. The element therefore uses
//!
//! - the exact (shear-corrected) stiffness of a uniform Timoshenko beam,
//!   Φ = 12 E I / (κ G A L²) in each bending plane, and
//! - the consistent mass built from the same static shape functions, with
//!   rotary inertia and the Φ terms (Przemieniecki, *Theory of Matrix
//!   Structural Analysis*, §11; Friedman & Kosmatka, Comput. Struct. 47 (1993)),
//!
//! plus linear rod terms for extension and for St-Venant torsion. The section's
//! shear centre is taken at its centroid and warping is ignored.
//!
//! Local frame: x runs from node a to node b, y is the section's lateral axis
//! (the caller's `lateral_axis`, orthogonalised against x; the rails' 1/40 cant
//! comes in through it), z = x × y is the section's vertical axis. Matrices are
//! returned in global axes, DOFs per node (ux, uy, uz, rx, ry, rz), node a first.

use faer::Mat;
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::solver::scenario::material::Material;

/// Degrees of freedom per beam node: three translations, three rotations.
pub const NODE_DOFS: usize = 6;
/// Degrees of freedom of one element.
pub const ELEMENT_DOFS: usize = 2 * NODE_DOFS;

/// Smallest sine of the angle between the lateral axis and the element axis
/// that still defines a usable frame; below it the orthogonalisation would
/// amplify rounding in the caller's vector by more than a million.
const MIN_LATERAL_SINE: f64 = 1e-6;

/// Cross-section properties of a prismatic beam, SI units, about the centroid.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamSection {
    /// Cross-section area A, m².
    pub area: f64,
    /// Second moment of area for bending in the vertical plane (about the
    /// section's lateral axis), m⁴.
    pub i_vertical: f64,
    /// Second moment of area for bending in the lateral plane (about the
    /// section's vertical axis), m⁴.
    pub i_lateral: f64,
    /// St-Venant torsion constant J, m⁴ (torsional stiffness G J).
    pub torsion_constant: f64,
    /// Polar second moment I_p for the torsional rotary inertia ρ I_p, m⁴;
    /// normally `i_vertical + i_lateral`.
    pub polar_inertia: f64,
    /// Shear coefficient κ for vertical shear (bending in the vertical plane).
    pub shear_coefficient_vertical: f64,
    /// Shear coefficient κ for lateral shear (bending in the lateral plane).
    pub shear_coefficient_lateral: f64,
}

impl BeamSection {
    /// The beam section of a rail profile's properties (torsional inertia
    /// about the centroid).
    pub fn from_properties(p: &crate::solver::model::section::SectionProperties) -> BeamSection {
        BeamSection {
            area: p.area,
            i_vertical: p.i_vertical,
            i_lateral: p.i_lateral,
            torsion_constant: p.torsion_constant,
            polar_inertia: p.i_vertical + p.i_lateral,
            shear_coefficient_vertical: p.shear_coefficient_vertical,
            shear_coefficient_lateral: p.shear_coefficient_lateral,
        }
    }
}

/// Element matrices in global axes, 12 × 12, DOFs (ux, uy, uz, rx, ry, rz) of
/// node a then node b.
#[derive(Clone, Debug)]
pub struct BeamElement {
    pub stiffness: Mat<f64>,
    pub mass: Mat<f64>,
}

/// Why a beam element could not be built.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum BeamError {
    #[error("beam node coordinates are not finite: a = {a}, b = {b}")]
    NonFiniteNode { a: DVec3, b: DVec3 },
    #[error("beam element has zero length (both nodes at {0})")]
    ZeroLength(DVec3),
    #[error("beam lateral axis {lateral_axis} is zero, not finite or parallel to the element axis {element_axis}")]
    LateralAxisParallel { lateral_axis: DVec3, element_axis: DVec3 },
    #[error("beam property {name} must be positive and finite, got {value}")]
    InvalidProperty { name: &'static str, value: f64 },
}

/// Stiffness and consistent mass of the Timoshenko beam element from `a` to `b`
/// whose section lateral axis is `lateral_axis` (any vector not parallel to
/// b − a; its component along the element is discarded).
pub fn timoshenko_element(
    a: DVec3,
    b: DVec3,
    lateral_axis: DVec3,
    section: &BeamSection,
    material: &Material,
) -> Result<BeamElement, BeamError> {
    validate(section, material)?;
    let (length, frame) = local_frame(a, b, lateral_axis)?;
    let (k_local, m_local) = local_matrices(length, section, material);
    let t = rotation(&frame);
    Ok(BeamElement { stiffness: to_global(&k_local, &t), mass: to_global(&m_local, &t) })
}

fn validate(section: &BeamSection, material: &Material) -> Result<(), BeamError> {
    let positive = [
        ("area", section.area),
        ("i_vertical", section.i_vertical),
        ("i_lateral", section.i_lateral),
        ("torsion_constant", section.torsion_constant),
        ("polar_inertia", section.polar_inertia),
        ("shear_coefficient_vertical", section.shear_coefficient_vertical),
        ("shear_coefficient_lateral", section.shear_coefficient_lateral),
        ("youngs_modulus", material.youngs_modulus),
        ("density", material.density),
        // G = E / (2 (1 + ν)) must be positive: ν > −1.
        ("1 + poisson_ratio", 1.0 + material.poisson_ratio),
    ];
    match positive.into_iter().find(|&(_, value)| !(value.is_finite() && value > 0.0)) {
        Some((name, value)) => Err(BeamError::InvalidProperty { name, value }),
        None => Ok(()),
    }
}

/// Element length and local axes [x, y, z] as unit vectors in global axes.
fn local_frame(a: DVec3, b: DVec3, lateral_axis: DVec3) -> Result<(f64, [DVec3; 3]), BeamError> {
    if !(a.is_finite() && b.is_finite()) {
        return Err(BeamError::NonFiniteNode { a, b });
    }
    let axis = b - a;
    let length = axis.length();
    if length == 0.0 {
        return Err(BeamError::ZeroLength(a));
    }
    let x = axis / length;
    let lateral_length = lateral_axis.length();
    let perpendicular = lateral_axis - lateral_axis.dot(x) * x;
    if !(lateral_length.is_finite() && perpendicular.length() > MIN_LATERAL_SINE * lateral_length) {
        return Err(BeamError::LateralAxisParallel { lateral_axis, element_axis: x });
    }
    let y = perpendicular.normalize();
    Ok((length, [x, y, x.cross(y)]))
}

/// Local stiffness and mass, DOFs per node (u, v, w, θx, θy, θz) along the
/// local (x, y, z) axes.
fn local_matrices(length: f64, section: &BeamSection, material: &Material) -> ([[f64; 12]; 12], [[f64; 12]; 12]) {
    let (e, g, rho) = (material.youngs_modulus, material.shear_modulus(), material.density);
    let s = section;
    let mut k = [[0.0; 12]; 12];
    let mut m = [[0.0; 12]; 12];

    let (rod_k, rod_m) = rod(e * s.area, rho * s.area, length);
    scatter(&mut k, &mut m, &rod_k, &rod_m, [0, 6], [1.0; 2]);
    let (rod_k, rod_m) = rod(g * s.torsion_constant, rho * s.polar_inertia, length);
    scatter(&mut k, &mut m, &rod_k, &rod_m, [3, 9], [1.0; 2]);

    let (lateral, vertical) = bending_planes(section, material);
    let (bend_k, bend_m) = lateral.matrices(length);
    scatter(&mut k, &mut m, &bend_k, &bend_m, LATERAL_PLANE.0, LATERAL_PLANE.1);
    let (bend_k, bend_m) = vertical.matrices(length);
    scatter(&mut k, &mut m, &bend_k, &bend_m, VERTICAL_PLANE.0, VERTICAL_PLANE.1);

    (k, m)
}

/// The two bending planes. Lateral: v along y with θz = v′ − γ. Vertical: w
/// along z with −θy = w′ − γ (a positive θy tilts x towards −z), so the same
/// matrices apply with the rotations negated.
fn bending_planes(s: &BeamSection, material: &Material) -> (BendingPlane, BendingPlane) {
    let (e, g, rho) = (material.youngs_modulus, material.shear_modulus(), material.density);
    let plane = |i: f64, kappa: f64| BendingPlane {
        flexural: e * i,
        shear: kappa * g * s.area,
        mass: rho * s.area,
        rotary: rho * i,
    };
    (plane(s.i_lateral, s.shear_coefficient_lateral), plane(s.i_vertical, s.shear_coefficient_vertical))
}

/// Two-node linear rod (extension or St-Venant torsion): stiffness per unit
/// strain `rigidity`, inertia per unit length `inertia`, consistent mass.
fn rod(rigidity: f64, inertia: f64, length: f64) -> ([[f64; 2]; 2], [[f64; 2]; 2]) {
    let k = rigidity / length;
    let m = inertia * length / 6.0;
    ([[k, -k], [-k, k]], [[2.0 * m, m], [m, 2.0 * m]])
}

/// One bending plane of a uniform Timoshenko beam.
struct BendingPlane {
    /// E I, N m².
    flexural: f64,
    /// κ G A, N.
    shear: f64,
    /// ρ A, kg/m.
    mass: f64,
    /// ρ I, kg m.
    rotary: f64,
}

impl BendingPlane {
    /// Exact stiffness and consistent mass for DOFs (v₁, θ₁, v₂, θ₂) with
    /// θ = v' − γ, from the static Timoshenko shape functions (cubic v,
    /// quadratic θ), which make the stiffness exact for a uniform beam.
    fn matrices(&self, l: f64) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
        let phi = 12.0 * self.flexural / (self.shear * l * l);
        let p2 = phi * phi;
        let l2 = l * l;

        let c = self.flexural / ((1.0 + phi) * l * l2);
        let (k11, k12, k22, k24) = (12.0 * c, 6.0 * l * c, (4.0 + phi) * l2 * c, (2.0 - phi) * l2 * c);
        let stiffness = [[k11, k12, -k11, k12], [k12, k22, -k12, k24], [-k11, -k12, k11, -k12], [k12, k24, -k12, k22]];

        // Translational inertia ρA ∫ Nᵥᵀ Nᵥ.
        let c = self.mass * l / ((1.0 + phi) * (1.0 + phi));
        let t11 = c * (13.0 / 35.0 + 7.0 / 10.0 * phi + p2 / 3.0);
        let t12 = c * l * (11.0 / 210.0 + 11.0 / 120.0 * phi + p2 / 24.0);
        let t13 = c * (9.0 / 70.0 + 3.0 / 10.0 * phi + p2 / 6.0);
        let t14 = -c * l * (13.0 / 420.0 + 3.0 / 40.0 * phi + p2 / 24.0);
        let t22 = c * l2 * (1.0 / 105.0 + phi / 60.0 + p2 / 120.0);
        let t24 = -c * l2 * (1.0 / 140.0 + phi / 60.0 + p2 / 120.0);
        // Rotary inertia ρI ∫ N_θᵀ N_θ.
        let c = self.rotary / ((1.0 + phi) * (1.0 + phi) * l);
        let r11 = c * 6.0 / 5.0;
        let r12 = c * l * (1.0 / 10.0 - phi / 2.0);
        let r22 = c * l2 * (2.0 / 15.0 + phi / 6.0 + p2 / 3.0);
        let r24 = c * l2 * (-1.0 / 30.0 - phi / 6.0 + p2 / 6.0);
        let mass = [
            [t11 + r11, t12 + r12, t13 - r11, t14 + r12],
            [t12 + r12, t22 + r22, -t14 - r12, t24 + r24],
            [t13 - r11, -t14 - r12, t11 + r11, -t12 - r12],
            [t14 + r12, t24 + r24, -t12 - r12, t22 + r22],
        ];
        (stiffness, mass)
    }
}

/// What Vlasov's thin-walled theory adds to the centroid beam: the shear
/// centre off the axis and the warping of the section. A rail's shear centre
/// lies well below its centroid (CHN60: 36 mm), and at the pinned–pinned
/// span its lateral and torsional modes are coupled through it and stiffened
/// by warping: the 0.6 m solid rail's pair is 500.8 / 826.3 Hz, the centroid
/// beam's 561.6 / 631 Hz (`rail_solid` tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarpingSection {
    /// Warping constant Γ, m⁶ (bimoment stiffness E Γ).
    pub warping_constant: f64,
    /// From the beam axis (the centroid) to the shear centre, global axes, m.
    pub shear_centre_offset: DVec3,
}

/// Degrees of freedom of one warping element: the two nodes' six, then the
/// rate of twist φ′ at node a and at node b.
pub const WARPING_ELEMENT_DOFS: usize = ELEMENT_DOFS + 2;

/// Stiffness and consistent mass of the warping beam from `a` to `b`, 14 × 14
/// (`WARPING_ELEMENT_DOFS`): the Timoshenko element's bending and shear taken
/// about the shear centre, St-Venant and warping torsion of a cubic twist,
/// and the inertia of the section at its centroid.
///
/// The strain energy ½∫[EA u′² + EI θ′² + κGA (v_s′ − θ)² + GJ φ′² + EΓ φ″²]
/// (both bending planes) is Timoshenko's in the shear centre's displacements
/// v_s = v − z_s φ, w_s = w + y_s φ, and the transverse shear acts there; the
/// kinetic energy ½∫ρ[A(u̇² + v̇² + ẇ²) + I θ̇² + I_p φ̇² + Γ φ̇′²] is the
/// centroid's. So the nodes keep the centroid beam's DOFs and the warping
/// DOFs join them; the stiffness is the exact Timoshenko one in (v_s, w_s)
/// plus the Hermite-cubic torsion, and the mass is integrated (4-point
/// Gauss, exact) over the same shape functions. With no offset it is the
/// Timoshenko element plus the warping torsion (tested).
pub fn warping_element(
    a: DVec3,
    b: DVec3,
    lateral_axis: DVec3,
    section: &BeamSection,
    warping: &WarpingSection,
    material: &Material,
) -> Result<BeamElement, BeamError> {
    validate(section, material)?;
    let (gamma, offset) = (warping.warping_constant, warping.shear_centre_offset);
    if !(gamma.is_finite() && gamma >= 0.0) {
        return Err(BeamError::InvalidProperty { name: "warping_constant", value: gamma });
    }
    if !offset.is_finite() {
        return Err(BeamError::InvalidProperty { name: "shear_centre_offset", value: offset.length() });
    }
    let (length, frame) = local_frame(a, b, lateral_axis)?;
    let centre = DVec2::new(offset.dot(frame[1]), offset.dot(frame[2]));
    let (k_local, m_local) = warping_local_matrices(length, section, gamma, centre, material);
    let mut t = Mat::<f64>::zeros(WARPING_ELEMENT_DOFS, WARPING_ELEMENT_DOFS);
    let rotation = rotation(&frame);
    for i in 0..ELEMENT_DOFS {
        for j in 0..ELEMENT_DOFS {
            t[(i, j)] = rotation[(i, j)];
        }
    }
    // The rates of twist are about the element's own axis: scalars.
    t[(12, 12)] = 1.0;
    t[(13, 13)] = 1.0;
    Ok(BeamElement { stiffness: to_global(&k_local, &t), mass: to_global(&m_local, &t) })
}

/// Each bending plane's DOFs (displacement, rotation at node a, then at b) in
/// the local order, with the rotation's sign against the plane's θ = v′ − γ:
/// lateral (v, θz); vertical (w, −θy), a positive θy tilting x towards −z.
const LATERAL_PLANE: ([usize; 4], [f64; 4]) = ([1, 5, 7, 11], [1.0; 4]);
const VERTICAL_PLANE: ([usize; 4], [f64; 4]) = ([2, 4, 8, 10], [1.0, -1.0, 1.0, -1.0]);

/// Local DOF order of the warping element: (u, v, w, θx, θy, θz) at a and at
/// b, then φ′ at a and at b.
const TWIST: [usize; 4] = [3, 12, 9, 13];

/// Local 14 × 14 stiffness and mass of the warping beam with its shear centre
/// at `centre` = (y_s, z_s) from the centroid in the element's (y, z) axes.
fn warping_local_matrices(
    length: f64,
    section: &BeamSection,
    gamma: f64,
    centre: DVec2,
    material: &Material,
) -> ([[f64; 14]; 14], [[f64; 14]; 14]) {
    const N: usize = WARPING_ELEMENT_DOFS;
    let (e, g, rho) = (material.youngs_modulus, material.shear_modulus(), material.density);
    let s = section;
    let l = length;
    let (lateral, vertical) = bending_planes(section, material);

    // Stiffness in the shear centre's displacements (v_s, w_s in place of v, w).
    let mut k_s = [[0.0; N]; N];
    let rod = e * s.area / l;
    for (i, j, sign) in [(0, 0, 1.0), (0, 6, -1.0), (6, 0, -1.0), (6, 6, 1.0)] {
        k_s[i][j] += sign * rod;
    }
    let mut add = |sub: &[[f64; 4]; 4], dofs: [usize; 4], signs: [f64; 4]| {
        for i in 0..4 {
            for j in 0..4 {
                k_s[dofs[i]][dofs[j]] += signs[i] * signs[j] * sub[i][j];
            }
        }
    };
    add(&lateral.matrices(l).0, LATERAL_PLANE.0, LATERAL_PLANE.1);
    add(&vertical.matrices(l).0, VERTICAL_PLANE.0, VERTICAL_PLANE.1);
    let (ew, gj, l2, l3) = (e * gamma, g * s.torsion_constant, l * l, l * l * l);
    let warping = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l2, -6.0 * l, 2.0 * l2],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l2, -6.0 * l, 4.0 * l2],
    ]
    .map(|row| row.map(|x| ew * x / l3));
    let st_venant = [
        [36.0, 3.0 * l, -36.0, 3.0 * l],
        [3.0 * l, 4.0 * l2, -3.0 * l, -l2],
        [-36.0, -3.0 * l, 36.0, -3.0 * l],
        [3.0 * l, -l2, -3.0 * l, 4.0 * l2],
    ]
    .map(|row| row.map(|x| gj * x / (30.0 * l)));
    add(&warping, TWIST, [1.0; 4]);
    add(&st_venant, TWIST, [1.0; 4]);

    // Each field of the element as a row over the 14 local DOFs at ξ = x/L.
    let (ys, zs) = (centre.x, centre.y);
    let fields = |xi: f64| -> [[f64; N]; 7] {
        let mut out = [[0.0; N]; 7];
        let [u, v, w, rot_z, rot_y, twist, rate] = &mut out;
        u[0] = 1.0 - xi;
        u[6] = xi;
        // φ by Hermite cubics of (φ, φ′) at both ends, and φ′.
        let h = hermite(xi, l);
        let dh = hermite_slope(xi, l);
        for (k, &d) in TWIST.iter().enumerate() {
            twist[d] += h[k];
            rate[d] += dh[k];
        }
        // v = v_s + z_s φ with v_s from the lateral plane's (v_s, θz) at the nodes,
        // v_s,i = v_i − z_s θx,i; likewise w = w_s − y_s φ, w_s,i = w_i + y_s θx,i.
        let plane = |p: &BendingPlane, (dofs, signs): ([usize; 4], [f64; 4]), shift: f64| {
            let (displacement, rotation) = p.shape(xi, l);
            let (mut d_row, mut r_row) = ([0.0; N], [0.0; N]);
            for k in 0..4 {
                d_row[dofs[k]] += signs[k] * displacement[k];
                r_row[dofs[k]] += signs[k] * rotation[k];
            }
            for (k, x) in [3, 9].into_iter().enumerate() {
                d_row[x] += shift * displacement[2 * k];
                r_row[x] += shift * rotation[2 * k];
            }
            (d_row, r_row)
        };
        (*v, *rot_z) = plane(&lateral, LATERAL_PLANE, -zs);
        (*w, *rot_y) = plane(&vertical, VERTICAL_PLANE, ys);
        for d in 0..N {
            v[d] += zs * twist[d];
            w[d] -= ys * twist[d];
        }
        out
    };
    let inertia = [
        rho * s.area,
        rho * s.area,
        rho * s.area,
        rho * s.i_lateral,
        rho * s.i_vertical,
        rho * s.polar_inertia,
        rho * gamma,
    ];
    let mut m = [[0.0; N]; N];
    for (xi, weight) in gauss4_unit() {
        for (field, &density) in fields(xi).iter().zip(&inertia) {
            for i in 0..N {
                for j in 0..N {
                    m[i][j] += weight * l * density * field[i] * field[j];
                }
            }
        }
    }

    // K = Tᵀ K_s T with (v_s, w_s) = (v − z_s θx, w + y_s θx) at each node.
    let mut t = [[0.0; N]; N];
    for (i, row) in t.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for (v, w, x) in [(1, 2, 3), (7, 8, 9)] {
        t[v][x] = -zs;
        t[w][x] = ys;
    }
    let mut k = [[0.0; N]; N];
    for i in 0..N {
        for j in 0..N {
            k[i][j] = (0..N).map(|p| t[p][i] * (0..N).map(|q| k_s[p][q] * t[q][j]).sum::<f64>()).sum();
        }
    }
    (k, m)
}

/// Hermite cubics on an element of length `l` for (f, f′) at ξ = 0 and ξ = 1.
fn hermite(xi: f64, l: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    [1.0 - 3.0 * x2 + 2.0 * x3, l * (xi - 2.0 * x2 + x3), 3.0 * x2 - 2.0 * x3, l * (x3 - x2)]
}

/// d/dx of [`hermite`].
fn hermite_slope(xi: f64, l: f64) -> [f64; 4] {
    let x2 = xi * xi;
    [(6.0 * x2 - 6.0 * xi) / l, 1.0 - 4.0 * xi + 3.0 * x2, (6.0 * xi - 6.0 * x2) / l, 3.0 * x2 - 2.0 * xi]
}

/// 4-point Gauss–Legendre on [0, 1] (exact to degree 7): (ξ, weight).
fn gauss4_unit() -> [(f64, f64); 4] {
    let (a, b) = ((3.0 / 7.0 - 2.0 / 7.0 * 1.2f64.sqrt()).sqrt(), (3.0 / 7.0 + 2.0 / 7.0 * 1.2f64.sqrt()).sqrt());
    let (wa, wb) = ((18.0 + 30f64.sqrt()) / 36.0, (18.0 - 30f64.sqrt()) / 36.0);
    [(-b, wb), (-a, wa), (a, wa), (b, wb)].map(|(x, w)| (0.5 * (1.0 + x), 0.5 * w))
}

impl BendingPlane {
    /// The static shape functions of (v₁, θ₁, v₂, θ₂) at ξ = x/L: the
    /// displacement's (cubic) and the rotation's (quadratic), from which
    /// `matrices` is integrated in closed form (Przemieniecki §11).
    fn shape(&self, xi: f64, l: f64) -> ([f64; 4], [f64; 4]) {
        let phi = 12.0 * self.flexural / (self.shear * l * l);
        let c = 1.0 / (1.0 + phi);
        let (x2, x3) = (xi * xi, xi * xi * xi);
        let v = [
            c * (1.0 - 3.0 * x2 + 2.0 * x3 + phi * (1.0 - xi)),
            c * l * (xi - 2.0 * x2 + x3 + 0.5 * phi * (xi - x2)),
            c * (3.0 * x2 - 2.0 * x3 + phi * xi),
            c * l * (x3 - x2 + 0.5 * phi * (x2 - xi)),
        ];
        let theta = [
            c * 6.0 * (x2 - xi) / l,
            c * (1.0 - 4.0 * xi + 3.0 * x2 + phi * (1.0 - xi)),
            -c * 6.0 * (x2 - xi) / l,
            c * (3.0 * x2 - 2.0 * xi + phi * xi),
        ];
        (v, theta)
    }
}

/// Adds an N-DOF sub-problem into the local 12 × 12 matrices at `dofs`, with
/// each sub-problem DOF multiplied by `signs` (to flip rotation conventions).
fn scatter<const N: usize>(
    k: &mut [[f64; 12]; 12],
    m: &mut [[f64; 12]; 12],
    sub_k: &[[f64; N]; N],
    sub_m: &[[f64; N]; N],
    dofs: [usize; N],
    signs: [f64; N],
) {
    for i in 0..N {
        for j in 0..N {
            let sign = signs[i] * signs[j];
            k[dofs[i]][dofs[j]] += sign * sub_k[i][j];
            m[dofs[i]][dofs[j]] += sign * sub_m[i][j];
        }
    }
}

/// T with q_local = T q_global: the rows of each 3 × 3 block are the local
/// axes in global coordinates.
fn rotation(frame: &[DVec3; 3]) -> Mat<f64> {
    Mat::from_fn(ELEMENT_DOFS, ELEMENT_DOFS, |i, j| if i / 3 == j / 3 { frame[i % 3][j % 3] } else { 0.0 })
}

/// Tᵀ A T, symmetrised so that rounding leaves no asymmetry for the
/// symmetric eigen solvers downstream.
fn to_global<const N: usize>(local: &[[f64; N]; N], t: &Mat<f64>) -> Mat<f64> {
    let a = Mat::from_fn(N, N, |i, j| local[i][j]);
    let g = t.transpose() * &a * t;
    Mat::from_fn(N, N, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::solver::numerics::eigen::dense::generalized_symmetric;
    use faer::linalg::solvers::Solve;
    use faer::Side;
    use glam::DQuat;
    use std::f64::consts::PI;

    /// Angular frequency ω (rad/s) of the n-th flexural mode of a simply
    /// supported uniform Timoshenko beam, lower (flexural) branch.
    ///
    /// With w = W sin(kx), ψ = Ψ cos(kx), k = nπ/L (which satisfies w = 0 and
    /// ψ' = 0 at both ends), the equations ρA ẅ = κGA (w'' − ψ') and
    /// ρI ψ̈ = EI ψ'' + κGA (w' − ψ) give
    /// ρA ρI ω⁴ − [ρA (EI k² + κGA) + ρI κGA k²] ω² + κGA EI k⁴ = 0,
    /// whose two roots are the two spectra; the smaller is the flexural one.
    pub(crate) fn timoshenko_simply_supported_frequency(
        n: usize,
        length: f64,
        i: f64,
        area: f64,
        kappa: f64,
        material: &Material,
    ) -> f64 {
        let k = n as f64 * PI / length;
        let (ei, kga) = (material.youngs_modulus * i, kappa * material.shear_modulus() * area);
        let (rho_a, rho_i) = (material.density * area, material.density * i);
        let a = rho_a * rho_i;
        let b = rho_a * (ei * k * k + kga) + rho_i * kga * k * k;
        let c = kga * ei * k.powi(4);
        // Smaller root of a x² − b x + c, written without cancellation.
        let omega2 = 2.0 * c / (b + (b * b - 4.0 * a * c).sqrt());
        omega2.sqrt()
    }

    /// Angular frequency ω = (nπ/L)² √(E I / (ρ A)) of the n-th mode of a
    /// simply supported Euler–Bernoulli beam, rad/s.
    fn euler_bernoulli_simply_supported_frequency(
        n: usize,
        length: f64,
        i: f64,
        area: f64,
        material: &Material,
    ) -> f64 {
        (n as f64 * PI / length).powi(2) * (material.youngs_modulus * i / (material.density * area)).sqrt()
    }

    /// A 60 kg/m rail-like section (facts.md: CHN60 / 60E1 values rounded).
    fn rail_section() -> BeamSection {
        BeamSection {
            area: 7.7e-3,
            i_vertical: 3.2e-5,
            i_lateral: 5.2e-6,
            torsion_constant: 2.21e-6,
            polar_inertia: 3.2e-5 + 5.2e-6,
            shear_coefficient_vertical: 0.4,
            shear_coefficient_lateral: 0.55,
        }
    }

    /// Dense K and M of a straight beam from `a` to `b` cut into `elements`
    /// equal elements, nodes numbered from `a`.
    fn assemble_line(a: DVec3, b: DVec3, lateral: DVec3, elements: usize) -> (Mat<f64>, Mat<f64>) {
        let n = NODE_DOFS * (elements + 1);
        let mut k = Mat::<f64>::zeros(n, n);
        let mut m = Mat::<f64>::zeros(n, n);
        let node = |i: usize| a + (b - a) * (i as f64 / elements as f64);
        for e in 0..elements {
            let el = timoshenko_element(node(e), node(e + 1), lateral, &rail_section(), &Material::default()).unwrap();
            let offset = NODE_DOFS * e;
            for i in 0..ELEMENT_DOFS {
                for j in 0..ELEMENT_DOFS {
                    k[(offset + i, offset + j)] += el.stiffness[(i, j)];
                    m[(offset + i, offset + j)] += el.mass[(i, j)];
                }
            }
        }
        (k, m)
    }

    /// Global DOFs of the two end nodes restrained by pins: all translations,
    /// plus the global rotation `rx` when `torsion` (the beam must then lie
    /// along global x for it to be the torsion rotation).
    fn pinned_end_dofs(elements: usize, torsion: bool) -> Vec<usize> {
        let per_node: &[usize] = if torsion { &[0, 1, 2, 3] } else { &[0, 1, 2] };
        [0, elements].iter().flat_map(|&node| per_node.iter().map(move |&d| NODE_DOFS * node + d)).collect()
    }

    /// Eigenpairs of the problem with `fixed` DOFs removed; eigenvectors are
    /// returned expanded to all DOFs (zeros at the fixed ones).
    ///
    /// K is divided by c = max K_ii / M_ii (≈ the largest ω²) before the solve:
    /// faer 0.24.4's divide-and-conquer symmetric eigen solver (n ≥ 128) is
    /// not scale-invariant, and on these matrices (‖L⁻¹ K L⁻ᵀ‖ ≈ 1e12) it
    /// returned eigenpairs with residuals of 1e-4 ‖A‖ unless scaled to O(1).
    /// Every pair is checked against K φ = ω² M φ.
    fn constrained_modes(k: &Mat<f64>, m: &Mat<f64>, fixed: &[usize]) -> (Vec<f64>, Mat<f64>) {
        let free: Vec<usize> = (0..k.nrows()).filter(|d| !fixed.contains(d)).collect();
        let c = free.iter().map(|&d| k[(d, d)] / m[(d, d)]).fold(0.0, f64::max);
        let kf = Mat::from_fn(free.len(), free.len(), |i, j| k[(free[i], free[j])] / c);
        let mf = Mat::from_fn(free.len(), free.len(), |i, j| m[(free[i], free[j])]);
        let (scaled, phi) = generalized_symmetric(&kf, &mf).unwrap();
        let residual =
            &kf * &phi - &mf * &phi * Mat::from_fn(free.len(), free.len(), |i, j| if i == j { scaled[i] } else { 0.0 });
        let scale = kf.norm_l2() + mf.norm_l2() * scaled[free.len() - 1].abs();
        for mode in 0..free.len() {
            let r = residual.col(mode).norm_l2() / (scale * phi.col(mode).norm_l2());
            assert!(r < 1e-12, "eigenpair {mode} has relative residual {r:.1e}");
        }
        let mut full = Mat::<f64>::zeros(k.nrows(), free.len());
        for (r, &d) in free.iter().enumerate() {
            for c in 0..free.len() {
                full[(d, c)] = phi[(r, c)];
            }
        }
        (scaled.iter().map(|v| v * c).collect(), full)
    }

    /// Motion families of a beam along global x with lateral axis global y,
    /// as local DOF indices within a node.
    const AXIAL: &[usize] = &[0];
    const LATERAL: &[usize] = &[1, 5];
    const VERTICAL: &[usize] = &[2, 4];
    const TORSION: &[usize] = &[3];

    /// Angular frequencies of the modes of `family`, ascending. For a beam
    /// along x the families decouple: each mode's kinetic energy (φᵀ M φ = 1)
    /// must lie wholly in one family, which is checked.
    fn family_frequencies(values: &[f64], phi: &Mat<f64>, m: &Mat<f64>, family: &[usize]) -> Vec<f64> {
        let energy_in = |mode: usize, f: &[usize]| {
            let dofs: Vec<usize> = (0..m.nrows()).filter(|d| f.contains(&(d % NODE_DOFS))).collect();
            dofs.iter()
                .flat_map(|&i| dofs.iter().map(move |&j| (i, j)))
                .map(|(i, j)| phi[(i, mode)] * m[(i, j)] * phi[(j, mode)])
                .sum::<f64>()
        };
        let mut out = Vec::new();
        for (mode, &value) in values.iter().enumerate() {
            let fractions = [AXIAL, LATERAL, VERTICAL, TORSION].map(|f| energy_in(mode, f));
            assert!(fractions.iter().any(|&e| (e - 1.0).abs() < 1e-9), "mode {mode} mixes families: {fractions:?}");
            if energy_in(mode, family) > 0.5 {
                out.push(value.sqrt());
            }
        }
        out
    }

    fn relative_error(fe: f64, exact: f64) -> f64 {
        (fe - exact) / exact
    }

    /// Simply supported 1.5 m rail (shear halves the 5th vertical frequency
    /// against Euler–Bernoulli): the first five bending modes in each plane
    /// against the closed-form Timoshenko frequencies. The element's shear
    /// strain is constant per element, so where shear dominates the error
    /// falls only as h² (vertical 5th mode: +1.8 % with 20 elements, +0.45 %
    /// with 40, +0.11 % with 80); 60 elements put 12 per half-wave of the 5th
    /// mode. The consistent mass makes every FE frequency an upper bound.
    #[test]
    fn simply_supported_bending_matches_timoshenko_closed_form() {
        let (length, elements) = (1.5, 60);
        let (k, m) = assemble_line(DVec3::ZERO, DVec3::X * length, DVec3::Y, elements);
        let (values, phi) = constrained_modes(&k, &m, &pinned_end_dofs(elements, true));
        let s = rail_section();
        let material = Material::default();
        for (name, family, i, kappa) in [
            ("vertical", VERTICAL, s.i_vertical, s.shear_coefficient_vertical),
            ("lateral", LATERAL, s.i_lateral, s.shear_coefficient_lateral),
        ] {
            let fe = family_frequencies(&values, &phi, &m, family);
            for n in 1..=5 {
                let exact = timoshenko_simply_supported_frequency(n, length, i, s.area, kappa, &material);
                let eb = euler_bernoulli_simply_supported_frequency(n, length, i, s.area, &material);
                let err = relative_error(fe[n - 1], exact);
                println!(
                    "{name} n={n}: FE {:.2} Hz, Timoshenko {:.2} Hz (EB {:.2} Hz), error {:+.4} %",
                    fe[n - 1] / (2.0 * PI),
                    exact / (2.0 * PI),
                    eb / (2.0 * PI),
                    100.0 * err
                );
                assert!(err > -1e-9 && err < 5e-3, "{name} mode {n}: FE {} vs closed form {exact}", fe[n - 1]);
            }
        }
    }

    /// First torsion mode of the 1.5 m rail with twist fixed at both ends
    /// against ω = (π/L) √(G J / (ρ I_p)).
    #[test]
    fn first_torsion_mode_matches_closed_form() {
        let (length, elements) = (1.5, 20);
        let (k, m) = assemble_line(DVec3::ZERO, DVec3::X * length, DVec3::Y, elements);
        let (values, phi) = constrained_modes(&k, &m, &pinned_end_dofs(elements, true));
        let (s, material) = (rail_section(), Material::default());
        let exact =
            PI / length * (material.shear_modulus() * s.torsion_constant / (material.density * s.polar_inertia)).sqrt();
        let fe = family_frequencies(&values, &phi, &m, TORSION)[0];
        let err = relative_error(fe, exact);
        println!(
            "torsion n=1: FE {:.2} Hz, exact {:.2} Hz, error {:+.4} %",
            fe / (2.0 * PI),
            exact / (2.0 * PI),
            100.0 * err
        );
        assert!(err.abs() < 5e-3, "torsion: FE {fe} vs closed form {exact}");
    }

    /// A 100 m rail (slenderness L/r ≈ 1600 vertically) against the
    /// Euler–Bernoulli frequencies, first five modes in each plane.
    #[test]
    fn slender_beam_tends_to_euler_bernoulli() {
        let (length, elements) = (100.0, 20);
        let (k, m) = assemble_line(DVec3::ZERO, DVec3::X * length, DVec3::Y, elements);
        let (values, phi) = constrained_modes(&k, &m, &pinned_end_dofs(elements, true));
        let (s, material) = (rail_section(), Material::default());
        for (name, family, i) in [("vertical", VERTICAL, s.i_vertical), ("lateral", LATERAL, s.i_lateral)] {
            let fe = family_frequencies(&values, &phi, &m, family);
            for n in 1..=5 {
                let eb = euler_bernoulli_simply_supported_frequency(n, length, i, s.area, &material);
                let err = relative_error(fe[n - 1], eb);
                println!(
                    "EB {name} n={n}: FE {:.4} Hz, EB {:.4} Hz, error {:+.4} %",
                    fe[n - 1] / (2.0 * PI),
                    eb / (2.0 * PI),
                    100.0 * err
                );
                assert!(err.abs() < 5e-3, "{name} mode {n}: FE {} vs Euler–Bernoulli {eb}", fe[n - 1]);
            }
        }
    }

    /// The 1.5 m beam rotated to a skew axis, with its lateral axis rotated
    /// alike and given a component along the beam (which must be discarded),
    /// has the same spectrum as the beam along x. Ends pinned in all three
    /// translations (an orientation-free restraint), so one rigid twist remains.
    #[test]
    fn spectrum_is_invariant_under_rotation() {
        let (length, elements) = (1.5, 12);
        let q = DQuat::from_axis_angle(DVec3::new(0.3, -0.5, 0.8).normalize(), 1.1);
        let origin = DVec3::new(2.0, -1.0, 0.5);
        let (k0, m0) = assemble_line(DVec3::ZERO, DVec3::X * length, DVec3::Y, elements);
        let lateral = q * DVec3::new(0.4, 1.0, 0.0);
        let (k1, m1) = assemble_line(origin, origin + q * (DVec3::X * length), lateral, elements);
        let fixed = pinned_end_dofs(elements, false);
        let (aligned, _) = constrained_modes(&k0, &m0, &fixed);
        let (skew, _) = constrained_modes(&k1, &m1, &fixed);
        let largest = aligned[aligned.len() - 1];
        assert!(aligned[0].abs() < 1e-12 * largest && skew[0].abs() < 1e-12 * largest, "rigid twist expected");
        let mut worst: f64 = 0.0;
        for (a, s) in aligned.iter().zip(&skew).skip(1).take(30) {
            let err = relative_error(s.sqrt(), a.sqrt()).abs();
            worst = worst.max(err);
            assert!(err < 1e-8, "skew {} vs aligned {}", s.sqrt(), a.sqrt());
        }
        println!("rotation invariance: worst relative frequency difference over 30 modes {worst:.2e}");
    }

    /// One element fixed at `a`, loaded at `b` along its local axes (lateral
    /// axis canted 1/40 like the rails and not orthogonal to the element):
    /// the exact-stiffness element must reproduce the closed-form Timoshenko
    /// cantilever, δ = P L³/(3 E I) + P L/(κ G A), θ = P L²/(2 E I), and the
    /// rod results P L/(E A), T L/(G J), each along the right global direction.
    #[test]
    fn canted_cantilever_matches_closed_form() {
        let (a, b) = (DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.9, 2.6, 2.8));
        let cant = (1.0f64 / 40.0).atan();
        let x = (b - a).normalize();
        let lateral_input = DQuat::from_axis_angle(x, cant) * x.any_orthonormal_vector() + 0.3 * x;
        let (s, material) = (rail_section(), Material::default());
        let el = timoshenko_element(a, b, lateral_input, &s, &material).unwrap();
        let (length, [ex, ey, ez]) = local_frame(a, b, lateral_input).unwrap();
        let (e, g) = (material.youngs_modulus, material.shear_modulus());

        let free = Mat::from_fn(6, 6, |i, j| el.stiffness[(6 + i, 6 + j)]);
        let llt = free.llt(Side::Lower).unwrap();
        let tip = |force: DVec3, moment: DVec3| {
            let f = Mat::from_fn(6, 1, |i, _| if i < 3 { force[i] } else { moment[i - 3] });
            let u = llt.solve(&f);
            (DVec3::new(u[(0, 0)], u[(1, 0)], u[(2, 0)]), DVec3::new(u[(3, 0)], u[(4, 0)], u[(5, 0)]))
        };
        let p = 1.0e4;
        let cases = [
            // (load, moment, expected tip displacement, expected tip rotation)
            (
                ez * p,
                DVec3::ZERO,
                ez * (p * length.powi(3) / (3.0 * e * s.i_vertical)
                    + p * length / (s.shear_coefficient_vertical * g * s.area)),
                -ey * (p * length * length / (2.0 * e * s.i_vertical)),
            ),
            (
                ey * p,
                DVec3::ZERO,
                ey * (p * length.powi(3) / (3.0 * e * s.i_lateral)
                    + p * length / (s.shear_coefficient_lateral * g * s.area)),
                ez * (p * length * length / (2.0 * e * s.i_lateral)),
            ),
            (ex * p, DVec3::ZERO, ex * (p * length / (e * s.area)), DVec3::ZERO),
            (DVec3::ZERO, ex * p, DVec3::ZERO, ex * (p * length / (g * s.torsion_constant))),
        ];
        for (force, moment, expect_u, expect_theta) in cases {
            let (u, theta) = tip(force, moment);
            // One length scale for both: rotations enter as θ L.
            let scale = expect_u.length() + expect_theta.length() * length;
            assert!((u - expect_u).length() < 1e-10 * scale, "displacement {u} vs {expect_u}");
            assert!((theta - expect_theta).length() * length < 1e-10 * scale, "rotation {theta} vs {expect_theta}");
        }
    }

    /// A free skew element: exactly six zero-energy modes (K r = 0 for the
    /// three rigid translations and three rigid rotations, rank 6), and the
    /// mass matrix carries ρ A L in every translation and ρ I_p L in the twist.
    #[test]
    fn free_element_has_six_rigid_modes_and_correct_mass() {
        let (a, b) = (DVec3::new(0.2, -0.4, 1.0), DVec3::new(0.9, 0.1, 0.3));
        let (s, material) = (rail_section(), Material::default());
        let el = timoshenko_element(a, b, DVec3::new(0.0, 0.3, 1.0), &s, &material).unwrap();
        let length = (b - a).length();

        let values = el.stiffness.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let largest = values[ELEMENT_DOFS - 1];
        let zeros = values.iter().filter(|v| v.abs() < 1e-11 * largest).count();
        println!("free element: smallest |λ| non-rigid / λmax = {:.2e}", values[6] / largest);
        assert_eq!(zeros, 6, "stiffness eigenvalues {values:?}");

        let rigid = |translation: DVec3, rotation: DVec3| {
            Mat::from_fn(ELEMENT_DOFS, 1, |i, _| {
                let node = if i < NODE_DOFS { a } else { b };
                let u = translation + rotation.cross(node - a);
                if i % NODE_DOFS < 3 {
                    u[i % 3]
                } else {
                    rotation[i % 3]
                }
            })
        };
        let norm_k = el.stiffness.norm_l2();
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            for r in [rigid(axis, DVec3::ZERO), rigid(DVec3::ZERO, axis)] {
                let residual = (&el.stiffness * &r).norm_l2();
                assert!(residual < 1e-12 * norm_k * r.norm_l2(), "K r = {residual} for rigid mode {r:?}");
            }
            let r = rigid(axis, DVec3::ZERO);
            let mass = (r.transpose() * &el.mass * &r)[(0, 0)];
            let expect = material.density * s.area * length;
            assert!((mass - expect).abs() < 1e-12 * expect, "translational mass {mass} vs ρAL {expect}");
        }
        let twist = rigid(DVec3::ZERO, (b - a) / length);
        let twist_inertia = (twist.transpose() * &el.mass * &twist)[(0, 0)];
        let expect = material.density * s.polar_inertia * length;
        assert!((twist_inertia - expect).abs() < 1e-12 * expect, "twist inertia {twist_inertia} vs ρ I_p L {expect}");
    }

    #[test]
    fn bad_input_is_an_error() {
        let (s, material) = (rail_section(), Material::default());
        let (a, b) = (DVec3::ZERO, DVec3::X);
        assert_eq!(timoshenko_element(a, a, DVec3::Y, &s, &material).unwrap_err(), BeamError::ZeroLength(a));
        assert!(matches!(
            timoshenko_element(a, DVec3::new(f64::NAN, 0.0, 0.0), DVec3::Y, &s, &material),
            Err(BeamError::NonFiniteNode { .. })
        ));
        for lateral in [DVec3::X * -2.0, DVec3::ZERO, DVec3::new(1.0, 1e-9, 0.0), DVec3::new(0.0, f64::INFINITY, 0.0)] {
            assert!(
                matches!(timoshenko_element(a, b, lateral, &s, &material), Err(BeamError::LateralAxisParallel { .. })),
                "lateral {lateral}"
            );
        }
        let bad_area = BeamSection { area: -1.0, ..s };
        assert_eq!(
            timoshenko_element(a, b, DVec3::Y, &bad_area, &material).unwrap_err(),
            BeamError::InvalidProperty { name: "area", value: -1.0 }
        );
        let nan_kappa = BeamSection { shear_coefficient_lateral: f64::NAN, ..s };
        assert!(matches!(
            timoshenko_element(a, b, DVec3::Y, &nan_kappa, &material),
            Err(BeamError::InvalidProperty { name: "shear_coefficient_lateral", .. })
        ));
        let no_density = Material { density: 0.0, ..material };
        assert!(matches!(
            timoshenko_element(a, b, DVec3::Y, &s, &no_density),
            Err(BeamError::InvalidProperty { name: "density", .. })
        ));
    }

    /// CHN60's warping constant and shear centre (`section_warping`: Γ = 17 211 cm⁶, 36.2 mm below
    /// the centroid), rounded.
    fn chn60_warping() -> WarpingSection {
        WarpingSection { warping_constant: 1.72e-8, shear_centre_offset: DVec3::new(0.0, 0.0, -0.0362) }
    }

    /// With the shear centre on the axis the warping element is the Timoshenko element plus the
    /// warping torsion: the bending and axial blocks of both matrices equal the closed-form ones,
    /// the mass here integrated numerically from the shape functions (an independent check of
    /// both), and the twist has no coupling to them.
    #[test]
    fn warping_element_without_offset_is_timoshenko_outside_the_twist() {
        let (a, b) = (DVec3::new(0.1, -0.2, 0.3), DVec3::new(0.17, -0.16, 0.31));
        let lateral = DVec3::new(0.2, 1.0, -0.1);
        let (s, material) = (rail_section(), Material::default());
        let centred = WarpingSection { shear_centre_offset: DVec3::ZERO, ..chn60_warping() };
        let plain = timoshenko_element(a, b, lateral, &s, &material).unwrap();
        let warped = warping_element(a, b, lateral, &s, &centred, &material).unwrap();
        let (_, frame) = local_frame(a, b, lateral).unwrap();
        // Rotations about the element axis at either node, in global axes: the twist DOFs.
        let twist = |m: &Mat<f64>, i: usize, j: usize| -> f64 {
            (0..3)
                .map(|p| (0..3).map(|q| frame[0][p] * m[(6 * i + 3 + p, 6 * j + 3 + q)] * frame[0][q]).sum::<f64>())
                .sum()
        };
        for (name, p, w) in [("stiffness", &plain.stiffness, &warped.stiffness), ("mass", &plain.mass, &warped.mass)] {
            // Remove each matrix's own twist part, then compare the rest.
            let strip = |m: &Mat<f64>| {
                let mut out = m.subrows(0, ELEMENT_DOFS).subcols(0, ELEMENT_DOFS).to_owned();
                for i in 0..2 {
                    for j in 0..2 {
                        let t = twist(m, i, j);
                        for p in 0..3 {
                            for q in 0..3 {
                                out[(6 * i + 3 + p, 6 * j + 3 + q)] -= frame[0][p] * t * frame[0][q];
                            }
                        }
                    }
                }
                out
            };
            let (ps, ws) = (strip(p), strip(w));
            let error = (&ps - &ws).norm_max() / ps.norm_max();
            assert!(error < 1e-12, "{name}: relative difference {error:e}");
        }
        // The twist block: Hermite torsion, St-Venant plus warping; a rigid twist costs nothing.
        let rigid = Mat::from_fn(WARPING_ELEMENT_DOFS, 1, |i, _| match i {
            3..=5 => frame[0][i - 3],
            9..=11 => frame[0][i - 9],
            _ => 0.0,
        });
        let force = &warped.stiffness * &rigid;
        assert!(force.norm_max() < 1e-9 * warped.stiffness.norm_max(), "{:e}", force.norm_max());
    }

    /// Pinned–pinned (translations and twist held at the ends, warping free) 0.6 m rail in 12
    /// elements, the model's 50 mm: the lateral and torsional modes of the first half-wave
    /// against the closed form of the same theory. With v_s = V sin kx, θ = Θ cos kx,
    /// φ = Φ sin kx (k = π/L) the energies above give, per unit of ∫sin², the 3 × 3 pencil
    ///   K = [[κGA k², −κGA k, 0], [−κGA k, EI k² + κGA, 0], [0, 0, GJ k² + EΓ k⁴]],
    ///   M = [[ρA, 0, ρA z_s], [0, ρI, 0], [ρA z_s, 0, ρ(A z_s² + I_p + Γ k²)]],
    /// coupled only through the mass (the centroid moves by z_s φ beside the shear centre).
    #[test]
    fn pinned_pinned_lateral_torsion_matches_the_vlasov_closed_form() {
        let (length, elements) = (0.6, 12);
        let (s, material, warping) = (rail_section(), Material::default(), chn60_warping());
        let nodes = elements + 1;
        let n = 6 * nodes + nodes;
        let (mut k, mut m) = (Mat::<f64>::zeros(n, n), Mat::<f64>::zeros(n, n));
        for e in 0..elements {
            let x = |i: usize| DVec3::X * (length * i as f64 / elements as f64);
            let el = warping_element(x(e), x(e + 1), DVec3::Y, &s, &warping, &material).unwrap();
            let dofs: Vec<usize> = (6 * e..6 * e + 12).chain([6 * nodes + e, 6 * nodes + e + 1]).collect();
            for (i, &di) in dofs.iter().enumerate() {
                for (j, &dj) in dofs.iter().enumerate() {
                    k[(di, dj)] += el.stiffness[(i, j)];
                    m[(di, dj)] += el.mass[(i, j)];
                }
            }
        }
        let fixed: Vec<usize> = [0, elements].iter().flat_map(|&node| (0..4).map(move |d| 6 * node + d)).collect();
        let (values, phi) = constrained_modes(&k, &m, &fixed);
        // Lateral–torsional modes: kinetic energy in v, θx, θz and the warping DOFs.
        let family = |d: usize| d >= 6 * nodes || [1, 3, 5].contains(&(d % 6));
        let fe: Vec<f64> = (0..values.len())
            .filter(|&mode| {
                let energy: f64 = (0..n)
                    .filter(|&i| family(i))
                    .flat_map(|i| (0..n).filter(|&j| family(j)).map(move |j| (i, j)))
                    .map(|(i, j)| phi[(i, mode)] * m[(i, j)] * phi[(j, mode)])
                    .sum();
                energy > 0.5
            })
            .map(|mode| values[mode].sqrt() / (2.0 * PI))
            .take(2)
            .collect();
        let (e, g, rho) = (material.youngs_modulus, material.shear_modulus(), material.density);
        let (kw, zs) = (PI / length, warping.shear_centre_offset.z);
        let kga = s.shear_coefficient_lateral * g * s.area;
        let closed_k = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) => kga * kw * kw,
            (0, 1) | (1, 0) => -kga * kw,
            (1, 1) => e * s.i_lateral * kw * kw + kga,
            (2, 2) => g * s.torsion_constant * kw * kw + e * warping.warping_constant * kw.powi(4),
            _ => 0.0,
        });
        let closed_m = Mat::from_fn(3, 3, |i, j| match (i, j) {
            (0, 0) => rho * s.area,
            (0, 2) | (2, 0) => rho * s.area * zs,
            (1, 1) => rho * s.i_lateral,
            (2, 2) => rho * (s.area * zs * zs + s.polar_inertia + warping.warping_constant * kw * kw),
            _ => 0.0,
        });
        let (exact, _) = generalized_symmetric(&closed_k, &closed_m).unwrap();
        for (mode, (&f, &w2)) in fe.iter().zip(&exact).enumerate() {
            let exact = w2.sqrt() / (2.0 * PI);
            let err = relative_error(f, exact);
            println!(
                "lateral-torsional mode {mode}: FE {f:.2} Hz, closed form {exact:.2} Hz, error {:+.4} %",
                100.0 * err
            );
            assert!(err > -1e-9 && err < 5e-3, "mode {mode}: FE {f} Hz against {exact} Hz");
        }
    }
}
