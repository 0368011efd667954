//! A rail profile as a mesh of 6-node (quadratic) triangles: the cross-section
//! that the solid rail extrudes along the track and that the section analysis
//! ([`super::section_warping`]) integrates over.
//!
//! How it is made: the right half of the outline (y ≥ 0) and the centre line
//! close a polygon, which is triangulated by a constrained Delaunay
//! triangulation with Ruppert refinement ([`spade`]) to a target edge length,
//! and mirrored, so that the mesh is exactly symmetric about y = 0 (a
//! symmetric rail's vertical and lateral modes then stay uncoupled). The
//! boundary is resampled evenly in arc length between its corners (vertices
//! where the outline turns by more than [`CORNER_TURN`]), and each boundary
//! edge's mid-side node lies on the outline half-way along it, so the
//! quadratic edges follow the head's arcs and the fillets.

use std::collections::{HashMap, HashSet};

use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, RefinementParameters, Triangulation};

use crate::solver::model::section::RailProfile;

/// An outline vertex where the boundary turns by more than this (rad) stays a
/// mesh vertex: the corners of a polygonal section. The rail's fillets are
/// sampled every ≤ 3°, so none of its vertices is a corner.
pub const CORNER_TURN: f64 = 0.35;
/// Largest turn of the outline along one boundary edge (rad): fillets get an
/// edge per this much of their arc however small they are.
pub const MAX_EDGE_TURN: f64 = 0.35;
/// Smallest angle the refinement aims at (degrees); Ruppert's algorithm
/// terminates for limits up to about 30°.
const ANGLE_LIMIT_DEG: f64 = 25.0;
/// Most triangles a section mesh may have: beyond it the size is surely a
/// unit mistake (a millimetre given as metres).
pub const MAX_SECTION_TRIANGLES: usize = 200_000;
/// Points closer to y = 0 than this (m) are on the centre line.
const CENTRE_LINE: f64 = 1e-12;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SectionMeshError {
    #[error("section element size {0} m must be positive and finite")]
    InvalidSize(f64),
    #[error("section element size {size} m would need about {triangles} triangles, more than {MAX_SECTION_TRIANGLES}")]
    TooFine { size: f64, triangles: usize },
    #[error("the solid rail needs a profile symmetric about y = 0: {0}")]
    NotSymmetric(String),
    #[error("the section triangulation failed: {0}")]
    Triangulation(String),
    #[error("the point ({y}, {z}) m to be a section node is not on the outline")]
    OffOutline { y: f64, z: f64 },
    #[error("section triangle {triangle} is distorted (Jacobian {determinant:e} at a sampling point)")]
    Distorted { triangle: usize, determinant: f64 },
}

/// A 6-node triangle mesh of a cross-section, in the profile's own frame
/// (y lateral, z up; `DVec2::x` is y, `DVec2::y` is z, as in [`RailProfile`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SectionMesh {
    pub nodes: Vec<DVec2>,
    /// Corners counter-clockwise, then the mid-side nodes of edges 0–1, 1–2, 2–0.
    pub triangles: Vec<[usize; 6]>,
    /// Whether each node is a triangle corner (not a mid-side node).
    pub is_corner: Vec<bool>,
    /// The element size it was made for, m.
    pub size: f64,
}

/// Integration points of the unit triangle (ξ, η) with weights summing to ½:
/// the 7-point rule exact for polynomials of degree 5 (Radon).
fn quadrature() -> [(DVec2, f64); 7] {
    let s15 = 15f64.sqrt();
    let (a1, b1) = ((6.0 - s15) / 21.0, (9.0 + 2.0 * s15) / 21.0);
    let (a2, b2) = ((6.0 + s15) / 21.0, (9.0 - 2.0 * s15) / 21.0);
    let (w0, w1, w2) = (9.0 / 80.0, (155.0 - s15) / 2400.0, (155.0 + s15) / 2400.0);
    let p = DVec2::new;
    [
        (p(1.0 / 3.0, 1.0 / 3.0), w0),
        (p(a1, a1), w1),
        (p(b1, a1), w1),
        (p(a1, b1), w1),
        (p(a2, a2), w2),
        (p(b2, a2), w2),
        (p(a2, b2), w2),
    ]
}

/// The six shape functions at (ξ, η) and their (ξ, η) gradients.
fn shape(p: DVec2) -> ([f64; 6], [DVec2; 6]) {
    let (x, e) = (p.x, p.y);
    let l = 1.0 - x - e;
    let n = [l * (2.0 * l - 1.0), x * (2.0 * x - 1.0), e * (2.0 * e - 1.0), 4.0 * l * x, 4.0 * x * e, 4.0 * e * l];
    let d = DVec2::new;
    let dn = [
        d(1.0 - 4.0 * l, 1.0 - 4.0 * l),
        d(4.0 * x - 1.0, 0.0),
        d(0.0, 4.0 * e - 1.0),
        d(4.0 * (l - x), -4.0 * x),
        d(4.0 * e, 4.0 * x),
        d(-4.0 * e, 4.0 * (l - e)),
    ];
    (n, dn)
}

/// One integration point of a section triangle, in physical coordinates.
#[derive(Clone, Copy, Debug)]
pub struct SectionPoint {
    pub position: DVec2,
    /// dA of the point (weight × Jacobian), m².
    pub weight: f64,
    /// Shape functions of the triangle's six nodes.
    pub shape: [f64; 6],
    /// Their physical gradients (∂/∂y, ∂/∂z).
    pub gradient: [DVec2; 6],
}

impl SectionMesh {
    /// Meshes `profile` to about `size` (m) edge length.
    pub fn new(profile: &RailProfile, size: f64) -> Result<Self, SectionMeshError> {
        Self::with_vertices(profile, size, &[])
    }

    /// Meshes `profile` with a node at each of the outline points `required`
    /// (and at their mirror images): where a contact is tied.
    pub fn with_vertices(profile: &RailProfile, size: f64, required: &[DVec2]) -> Result<Self, SectionMeshError> {
        if !(size.is_finite() && size > 0.0) {
            return Err(SectionMeshError::InvalidSize(size));
        }
        let mut half = right_half(profile.outline())?;
        let mut pinned = Vec::new();
        for &p in required {
            pinned.push(insert_on_outline(&mut half, DVec2::new(p.x.abs(), p.y))?);
        }
        let area = polygon_area(&half);
        let triangles = (4.0 * area / (3f64.sqrt() * size * size)).ceil() as usize * 2;
        if triangles > MAX_SECTION_TRIANGLES {
            return Err(SectionMeshError::TooFine { size, triangles });
        }
        let (boundary, mids) = resample(&half, size, &pinned);
        let (nodes, corners) = triangulate(&boundary, size)?;
        let mesh = quadratic_half(nodes, corners, &mids);
        let mesh = mirrored(mesh, size);
        mesh.check_jacobians()?;
        Ok(mesh)
    }

    /// The integration points of triangle `t`.
    pub fn points(&self, t: usize) -> impl Iterator<Item = SectionPoint> + '_ {
        let nodes = self.triangles[t].map(|n| self.nodes[n]);
        quadrature().into_iter().map(move |(p, w)| {
            let (n, dn) = shape(p);
            let (mut jy, mut jz) = (DVec2::ZERO, DVec2::ZERO);
            let mut position = DVec2::ZERO;
            for k in 0..6 {
                position += n[k] * nodes[k];
                jy += nodes[k].x * dn[k];
                jz += nodes[k].y * dn[k];
            }
            // J = [[∂y/∂ξ, ∂y/∂η], [∂z/∂ξ, ∂z/∂η]]; physical gradient = J⁻ᵀ ∇_ξ.
            let det = jy.x * jz.y - jy.y * jz.x;
            let gradient = dn.map(|g| DVec2::new(jz.y * g.x - jz.x * g.y, -jy.y * g.x + jy.x * g.y) / det);
            SectionPoint { position, weight: w * det, shape: n, gradient }
        })
    }

    /// ∫ f dA over the mesh.
    pub fn integrate(&self, f: impl Fn(DVec2) -> f64) -> f64 {
        (0..self.triangles.len()).flat_map(|t| self.points(t)).map(|p| p.weight * f(p.position)).sum()
    }

    /// Each corner node's tributary area (a third of each triangle it is a
    /// corner of, by the triangle's exact area), zero for mid-side nodes: the
    /// weights of a distributing coupling over the corners alone.
    pub fn corner_areas(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.nodes.len()];
        for t in 0..self.triangles.len() {
            let area: f64 = self.points(t).map(|p| p.weight).sum();
            for &n in &self.triangles[t][..3] {
                out[n] += area / 3.0;
            }
        }
        out
    }

    fn check_jacobians(&self) -> Result<(), SectionMeshError> {
        for t in 0..self.triangles.len() {
            if let Some(p) = self.points(t).find(|p| !(p.weight > 0.0)) {
                return Err(SectionMeshError::Distorted { triangle: t, determinant: p.weight });
            }
        }
        Ok(())
    }
}

/// The outline's half with y ≥ 0, from the foot-bottom centre to the crown
/// top, after checking that the outline is its own mirror image.
fn right_half(outline: &[DVec2]) -> Result<Vec<DVec2>, SectionMeshError> {
    let on_line: Vec<usize> = (0..outline.len()).filter(|&i| outline[i].x.abs() <= CENTRE_LINE).collect();
    let [bottom, top] = on_line[..] else {
        return Err(SectionMeshError::NotSymmetric(format!(
            "{} outline points lie on y = 0, where a symmetric outline has exactly two",
            on_line.len()
        )));
    };
    let (bottom, top) = if outline[bottom].y < outline[top].y { (bottom, top) } else { (top, bottom) };
    let n = outline.len();
    let walk = |from: usize, to: usize| -> Vec<DVec2> {
        let steps = (to + n - from) % n;
        (0..=steps).map(|k| outline[(from + k) % n]).collect()
    };
    let right = walk(bottom, top);
    let left = walk(top, bottom);
    let mirrored_left: Vec<DVec2> = left.iter().rev().map(|p| DVec2::new(-p.x, p.y)).collect();
    if right.len() != mirrored_left.len()
        || right.iter().zip(&mirrored_left).any(|(a, b)| a.distance(*b) > 1e-9)
        || right.iter().any(|p| p.x < -CENTRE_LINE)
    {
        return Err(SectionMeshError::NotSymmetric("the two halves of the outline differ".into()));
    }
    Ok(right)
}

/// Puts `p` into the half outline as a vertex (it must lie on one of its
/// segments; on a vertex, that vertex is it) and returns it.
fn insert_on_outline(half: &mut Vec<DVec2>, p: DVec2) -> Result<DVec2, SectionMeshError> {
    let tolerance = 1e-9;
    let nearest = half
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let d = w[1] - w[0];
            let t = ((p - w[0]).dot(d) / d.length_squared()).clamp(0.0, 1.0);
            (k, t, (w[0] + t * d).distance(p))
        })
        .min_by(|a, b| a.2.total_cmp(&b.2));
    match nearest {
        Some((k, t, distance)) if distance <= tolerance => {
            if t > 1e-9 && t < 1.0 - 1e-9 {
                half.insert(k + 1, p);
            }
            Ok(p)
        }
        _ => Err(SectionMeshError::OffOutline { y: p.x, z: p.y }),
    }
}

fn polygon_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    (0..n).map(|k| points[k].perp_dot(points[(k + 1) % n])).sum::<f64>() / 2.0
}

/// The closed half-section boundary (the outline half, then the centre line
/// down from the crown), resampled evenly between corners (and the `pinned`
/// outline vertices, kept) at spacing ≤ `size`:
/// the vertices in order, and for each boundary edge (vertex k to k + 1) the
/// point half-way along the outline.
fn resample(half: &[DVec2], size: f64, pinned: &[DVec2]) -> (Vec<DVec2>, Vec<DVec2>) {
    // The closed loop: half-outline, then the centre line back to its start.
    let mut loop_points = half.to_vec();
    let (top, bottom) = (half[half.len() - 1], half[0]);
    let steps = ((top.y - bottom.y) / size).ceil().max(1.0) as usize;
    loop_points.extend((1..steps).map(|k| top.lerp(bottom, k as f64 / steps as f64)));
    let n = loop_points.len();
    let turn = |i: usize| {
        let (a, b, c) = (loop_points[(i + n - 1) % n], loop_points[i], loop_points[(i + 1) % n]);
        (b - a).angle_to(c - b).abs()
    };
    // Corners: the centre line's two ends, every sharp turn and the pinned points.
    let corners: Vec<usize> = (0..n)
        .filter(|&i| i == 0 || i == half.len() - 1 || turn(i) > CORNER_TURN || pinned.contains(&loop_points[i]))
        .collect();
    let (mut vertices, mut mids) = (Vec::new(), Vec::new());
    for (c, &from) in corners.iter().enumerate() {
        let to = corners[(c + 1) % corners.len()];
        let chain: Vec<DVec2> = (0..=(to + n - from) % n).map(|k| loop_points[(from + k) % n]).collect();
        let walk = ChainMeasure::new(&chain, size);
        let pieces = walk.total().ceil().max(1.0) as usize;
        let step = walk.total() / pieces as f64;
        for p in 0..pieces {
            let (s0, s1) = (walk.arc_length(step * p as f64), walk.arc_length(step * (p + 1) as f64));
            vertices.push(if p == 0 { chain[0] } else { walk.point(s0) });
            mids.push(walk.point((s0 + s1) / 2.0));
        }
    }
    (vertices, mids)
}

/// A measure along a polyline that grows by 1 per `size` of length and by 1
/// per [`MAX_EDGE_TURN`] of turning (at its vertices): equal steps of it give
/// edges no longer than `size` that bend by at most that angle, so small
/// fillets get several edges.
struct ChainMeasure<'a> {
    chain: &'a [DVec2],
    /// Arc length at each vertex.
    length: Vec<f64>,
    /// The measure at each vertex before and after its turn.
    before: Vec<f64>,
    after: Vec<f64>,
}

impl<'a> ChainMeasure<'a> {
    fn new(chain: &'a [DVec2], size: f64) -> Self {
        let (mut length, mut before, mut after) = (vec![0.0], vec![0.0], vec![0.0]);
        for k in 1..chain.len() {
            let step = chain[k - 1].distance(chain[k]);
            let turn = match chain.get(k + 1) {
                Some(&next) => (chain[k] - chain[k - 1]).angle_to(next - chain[k]).abs(),
                None => 0.0,
            };
            length.push(length[k - 1] + step);
            before.push(after[k - 1] + step / size);
            after.push(before[k] + turn / MAX_EDGE_TURN);
        }
        ChainMeasure { chain, length, before, after }
    }

    fn total(&self) -> f64 {
        self.after[self.after.len() - 1]
    }

    /// The arc length where the measure is `m` (a vertex's while m is within its turn).
    fn arc_length(&self, m: f64) -> f64 {
        let k = self.after.partition_point(|&a| a < m).min(self.chain.len() - 1);
        if k == 0 || m >= self.before[k] {
            return self.length[k];
        }
        let t = (m - self.after[k - 1]) / (self.before[k] - self.after[k - 1]);
        self.length[k - 1] + t * (self.length[k] - self.length[k - 1])
    }

    /// The point at arc length `s`.
    fn point(&self, s: f64) -> DVec2 {
        let k = self.length.partition_point(|&l| l < s).clamp(1, self.chain.len() - 1);
        let t = (s - self.length[k - 1]) / (self.length[k] - self.length[k - 1]);
        self.chain[k - 1].lerp(self.chain[k], t.clamp(0.0, 1.0))
    }
}

/// Constrained Delaunay triangulation of the closed polygon `boundary`,
/// refined to triangles of about `size`: the vertices (the boundary's first,
/// in order) and the triangles' corners, counter-clockwise.
fn triangulate(boundary: &[DVec2], size: f64) -> Result<(Vec<DVec2>, Vec<[usize; 3]>), SectionMeshError> {
    let fail = |e: &dyn std::fmt::Debug| SectionMeshError::Triangulation(format!("{e:?}"));
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let handles = boundary
        .iter()
        .map(|p| cdt.insert(Point2::new(p.x, p.y)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| fail(&e))?;
    for k in 0..handles.len() {
        cdt.add_constraint(handles[k], handles[(k + 1) % handles.len()]);
    }
    let max_area = 3f64.sqrt() / 4.0 * size * size;
    let result = cdt.refine(
        RefinementParameters::new()
            .exclude_outer_faces(true)
            .with_max_allowed_area(max_area)
            .with_min_required_area(max_area / 64.0)
            .with_angle_limit(spade::AngleLimit::from_deg(ANGLE_LIMIT_DEG)),
    );
    if !result.refinement_complete {
        return Err(SectionMeshError::Triangulation("the refinement did not complete".into()));
    }
    let outer: HashSet<_> = result.excluded_faces.into_iter().collect();
    // Vertex numbering: the boundary's vertices keep their places.
    let mut index: HashMap<usize, usize> = handles.iter().enumerate().map(|(i, h)| (h.index(), i)).collect();
    let mut nodes = boundary.to_vec();
    let mut corners = Vec::new();
    for face in cdt.inner_faces().filter(|f| !outer.contains(&f.fix())) {
        let tri = face.vertices().map(|v| {
            *index.entry(v.fix().index()).or_insert_with(|| {
                let p = v.position();
                nodes.push(DVec2::new(p.x, p.y));
                nodes.len() - 1
            })
        });
        let (a, b, c) = (nodes[tri[0]], nodes[tri[1]], nodes[tri[2]]);
        corners.push(if (b - a).perp_dot(c - a) > 0.0 { tri } else { [tri[0], tri[2], tri[1]] });
    }
    Ok((nodes, corners))
}

/// Adds the mid-side nodes: on the outline for the boundary's edges (vertex
/// k to k + 1 of the first `mids.len()` nodes), straight elsewhere.
fn quadratic_half(mut nodes: Vec<DVec2>, corners: Vec<[usize; 3]>, mids: &[DVec2]) -> SectionMesh {
    let boundary = mids.len();
    let corner_count = nodes.len();
    let mut mid_of: HashMap<(usize, usize), usize> = HashMap::new();
    let triangles = corners
        .iter()
        .map(|&[a, b, c]| {
            let mut mid = |p: usize, q: usize| {
                *mid_of.entry((p.min(q), p.max(q))).or_insert_with(|| {
                    let on_outline = match (p.min(q), p.max(q)) {
                        (lo, hi) if hi < boundary && hi == lo + 1 => Some(mids[lo]),
                        (0, hi) if hi == boundary - 1 => Some(mids[hi]),
                        _ => None,
                    };
                    nodes.push(on_outline.unwrap_or((nodes[p] + nodes[q]) / 2.0));
                    nodes.len() - 1
                })
            };
            [a, b, c, mid(a, b), mid(b, c), mid(c, a)]
        })
        .collect();
    let is_corner = (0..nodes.len()).map(|i| i < corner_count).collect();
    SectionMesh { nodes, triangles, is_corner, size: 0.0 }
}

/// The half mesh and its mirror image, nodes on y = 0 shared.
fn mirrored(half: SectionMesh, size: f64) -> SectionMesh {
    let mut nodes = half.nodes.clone();
    let mut is_corner = half.is_corner.clone();
    let image: Vec<usize> = half
        .nodes
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.x.abs() <= CENTRE_LINE {
                i
            } else {
                nodes.push(DVec2::new(-p.x, p.y));
                is_corner.push(half.is_corner[i]);
                nodes.len() - 1
            }
        })
        .collect();
    let mut triangles = half.triangles.clone();
    triangles.extend(half.triangles.iter().map(|t| [t[0], t[2], t[1], t[5], t[4], t[3]].map(|n| image[n])));
    SectionMesh { nodes, triangles, is_corner, size }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Area, centroid and second moments of the CHN60 mesh against the
    /// outline's exact polygon integrals (`RailProfile::properties`, an
    /// independent formula): the quadratic edges through outline points
    /// differ from the polygon by far less than the tolerance.
    #[test]
    fn chn60_mesh_integrals_equal_the_outline_polygon_integrals() {
        let profile = RailProfile::chn60().unwrap();
        let exact = profile.properties().unwrap();
        for size in [0.012, 0.006] {
            let mesh = SectionMesh::new(&profile, size).unwrap();
            let area = mesh.integrate(|_| 1.0);
            let zc = mesh.integrate(|p| p.y) / area;
            let yc = mesh.integrate(|p| p.x) / area;
            let iv = mesh.integrate(|p| (p.y - zc).powi(2));
            let il = mesh.integrate(|p| p.x * p.x);
            let rel = |a: f64, b: f64| (a - b).abs() / b;
            assert!(rel(area, exact.area) < 2e-4, "size {size}: area {area} vs {}", exact.area);
            assert!((zc - exact.centroid.y).abs() < 2e-5 && yc.abs() < 1e-15, "size {size}: centroid {yc} {zc}");
            assert!(rel(iv, exact.i_vertical) < 5e-4 && rel(il, exact.i_lateral) < 5e-4, "size {size}: {iv} {il}");
        }
    }

    /// The mesh is its own mirror image, the requested size bounds the
    /// boundary's edges, and finer sizes give more triangles.
    #[test]
    fn chn60_mesh_is_symmetric_and_sized() {
        let profile = RailProfile::chn60().unwrap();
        let coarse = SectionMesh::new(&profile, 0.01).unwrap();
        let fine = SectionMesh::new(&profile, 0.005).unwrap();
        assert!(fine.triangles.len() > 2 * coarse.triangles.len());
        for mesh in [&coarse, &fine] {
            for p in &mesh.nodes {
                assert!(mesh.nodes.iter().any(|q| q.distance(DVec2::new(-p.x, p.y)) < 1e-12));
            }
            for t in &mesh.triangles {
                for (a, b) in [(0, 1), (1, 2), (2, 0)] {
                    assert!(mesh.nodes[t[a]].distance(mesh.nodes[t[b]]) < 1.5 * mesh.size);
                }
            }
        }
    }

    /// A rectangle's corners survive as vertices: its mesh integrates the
    /// area and I exactly (straight edges, a degree-5 rule).
    #[test]
    fn rectangle_mesh_keeps_its_corners() {
        let (b, h) = (0.04, 0.1);
        let outline = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(b / 2.0, 0.0),
            DVec2::new(b / 2.0, h),
            DVec2::new(0.0, h),
            DVec2::new(-b / 2.0, h),
            DVec2::new(-b / 2.0, 0.0),
        ];
        let mesh = SectionMesh::new(&RailProfile::from_outline("box", outline).unwrap(), 0.01).unwrap();
        assert!((mesh.integrate(|_| 1.0) - b * h).abs() < 1e-15);
        assert!((mesh.integrate(|p| p.x * p.x) - h * b.powi(3) / 12.0).abs() < 1e-18);
    }

    /// A required head point becomes a node, on both sides.
    #[test]
    fn a_required_outline_point_is_a_node() {
        let profile = RailProfile::chn60().unwrap();
        let (p, _) = profile.head_contact_point(0.6).unwrap();
        let mesh = SectionMesh::with_vertices(&profile, 0.012, &[p]).unwrap();
        for q in [p, DVec2::new(-p.x, p.y)] {
            assert!(mesh.nodes.iter().zip(&mesh.is_corner).any(|(n, &c)| c && n.distance(q) < 1e-15), "{q}");
        }
        let off = SectionMesh::with_vertices(&profile, 0.012, &[DVec2::new(0.0, 0.1)]).unwrap_err();
        assert!(matches!(off, SectionMeshError::OffOutline { .. }), "{off}");
    }

    #[test]
    fn bad_sizes_and_asymmetric_outlines_are_errors() {
        let profile = RailProfile::chn60().unwrap();
        assert_eq!(SectionMesh::new(&profile, -1.0), Err(SectionMeshError::InvalidSize(-1.0)));
        assert!(matches!(SectionMesh::new(&profile, 1e-5), Err(SectionMeshError::TooFine { .. })));
        let skew = vec![DVec2::new(0.0, 0.0), DVec2::new(0.1, 0.0), DVec2::new(0.0, 0.1), DVec2::new(-0.05, 0.05)];
        let e = SectionMesh::new(&RailProfile::from_outline("skew", skew).unwrap(), 0.01).unwrap_err();
        assert!(matches!(e, SectionMeshError::NotSymmetric(_)), "{e}");
    }
}
