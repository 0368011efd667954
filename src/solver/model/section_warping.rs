//! Saint-Venant warping of a cross-section on its [`SectionMesh`]: the torsion
//! constant, the shear centre and the warping constant that a beam model of
//! the rail needs and that the outline alone (polygon integrals) does not give.
//!
//! The warping function ω about the centroid solves ∇²ω = 0 in the section with
//! ∂ω/∂n = z n_y − y n_z on the outline (traction-free sides); in weak form
//! ∫∇ω·∇v dA = ∫(z ∂v/∂y − y ∂v/∂z) dA, solved with the mesh's quadratic
//! triangles, ω fixed at one node and then shifted to zero mean. From it:
//! - J = ∫(y² + z² + y ∂ω/∂z − z ∂ω/∂y) dA;
//! - the shear centre (Trefftz): the pole P for which the warping function
//!   ω_P = ω − z_P y + y_P z has no product with y or z, i.e. twisting about P
//!   is uncoupled from bending;
//! - the warping constant Γ = ∫ω_P² dA (ω_P of zero mean).

use faer::prelude::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::Col;
use glam::DVec2;

use crate::solver::model::section_mesh::SectionMesh;

/// What the warping solve gives, SI units; positions in the profile frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarpingProperties {
    pub area: f64,
    pub centroid: DVec2,
    /// Saint-Venant torsion constant J, m⁴.
    pub torsion_constant: f64,
    /// Shear centre (y, z), m.
    pub shear_centre: DVec2,
    /// Warping constant Γ about the shear centre, m⁶.
    pub warping_constant: f64,
}

#[derive(Debug, thiserror::Error)]
#[error("section warping solve failed: {0}")]
pub struct WarpingError(String);

/// Solves the warping function on `mesh`.
pub fn warping_properties(mesh: &SectionMesh) -> Result<WarpingProperties, WarpingError> {
    let area = mesh.integrate(|_| 1.0);
    let centroid = DVec2::new(mesh.integrate(|p| p.x), mesh.integrate(|p| p.y)) / area;
    let n = mesh.nodes.len();
    // Unknowns: every node but node 0 (ω = 0 there removes the constant).
    let unknown = |i: usize| i.checked_sub(1);
    let mut triplets = Vec::new();
    let mut load = vec![0.0; n];
    for t in 0..mesh.triangles.len() {
        let nodes = mesh.triangles[t];
        for p in mesh.points(t) {
            let r = p.position - centroid;
            for a in 0..6 {
                load[nodes[a]] += p.weight * (r.y * p.gradient[a].x - r.x * p.gradient[a].y);
                let Some(row) = unknown(nodes[a]) else { continue };
                for (&node, gradient) in nodes.iter().zip(&p.gradient) {
                    if let Some(col) = unknown(node) {
                        triplets.push(Triplet::new(row, col, p.weight * p.gradient[a].dot(*gradient)));
                    }
                }
            }
        }
    }
    let fail = |e: &dyn std::fmt::Debug| WarpingError(format!("{e:?}"));
    let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(n - 1, n - 1, &triplets).map_err(|e| fail(&e))?;
    let lu = matrix.sp_lu().map_err(|e| fail(&e))?;
    let solution = lu.solve(Col::<f64>::from_fn(n - 1, |i| load[i + 1]));
    let omega: Vec<f64> = (0..n).map(|i| unknown(i).map_or(0.0, |k| solution[k])).collect();

    // Integrals over the mesh of ω, its gradient and the centroidal coordinates.
    let (mut w, mut wy, mut wz, mut ww) = (0.0, 0.0, 0.0, 0.0);
    let (mut yy, mut zz, mut yz, mut twist) = (0.0, 0.0, 0.0, 0.0);
    for t in 0..mesh.triangles.len() {
        let nodes = mesh.triangles[t];
        for p in mesh.points(t) {
            let r = p.position - centroid;
            let value: f64 = (0..6).map(|a| p.shape[a] * omega[nodes[a]]).sum();
            let grad: DVec2 = (0..6).map(|a| omega[nodes[a]] * p.gradient[a]).sum();
            let dw = p.weight;
            w += dw * value;
            wy += dw * value * r.x;
            wz += dw * value * r.y;
            ww += dw * value * value;
            yy += dw * r.x * r.x;
            zz += dw * r.y * r.y;
            yz += dw * r.x * r.y;
            twist += dw * (r.x * grad.y - r.y * grad.x);
        }
    }
    // ∫ω_P y = ∫ω y − z_P ∫y² + y_P ∫yz = 0 and ∫ω_P z = ∫ω z − z_P ∫yz + y_P ∫z² = 0,
    // with ω of zero mean (its products with y and z do not change: they have zero mean too).
    let det = -yy * zz + yz * yz;
    let z_p = (-wy * zz + wz * yz) / det;
    let y_p = (-yy * wz + yz * wy) / det;
    let mean = w / area;
    // ∫(ω_P − mean)² with ω_P = ω − z_P y + y_P z, expanded.
    let warping_constant =
        ww - area * mean * mean + z_p * z_p * yy + y_p * y_p * zz - 2.0 * z_p * y_p * yz - 2.0 * z_p * wy
            + 2.0 * y_p * wz;
    Ok(WarpingProperties {
        area,
        centroid,
        torsion_constant: yy + zz + twist,
        shear_centre: centroid + DVec2::new(y_p, z_p),
        warping_constant,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::model::section::RailProfile;

    fn symmetric(half: &[(f64, f64)]) -> RailProfile {
        // `half`: the right half from the bottom centre to the top centre (both on y = 0).
        let mut outline: Vec<DVec2> = half.iter().map(|&(y, z)| DVec2::new(y, z)).collect();
        outline.extend(half[1..half.len() - 1].iter().rev().map(|&(y, z)| DVec2::new(-y, z)));
        RailProfile::from_outline("test", outline).unwrap()
    }

    /// A rectangle's J against the Saint-Venant series (closed form), and its
    /// shear centre at the centroid (double symmetry; the mesh is symmetric
    /// about y only, so this holds to the discretisation only).
    #[test]
    fn rectangle_torsion_constant_equals_the_saint_venant_series() {
        let (b, h) = (0.04, 0.1);
        let box_section = symmetric(&[(0.0, 0.0), (b / 2.0, 0.0), (b / 2.0, h), (0.0, h)]);
        let p = warping_properties(&SectionMesh::new(&box_section, 0.004).unwrap()).unwrap();
        let series = crate::solver::model::section::tests::rectangle_torsion_series(h, b);
        assert!((p.torsion_constant - series).abs() < 1e-4 * series, "J {} vs {series}", p.torsion_constant);
        assert!((p.shear_centre - p.centroid).length() < 1e-6 * h, "{:?} vs {:?}", p.shear_centre, p.centroid);
    }

    /// A thin-walled I with unequal flanges against thin-walled beam theory
    /// (closed form): the shear centre divides the flanges' distance h in the
    /// ratio of their lateral second moments, e₁ = h I₂/(I₁ + I₂) from the
    /// wide flange, and Γ = h² I₁ I₂/(I₁ + I₂). Walls are 1/30 of the depth,
    /// so thin-wall theory is good to about that order.
    #[test]
    fn monosymmetric_i_shear_centre_and_warping_equal_thin_walled_theory() {
        let t = 0.01;
        let (b1, b2, h) = (0.2, 0.1, 0.3); // top flange, bottom flange, centre-line distance
        let half = [
            (0.0, 0.0),
            (b2 / 2.0, 0.0),
            (b2 / 2.0, t),
            (t / 2.0, t),
            (t / 2.0, h),
            (b1 / 2.0, h),
            (b1 / 2.0, h + t),
            (0.0, h + t),
        ];
        let p = warping_properties(&SectionMesh::new(&symmetric(&half), 0.005).unwrap()).unwrap();
        let (i1, i2) = (t * b1.powi(3) / 12.0, t * b2.powi(3) / 12.0);
        let top_flange = h + t / 2.0;
        let e1 = h * i2 / (i1 + i2);
        let gamma = h * h * i1 * i2 / (i1 + i2);
        let measured = top_flange - p.shear_centre.y;
        assert!(p.shear_centre.x.abs() < 1e-12);
        assert!((measured - e1).abs() < 0.03 * e1, "shear centre {measured} m below the top flange, theory {e1}");
        assert!((p.warping_constant - gamma).abs() < 0.05 * gamma, "Γ {} vs {gamma}", p.warping_constant);
    }

    /// CHN60: J by this warping solve against the Prandtl stress function on
    /// a finite-difference grid (`RailProfile::torsion_constant`), two
    /// independent methods.
    #[test]
    fn chn60_torsion_constant_agrees_with_the_prandtl_solve() {
        let profile = RailProfile::chn60().unwrap();
        let prandtl = profile.properties().unwrap().torsion_constant;
        let p = warping_properties(&SectionMesh::new(&profile, 0.003).unwrap()).unwrap();
        assert!((p.torsion_constant - prandtl).abs() < 5e-3 * prandtl, "J {} vs {prandtl}", p.torsion_constant);
        eprintln!(
            "CHN60: J {:.2} cm⁴, shear centre {:.1} mm below the centroid, Γ {:.1} cm⁶",
            p.torsion_constant * 1e8,
            (p.centroid.y - p.shear_centre.y) * 1e3,
            p.warping_constant * 1e12
        );
    }
}
