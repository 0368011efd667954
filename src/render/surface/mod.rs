//! The model made drawable: the triangles and ghost edges of the wheelset's
//! solid surface, the rails swept along their beams, sleepers, ground and the
//! supports' spring glyphs, and for every vertex how its displacement follows
//! from the model's DOFs. This is the only part of the renderer that reads the
//! finite element model; the GPU side sees [`super::primitives`].
//!
//! The surface is built once per model. A vertex stores its undeformed
//! position and two surface tangents A, B (outward normal A × B); its
//! [`Interpolation`] gives the displacement u and the derivatives ∂u/∂a,
//! ∂u/∂b along the same parameters, so the GPU can deform the tangents with
//! the mode and light the deformed surface exactly (to first order).
//! Chunks of the index lists carry a [`Layer`], so that sleepers and the
//! support spring glyphs are switched per frame by skipping draw ranges.

mod rails;
mod solid_faces;
mod springs;

use std::ops::Range;

use glam::{DVec3, Vec3};

use crate::render::primitives::{Chunk, Landmarks, Layer, ModalVertex, StaticVertex, SurfaceKind};
use crate::solver::model::track::RailLayout;
use crate::solver::model::Model;

use rails::add_rails;
use solid_faces::add_solids;
use springs::add_springs;

/// Displacement of a vertex and its derivatives along the tangents A and B.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LocalDisplacement {
    pub u: DVec3,
    pub du_a: DVec3,
    pub du_b: DVec3,
}

/// How a vertex's displacement follows from the model's DOF vector.
#[derive(Clone, Debug)]
pub enum Interpolation {
    /// Not moved by the mode (sleepers, ground).
    Fixed,
    /// A point of a quadratic solid face: u = Σ Nₖ uₖ over the face nodes,
    /// each with its first DOF (ux, uy, uz follow), shape value and the
    /// shape derivatives along the face parameters a, b.
    Solid { first_dofs: [usize; 8], count: usize, n: [f64; 8], dn_a: [f64; 8], dn_b: [f64; 8] },
    /// A point of a rail's surface: the section point `point`, with
    /// `offset_a` = ∂r/∂a along the outline; b is x itself.
    Beam { point: SectionPoint, offset_a: DVec3 },
    /// A point of a spring glyph, between its end on a rail (`anchor`) and
    /// its fixed end: u = w u_anchor with the weight w falling linearly from
    /// 1 to 0 along the glyph, so the coil stretches and compresses with the
    /// rail; `weight_a` = ∂w/∂a along the coil's wire, and the weight is
    /// constant round the wire (∂w/∂b = 0).
    Glyph { anchor: GlyphAnchor, weight: f64, weight_a: f64 },
}

/// What a spring glyph's rail end moves with.
#[derive(Clone, Copy, Debug)]
pub enum GlyphAnchor {
    /// A point carried by a beam rail's cross-section.
    Section(SectionPoint),
    /// A node of a solid rail segment (its first DOF; ux, uy, uz follow):
    /// the foot node that one of the support's springs acts on.
    Node(usize),
}

impl GlyphAnchor {
    /// Displacement of the anchor from a real DOF vector.
    pub fn displacement(&self, dofs: &[f64]) -> DVec3 {
        match self {
            GlyphAnchor::Section(point) => point.displacement(dofs),
            GlyphAnchor::Node(d) => DVec3::new(dofs[*d], dofs[d + 1], dofs[d + 2]),
        }
    }
}

/// A point carried rigidly by a rail cross-section: on the beam element
/// with nodes' first DOFs `first_dofs` and length `length` (along +x), at
/// ξ ∈ [0, 1], at `offset` r from the beam axis. It moves by u + θ × r.
#[derive(Clone, Copy, Debug)]
pub struct SectionPoint {
    pub first_dofs: [usize; 2],
    pub length: f64,
    pub xi: f64,
    pub offset: DVec3,
}

impl SectionPoint {
    /// The section's interpolated motion at this point's ξ.
    fn section_motion(&self, dofs: &[f64]) -> SectionMotion {
        let node = |i: usize| -> [f64; 6] { std::array::from_fn(|k| dofs[self.first_dofs[i] + k]) };
        beam_section_motion(node(0), node(1), self.length, self.xi)
    }

    /// Displacement u + θ × r of the point from a real DOF vector.
    pub fn displacement(&self, dofs: &[f64]) -> DVec3 {
        let section = self.section_motion(dofs);
        section.u + section.theta.cross(self.offset)
    }
}

impl Interpolation {
    /// Evaluates the displacement from a real DOF vector (Re or Im of a mode).
    pub fn evaluate(&self, dofs: &[f64]) -> LocalDisplacement {
        match self {
            Interpolation::Fixed => LocalDisplacement::default(),
            Interpolation::Solid { first_dofs, count, n, dn_a, dn_b } => {
                let mut out = LocalDisplacement::default();
                for k in 0..*count {
                    let d = first_dofs[k];
                    let node = DVec3::new(dofs[d], dofs[d + 1], dofs[d + 2]);
                    out.u += n[k] * node;
                    out.du_a += dn_a[k] * node;
                    out.du_b += dn_b[k] * node;
                }
                out
            }
            Interpolation::Beam { point, offset_a } => {
                let section = point.section_motion(dofs);
                LocalDisplacement {
                    u: section.u + section.theta.cross(point.offset),
                    du_a: section.theta.cross(*offset_a),
                    du_b: section.du_dx + section.dtheta_dx.cross(point.offset),
                }
            }
            Interpolation::Glyph { anchor, weight, weight_a } => {
                let end = anchor.displacement(dofs);
                LocalDisplacement { u: *weight * end, du_a: *weight_a * end, du_b: DVec3::ZERO }
            }
        }
    }
}

/// Axis displacement and section rotation of a beam element at ξ, with their
/// x-derivatives.
struct SectionMotion {
    u: DVec3,
    theta: DVec3,
    du_dx: DVec3,
    dtheta_dx: DVec3,
}

/// Interpolates a beam element along +x between node values (ux, uy, uz,
/// rx, ry, rz) at ξ = 0 and 1, as the beam shape functions do: cubic
/// Hermite for the transverse displacements with the rotations as slopes
/// (uy′ = rz, uz′ = −ry), linear for extension and twist. The section
/// rotations inside follow from the slopes, so the drawn axis is C¹ across
/// elements. (The Timoshenko element's shear terms change its internal shape
/// by O(Φ), under 1 % for 50 mm rail elements; ignored for drawing.)
fn beam_section_motion(a: [f64; 6], b: [f64; 6], length: f64, xi: f64) -> SectionMotion {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    // Hermite basis and its first and second derivatives with respect to x.
    let h = [1.0 - 3.0 * x2 + 2.0 * x3, length * (xi - 2.0 * x2 + x3), 3.0 * x2 - 2.0 * x3, length * (x3 - x2)];
    let dh = [
        (-6.0 * xi + 6.0 * x2) / length,
        1.0 - 4.0 * xi + 3.0 * x2,
        (6.0 * xi - 6.0 * x2) / length,
        3.0 * x2 - 2.0 * xi,
    ];
    let ddh = [
        (-6.0 + 12.0 * xi) / (length * length),
        (-4.0 + 6.0 * xi) / length,
        (6.0 - 12.0 * xi) / (length * length),
        (6.0 * xi - 2.0) / length,
    ];
    let hermite = |basis: &[f64; 4], va: f64, sa: f64, vb: f64, sb: f64| {
        basis[0] * va + basis[1] * sa + basis[2] * vb + basis[3] * sb
    };
    // Transverse values with their slopes: v = uy (slope rz), w = uz (slope −ry).
    let v = |basis: &[f64; 4]| hermite(basis, a[1], a[5], b[1], b[5]);
    let w = |basis: &[f64; 4]| hermite(basis, a[2], -a[4], b[2], -b[4]);
    let linear = |k: usize| (a[k] + xi * (b[k] - a[k]), (b[k] - a[k]) / length);
    let (ux, dux) = linear(0);
    let (rx, drx) = linear(3);
    SectionMotion {
        u: DVec3::new(ux, v(&h), w(&h)),
        theta: DVec3::new(rx, -w(&dh), v(&dh)),
        du_dx: DVec3::new(dux, v(&dh), w(&dh)),
        dtheta_dx: DVec3::new(drx, -w(&ddh), v(&ddh)),
    }
}

/// Drawable geometry of a model: vertices, surface triangles, ghost edges.
#[derive(Clone, Debug)]
pub struct SceneGeometry {
    pub vertices: Vec<StaticVertex>,
    pub interpolation: Vec<Interpolation>,
    /// Triangle list, counter-clockwise seen from outside.
    pub triangles: Vec<u32>,
    /// Line list of the undeformed feature edges (element edges of the
    /// wheelset surface, profile creases along the rails).
    pub edges: Vec<u32>,
    /// Parts of the index lists with their undeformed bounds and layer, so
    /// that a frame draws only what its camera can see and its layers show.
    pub chunks: Vec<Chunk>,
    /// The sleeper support spring glyphs (drawn in [`Layer::Springs`]).
    pub springs: Vec<SpringGlyph>,
    pub landmarks: Landmarks,
    /// DOF count of the model the interpolation refers to.
    pub ndof: usize,
}

/// Where a chunk's indices start (from [`SceneGeometry::begin_chunk`]).
#[derive(Clone, Copy, Debug)]
pub(super) struct ChunkStart {
    triangles: u32,
    edges: u32,
    layer: Layer,
}

/// Which way a support spring acts (global axis, as the model's ground springs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpringDirection {
    /// k_V along z, between the rail foot and the sleeper top.
    Vertical,
    /// k_L along y, between the foot's field side and a post on the sleeper.
    Lateral,
}

/// One spring glyph: a coil between a point carried by a rail and a fixed
/// point, its vertices ring by ring from the rail end to the fixed end.
#[derive(Clone, Debug, PartialEq)]
pub struct SpringGlyph {
    pub direction: SpringDirection,
    /// Index of the rail in `Model::rails`.
    pub rail: usize,
    /// x of the sleeper support, m.
    pub x: f64,
    /// The coil's axis ends, undeformed, m.
    pub rail_end: DVec3,
    pub fixed_end: DVec3,
    /// The coil's vertices, `ring` per cross-section of the wire.
    pub vertices: Range<u32>,
    pub ring: u32,
}

impl SpringGlyph {
    /// The wire's first cross-section, at the rail end (moves with the rail).
    pub fn rail_end_vertices(&self) -> Range<u32> {
        self.vertices.start..self.vertices.start + self.ring
    }

    /// The wire's last cross-section, at the fixed end (does not move).
    pub fn fixed_end_vertices(&self) -> Range<u32> {
        self.vertices.end - self.ring..self.vertices.end
    }
}

/// Sleeper block size not given by the scenario: a standard concrete
/// sleeper's length and depth, m (only drawn, not modelled).
const SLEEPER_LENGTH: f64 = 2.6;
const SLEEPER_DEPTH: f64 = 0.2;
/// Rail pad between rail foot and sleeper, m (drawn gap).
const PAD_THICKNESS: f64 = 0.01;
/// How much lower the sleepers are drawn when the spring glyphs are shown,
/// m: the pad gap alone is too thin for a coil to read as one. Like the
/// sleeper blocks themselves this is drawing only; the model's springs tie
/// the rail to the ground.
pub const SPRING_ROOM: f64 = 0.08;

impl SceneGeometry {
    /// No surfaces yet, for a model of `ndof` DOFs.
    pub(super) fn empty(landmarks: Landmarks, ndof: usize) -> SceneGeometry {
        SceneGeometry {
            vertices: Vec::new(),
            interpolation: Vec::new(),
            triangles: Vec::new(),
            edges: Vec::new(),
            chunks: Vec::new(),
            springs: Vec::new(),
            landmarks,
            ndof,
        }
    }

    /// The wheelset surface, both rails over their full length, sleepers,
    /// ground, and the support springs with the sleepers lowered for them.
    pub fn new(model: &Model) -> SceneGeometry {
        let mut geometry = SceneGeometry::empty(landmarks(model), model.ndof);
        let start = geometry.begin_chunk(Layer::Always);
        add_solids(&mut geometry, model);
        geometry.end_chunk(start);
        add_rails(&mut geometry, model);
        let top = sleeper_top(model);
        let start = geometry.begin_chunk(Layer::Sleepers);
        add_sleepers(&mut geometry, model, top);
        geometry.end_chunk(start);
        let start = geometry.begin_chunk(Layer::Always);
        add_ground(&mut geometry, model);
        geometry.end_chunk(start);
        let start = geometry.begin_chunk(Layer::SprungSleepers);
        add_sleepers(&mut geometry, model, top - SPRING_ROOM);
        geometry.end_chunk(start);
        add_springs(&mut geometry, model, top - SPRING_ROOM);
        geometry
    }

    /// Marks the start of a chunk of `layer` at the current ends of the index lists.
    pub(super) fn begin_chunk(&self, layer: Layer) -> ChunkStart {
        ChunkStart { triangles: self.triangles.len() as u32, edges: self.edges.len() as u32, layer }
    }

    /// Closes the chunk begun at `start` (if it has any indices) with the
    /// bounds of the vertices it uses.
    pub(super) fn end_chunk(&mut self, start: ChunkStart) {
        let triangles = start.triangles..self.triangles.len() as u32;
        let edges = start.edges..self.edges.len() as u32;
        let used = self.triangles[triangles.start as usize..].iter().chain(&self.edges[edges.start as usize..]);
        let (low, high) = used.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &i| {
            let p = Vec3::from_array(self.vertices[i as usize].position);
            (lo.min(p), hi.max(p))
        });
        if low.cmple(high).all() {
            self.chunks.push(Chunk { triangles, edges, low, high, layer: start.layer });
        }
    }

    /// Appends a vertex and returns its index.
    pub(super) fn push(
        &mut self,
        position: DVec3,
        tangent_a: DVec3,
        tangent_b: DVec3,
        surface: SurfaceKind,
        interpolation: Interpolation,
    ) -> u32 {
        let index = self.vertices.len() as u32;
        self.vertices.push(StaticVertex {
            position: position.as_vec3().to_array(),
            tangent_a: tangent_a.as_vec3().to_array(),
            tangent_b: tangent_b.as_vec3().to_array(),
            surface: surface as u32,
        });
        self.interpolation.push(interpolation);
        index
    }

    /// Static axis-aligned box (flat-shaded, one quad per face).
    pub(super) fn push_box(&mut self, low: DVec3, high: DVec3, surface: SurfaceKind) {
        let size = high - low;
        // Each face: a corner and two edge vectors whose cross product points outward.
        let faces = [
            (low, DVec3::Y * size.y, DVec3::X * size.x), // bottom (−z)
            (DVec3::new(low.x, low.y, high.z), DVec3::X * size.x, DVec3::Y * size.y), // top (+z)
            (low, DVec3::X * size.x, DVec3::Z * size.z), // −y
            (DVec3::new(low.x, high.y, low.z), DVec3::Z * size.z, DVec3::X * size.x), // +y
            (low, DVec3::Z * size.z, DVec3::Y * size.y), // −x
            (DVec3::new(high.x, low.y, low.z), DVec3::Y * size.y, DVec3::Z * size.z), // +x
        ];
        for (corner, a, b) in faces {
            self.push_quad(corner, a, b, surface);
        }
    }

    /// Static parallelogram corner, corner + a, corner + a + b, corner + b.
    fn push_quad(&mut self, corner: DVec3, a: DVec3, b: DVec3, surface: SurfaceKind) {
        let (ta, tb) = (a.normalize(), b.normalize());
        let first = self.vertices.len() as u32;
        for p in [corner, corner + a, corner + a + b, corner + b] {
            self.push(p, ta, tb, surface, Interpolation::Fixed);
        }
        self.triangles.extend([first, first + 1, first + 2, first, first + 2, first + 3]);
    }

    /// Per-vertex Re/Im data of a complex mode given as its real and
    /// imaginary DOF vectors (each of length `ndof`).
    pub fn modal_vertices(&self, re: &[f64], im: &[f64]) -> Vec<ModalVertex> {
        let f = |v: DVec3| v.as_vec3().to_array();
        self.interpolation
            .iter()
            .map(|interp| {
                let (r, i) = (interp.evaluate(re), interp.evaluate(im));
                ModalVertex {
                    re_u: f(r.u),
                    im_u: f(i.u),
                    re_da: f(r.du_a),
                    im_da: f(i.du_a),
                    re_db: f(r.du_b),
                    im_db: f(i.du_b),
                }
            })
            .collect()
    }

    /// Position of vertex `index`, m.
    pub fn position(&self, index: usize) -> Vec3 {
        Vec3::from_array(self.vertices[index].position)
    }
}

fn landmarks(model: &Model) -> Landmarks {
    let axis_distance = |p: DVec3| (p.x * p.x + p.z * p.z).sqrt();
    let contacts = model.contacts.each_ref().map(|c| c.point);
    let nodes = &model.wheelset.mesh.nodes;
    let flange_radius = nodes.iter().map(|&p| axis_distance(p)).fold(0.0, f64::max);
    let (y_min, y_max) =
        nodes.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p.y), hi.max(p.y)));
    Landmarks {
        contacts,
        wheel_radius: 0.5 * (axis_distance(contacts[0]) + axis_distance(contacts[1])),
        flange_radius,
        wheelset_y: [y_min, y_max],
        rail_length: model.scenario.track.rail_length,
        track_centre_y: 0.5 * (model.rails[0].axis_origin.y + model.rails[1].axis_origin.y),
        ground_z: sleeper_top(model) - SLEEPER_DEPTH * 0.75,
    }
}

/// Height of the sleeper tops: a pad below the lower rail foot.
fn sleeper_top(model: &Model) -> f64 {
    let foot = model.profile.foot_bottom();
    model
        .rails
        .iter()
        .map(|rail| {
            let centre = glam::DVec2::new(rail.profile_centroid.x, foot) - rail.profile_centroid;
            (rail.axis_origin + rail.frame.to_global(centre)).z
        })
        .fold(f64::INFINITY, f64::min)
        - PAD_THICKNESS
}

/// One sleeper block under both rails at every support, its top at `top`.
fn add_sleepers(geometry: &mut SceneGeometry, model: &Model, top: f64) {
    let track = &model.scenario.track;
    let layout = RailLayout::new(&model.scenario);
    let yc = geometry.landmarks.track_centre_y;
    for support in &layout.supports {
        let half = DVec3::new(track.sleeper_width / 2.0, SLEEPER_LENGTH / 2.0, 0.0);
        let centre = DVec3::new(support.x, yc, top);
        geometry.push_box(centre - half - DVec3::Z * SLEEPER_DEPTH, centre + half, SurfaceKind::Sleeper);
    }
}

/// The ground (ballast) plane that the sleepers sit in.
fn add_ground(geometry: &mut SceneGeometry, model: &Model) {
    let track = &model.scenario.track;
    let yc = geometry.landmarks.track_centre_y;
    let margin = 2.0;
    let (length, width) = (track.rail_length + 2.0 * margin, 4.0 * SLEEPER_LENGTH);
    let corner = DVec3::new(-length / 2.0, yc - width / 2.0, geometry.landmarks.ground_z);
    geometry.push_quad(corner, DVec3::X * length, DVec3::Y * width, SurfaceKind::Ground);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A beam bent into an exact cubic v(x) = c x³ (and w = −v) takes the
    /// cubic exactly from its nodal values and slopes: Hermite interpolation
    /// reproduces cubics, with rotation = slope and curvature v″ = 6 c x.
    #[test]
    fn beam_interpolation_reproduces_a_cubic_closed_form() {
        let (c, length, x0) = (0.7, 0.05, 0.3);
        let v = |x: f64| c * x * x * x;
        let dv = |x: f64| 3.0 * c * x * x;
        let node = |x: f64| [0.1 * x, v(x), -v(x), 0.02 * x, dv(x), dv(x)];
        for xi in [0.0, 0.25, 0.6, 1.0] {
            let m = beam_section_motion(node(x0), node(x0 + length), length, xi);
            let x = x0 + xi * length;
            assert!((m.u - DVec3::new(0.1 * x, v(x), -v(x))).length() < 1e-14);
            assert!((m.theta - DVec3::new(0.02 * x, dv(x), dv(x))).length() < 1e-13);
            assert!((m.du_dx - DVec3::new(0.1, dv(x), -dv(x))).length() < 1e-12);
            assert!((m.dtheta_dx - DVec3::new(0.02, 6.0 * c * x, 6.0 * c * x)).length() < 1e-9, "{xi}");
        }
    }
}
