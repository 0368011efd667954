//! Glyphs of the sleeper supports: the model's vertical (k_V) and lateral
//! (k_L) spring–dampers to ground, drawn as coils of wire.
//!
//! Each coil runs from a point carried by its rail's cross-section (the end
//! that moves with the mode; under a solid rail segment, the foot node
//! nearest to it that the support's springs act on) to a fixed point on the
//! sleeper; in between the
//! displacement falls linearly ([`Interpolation::Glyph`]), so the GPU
//! stretches and compresses the coil with the same Re/Im vertex data as the
//! rest of the scene and nothing is rebuilt per frame. The vertical coils
//! stand where the model's vertical springs act (the two points across the
//! foot's bearing width), the lateral coil on the foot's field side, pushing
//! against a small post. The sleepers under them are drawn
//! [`SPRING_ROOM`](super::SPRING_ROOM) lower so the coils have room.

use std::f64::consts::TAU;
use std::ops::Range;

use glam::{DVec2, DVec3};

use crate::solver::model::contact::Side;
use crate::solver::model::section::RailProfile;
use crate::solver::model::track::RailLayout;
use crate::solver::model::{Model, SupportKind};

use super::{GlyphAnchor, Interpolation, SceneGeometry, SectionPoint, SpringDirection, SpringGlyph};
use crate::render::primitives::{Layer, SurfaceKind};

/// A coil's shape: radius of the helix, radius of the wire, turns.
struct Coil {
    radius: f64,
    wire_radius: f64,
    turns: f64,
}

/// Vertical coils: two side by side under the foot (84 mm apart for a
/// 146 mm bearing width), so narrower than half that spacing.
const VERTICAL_COIL: Coil = Coil { radius: 0.018, wire_radius: 0.003, turns: 4.0 };
const LATERAL_COIL: Coil = Coil { radius: 0.012, wire_radius: 0.0025, turns: 4.0 };
/// Length of the lateral coil from the foot edge to its post, m.
const LATERAL_LENGTH: f64 = 0.06;
/// The post the lateral coil pushes against: size along x and y, and how
/// far it reaches above the coil, m.
const POST_WIDTH: f64 = 0.03;
const POST_THICKNESS: f64 = 0.02;
const POST_HEAD: f64 = 0.01;
/// How finely a coil is tessellated: wire cross-sections per turn, and
/// vertices round each.
struct Detail {
    segments_per_turn: usize,
    wire_sides: usize,
}

/// Round coils where the close-ups see them (the sleepers within
/// `NEAR_REACH` of the wheelset, as far as the rails are drawn densely);
/// beyond, where only the track view sees coils a few pixels tall, a
/// coarse zig-zag of the same shape keeps the vertex count down.
const NEAR_DETAIL: Detail = Detail { segments_per_turn: 12, wire_sides: 6 };
const FAR_DETAIL: Detail = Detail { segments_per_turn: 6, wire_sides: 4 };
const NEAR_REACH: f64 = 3.0;
/// Foot outline points within this distance of the foot's outermost point
/// make up its edge face, m.
const FOOT_EDGE_TOLERANCE: f64 = 5e-4;

/// Adds the coils (and posts) of every sleeper support under both rails,
/// one chunk per rail and sleeper, the sleeper tops at `sleeper_top`.
pub(super) fn add_springs(geometry: &mut SceneGeometry, model: &Model, sleeper_top: f64) {
    let layout = RailLayout::new(&model.scenario);
    let centre_y = geometry.landmarks.track_centre_y;
    for (index, rail) in model.rails.iter().enumerate() {
        let sleeper_springs = |axis: usize| {
            let mut offsets: Vec<DVec3> = Vec::new();
            let acting = model.supports.iter().filter(|s| {
                s.kind == SupportKind::Sleeper(rail.side) && s.axis == axis && model.node_dofs(s.node) == 6
            });
            for s in acting {
                if offsets.iter().all(|o| o.distance(s.offset) > 1e-9) {
                    offsets.push(s.offset);
                }
            }
            offsets
        };
        let vertical = sleeper_springs(2);
        let has_lateral = !sleeper_springs(1).is_empty();
        let field = (rail.axis_origin.y - centre_y).signum();
        let edge = rail.frame.to_global(foot_edge(&model.profile, field) - rail.profile_centroid);
        let x: Vec<f64> = rail.nodes.iter().map(|&n| model.positions[n].x).collect();
        let solid_gap = rail.solid.as_ref().map(|s| s.gap);
        for support in &layout.supports {
            let Some((e, xi)) = element_at(&x, support.x) else {
                continue;
            };
            let (a, b) = (rail.nodes[e], rail.nodes[e + 1]);
            let axis = model.positions[a].lerp(model.positions[b], xi);
            // Under a solid segment the springs act on its foot nodes: a coil moves with the
            // node of its direction's springs at this sleeper nearest to its rail end.
            let anchor = |offset: DVec3, direction: usize| -> Option<GlyphAnchor> {
                if solid_gap == Some(e) {
                    let node = nearest_support_node(model, rail.side, direction, support.x, axis + offset)?;
                    Some(GlyphAnchor::Node(model.first_dof[node]))
                } else {
                    Some(GlyphAnchor::Section(SectionPoint {
                        first_dofs: [model.first_dof[a], model.first_dof[b]],
                        length: x[e + 1] - x[e],
                        xi,
                        offset,
                    }))
                }
            };
            let detail = if support.x.abs() <= NEAR_REACH { &NEAR_DETAIL } else { &FAR_DETAIL };
            let glyph = |direction, rail_end, fixed_end, vertices| SpringGlyph {
                direction,
                rail: index,
                x: support.x,
                rail_end,
                fixed_end,
                vertices,
                ring: detail.wire_sides as u32,
            };
            let start = geometry.begin_chunk(Layer::Springs);
            for &offset in &vertical {
                let top = axis + offset;
                let bottom = DVec3::new(top.x, top.y, sleeper_top);
                if let (true, Some(anchor)) = (top.z > bottom.z, anchor(offset, 2)) {
                    let vertices = push_coil(geometry, &VERTICAL_COIL, detail, top, bottom, anchor);
                    geometry.springs.push(glyph(SpringDirection::Vertical, top, bottom, vertices));
                }
            }
            if let (true, Some(anchor)) = (has_lateral, anchor(edge, 1)) {
                let foot = axis + edge;
                let post_face = foot + field * LATERAL_LENGTH * DVec3::Y;
                let vertices = push_coil(geometry, &LATERAL_COIL, detail, foot, post_face, anchor);
                geometry.springs.push(glyph(SpringDirection::Lateral, foot, post_face, vertices));
                let back = post_face.y + field * POST_THICKNESS;
                geometry.push_box(
                    DVec3::new(support.x - POST_WIDTH / 2.0, post_face.y.min(back), sleeper_top),
                    DVec3::new(
                        support.x + POST_WIDTH / 2.0,
                        post_face.y.max(back),
                        post_face.z + LATERAL_COIL.radius + POST_HEAD,
                    ),
                    SurfaceKind::Sleeper,
                );
            }
            geometry.end_chunk(start);
        }
    }
}

/// Of the solid foot nodes (3 DOFs) that the `side` rail's sleeper springs along `direction` act
/// on at the sleeper at `sleeper_x` (within half its width), the one nearest to `point`.
fn nearest_support_node(model: &Model, side: Side, direction: usize, sleeper_x: f64, point: DVec3) -> Option<usize> {
    let half_width = model.scenario.track.sleeper_width / 2.0 + 1e-9;
    model
        .supports
        .iter()
        .filter(|s| {
            s.kind == SupportKind::Sleeper(side)
                && s.axis == direction
                && model.node_dofs(s.node) == 3
                && (model.positions[s.node].x - sleeper_x).abs() <= half_width
        })
        .map(|s| s.node)
        .min_by(|&m, &n| model.positions[m].distance(point).total_cmp(&model.positions[n].distance(point)))
}

/// The element holding x along a rail with node positions `rail_x`, and ξ there.
fn element_at(rail_x: &[f64], x: f64) -> Option<(usize, f64)> {
    let e = rail_x.windows(2).position(|w| w[0] <= x && x <= w[1])?;
    Some((e, (x - rail_x[e]) / (rail_x[e + 1] - rail_x[e])))
}

/// Middle of the foot's edge face on the side `side` (sign of y′), in
/// profile coordinates: where the lateral coil meets the rail.
fn foot_edge(profile: &RailProfile, side: f64) -> DVec2 {
    let outline = profile.outline();
    let outermost = outline.iter().map(|p| side * p.x).fold(f64::NEG_INFINITY, f64::max);
    let face: Vec<&DVec2> = outline.iter().filter(|p| outermost - side * p.x <= FOOT_EDGE_TOLERANCE).collect();
    face.iter().copied().sum::<DVec2>() / face.len() as f64
}

/// Appends a helical tube from `rail_end`, moving with `anchor`, to the
/// fixed `fixed_end` and returns its vertices (ring by ring from the rail
/// end). Tangent A runs along the wire, B round it (A × B outward).
fn push_coil(
    geometry: &mut SceneGeometry,
    coil: &Coil,
    detail: &Detail,
    rail_end: DVec3,
    fixed_end: DVec3,
    anchor: GlyphAnchor,
) -> Range<u32> {
    let axis = fixed_end - rail_end;
    let e3 = axis.normalize();
    let e1 = e3.any_orthonormal_vector();
    let e2 = e3.cross(e1);
    let rings = (coil.turns * detail.segments_per_turn as f64).ceil() as usize;
    let sweep = TAU * coil.turns;
    // Speed |dc/dt| of the helix centre line c(t), the same all along it:
    // the weight w = 1 − t falls by 1/speed per metre of wire.
    let speed = (axis.length_squared() + (sweep * coil.radius).powi(2)).sqrt();
    let first = geometry.vertices.len() as u32;
    for i in 0..=rings {
        let t = i as f64 / rings as f64;
        let (sin, cos) = (sweep * t).sin_cos();
        let radial = cos * e1 + sin * e2;
        let centre = rail_end + t * axis + coil.radius * radial;
        let along = (axis + sweep * coil.radius * (cos * e2 - sin * e1)) / speed;
        let binormal = along.cross(radial);
        for j in 0..detail.wire_sides {
            let (s, c) = (TAU * j as f64 / detail.wire_sides as f64).sin_cos();
            let outward = c * radial + s * binormal;
            let around = s * radial - c * binormal;
            let interpolation = Interpolation::Glyph { anchor, weight: 1.0 - t, weight_a: -1.0 / speed };
            geometry.push(centre + coil.wire_radius * outward, along, around, SurfaceKind::Spring, interpolation);
        }
    }
    // Quads between consecutive rings, counter-clockwise seen from outside.
    let n = detail.wire_sides as u32;
    for i in 0..rings as u32 {
        let (r0, r1) = (first + i * n, first + (i + 1) * n);
        for j in 0..n {
            let next = (j + 1) % n;
            let (a, b, c, d) = (r0 + j, r0 + next, r1 + next, r1 + j);
            geometry.triangles.extend([a, b, c, a, c, d]);
        }
    }
    first..geometry.vertices.len() as u32
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::render::primitives::Landmarks;

    /// The element search: ξ = 0 and 1 at nodes, in between inside, none
    /// beyond the rail.
    #[test]
    fn element_at_finds_the_element_and_xi() {
        let x = [-0.1, 0.0, 0.1, 0.2];
        assert_eq!(element_at(&x, -0.1), Some((0, 0.0)));
        let (e, xi) = element_at(&x, 0.15).unwrap();
        assert_eq!(e, 2);
        assert!((xi - 0.5).abs() < 1e-12);
        assert_eq!(element_at(&x, 0.2), Some((2, 1.0)));
        assert_eq!(element_at(&x, 0.25), None);
    }

    /// Under a solid rail segment the sleepers keep their three coils, each
    /// moving with a foot node that a spring of its direction acts on at its
    /// sleeper, within a few centimetres of the coil's rail end: a shape that
    /// moves that node alone by u moves the rail-end ring by u.
    #[test]
    fn coils_under_a_solid_rail_segment_move_with_its_foot_nodes() {
        let overrides: Vec<String> = [
            "track.rail_length=6.0",
            "mesh.rail_element_length=0.15",
            "mesh.wheel_circumferential_divisions=8",
            "mesh.wheel_element_size=0.08",
            "track.solid_length=1.3",
            "mesh.rail_section_size=0.03",
        ]
        .map(String::from)
        .to_vec();
        let text = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/curved-r300.toml"));
        let scenario = crate::solver::scenario::Scenario::from_toml_str(text, "curved-r300", &overrides).unwrap();
        let model = Model::build(&scenario).unwrap();
        let geometry = SceneGeometry::new(&model);
        let supports = RailLayout::new(&scenario).supports;
        assert_eq!(
            geometry.springs.len(),
            2 * supports.len() * 3,
            "two vertical and one lateral coil per rail and sleeper"
        );
        let node_of_dof = |d: usize| (0..model.positions.len()).find(|&n| model.first_dof[n] == d).unwrap();
        let mut under_solid = 0;
        for glyph in &geometry.springs {
            let first = glyph.rail_end_vertices().start as usize;
            let Interpolation::Glyph { anchor: GlyphAnchor::Node(d), .. } = geometry.interpolation[first] else {
                continue;
            };
            under_solid += 1;
            let node = node_of_dof(d);
            let direction = match glyph.direction {
                SpringDirection::Vertical => 2,
                SpringDirection::Lateral => 1,
            };
            let side = model.rails[glyph.rail].side;
            assert!(model.supports.iter().any(|s| s.node == node
                && s.axis == direction
                && s.kind == SupportKind::Sleeper(side)
                && (model.positions[node].x - glyph.x).abs() <= scenario.track.sleeper_width / 2.0 + 1e-9));
            let apart = model.positions[node].distance(glyph.rail_end);
            assert!(apart < 0.03, "{:?} coil at x = {}: its node is {apart} m from its end", glyph.direction, glyph.x);
            let mut dofs = vec![0.0; model.ndof];
            let u = DVec3::new(0.1, -0.2, 0.3);
            dofs[d..d + 3].copy_from_slice(&u.to_array());
            for i in glyph.rail_end_vertices() {
                let moved = geometry.interpolation[i as usize].evaluate(&dofs).u;
                assert!((moved - u).length() < 1e-12, "the rail end moved by {moved}");
            }
        }
        // A 1.3 m segment covers two sleepers per rail (0.6 m apart, the wheelset midway).
        assert_eq!(under_solid, 2 * 2 * 3);
    }

    /// A vertical coil is a tube of the wire radius round a helix of the
    /// coil radius: each ring's vertices lie at the wire radius from the
    /// ring's centre, which lies at the coil radius from the axis, between
    /// the ends; the lit normal A × B and every triangle's winding face
    /// away from the wire; the weight runs from 1 at the rail end to 0.
    #[test]
    fn coil_is_a_tube_round_a_helix_facing_out() {
        let landmarks = Landmarks {
            contacts: [DVec3::ZERO; 2],
            wheel_radius: 0.46,
            flange_radius: 0.5,
            wheelset_y: [-1.0, 1.0],
            rail_length: 1.0,
            track_centre_y: 0.0,
            ground_z: -1.0,
        };
        let mut geometry = SceneGeometry::empty(landmarks, 12);
        let anchor =
            GlyphAnchor::Section(SectionPoint { first_dofs: [0, 6], length: 0.05, xi: 0.0, offset: DVec3::ZERO });
        let (top, bottom) = (DVec3::new(0.3, 0.7, 0.09), DVec3::new(0.3, 0.7, 0.0));
        let vertices = push_coil(&mut geometry, &VERTICAL_COIL, &NEAR_DETAIL, top, bottom, anchor);
        let n = NEAR_DETAIL.wire_sides;
        let rings = vertices.len() / n;
        assert_eq!(rings, 4 * 12 + 1);
        let position = |i: usize| geometry.vertices[i].position.map(f64::from);
        let ring_centre = |r: usize| (0..n).map(|j| DVec3::from_array(position(r * n + j))).sum::<DVec3>() / n as f64;
        for r in 0..rings {
            let centre = ring_centre(r);
            let from_axis = (centre - top).reject_from(DVec3::Z).length();
            assert!((from_axis - VERTICAL_COIL.radius).abs() < 1e-6, "ring {r}: {from_axis}");
            assert!(centre.z <= top.z + 1e-6 && centre.z >= bottom.z - 1e-6);
            for j in 0..n {
                let v = &geometry.vertices[r * n + j];
                let out = DVec3::from_array(position(r * n + j)) - centre;
                assert!((out.length() - VERTICAL_COIL.wire_radius).abs() < 1e-6);
                let normal = Vec3::from_array(v.tangent_a).cross(Vec3::from_array(v.tangent_b)).as_dvec3();
                assert!(normal.normalize().dot(out.normalize()) > 0.95, "ring {r} vertex {j}");
                let Interpolation::Glyph { weight, .. } = geometry.interpolation[r * n + j] else { panic!() };
                assert!((weight - (1.0 - r as f64 / (rings - 1) as f64)).abs() < 1e-12);
            }
        }
        for triangle in geometry.triangles.chunks(3) {
            let [a, b, c] = [0, 1, 2].map(|k| DVec3::from_array(position(triangle[k] as usize)));
            let r = triangle[0] as usize / n;
            let facing = (b - a).cross(c - a).dot(a - ring_centre(r));
            assert!(facing > 0.0, "triangle {triangle:?} faces the wire");
        }
    }
}
