//! The rails: the profile outline swept along each beam axis over the full
//! rail length, each cross-section moving rigidly with its beam element's
//! interpolated displacement and rotation.
//!
//! Sections are dense under the wheelset, where the contact deforms the rail
//! on short wavelengths, and sparse towards the ends, where only the track
//! view sees them. The profile outline (hundreds of points sampled for the
//! contact geometry) is thinned to the points that keep its shape.

use glam::{DVec2, DVec3};

use crate::solver::model::{Model, Rail};

use super::{Interpolation, SceneGeometry, SectionPoint};
use crate::render::primitives::{Layer, SurfaceKind};

/// Section spacing by distance from the wheelset (|x| up to the first
/// value, m): the spacing there, m. Beyond the last, `FAR_SPACING`.
const SECTION_ZONES: [(f64, f64); 2] = [(1.0, 0.025), (3.0, 0.05)];
const FAR_SPACING: f64 = 0.3;
/// Length of rail drawn as one chunk (culled as a whole when off screen), m.
const RAIL_CHUNK_LENGTH: f64 = 0.5;

/// Outline thinning: a point is kept once the outline has turned by
/// `KEEP_TURN` over at least `MIN_LENGTH`, or after `MAX_LENGTH` in any case.
const KEEP_TURN: f64 = 15.0 * std::f64::consts::PI / 180.0;
const MIN_LENGTH: f64 = 0.003;
const MAX_LENGTH: f64 = 0.025;
/// A kept point whose neighbouring segments turn by more than this is drawn
/// as a sharp edge (split normals, a ghost line along the rail).
const CREASE_TURN: f64 = 40.0 * std::f64::consts::PI / 180.0;

/// A thinned outline point: position (y′, z′) and its outline tangents
/// before and after it (equal unless it is a crease).
struct OutlinePoint {
    p: DVec2,
    tangent_in: DVec2,
    tangent_out: DVec2,
}

impl OutlinePoint {
    fn is_crease(&self) -> bool {
        self.tangent_in.dot(self.tangent_out) < CREASE_TURN.cos()
    }
}

/// Thins a closed counter-clockwise outline and attaches tangents.
fn thin_outline(outline: &[DVec2]) -> Vec<OutlinePoint> {
    let n = outline.len();
    let direction = |i: usize| (outline[(i + 1) % n] - outline[i]).normalize();
    let mut kept = vec![0];
    let (mut turned, mut length) = (0.0, 0.0);
    for i in 1..n {
        length += outline[i].distance(outline[i - 1]);
        turned += direction(i - 1).angle_to(direction(i)).abs();
        // (The tolerance keeps equal steps that add up to KEEP_TURN from rounding short.)
        if (turned >= KEEP_TURN - 1e-9 && length >= MIN_LENGTH) || length >= MAX_LENGTH {
            kept.push(i);
            turned = 0.0;
            length = 0.0;
        }
    }
    let m = kept.len();
    (0..m)
        .map(|k| {
            let (prev, here, next) = (outline[kept[(k + m - 1) % m]], outline[kept[k]], outline[kept[(k + 1) % m]]);
            let (t_in, t_out) = ((here - prev).normalize(), (next - here).normalize());
            let smooth = (t_in + t_out).normalize();
            let point = OutlinePoint { p: here, tangent_in: t_in, tangent_out: t_out };
            if point.is_crease() {
                point
            } else {
                OutlinePoint { p: here, tangent_in: smooth, tangent_out: smooth }
            }
        })
        .collect()
}

/// Sections along a rail as (element index, ξ), in x order: every element
/// split to the zone's spacing near the wheelset, whole nodes far away.
fn stations(rail_x: &[f64]) -> Vec<(usize, f64)> {
    let spacing = |x: f64| SECTION_ZONES.iter().find(|(reach, _)| x.abs() <= *reach).map_or(FAR_SPACING, |z| z.1);
    let elements = rail_x.len() - 1;
    let mut out = vec![(0, 0.0)];
    let mut last_x = rail_x[0];
    for e in 0..elements {
        let (x0, x1) = (rail_x[e], rail_x[e + 1]);
        let h = x1 - x0;
        let parts = (h / spacing(0.5 * (x0 + x1)) - 1e-9).ceil().max(1.0) as usize;
        for k in 1..=parts {
            let x = x0 + h * k as f64 / parts as f64;
            let end = e + 1 == elements;
            // Far away, skip nodes until the spacing is reached.
            if parts == 1 && !end && x - last_x < spacing(x) - 1e-9 {
                continue;
            }
            out.push((e, k as f64 / parts as f64));
            last_x = x;
        }
    }
    out
}

/// Adds both rails' swept surfaces and their crease lines.
pub(super) fn add_rails(geometry: &mut SceneGeometry, model: &Model) {
    let outline = thin_outline(model.profile.outline());
    for rail in &model.rails {
        // One sweep per run of beam elements: the solid segment (drawn with the solids) splits them.
        match &rail.solid {
            None => add_beam_run(geometry, model, rail, &rail.nodes, &outline),
            Some(segment) => {
                let (before, after) = rail.nodes.split_at(segment.gap + 1);
                add_beam_run(geometry, model, rail, before, &outline);
                add_beam_run(geometry, model, rail, after, &outline);
            }
        }
    }
}

fn add_beam_run(geometry: &mut SceneGeometry, model: &Model, rail: &Rail, nodes: &[usize], outline: &[OutlinePoint]) {
    if nodes.len() < 2 {
        return;
    }
    let x: Vec<f64> = nodes.iter().map(|&n| model.positions[n].x).collect();
    // Ring layout: one vertex per outline point, two at a crease.
    let ring: Vec<(usize, DVec2)> = outline
        .iter()
        .enumerate()
        .flat_map(
            |(k, q)| if q.is_crease() { vec![(k, q.tangent_in), (k, q.tangent_out)] } else { vec![(k, q.tangent_in)] },
        )
        .collect();
    let (mut rings, mut ring_x) = (Vec::new(), Vec::new());
    for (e, xi) in stations(&x) {
        let (a, b) = (nodes[e], nodes[e + 1]);
        let length = x[e + 1] - x[e];
        let axis = model.positions[a].lerp(model.positions[b], xi);
        let first_dofs = [model.first_dof[a], model.first_dof[b]];
        let first = geometry.vertices.len() as u32;
        for &(k, tangent) in &ring {
            let offset = rail.frame.to_global(outline[k].p - rail.profile_centroid);
            let offset_a = rail.frame.to_global(tangent);
            let interpolation =
                Interpolation::Beam { point: SectionPoint { first_dofs, length, xi, offset }, offset_a };
            // Outward normal = outline tangent × x for a counter-clockwise outline.
            geometry.push(axis + offset, offset_a, DVec3::X, SurfaceKind::Modal, interpolation);
        }
        rings.push(first);
        ring_x.push(axis.x);
    }
    // Quads between consecutive rings: the outline segment after each point
    // (at a crease, from its outgoing vertex); ghost lines along the creases
    // and round both end outlines. Chunks of about RAIL_CHUNK_LENGTH.
    let count = ring.len() as u32;
    let segment_start: Vec<u32> =
        (0..ring.len()).filter(|&j| ring.get(j + 1).is_none_or(|next| next.0 != ring[j].0)).map(|j| j as u32).collect();
    let crease_vertex: Vec<u32> = (0..ring.len())
        .filter(|&j| outline[ring[j].0].is_crease() && (j == 0 || ring[j - 1].0 != ring[j].0))
        .map(|j| j as u32)
        .collect();
    let end_outline = |geometry: &mut SceneGeometry, r: u32| {
        for &j in &segment_start {
            geometry.edges.extend([r + j, r + (j + 1) % count]);
        }
    };
    let mut chunk = geometry.begin_chunk(Layer::Always);
    let mut chunk_x = ring_x[0];
    end_outline(geometry, rings[0]);
    for (p, pair) in rings.windows(2).enumerate() {
        let (r0, r1) = (pair[0], pair[1]);
        for &j in &segment_start {
            let next = (j + 1) % count;
            let (a, b, c, d) = (r0 + j, r0 + next, r1 + next, r1 + j);
            geometry.triangles.extend([a, b, c, a, c, d]);
        }
        for &j in &crease_vertex {
            geometry.edges.extend([r0 + j, r1 + j]);
        }
        let last = p + 2 == rings.len();
        if last {
            end_outline(geometry, r1);
        }
        if last || ring_x[p + 1] - chunk_x >= RAIL_CHUNK_LENGTH {
            geometry.end_chunk(chunk);
            chunk = geometry.begin_chunk(Layer::Always);
            chunk_x = ring_x[p + 1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sampled circle thins to points every 15° (its turning rule) and
    /// keeps no creases; a square keeps its four corners as creases.
    #[test]
    fn outline_thinning_keeps_shape_and_corners() {
        let circle: Vec<DVec2> =
            (0..720).map(|k| 0.05 * DVec2::from_angle(k as f64 * std::f64::consts::TAU / 720.0)).collect();
        let thinned = thin_outline(&circle);
        assert_eq!(thinned.len(), 24, "{}", thinned.len());
        assert!(thinned.iter().all(|p| !p.is_crease()));
        let mut square = Vec::new();
        for side in 0..4 {
            let (start, dir) = [
                (DVec2::new(-0.05, -0.05), DVec2::X),
                (DVec2::new(0.05, -0.05), DVec2::Y),
                (DVec2::new(0.05, 0.05), -DVec2::X),
                (DVec2::new(-0.05, 0.05), -DVec2::Y),
            ][side];
            square.extend((0..10).map(|k| start + dir * 0.01 * k as f64));
        }
        let thinned = thin_outline(&square);
        assert_eq!(thinned.iter().filter(|p| p.is_crease()).count(), 4);
    }

    /// Sections: dense near x = 0, sparse far away, ending at both rail ends.
    #[test]
    fn stations_follow_the_zones() {
        let x: Vec<f64> = (0..=720).map(|i| -18.0 + 0.05 * i as f64).collect();
        let s = stations(&x);
        let at = |&(e, xi): &(usize, f64)| x[e] + xi * (x[e + 1] - x[e]);
        let xs: Vec<f64> = s.iter().map(at).collect();
        assert_eq!(xs[0], -18.0);
        assert!((xs[xs.len() - 1] - 18.0).abs() < 1e-12);
        assert!(xs.windows(2).all(|w| w[1] > w[0]));
        let largest_gap = |from: f64, to: f64| {
            xs.windows(2)
                .filter(|w| w.iter().all(|x| x.abs() >= from - 1e-6 && x.abs() <= to - 1e-6))
                .map(|w| w[1] - w[0])
                .fold(0.0, f64::max)
        };
        assert!((largest_gap(0.0, 1.0) - 0.025).abs() < 1e-9);
        assert!((largest_gap(1.0, 3.0) - 0.05).abs() < 1e-9);
        assert!((largest_gap(3.0, 18.0) - FAR_SPACING).abs() < 1e-9);
        println!("{} sections per rail", xs.len());
    }
}
