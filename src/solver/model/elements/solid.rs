//! Quadratic isoparametric solid elements for the wheelset: the 20-node
//! serendipity hexahedron and the 15-node wedge (ABAQUS C3D20 / C3D15 node
//! order), with consistent mass and full integration.
//!
//! Quadratic elements follow the curved wheel profile with few elements and do
//! not lock in bending, so the wheel's bending modes converge on coarse meshes.
//! Wedges fill the axis and other regions that a structured hex mesh cannot.
//! DOF order: (ux, uy, uz) per node, nodes in element order.

use faer::Mat;
use glam::{DMat3, DVec3};

use crate::solver::scenario::material::Material;

/// Which quadratic solid element.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SolidElementKind {
    /// 20-node serendipity hexahedron (C3D20).
    Hex20,
    /// 15-node wedge / triangular prism (C3D15).
    Wedge15,
}

/// Stiffness and consistent mass of one element, both 3·nodes square.
#[derive(Clone, Debug)]
pub struct SolidElement {
    pub stiffness: Mat<f64>,
    pub mass: Mat<f64>,
}

/// Why an element's matrices could not be formed.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SolidError {
    #[error("{kind:?} element needs {expected} nodes, got {got}")]
    NodeCount { kind: SolidElementKind, expected: usize, got: usize },
    #[error(
        "{kind:?} element is inverted or distorted: Jacobian determinant {determinant:e} \
         at integration point {point} (reference coordinates {reference:?})"
    )]
    Distorted { kind: SolidElementKind, determinant: f64, point: usize, reference: [f64; 3] },
}

/// Largest node count of the kinds here; sizes the shape-function buffers.
const MAX_NODES: usize = 20;

/// Hex20 reference coordinates (ξ, η, ζ) ∈ [−1, 1]³ in C3D20 order.
const HEX20_REFERENCE: [DVec3; 20] = [
    DVec3::new(-1.0, -1.0, -1.0),
    DVec3::new(1.0, -1.0, -1.0),
    DVec3::new(1.0, 1.0, -1.0),
    DVec3::new(-1.0, 1.0, -1.0),
    DVec3::new(-1.0, -1.0, 1.0),
    DVec3::new(1.0, -1.0, 1.0),
    DVec3::new(1.0, 1.0, 1.0),
    DVec3::new(-1.0, 1.0, 1.0),
    DVec3::new(0.0, -1.0, -1.0),
    DVec3::new(1.0, 0.0, -1.0),
    DVec3::new(0.0, 1.0, -1.0),
    DVec3::new(-1.0, 0.0, -1.0),
    DVec3::new(0.0, -1.0, 1.0),
    DVec3::new(1.0, 0.0, 1.0),
    DVec3::new(0.0, 1.0, 1.0),
    DVec3::new(-1.0, 0.0, 1.0),
    DVec3::new(-1.0, -1.0, 0.0),
    DVec3::new(1.0, -1.0, 0.0),
    DVec3::new(1.0, 1.0, 0.0),
    DVec3::new(-1.0, 1.0, 0.0),
];

/// Wedge15 reference coordinates (ξ, η, ζ) in C3D15 order: (ξ, η) on the unit
/// triangle (corners (0,0), (1,0), (0,1)), ζ ∈ [−1, 1] through the thickness.
const WEDGE15_REFERENCE: [DVec3; 15] = [
    DVec3::new(0.0, 0.0, -1.0),
    DVec3::new(1.0, 0.0, -1.0),
    DVec3::new(0.0, 1.0, -1.0),
    DVec3::new(0.0, 0.0, 1.0),
    DVec3::new(1.0, 0.0, 1.0),
    DVec3::new(0.0, 1.0, 1.0),
    DVec3::new(0.5, 0.0, -1.0),
    DVec3::new(0.5, 0.5, -1.0),
    DVec3::new(0.0, 0.5, -1.0),
    DVec3::new(0.5, 0.0, 1.0),
    DVec3::new(0.5, 0.5, 1.0),
    DVec3::new(0.0, 0.5, 1.0),
    DVec3::new(0.0, 0.0, 0.0),
    DVec3::new(1.0, 0.0, 0.0),
    DVec3::new(0.0, 1.0, 0.0),
];

/// Hex20 faces, corners counter-clockwise seen from outside (outward normal by
/// the right-hand rule), then the mid-edge nodes in the same order.
const HEX20_FACES: [&[usize]; 6] = [
    &[0, 3, 2, 1, 11, 10, 9, 8],
    &[4, 5, 6, 7, 12, 13, 14, 15],
    &[0, 1, 5, 4, 8, 17, 12, 16],
    &[1, 2, 6, 5, 9, 18, 13, 17],
    &[2, 3, 7, 6, 10, 19, 14, 18],
    &[3, 0, 4, 7, 11, 16, 15, 19],
];

/// Wedge15 faces in the same convention: two 6-node triangles, three 8-node quads.
const WEDGE15_FACES: [&[usize]; 5] = [
    &[0, 2, 1, 8, 7, 6],
    &[3, 4, 5, 9, 10, 11],
    &[0, 1, 4, 3, 6, 13, 9, 12],
    &[1, 2, 5, 4, 7, 14, 10, 13],
    &[2, 0, 3, 5, 8, 12, 11, 14],
];

/// Wedge triangle edges (corner pairs) in the order of their mid-edge nodes.
const WEDGE_TRIANGLE_EDGES: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

impl SolidElementKind {
    pub const fn node_count(self) -> usize {
        match self {
            SolidElementKind::Hex20 => 20,
            SolidElementKind::Wedge15 => 15,
        }
    }

    /// Reference (natural) coordinates of the nodes, in node order; a mesh
    /// generator maps these to place the mid-edge nodes consistently.
    pub fn reference_coordinates(self) -> &'static [DVec3] {
        match self {
            SolidElementKind::Hex20 => &HEX20_REFERENCE,
            SolidElementKind::Wedge15 => &WEDGE15_REFERENCE,
        }
    }

    /// Boundary faces as local node indices: 8-node quads and 6-node triangles,
    /// corners first, ordered counter-clockwise seen from outside the element.
    pub fn faces(self) -> &'static [&'static [usize]] {
        match self {
            SolidElementKind::Hex20 => &HEX20_FACES,
            SolidElementKind::Wedge15 => &WEDGE15_FACES,
        }
    }

    /// Shape functions N and their reference gradients ∂N/∂(ξ, η, ζ) at `p`.
    fn shape(self, p: DVec3, n: &mut [f64], dn: &mut [DVec3]) {
        match self {
            SolidElementKind::Hex20 => hex20_shape(p, n, dn),
            SolidElementKind::Wedge15 => wedge15_shape(p, n, dn),
        }
    }

    /// Full-integration rule: (reference point, weight). Hex: 3×3×3 Gauss.
    /// Wedge: the 6-point triangle rule (exact to degree 4) times 3-point Gauss.
    /// Both integrate the consistent mass of an undistorted element exactly.
    fn integration_points(self) -> Vec<(DVec3, f64)> {
        let gauss = gauss3();
        match self {
            SolidElementKind::Hex20 => {
                let mut points = Vec::with_capacity(27);
                for &(z, wz) in &gauss {
                    for &(y, wy) in &gauss {
                        for &(x, wx) in &gauss {
                            points.push((DVec3::new(x, y, z), wx * wy * wz));
                        }
                    }
                }
                points
            }
            SolidElementKind::Wedge15 => {
                let mut points = Vec::with_capacity(18);
                for &(z, wz) in &gauss {
                    for &(x, y, wt) in &triangle_degree4() {
                        points.push((DVec3::new(x, y, z), wt * wz));
                    }
                }
                points
            }
        }
    }
}

/// 3-point Gauss–Legendre on [−1, 1]: (abscissa, weight), exact to degree 5.
fn gauss3() -> [(f64, f64); 3] {
    let a = (0.6f64).sqrt();
    [(-a, 5.0 / 9.0), (0.0, 8.0 / 9.0), (a, 5.0 / 9.0)]
}

/// Strang–Fix/Dunavant 6-point rule on the unit triangle (area ½): (ξ, η, weight),
/// exact for polynomials of degree 4.
fn triangle_degree4() -> [(f64, f64, f64); 6] {
    let (a, wa) = (0.445_948_490_915_964_9, 0.5 * 0.223_381_589_678_011_5);
    let (b, wb) = (0.091_576_213_509_770_74, 0.5 * 0.109_951_743_655_321_9);
    [
        (a, a, wa),
        (1.0 - 2.0 * a, a, wa),
        (a, 1.0 - 2.0 * a, wa),
        (b, b, wb),
        (1.0 - 2.0 * b, b, wb),
        (b, 1.0 - 2.0 * b, wb),
    ]
}

/// Serendipity hexahedron: corners ⅛ Π(1 + ξᵢξ)·(Σ ξᵢξ − 2); a mid-edge node
/// takes (1 − t²) along its edge's direction and (1 + tᵢt) across it, times ¼.
fn hex20_shape(p: DVec3, n: &mut [f64], dn: &mut [DVec3]) {
    for (a, node) in HEX20_REFERENCE.iter().enumerate() {
        let node = node.to_array();
        let t = p.to_array();
        if node.iter().all(|&c| c != 0.0) {
            let f = [1.0 + node[0] * t[0], 1.0 + node[1] * t[1], 1.0 + node[2] * t[2]];
            let s = node[0] * t[0] + node[1] * t[1] + node[2] * t[2] - 2.0;
            n[a] = 0.125 * f[0] * f[1] * f[2] * s;
            dn[a] = 0.125
                * DVec3::new(
                    node[0] * f[1] * f[2] * (s + f[0]),
                    node[1] * f[0] * f[2] * (s + f[1]),
                    node[2] * f[0] * f[1] * (s + f[2]),
                );
        } else {
            // Factor and derivative per direction.
            let g: [(f64, f64); 3] = std::array::from_fn(|d| {
                if node[d] == 0.0 {
                    (1.0 - t[d] * t[d], -2.0 * t[d])
                } else {
                    (1.0 + node[d] * t[d], node[d])
                }
            });
            n[a] = 0.25 * g[0].0 * g[1].0 * g[2].0;
            dn[a] = 0.25 * DVec3::new(g[0].1 * g[1].0 * g[2].0, g[0].0 * g[1].1 * g[2].0, g[0].0 * g[1].0 * g[2].1);
        }
    }
}

/// Quadratic wedge in area coordinates L = (1 − ξ − η, ξ, η) and ζ:
/// corner ½ Lᵢ[(2Lᵢ − 1)(1 + ζᵢζ) − (1 − ζ²)], triangle mid-edge 2 LᵢLⱼ(1 + ζₖζ),
/// vertical mid-edge Lᵢ(1 − ζ²).
fn wedge15_shape(p: DVec3, n: &mut [f64], dn: &mut [DVec3]) {
    let l = [1.0 - p.x - p.y, p.x, p.y];
    let dl = [DVec3::new(-1.0, -1.0, 0.0), DVec3::X, DVec3::Y];
    let z = p.z;
    let bubble = 1.0 - z * z;
    for (layer, face_z) in [(0, -1.0), (1, 1.0)] {
        let f = 1.0 + face_z * z;
        for i in 0..3 {
            let a = 3 * layer + i;
            let q = (2.0 * l[i] - 1.0) * f - bubble;
            n[a] = 0.5 * l[i] * q;
            dn[a] = 0.5 * (dl[i] * q + l[i] * 2.0 * f * dl[i])
                + DVec3::Z * (0.5 * l[i] * ((2.0 * l[i] - 1.0) * face_z + 2.0 * z));
        }
        for (e, &(i, j)) in WEDGE_TRIANGLE_EDGES.iter().enumerate() {
            let a = 6 + 3 * layer + e;
            n[a] = 2.0 * l[i] * l[j] * f;
            dn[a] = 2.0 * f * (dl[i] * l[j] + dl[j] * l[i]) + DVec3::Z * (2.0 * l[i] * l[j] * face_z);
        }
    }
    for i in 0..3 {
        n[12 + i] = l[i] * bubble;
        dn[12 + i] = dl[i] * bubble + DVec3::Z * (-2.0 * z * l[i]);
    }
}

fn check_node_count(kind: SolidElementKind, coords: &[DVec3]) -> Result<(), SolidError> {
    let expected = kind.node_count();
    if coords.len() == expected {
        Ok(())
    } else {
        Err(SolidError::NodeCount { kind, expected, got: coords.len() })
    }
}

/// Jacobian J = ∂x/∂(ξ, η, ζ) (columns: derivative along each reference axis).
fn jacobian(coords: &[DVec3], dn: &[DVec3]) -> DMat3 {
    let mut cols = [DVec3::ZERO; 3];
    for (x, g) in coords.iter().zip(dn) {
        cols[0] += *x * g.x;
        cols[1] += *x * g.y;
        cols[2] += *x * g.z;
    }
    DMat3::from_cols(cols[0], cols[1], cols[2])
}

/// Smallest Jacobian determinant over the integration points and the nodes, in
/// m³ per unit reference volume. A mesh is usable when this is positive for every
/// element; the nodes are included because a folded corner can hide between the
/// integration points.
pub fn min_jacobian(kind: SolidElementKind, coords: &[DVec3]) -> Result<f64, SolidError> {
    check_node_count(kind, coords)?;
    let (mut n, mut dn) = ([0.0; MAX_NODES], [DVec3::ZERO; MAX_NODES]);
    let points = kind.integration_points();
    let samples = points.iter().map(|(p, _)| *p).chain(kind.reference_coordinates().iter().copied());
    let mut smallest = f64::INFINITY;
    for p in samples {
        kind.shape(p, &mut n, &mut dn);
        smallest = smallest.min(jacobian(coords, &dn[..coords.len()]).determinant());
    }
    Ok(smallest)
}

/// Stiffness and consistent mass of one element with nodes at `coords`
/// (in the kind's node order), fully integrated.
///
/// Stiffness in index form, K_(a i),(b j) = ∫ λ ∂ᵢNₐ ∂ⱼN_b + μ (∂ⱼNₐ ∂ᵢN_b + δᵢⱼ ∇Nₐ·∇N_b) dV,
/// is the isotropic Bᵀ D B without forming B; mass M_(a i),(b j) = δᵢⱼ ∫ ρ Nₐ N_b dV.
pub fn solid_element(
    kind: SolidElementKind,
    coords: &[DVec3],
    material: &Material,
) -> Result<SolidElement, SolidError> {
    check_node_count(kind, coords)?;
    let nodes = coords.len();
    let (lambda, mu, rho) = (material.lame_lambda(), material.shear_modulus(), material.density);
    let mut stiffness = Mat::<f64>::zeros(3 * nodes, 3 * nodes);
    let mut mass = Mat::<f64>::zeros(3 * nodes, 3 * nodes);
    let (mut n, mut dn) = ([0.0; MAX_NODES], [DVec3::ZERO; MAX_NODES]);
    let mut grad = [DVec3::ZERO; MAX_NODES];

    for (point, (p, weight)) in kind.integration_points().into_iter().enumerate() {
        kind.shape(p, &mut n, &mut dn);
        let jac = jacobian(coords, &dn[..nodes]);
        let determinant = jac.determinant();
        if determinant.is_nan() || determinant <= 0.0 {
            return Err(SolidError::Distorted { kind, determinant, point, reference: p.to_array() });
        }
        // ∇ₓN = J⁻ᵀ ∇_ξN.
        let j_inv_t = jac.inverse().transpose();
        for a in 0..nodes {
            grad[a] = j_inv_t * dn[a];
        }
        let dv = weight * determinant;
        for a in 0..nodes {
            for b in a..nodes {
                let (ga, gb) = (grad[a].to_array(), grad[b].to_array());
                let dot = grad[a].dot(grad[b]);
                let m = rho * n[a] * n[b] * dv;
                for i in 0..3 {
                    mass[(3 * a + i, 3 * b + i)] += m;
                    if b != a {
                        mass[(3 * b + i, 3 * a + i)] += m;
                    }
                    for j in 0..3 {
                        let diagonal = if i == j { dot } else { 0.0 };
                        let k = dv * (lambda * ga[i] * gb[j] + mu * (ga[j] * gb[i] + diagonal));
                        stiffness[(3 * a + i, 3 * b + j)] += k;
                        if b != a {
                            stiffness[(3 * b + j, 3 * a + i)] += k;
                        }
                    }
                }
            }
        }
    }
    Ok(SolidElement { stiffness, mass })
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use faer::linalg::solvers::Solve;
    use faer::Side;

    use super::*;
    use crate::solver::numerics::eigen::dense::generalized_symmetric;

    const KINDS: [SolidElementKind; 2] = [SolidElementKind::Hex20, SolidElementKind::Wedge15];

    /// Nodes of one element placed by mapping its reference coordinates.
    fn mapped_element(kind: SolidElementKind, map: impl Fn(DVec3) -> DVec3) -> Vec<DVec3> {
        kind.reference_coordinates().iter().map(|&p| map(p)).collect()
    }

    /// Straight-edged oblique frustum: the bottom section (2 × 2 square for the
    /// hex, the unit right triangle ×2 for the wedge) at z = 0 shrinks to half size
    /// and shifts by (0.3, −0.2) at z = h = 1.5. Volume by Cavalieri: h/3 (A₁ + A₂ + √(A₁A₂)).
    fn frustum(kind: SolidElementKind) -> (Vec<DVec3>, f64) {
        let h = 1.5;
        let map = |p: DVec3| {
            let t = 0.5 * (p.z + 1.0);
            let scale = 1.0 - 0.5 * t;
            let section = match kind {
                SolidElementKind::Hex20 => DVec3::new(p.x, p.y, 0.0),
                SolidElementKind::Wedge15 => DVec3::new(2.0 * p.x, 2.0 * p.y, 0.0),
            };
            section * scale + DVec3::new(0.3, -0.2, h) * t
        };
        let bottom_area: f64 = match kind {
            SolidElementKind::Hex20 => 4.0,
            SolidElementKind::Wedge15 => 2.0,
        };
        let top_area = bottom_area / 4.0;
        let volume = h / 3.0 * (bottom_area + top_area + (bottom_area * top_area).sqrt());
        (mapped_element(kind, map), volume)
    }

    /// The frustum with its mid-edge nodes pushed off the edges: curved edges,
    /// a genuinely non-affine element.
    fn curved(kind: SolidElementKind) -> Vec<DVec3> {
        let (mut nodes, _) = frustum(kind);
        let corners = match kind {
            SolidElementKind::Hex20 => 8,
            SolidElementKind::Wedge15 => 6,
        };
        for (a, x) in nodes.iter_mut().enumerate().skip(corners) {
            let s = a as f64;
            *x += 0.06 * DVec3::new((1.3 * s).sin(), (0.7 * s).cos(), (2.1 * s).sin());
        }
        nodes
    }

    #[test]
    fn shape_functions_interpolate_nodes_and_sum_to_one() {
        for kind in KINDS {
            let count = kind.node_count();
            let (mut n, mut dn) = ([0.0; MAX_NODES], [DVec3::ZERO; MAX_NODES]);
            for (b, &p) in kind.reference_coordinates().iter().enumerate() {
                kind.shape(p, &mut n, &mut dn);
                for (a, &value) in n[..count].iter().enumerate() {
                    let expect = if a == b { 1.0 } else { 0.0 };
                    assert!((value - expect).abs() < 1e-14, "{kind:?} N{a} at node {b}: {value}");
                }
            }
            // Gradients against central differences at a generic interior point.
            let p = DVec3::new(0.23, 0.31, -0.37);
            kind.shape(p, &mut n, &mut dn);
            let sum: f64 = n[..count].iter().sum();
            let grad_sum = dn[..count].iter().fold(DVec3::ZERO, |s, g| s + *g);
            assert!((sum - 1.0).abs() < 1e-14 && grad_sum.length() < 1e-13);
            let h = 1e-6;
            for (d, axis) in DVec3::AXES.into_iter().enumerate() {
                let step = axis * h;
                let (mut np, mut nm, mut scratch) = ([0.0; MAX_NODES], [0.0; MAX_NODES], [DVec3::ZERO; MAX_NODES]);
                kind.shape(p + step, &mut np, &mut scratch);
                kind.shape(p - step, &mut nm, &mut scratch);
                for a in 0..count {
                    let fd = (np[a] - nm[a]) / (2.0 * h);
                    assert!((fd - dn[a][d]).abs() < 1e-8, "{kind:?} dN{a}/d{d}: {fd} vs {}", dn[a][d]);
                }
            }
        }
    }

    /// ∫_T ξᵃ ηᵇ over the unit triangle = a! b! / (a + b + 2)! (closed form).
    #[test]
    fn triangle_rule_is_exact_to_degree_four() {
        let fact = |k: u32| (1..=k).product::<u32>() as f64;
        for (a, b) in [(0, 0), (1, 0), (2, 1), (4, 0), (2, 2), (3, 1), (1, 3)] {
            let quad: f64 = triangle_degree4().iter().map(|&(x, y, w)| w * x.powi(a) * y.powi(b)).sum();
            let exact = fact(a as u32) * fact(b as u32) / fact(a as u32 + b as u32 + 2);
            assert!((quad - exact).abs() < 1e-15, "ξ^{a} η^{b}: {quad} vs {exact}");
        }
    }

    /// Faces: each face's corner normal points away from the element centre, and
    /// every edge appears in exactly two faces, once in each direction (closed surface).
    #[test]
    fn faces_are_outward_and_close_the_element() {
        for kind in KINDS {
            let (nodes, _) = frustum(kind);
            let centre = nodes.iter().fold(DVec3::ZERO, |s, x| s + *x) / nodes.len() as f64;
            let mut directed_edges = HashMap::new();
            for face in kind.faces() {
                let corners = face.len() / 2;
                let ring: Vec<DVec3> = face[..corners].iter().map(|&a| nodes[a]).collect();
                let normal = (0..corners).fold(DVec3::ZERO, |s, i| s + ring[i].cross(ring[(i + 1) % corners]));
                let face_centre = ring.iter().fold(DVec3::ZERO, |s, x| s + *x) / corners as f64;
                assert!(normal.dot(face_centre - centre) > 0.0, "{kind:?} face {face:?} points inward");
                for i in 0..corners {
                    let (from, to, mid) = (face[i], face[(i + 1) % corners], face[corners + i]);
                    let midpoint = 0.5 * (nodes[from] + nodes[to]);
                    assert!((nodes[mid] - midpoint).length() < 1e-12, "{kind:?} face {face:?}: node {mid}");
                    *directed_edges.entry((from, to)).or_insert(0) += 1;
                }
            }
            for (&(from, to), &count) in &directed_edges {
                assert_eq!(count, 1, "{kind:?} edge {from}->{to}");
                assert_eq!(directed_edges.get(&(to, from)), Some(&1), "{kind:?} edge {to}->{from}");
            }
        }
    }

    #[test]
    fn wrong_node_count_and_inverted_element_are_errors() {
        let steel = Material::default();
        let (nodes, _) = frustum(SolidElementKind::Hex20);
        let err = solid_element(SolidElementKind::Wedge15, &nodes, &steel).unwrap_err();
        assert_eq!(err, SolidError::NodeCount { kind: SolidElementKind::Wedge15, expected: 15, got: 20 });
        assert!(min_jacobian(SolidElementKind::Hex20, &nodes[..8]).is_err());
        for kind in KINDS {
            let (nodes, _) = frustum(kind);
            let mirrored: Vec<DVec3> = nodes.iter().map(|x| DVec3::new(-x.x, x.y, x.z)).collect();
            assert!(min_jacobian(kind, &mirrored).unwrap() < 0.0);
            let err = solid_element(kind, &mirrored, &steel).unwrap_err();
            assert!(matches!(err, SolidError::Distorted { determinant, .. } if determinant < 0.0), "{err}");
            println!("{err}");
        }
    }

    /// Rigid-body check: the free element's K has exactly six zero eigenvalues.
    #[test]
    fn free_element_has_six_rigid_body_modes() {
        for kind in KINDS {
            let nodes = curved(kind);
            assert!(min_jacobian(kind, &nodes).unwrap() > 0.0);
            let element = solid_element(kind, &nodes, &Material::default()).unwrap();
            let values = element.stiffness.self_adjoint_eigenvalues(Side::Lower).unwrap();
            let largest = values.last().copied().unwrap();
            let zeros = values.iter().filter(|v| v.abs() < 1e-10 * largest).count();
            println!("{kind:?}: |λ₆|/λmax = {:.1e}, λ₇/λmax = {:.1e}", values[5].abs() / largest, values[6] / largest);
            assert_eq!(zeros, 6, "{kind:?}");
            assert!(values[6] > 1e-4 * largest, "{kind:?}: seventh eigenvalue {}", values[6]);
        }
    }

    /// Consistent mass on the oblique frustum: each direction's block sums to ρV
    /// (V by Cavalieri's formula), and no mass couples different directions.
    #[test]
    fn mass_sums_to_density_times_volume() {
        let steel = Material::default();
        for kind in KINDS {
            let (nodes, volume) = frustum(kind);
            let mass = solid_element(kind, &nodes, &steel).unwrap().mass;
            let mut sums = [[0.0; 3]; 3];
            for r in 0..mass.nrows() {
                for c in 0..mass.ncols() {
                    sums[r % 3][c % 3] += mass[(r, c)];
                }
            }
            let expected = steel.density * volume;
            for (i, row) in sums.iter().enumerate() {
                for (j, &sum) in row.iter().enumerate() {
                    let target = if i == j { expected } else { 0.0 };
                    assert!((sum - target).abs() < 1e-12 * expected, "{kind:?} [{i}][{j}]: {sum}");
                }
            }
        }
    }

    /// Displacement gradients u = G x: the 9 unit gradients plus 3 translations.
    fn linear_fields() -> Vec<(DMat3, DVec3)> {
        let mut fields = Vec::new();
        for c in 0..3 {
            for r in 0..3 {
                let mut g = DMat3::ZERO;
                g.col_mut(c)[r] = 1.0;
                fields.push((g, DVec3::ZERO));
            }
        }
        fields.extend(DVec3::AXES.iter().map(|&t| (DMat3::ZERO, t)));
        fields
    }

    /// Exact strain energy bilinear form of two uniform strains per unit volume:
    /// λ tr ε₁ tr ε₂ + 2μ ε₁ : ε₂.
    fn energy_density(material: &Material, g1: DMat3, g2: DMat3) -> f64 {
        let sym = |g: DMat3| (g + g.transpose()) * 0.5;
        let (e1, e2) = (sym(g1), sym(g2));
        let trace = |e: DMat3| e.x_axis.x + e.y_axis.y + e.z_axis.z;
        let contraction = e1.x_axis.dot(e2.x_axis) + e1.y_axis.dot(e2.y_axis) + e1.z_axis.dot(e2.z_axis);
        material.lame_lambda() * trace(e1) * trace(e2) + 2.0 * material.shear_modulus() * contraction
    }

    fn nodal_field(nodes: &[DVec3], (g, t): (DMat3, DVec3)) -> Vec<f64> {
        nodes.iter().flat_map(|&x| (g * x + t).to_array()).collect()
    }

    /// Constant-strain patch test on one curved element: for every pair of linear
    /// fields, uᵀ K v equals the exact uniform-strain energy form times the
    /// element's volume (as its mass matrix measures it).
    #[test]
    fn linear_fields_give_exact_strain_energy_on_curved_element() {
        let steel = Material::default();
        for kind in KINDS {
            let nodes = curved(kind);
            let element = solid_element(kind, &nodes, &steel).unwrap();
            let x_block_mass: f64 = (0..nodes.len())
                .flat_map(|a| (0..nodes.len()).map(move |b| (a, b)))
                .map(|(a, b)| element.mass[(3 * a, 3 * b)])
                .sum();
            let volume = x_block_mass / steel.density;
            let fields = linear_fields();
            let vectors: Vec<Vec<f64>> = fields.iter().map(|&f| nodal_field(&nodes, f)).collect();
            let scale = steel.youngs_modulus * volume;
            let mut worst: f64 = 0.0;
            for (f1, u) in fields.iter().zip(&vectors) {
                for (f2, v) in fields.iter().zip(&vectors) {
                    let mut energy = 0.0;
                    for (r, ur) in u.iter().enumerate() {
                        for (c, vc) in v.iter().enumerate() {
                            energy += ur * element.stiffness[(r, c)] * vc;
                        }
                    }
                    let exact = energy_density(&steel, f1.0, f2.0) * volume;
                    worst = worst.max((energy - exact).abs() / scale);
                }
            }
            println!("{kind:?}: worst |uᵀKv − V ε:D:ε| / (E V) = {worst:.1e}");
            assert!(worst < 1e-10, "{kind:?}");
        }
    }

    /// A structured mesh of a box, each cell one Hex20 or two Wedge15 (split
    /// along the cell's x–y diagonal). Nodes are shared through their index on the
    /// half-cell lattice, so neighbouring elements conform.
    struct BoxMesh {
        nodes: Vec<DVec3>,
        /// Lattice index of each node (0 ..= 2·cells per axis).
        lattice: Vec<[i64; 3]>,
        elements: Vec<(SolidElementKind, Vec<usize>)>,
    }

    fn box_mesh(size: DVec3, cells: [usize; 3], kind_of_cell: impl Fn([usize; 3]) -> SolidElementKind) -> BoxMesh {
        let half_step = size / (2.0 * DVec3::new(cells[0] as f64, cells[1] as f64, cells[2] as f64));
        let mut index: HashMap<[i64; 3], usize> = HashMap::new();
        let mut mesh = BoxMesh { nodes: Vec::new(), lattice: Vec::new(), elements: Vec::new() };
        // Corner lattice offsets (x, y) of the two wedge triangles in a cell.
        let triangles = [[(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)], [(2.0, 2.0), (0.0, 2.0), (2.0, 0.0)]];
        for k in 0..cells[2] {
            for j in 0..cells[1] {
                for i in 0..cells[0] {
                    let base = DVec3::new(2.0 * i as f64, 2.0 * j as f64, 2.0 * k as f64);
                    let kind = kind_of_cell([i, j, k]);
                    let local_maps: Vec<Box<dyn Fn(DVec3) -> DVec3>> = match kind {
                        SolidElementKind::Hex20 => vec![Box::new(|p: DVec3| p + DVec3::ONE)],
                        SolidElementKind::Wedge15 => triangles
                            .iter()
                            .map(|&[p0, p1, p2]| {
                                Box::new(move |p: DVec3| {
                                    DVec3::new(
                                        p0.0 + p.x * (p1.0 - p0.0) + p.y * (p2.0 - p0.0),
                                        p0.1 + p.x * (p1.1 - p0.1) + p.y * (p2.1 - p0.1),
                                        p.z + 1.0,
                                    )
                                }) as Box<dyn Fn(DVec3) -> DVec3>
                            })
                            .collect(),
                    };
                    for local in local_maps {
                        let connectivity = kind
                            .reference_coordinates()
                            .iter()
                            .map(|&p| {
                                let l = (base + local(p)).round();
                                let key = [l.x as i64, l.y as i64, l.z as i64];
                                *index.entry(key).or_insert_with(|| {
                                    mesh.nodes.push(l * half_step);
                                    mesh.lattice.push(key);
                                    mesh.nodes.len() - 1
                                })
                            })
                            .collect();
                        mesh.elements.push((kind, connectivity));
                    }
                }
            }
        }
        mesh
    }

    /// Dense global K and M.
    fn assemble(mesh: &BoxMesh, material: &Material) -> (Mat<f64>, Mat<f64>) {
        let dofs = 3 * mesh.nodes.len();
        let (mut k, mut m) = (Mat::<f64>::zeros(dofs, dofs), Mat::<f64>::zeros(dofs, dofs));
        for (kind, connectivity) in &mesh.elements {
            let coords: Vec<DVec3> = connectivity.iter().map(|&a| mesh.nodes[a]).collect();
            let element = solid_element(*kind, &coords, material).unwrap();
            let global = |local: usize| 3 * connectivity[local / 3] + local % 3;
            for r in 0..3 * coords.len() {
                for c in 0..3 * coords.len() {
                    k[(global(r), global(c))] += element.stiffness[(r, c)];
                    m[(global(r), global(c))] += element.mass[(r, c)];
                }
            }
        }
        (k, m)
    }

    /// Multi-element patch test (MacNeal–Harder style) on a curved 3×3×3 mesh that
    /// mixes Hex20 and Wedge15 cells in a checkerboard: boundary nodes prescribed
    /// by a linear field, the solved interior nodes must reproduce it exactly.
    #[test]
    fn mixed_curved_patch_reproduces_linear_field() {
        let cells = [3, 3, 3];
        // Checkerboard in plan only: wedge columns keep triangle faces on triangle faces.
        let mut mesh = box_mesh(DVec3::new(1.0, 1.2, 0.9), cells, |[i, j, _]| {
            if (i + j) % 2 == 0 {
                SolidElementKind::Hex20
            } else {
                SolidElementKind::Wedge15
            }
        });
        for x in &mut mesh.nodes {
            *x += 0.04 * DVec3::new((3.0 * x.y).sin() + x.z * x.z, (2.5 * x.z).cos() * x.x, (2.0 * x.x + x.y).sin());
        }
        for (kind, connectivity) in &mesh.elements {
            let coords: Vec<DVec3> = connectivity.iter().map(|&a| mesh.nodes[a]).collect();
            assert!(min_jacobian(*kind, &coords).unwrap() > 0.0);
        }
        let steel = Material::default();
        let (k, _) = assemble(&mesh, &steel);
        let on_boundary = |l: &[i64; 3]| (0..3).any(|d| l[d] == 0 || l[d] == 2 * cells[d] as i64);
        let (mut free, mut fixed) = (Vec::new(), Vec::new());
        for (a, l) in mesh.lattice.iter().enumerate() {
            let target = if on_boundary(l) { &mut fixed } else { &mut free };
            target.extend((0..3).map(|i| 3 * a + i));
        }
        let g = DMat3::from_cols_array(&[1.0e-3, -0.4e-3, 0.7e-3, 0.2e-3, -0.9e-3, 0.5e-3, 0.3e-3, 0.6e-3, 1.1e-3]);
        let exact = nodal_field(&mesh.nodes, (g, DVec3::new(1e-4, -2e-4, 3e-4)));
        let k_ff = Mat::from_fn(free.len(), free.len(), |r, c| k[(free[r], free[c])]);
        let rhs = Mat::from_fn(free.len(), 1, |r, _| -fixed.iter().map(|&c| k[(free[r], c)] * exact[c]).sum::<f64>());
        let solved = k_ff.llt(Side::Lower).unwrap().solve(&rhs);
        let worst = free.iter().enumerate().map(|(r, &d)| (solved[(r, 0)] - exact[d]).abs()).fold(0.0, f64::max);
        let reference = exact.iter().map(|u| u.abs()).fold(0.0, f64::max);
        let (elements, relative) = (mesh.elements.len(), worst / reference);
        println!("patch: {elements} elements, {} interior DOFs, worst relative error {relative:.1e}", free.len());
        assert!(worst < 1e-10 * reference);
    }

    /// Natural frequencies squared ω² (ascending) of a box mesh with the DOFs
    /// for which `fixed(node, direction)` holds removed.
    fn constrained_modes(mesh: &BoxMesh, material: &Material, fixed: impl Fn(usize, usize) -> bool) -> Vec<f64> {
        let (k, m) = assemble(mesh, material);
        let free: Vec<usize> = (0..3 * mesh.nodes.len()).filter(|&d| !fixed(d / 3, d % 3)).collect();
        let reduce = |a: &Mat<f64>| Mat::from_fn(free.len(), free.len(), |r, c| a[(free[r], free[c])]);
        generalized_symmetric(&reduce(&k), &reduce(&m)).unwrap().0
    }

    fn hertz(omega2: f64) -> f64 {
        omega2.max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// Exact ω² of an elastic box whose six faces are rollers (normal displacement
    /// zero, no shear traction): standing waves u ∝ sin/cos products with wave
    /// vector k = π (l/a, m/b, n/c). Each k carries one dilatational mode,
    /// ω² = (λ + 2μ)|k|²/ρ, and d − 1 shear modes, ω² = μ|k|²/ρ, where d is the
    /// number of non-zero indices (the displacement components that can vary).
    fn roller_box_exact(size: DVec3, material: &Material, count: usize) -> Vec<f64> {
        let (lambda, mu, rho) = (material.lame_lambda(), material.shear_modulus(), material.density);
        let mut omega2 = Vec::new();
        for l in 0..8 {
            for m in 0..8 {
                for n in 0..8 {
                    let indices = [l, m, n];
                    let d = indices.iter().filter(|&&i| i > 0).count();
                    let k = std::f64::consts::PI * DVec3::new(l as f64, m as f64, n as f64) / size;
                    if d > 0 {
                        omega2.push((lambda + 2.0 * mu) * k.length_squared() / rho);
                        omega2.extend(std::iter::repeat_n(mu * k.length_squared() / rho, d - 1));
                    }
                }
            }
        }
        omega2.sort_by(f64::total_cmp);
        omega2.truncate(count);
        omega2
    }

    /// Convergence against an exact 3D elasticity solution (smooth, unlike FV52):
    /// a 1.0 × 0.8 × 0.6 m steel box on rollers, lowest 12 modes, each kind on
    /// 2 × 2 × 2 and 4 × 4 × 4 meshes. Rayleigh–Ritz bounds every computed frequency
    /// from above; halving h must cut the error of the seven lowest modes (those the
    /// coarse mesh already resolves to a few per cent) at least 8× — order ≥ 3,
    /// where quadratic elements should approach 16× (order 4).
    #[test]
    fn roller_box_modes_match_closed_form() {
        let (size, modes, resolved) = (DVec3::new(1.0, 0.8, 0.6), 12, 7);
        let steel = Material::default();
        let exact: Vec<f64> = roller_box_exact(size, &steel, modes).into_iter().map(hertz).collect();
        for kind in KINDS {
            let errors: Vec<Vec<f64>> = [[2, 2, 2], [4, 4, 4]]
                .iter()
                .map(|&cells| {
                    let mesh = box_mesh(size, cells, |_| kind);
                    let on_face = |node: usize, direction: usize| {
                        let l = mesh.lattice[node][direction];
                        l == 0 || l == 2 * cells[direction] as i64
                    };
                    let computed = constrained_modes(&mesh, &steel, on_face);
                    (0..modes).map(|i| (hertz(computed[i]) - exact[i]) / exact[i]).collect()
                })
                .collect();
            println!("roller box, {kind:?}\nmode   exact Hz   error 2x2x2 %   error 4x4x4 %   ratio");
            for i in 0..modes {
                let (coarse, fine) = (errors[0][i], errors[1][i]);
                let (mode, ratio) = (i + 1, coarse / fine);
                println!(
                    "{mode:>4}   {:>8.2}   {:>13.4}   {:>13.4}   {ratio:>5.1}",
                    exact[i],
                    100.0 * coarse,
                    100.0 * fine
                );
                assert!(coarse > -1e-9 && fine > -1e-9, "{kind:?} mode {} below the exact frequency", i + 1);
                if i < resolved {
                    assert!(coarse / fine >= 8.0, "{kind:?} mode {}: error ratio {:.1}", i + 1, coarse / fine);
                }
            }
        }
    }

    /// NAFEMS FV52 (simply supported solid square plate): 10 × 10 × 1 m, E 200 GPa,
    /// ν 0.3, ρ 8000 kg/m³, uz = 0 along the four bottom edges. Prints modes 1–10
    /// against the NAFEMS R0015 target (45.897 Hz …) and, where given, a second
    /// reference; asserts the three rigid modes and returns all ω².
    fn nafems_fv52(kind: SolidElementKind, cells: [usize; 3], mesh_reference: Option<&[f64; 7]>) -> Vec<f64> {
        const TARGET_HZ: [f64; 7] = [45.897, 109.44, 109.44, 167.89, 193.59, 206.19, 206.19];
        let material = Material { youngs_modulus: 200e9, poisson_ratio: 0.3, density: 8000.0 };
        let mesh = box_mesh(DVec3::new(10.0, 10.0, 1.0), cells, |_| kind);
        let bottom_edge = |l: &[i64; 3]| {
            l[2] == 0 && (l[0] == 0 || l[0] == 2 * cells[0] as i64 || l[1] == 0 || l[1] == 2 * cells[1] as i64)
        };
        let omega2 =
            constrained_modes(&mesh, &material, |node, direction| direction == 2 && bottom_edge(&mesh.lattice[node]));
        println!("NAFEMS FV52, {kind:?} {}x{}x{} cells", cells[0], cells[1], cells[2]);
        println!("mode   computed Hz   R0015 target Hz   error %   4x4x1 Hex20 ref Hz   error %");
        for (mode, &w2) in omega2.iter().take(10).enumerate() {
            let f = hertz(w2);
            if mode < 3 {
                println!("{:>4}   {f:>11.4}   {:>15}", mode + 1, "rigid");
                continue;
            }
            let target = TARGET_HZ[mode - 3];
            let mut line =
                format!("{:>4}   {f:>11.4}   {target:>15.3}   {:>+7.3}", mode + 1, 100.0 * (f - target) / target);
            if let Some(reference) = mesh_reference {
                let r = reference[mode - 3];
                line += &format!("   {r:>18.3}   {:>+7.3}", 100.0 * (f - r) / r);
            }
            println!("{line}");
        }
        // Rigid modes: zero to the dense solver's round-off, which scales with the
        // largest eigenvalue.
        let round_off = 1e-10 * omega2.last().unwrap();
        assert!(omega2[..3].iter().all(|w2| w2.abs() < round_off), "rigid modes: {:?}", &omega2[..3]);
        assert!(omega2[3] > 1e4 * round_off, "mode 4 is not clear of round-off");
        omega2
    }

    /// NAFEMS TNSB Rev. 3 (1990) FV52 reference, computed with 20-node bricks on a
    /// 4 × 4 × 1 mesh (as Code_Aster's validation manual V2.03.502 §2.1 records).
    const FV52_HEX20_4X4X1_HZ: [f64; 7] = [44.762, 110.52, 110.52, 169.08, 193.93, 206.64, 206.64];

    /// FV52 on NAFEMS's own 4 × 4 × 1 Hex20 mesh must reproduce NAFEMS's values for
    /// that mesh within 0.2 %. The line support makes the benchmark mesh dependent
    /// (a 3D line constraint is singular, so frequencies keep falling as the mesh
    /// is refined: mode 4 measured 44.80, 44.49, 43.96, 43.72 Hz on 4×4×1, 4×4×2,
    /// 6×6×2, 8×8×2); the R0015 target (45.897 Hz …) is printed alongside.
    #[test]
    fn nafems_fv52_plate_hex20_matches_nafems_mesh_reference() {
        let omega2 = nafems_fv52(SolidElementKind::Hex20, [4, 4, 1], Some(&FV52_HEX20_4X4X1_HZ));
        for (i, &reference) in FV52_HEX20_4X4X1_HZ.iter().enumerate() {
            let error = (hertz(omega2[i + 3]) - reference) / reference;
            assert!(error.abs() < 2e-3, "mode {}: {:+.3} %", i + 4, 100.0 * error);
        }
    }

    /// FV52 with each cell of the 4 × 4 × 1 plate split into two Wedge15: the same
    /// benchmark through the wedge. No published reference exists for this mesh,
    /// so only the three rigid modes are asserted; the table is for the record
    /// (the wedge's numbers are checked by `roller_box_modes_match_closed_form`).
    #[test]
    fn nafems_fv52_plate_wedge15() {
        nafems_fv52(SolidElementKind::Wedge15, [4, 4, 1], Some(&FV52_HEX20_4X4X1_HZ));
    }
}
