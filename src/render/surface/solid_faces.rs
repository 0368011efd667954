//! The drawn surface of the solids (the wheelset, the rails' solid
//! segments): the boundary faces of their quadratic elements (faces used by
//! exactly one element), each subdivided and
//! interpolated with the face's own quadratic shape functions, so the
//! curved tread, flange and web look smooth and deform as the elements do.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use crate::solver::model::elements::solid::SolidElementKind;
use crate::solver::model::wheelset::SolidMesh;
use crate::solver::model::Model;

use super::{Interpolation, SceneGeometry};
use crate::render::primitives::SurfaceKind;

/// Subdivisions of each element face edge: 3 turns a 22.5° element arc
/// into 7.5° facets, smooth (shaded with the interpolated normals) at the
/// sizes drawn.
const FACE_SUBDIVISIONS: usize = 3;

/// A boundary face: its nodes (corners first, counter-clockwise from outside,
/// then the mid-edge nodes, the i-th between corners i and i + 1).
struct Face {
    nodes: Vec<usize>,
}

/// The faces of all elements of `mesh` that no other element shares, on the
/// model's nodes (the mesh's node 0 is model node `first_node`).
fn boundary_faces(mesh: &SolidMesh, first_node: usize) -> Vec<Face> {
    let elements = mesh
        .hex20
        .iter()
        .map(|e| (SolidElementKind::Hex20, &e[..]))
        .chain(mesh.wedge15.iter().map(|e| (SolidElementKind::Wedge15, &e[..])));
    let mut count: HashMap<Vec<usize>, usize> = HashMap::new();
    let mut faces = Vec::new();
    for (kind, element) in elements {
        for local in kind.faces() {
            let nodes: Vec<usize> = local.iter().map(|&a| first_node + element[a]).collect();
            let mut key = nodes[..nodes.len() / 2].to_vec();
            key.sort_unstable();
            *count.entry(key).or_insert(0) += 1;
            faces.push(Face { nodes });
        }
    }
    faces.retain(|face| {
        let mut key = face.nodes[..face.nodes.len() / 2].to_vec();
        key.sort_unstable();
        count[&key] == 1
    });
    faces
}

/// Shape functions of a face and their derivatives along its parameters
/// (a, b) at `p`: the 8-node serendipity quad on [−1, 1]² (corners at
/// (−1,−1), (1,−1), (1,1), (−1,1)) or the 6-node triangle on the unit
/// triangle (corners (0,0), (1,0), (0,1)), mid-edge nodes in edge order.
fn face_shape(nodes: usize, p: DVec2, n: &mut [f64; 8], da: &mut [f64; 8], db: &mut [f64; 8]) {
    let (a, b) = (p.x, p.y);
    if nodes == 8 {
        const CORNERS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        for (k, &(ak, bk)) in CORNERS.iter().enumerate() {
            let (fa, fb, s) = (1.0 + a * ak, 1.0 + b * bk, a * ak + b * bk - 1.0);
            n[k] = 0.25 * fa * fb * s;
            da[k] = 0.25 * ak * fb * (s + fa);
            db[k] = 0.25 * bk * fa * (s + fb);
        }
        // Mid-edge nodes at (0,−1), (1,0), (0,1), (−1,0).
        for (k, &(ak, bk)) in [(0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)].iter().enumerate() {
            if ak == 0.0 {
                n[4 + k] = 0.5 * (1.0 - a * a) * (1.0 + b * bk);
                da[4 + k] = -a * (1.0 + b * bk);
                db[4 + k] = 0.5 * (1.0 - a * a) * bk;
            } else {
                n[4 + k] = 0.5 * (1.0 + a * ak) * (1.0 - b * b);
                da[4 + k] = 0.5 * ak * (1.0 - b * b);
                db[4 + k] = -b * (1.0 + a * ak);
            }
        }
    } else {
        let l = [1.0 - a - b, a, b];
        let dl = [(-1.0, -1.0), (1.0, 0.0), (0.0, 1.0)];
        for k in 0..3 {
            n[k] = l[k] * (2.0 * l[k] - 1.0);
            da[k] = dl[k].0 * (4.0 * l[k] - 1.0);
            db[k] = dl[k].1 * (4.0 * l[k] - 1.0);
        }
        for (k, (i, j)) in [(0, 1), (1, 2), (2, 0)].into_iter().enumerate() {
            n[3 + k] = 4.0 * l[i] * l[j];
            da[3 + k] = 4.0 * (dl[i].0 * l[j] + l[i] * dl[j].0);
            db[3 + k] = 4.0 * (dl[i].1 * l[j] + l[i] * dl[j].1);
        }
    }
}

/// Parameter points of a subdivided face, row by row, and its triangles
/// (counter-clockwise in (a, b), so outward like the face).
fn face_lattice(nodes: usize, m: usize) -> (Vec<DVec2>, Vec<[usize; 3]>) {
    let mut points = Vec::new();
    let mut triangles = Vec::new();
    if nodes == 8 {
        let at = |i: usize, j: usize| j * (m + 1) + i;
        for j in 0..=m {
            for i in 0..=m {
                points.push(DVec2::new(-1.0 + 2.0 * i as f64 / m as f64, -1.0 + 2.0 * j as f64 / m as f64));
            }
        }
        for j in 0..m {
            for i in 0..m {
                triangles.push([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
                triangles.push([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
    } else {
        let mut index = HashMap::new();
        for j in 0..=m {
            for i in 0..=m - j {
                index.insert((i, j), points.len());
                points.push(DVec2::new(i as f64 / m as f64, j as f64 / m as f64));
            }
        }
        for j in 0..m {
            for i in 0..m - j {
                triangles.push([index[&(i, j)], index[&(i + 1, j)], index[&(i, j + 1)]]);
                if i + j + 1 < m {
                    triangles.push([index[&(i + 1, j)], index[&(i + 1, j + 1)], index[&(i, j + 1)]]);
                }
            }
        }
    }
    (points, triangles)
}

/// Lattice points along each face edge, from corner i to corner i + 1.
fn edge_points(nodes: usize, m: usize) -> Vec<Vec<DVec2>> {
    let corners: &[DVec2] = if nodes == 8 {
        &[DVec2::new(-1.0, -1.0), DVec2::new(1.0, -1.0), DVec2::new(1.0, 1.0), DVec2::new(-1.0, 1.0)]
    } else {
        &[DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)]
    };
    (0..corners.len())
        .map(|e| {
            let (p, q) = (corners[e], corners[(e + 1) % corners.len()]);
            (0..=m).map(|k| p.lerp(q, k as f64 / m as f64)).collect()
        })
        .collect()
}

/// Index of the lattice point at `p` (edge points are lattice points).
fn lattice_index(lattice: &[DVec2], p: DVec2) -> usize {
    lattice.iter().position(|q| q.distance_squared(p) < 1e-18).expect("edge point on the face lattice")
}

/// Adds the boundary surfaces and element edges (each edge once) of the
/// wheelset and of the rails' solid segments.
pub(super) fn add_solids(geometry: &mut SceneGeometry, model: &Model) {
    add_solid(geometry, model, &model.wheelset.mesh, 0);
    for segment in model.rails.iter().filter_map(|r| r.solid.as_ref()) {
        add_solid(geometry, model, &segment.solid.mesh, segment.first_node);
    }
}

fn add_solid(geometry: &mut SceneGeometry, model: &Model, mesh: &SolidMesh, first_node: usize) {
    let positions = &model.positions;
    let m = FACE_SUBDIVISIONS;
    let lattices = [8, 6].map(|nodes| (nodes, face_lattice(nodes, m), edge_points(nodes, m)));
    let mut drawn_edges = std::collections::HashSet::new();
    for face in boundary_faces(mesh, first_node) {
        let count = face.nodes.len();
        let (_, (lattice, triangles), edges) =
            lattices.iter().find(|(nodes, ..)| *nodes == count).expect("faces are quads or triangles");
        let mut first_dofs = [0; 8];
        for (k, &node) in face.nodes.iter().enumerate() {
            first_dofs[k] = model.first_dof[node];
        }
        let vertex_at = |geometry: &mut SceneGeometry, p: DVec2| {
            let (mut n, mut da, mut db) = ([0.0; 8], [0.0; 8], [0.0; 8]);
            face_shape(count, p, &mut n, &mut da, &mut db);
            let (mut x, mut ta, mut tb) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
            for (k, &node) in face.nodes.iter().enumerate() {
                x += n[k] * positions[node];
                ta += da[k] * positions[node];
                tb += db[k] * positions[node];
            }
            geometry.push(
                x,
                ta,
                tb,
                SurfaceKind::Modal,
                Interpolation::Solid { first_dofs, count, n, dn_a: da, dn_b: db },
            )
        };
        let base: Vec<u32> = lattice.iter().map(|&p| vertex_at(geometry, p)).collect();
        for t in triangles {
            geometry.triangles.extend(t.iter().map(|&k| base[k]));
        }
        // Ghost edges: the lattice points along each element edge not drawn yet.
        let corners = count / 2;
        for (e, points) in edges.iter().enumerate() {
            let mut key = [face.nodes[e], face.nodes[(e + 1) % corners]];
            key.sort_unstable();
            if !drawn_edges.insert(key) {
                continue;
            }
            for pair in points.windows(2) {
                geometry.edges.extend(pair.iter().map(|&p| base[lattice_index(lattice, p)]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both face kinds: shape functions sum to one, their derivatives to
    /// zero (partition of unity), and each is one at its own node and zero at
    /// the others; derivatives match central differences.
    #[test]
    fn face_shape_functions_interpolate_and_differentiate() {
        let quad_nodes =
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (0.0, -1.0), (1.0, 0.0), (0.0, 1.0), (-1.0, 0.0)];
        let tri_nodes = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (0.5, 0.0), (0.5, 0.5), (0.0, 0.5)];
        for (count, nodes) in [(8, &quad_nodes[..]), (6, &tri_nodes[..])] {
            let (mut n, mut da, mut db) = ([0.0; 8], [0.0; 8], [0.0; 8]);
            for (k, &(a, b)) in nodes.iter().enumerate() {
                face_shape(count, DVec2::new(a, b), &mut n, &mut da, &mut db);
                for (j, value) in n[..count].iter().enumerate() {
                    assert!((value - if j == k { 1.0 } else { 0.0 }).abs() < 1e-14, "{count}: N{j} at node {k}");
                }
            }
            let p = DVec2::new(0.21, 0.33);
            face_shape(count, p, &mut n, &mut da, &mut db);
            assert!((n[..count].iter().sum::<f64>() - 1.0).abs() < 1e-14);
            assert!(da[..count].iter().sum::<f64>().abs() < 1e-13 && db[..count].iter().sum::<f64>().abs() < 1e-13);
            let h = 1e-6;
            let (mut np, mut nm, mut scratch_a, mut scratch_b) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 8]);
            for (axis, d) in [(DVec2::X, &da), (DVec2::Y, &db)] {
                face_shape(count, p + h * axis, &mut np, &mut scratch_a, &mut scratch_b);
                face_shape(count, p - h * axis, &mut nm, &mut scratch_a, &mut scratch_b);
                for j in 0..count {
                    assert!(((np[j] - nm[j]) / (2.0 * h) - d[j]).abs() < 1e-8, "{count}: dN{j}");
                }
            }
        }
    }

    /// The lattices cover their reference faces: area sums to 4 (quad) and
    /// ½ (triangle), every triangle counter-clockwise.
    #[test]
    fn lattices_tile_the_reference_faces() {
        for (count, area) in [(8, 4.0), (6, 0.5)] {
            let (points, triangles) = face_lattice(count, 3);
            let total: f64 = triangles
                .iter()
                .map(|t| {
                    let (p, q, r) = (points[t[0]], points[t[1]], points[t[2]]);
                    let signed = 0.5 * (q - p).perp_dot(r - p);
                    assert!(signed > 0.0, "{count}: clockwise triangle {t:?}");
                    signed
                })
                .sum();
            assert!((total - area).abs() < 1e-12, "{count}: {total}");
        }
    }
}
