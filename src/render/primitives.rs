//! What the GPU draws, in generic primitives: vertices with their tangents and kind, per-vertex mode
//! data, switchable layers and culling chunks, and the landmarks a camera frames. The translation from
//! the finite element model to these lives in [`super::surface`]; nothing here knows the model.

use std::ops::Range;

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

/// What a vertex is, for its colour: modal surfaces take the colour map.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum SurfaceKind {
    /// Wheelset and rails: deformed by the mode, coloured by the colour map.
    Modal = 0,
    /// Sleepers: static blocks.
    Sleeper = 1,
    /// The ground plane.
    Ground = 2,
    /// Support spring glyphs: deformed with the rail they hang from, in
    /// their own colour so they read as springs, not as rail.
    Spring = 3,
}

/// A switchable layer of the scene: chunks carry one, and a frame draws or
/// skips their index ranges (`FrameSettings::show_sleepers`, `show_springs`)
/// without touching the buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    /// Wheelset, rails, ground: always drawn.
    Always,
    /// Sleepers one rail pad below the rail feet.
    Sleepers,
    /// The same sleepers lowered by [`SPRING_ROOM`](super::surface::SPRING_ROOM), drawn instead of
    /// [`Layer::Sleepers`] when the springs are shown so that the coils have
    /// room to be seen.
    SprungSleepers,
    /// The sleeper support spring glyphs and their posts.
    Springs,
}

/// Per-vertex static data, as the vertex shader reads it (buffer slot 0).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct StaticVertex {
    pub position: [f32; 3],
    pub tangent_a: [f32; 3],
    pub tangent_b: [f32; 3],
    pub surface: u32,
}

/// Per-vertex mode data (buffer slot 1): Re and Im of u, ∂u/∂a and ∂u/∂b,
/// per unit of the mode vector (the shader applies the scale).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ModalVertex {
    pub re_u: [f32; 3],
    pub im_u: [f32; 3],
    pub re_da: [f32; 3],
    pub im_da: [f32; 3],
    pub re_db: [f32; 3],
    pub im_db: [f32; 3],
}

/// Places in the scene that the camera presets frame.
#[derive(Clone, Copy, Debug)]
pub struct Landmarks {
    /// Wheel–rail contact points [left (high rail), right (low rail)], m.
    pub contacts: [DVec3; 2],
    /// Rolling radius: mean distance of the contact points from the axle axis, m.
    pub wheel_radius: f64,
    /// Largest distance of a wheelset node from the axle axis (flange tips), m.
    pub flange_radius: f64,
    /// Lateral extent of the wheelset (journal ends), m.
    pub wheelset_y: [f64; 2],
    /// Rail length, m, and the lateral position of the track centre line.
    pub rail_length: f64,
    pub track_centre_y: f64,
    /// Height of the ground plane, m.
    pub ground_z: f64,
}

/// A contiguous run of triangles and ghost edges of one layer and the box
/// that holds their undeformed vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct Chunk {
    pub triangles: Range<u32>,
    pub edges: Range<u32>,
    pub low: Vec3,
    pub high: Vec3,
    pub layer: Layer,
}

/// Largest |Re(φ e^{iθ})| over θ of a vertex's displacement, in closed form:
/// the larger singular value of [Re u, Im u].
pub fn envelope(re: Vec3, im: Vec3) -> f32 {
    let (a, b, c) = (re.length_squared(), im.length_squared(), re.dot(im));
    (0.5 * (a + b) + (0.25 * (a - b) * (a - b) + c * c).sqrt()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form envelope equals a brute-force maximum over θ.
    #[test]
    fn envelope_matches_sampled_maximum() {
        let (re, im) = (Vec3::new(0.3, -1.0, 0.2), Vec3::new(0.8, 0.5, -0.4));
        let sampled = (0..20000)
            .map(|k| {
                let t = k as f32 * std::f32::consts::TAU / 20000.0;
                (re * t.cos() - im * t.sin()).length()
            })
            .fold(0.0, f32::max);
        assert!((envelope(re, im) - sampled).abs() < 1e-5, "{} vs {sampled}", envelope(re, im));
    }
}
