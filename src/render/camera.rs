//! Cameras: an orbit camera (orbit, pan, zoom) and the named views that
//! frame the contacts, the wheelset and the track.
//!
//! World axes: x along the track, y lateral, z up. Projection is
//! right-handed with depth in [0, 1] (wgpu's convention).

use glam::{Mat4, Vec2, Vec3};

use super::primitives::Landmarks;

/// A perspective camera in world coordinates (m), z up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub eye: Vec3,
    pub target: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    pub near: f32,
    pub far: f32,
}

impl Camera {
    /// Clip-from-world matrix for a frame of `aspect` = width / height.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up());
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect, self.near, self.far) * view
    }

    /// World z, or y when looking straight down or up.
    fn up(&self) -> Vec3 {
        let forward = (self.target - self.eye).normalize_or_zero();
        if forward.cross(Vec3::Z).length_squared() < 1e-8 {
            Vec3::Y
        } else {
            Vec3::Z
        }
    }

    /// Pixel position (x right, y down, pixel centres at half-integers) of a
    /// world point in a `width` × `height` frame, as the rasteriser places
    /// it; `None` behind the camera.
    pub fn project(&self, point: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let clip = self.view_projection(width as f32 / height as f32) * point.extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(Vec2::new((ndc.x + 1.0) * 0.5 * width as f32, (1.0 - ndc.y) * 0.5 * height as f32))
    }
}

/// A camera circling a target: the viewer's interactive camera, and what
/// the presets produce.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    /// Eye distance from the target, m.
    pub distance: f32,
    /// Direction from the target to the eye: angle from +x towards +y
    /// about z, and angle above the horizontal, radians.
    pub azimuth: f32,
    pub elevation: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

/// Elevation stays short of the poles, where the azimuth is undefined.
const MAX_ELEVATION: f32 = 1.55;

impl OrbitCamera {
    pub fn camera(&self) -> Camera {
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let eye = self.target + self.distance * Vec3::new(ce * ca, ce * sa, se);
        Camera {
            eye,
            target: self.target,
            fov_y: self.fov_y,
            near: 0.01 * self.distance,
            far: 20.0 * self.distance + 50.0,
        }
    }

    /// Turns the eye about the target by the given angles (radians).
    pub fn orbit(&mut self, d_azimuth: f32, d_elevation: f32) {
        self.azimuth += d_azimuth;
        self.elevation = (self.elevation + d_elevation).clamp(-MAX_ELEVATION, MAX_ELEVATION);
    }

    /// Moves target and eye in the view plane by fractions of the view
    /// height (right, up), so a drag moves the scene with the pointer.
    pub fn pan(&mut self, right: f32, up: f32) {
        let camera = self.camera();
        let forward = (camera.target - camera.eye).normalize();
        let right_axis = forward.cross(camera.up()).normalize();
        let up_axis = right_axis.cross(forward);
        let height = 2.0 * self.distance * (0.5 * self.fov_y).tan();
        self.target += height * (right * right_axis + up * up_axis);
    }

    /// Scales the distance (factor < 1 zooms in); kept positive.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance *= factor;
        }
    }
}

/// The named views.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewPreset {
    /// Close-up of the high-rail contact (flange root), seen along the track.
    ContactLeft,
    /// Close-up of the low-rail contact (tread), seen along the track.
    ContactRight,
    /// The whole wheelset on the rails, from the front and above.
    Wheelset,
    /// Along −y from the high-rail side: wheel discs edge-on to the rails.
    Side,
    /// Along −x, looking at the wheelset in the running direction's face.
    End,
    /// The full rail length.
    Track,
}

impl ViewPreset {
    pub const ALL: [ViewPreset; 6] = [
        ViewPreset::ContactLeft,
        ViewPreset::ContactRight,
        ViewPreset::Wheelset,
        ViewPreset::Side,
        ViewPreset::End,
        ViewPreset::Track,
    ];

    /// Command-line name: contact-left, contact-right, wheelset, side, end, track.
    pub fn name(self) -> &'static str {
        match self {
            ViewPreset::ContactLeft => "contact-left",
            ViewPreset::ContactRight => "contact-right",
            ViewPreset::Wheelset => "wheelset",
            ViewPreset::Side => "side",
            ViewPreset::End => "end",
            ViewPreset::Track => "track",
        }
    }

    pub fn from_name(name: &str) -> Option<ViewPreset> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }

    /// The orbit camera of this view for a scene's landmarks in a frame of
    /// width/height `aspect`. The views are framed for 16:9; a narrower frame
    /// (the viewer's 3D view between its panels) steps back so that the
    /// same width stays in view.
    pub fn orbit(self, marks: &Landmarks, aspect: f32) -> OrbitCamera {
        let mut orbit = self.framed(marks);
        let framed_for = 16.0 / 9.0;
        if aspect.is_finite() && aspect > 0.0 && aspect < framed_for {
            orbit.distance *= framed_for / aspect;
        }
        orbit
    }

    /// The orbit camera of this view in a 16:9 frame.
    fn framed(self, marks: &Landmarks) -> OrbitCamera {
        let deg = f32::to_radians;
        let radius = marks.wheel_radius as f32;
        let wheelset_centre = Vec3::new(0.0, 0.5 * (marks.wheelset_y[0] + marks.wheelset_y[1]) as f32, -0.3 * radius);
        let width = (marks.wheelset_y[1] - marks.wheelset_y[0]) as f32;
        let fov_y = deg(35.0);
        // Close-ups: along the track from ahead and a little from the field
        // side, low, so the wheel and rail profiles meet at the contact in
        // the lower middle of the frame with the wheel above.
        let close_up = |contact: glam::DVec3, azimuth: f32| OrbitCamera {
            target: contact.as_vec3() + Vec3::new(0.0, 0.0, 0.2 * radius),
            distance: 1.5 * radius,
            azimuth,
            elevation: deg(6.0),
            fov_y,
        };
        match self {
            ViewPreset::ContactLeft => close_up(marks.contacts[0], deg(25.0)),
            ViewPreset::ContactRight => close_up(marks.contacts[1], deg(-25.0)),
            ViewPreset::Wheelset => OrbitCamera {
                target: wheelset_centre,
                distance: 1.5 * width,
                azimuth: deg(-35.0),
                elevation: deg(20.0),
                fov_y,
            },
            ViewPreset::Side => OrbitCamera {
                target: wheelset_centre,
                distance: 1.6 * width,
                azimuth: deg(90.0),
                elevation: deg(8.0),
                fov_y,
            },
            ViewPreset::End => {
                OrbitCamera { target: wheelset_centre, distance: 1.5 * width, azimuth: 0.0, elevation: deg(4.0), fov_y }
            }
            ViewPreset::Track => OrbitCamera {
                target: Vec3::new(0.0, marks.track_centre_y as f32, marks.contacts[0].z as f32),
                distance: 0.6 * marks.rail_length as f32,
                azimuth: deg(-20.0),
                elevation: deg(15.0),
                fov_y,
            },
        }
    }
}

/// Where a frame is seen from: a named view, or an orbit camera of the
/// caller's (the viewer's current camera).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum View {
    Preset(ViewPreset),
    Orbit(OrbitCamera),
}

impl View {
    /// The camera in a frame of width/height `aspect`.
    pub fn camera(&self, marks: &Landmarks, aspect: f32) -> Camera {
        match self {
            View::Preset(preset) => preset.orbit(marks, aspect).camera(),
            View::Orbit(orbit) => orbit.camera(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The target projects to the frame centre, a point to its right
    /// (seen from the eye) to the right half, a point above it to the upper half.
    #[test]
    fn projection_puts_target_in_the_centre_and_keeps_orientation() {
        let orbit =
            OrbitCamera { target: Vec3::new(1.0, 2.0, 0.5), distance: 3.0, azimuth: 0.3, elevation: 0.2, fov_y: 0.7 };
        let camera = orbit.camera();
        let centre = camera.project(orbit.target, 640, 480).unwrap();
        assert!((centre - Vec2::new(320.0, 240.0)).length() < 1e-3, "{centre}");
        let forward = (camera.target - camera.eye).normalize();
        let right = forward.cross(Vec3::Z).normalize();
        assert!(camera.project(orbit.target + 0.1 * right, 640, 480).unwrap().x > 330.0);
        assert!(camera.project(orbit.target + 0.1 * Vec3::Z, 640, 480).unwrap().y < 230.0);
        assert!(camera.project(camera.eye - forward, 640, 480).is_none());
    }

    /// Pan moves the target in the view plane by the asked fraction of the
    /// view height; zoom and orbit keep the target.
    #[test]
    fn pan_zoom_orbit() {
        let mut orbit = OrbitCamera { target: Vec3::ZERO, distance: 2.0, azimuth: 0.0, elevation: 0.0, fov_y: 1.0 };
        orbit.pan(0.0, 0.5);
        let height = 2.0 * 2.0 * 0.5f32.tan();
        assert!((orbit.target - Vec3::Z * 0.5 * height).length() < 1e-5, "{}", orbit.target);
        orbit.zoom(0.5);
        orbit.zoom(-1.0);
        assert_eq!(orbit.distance, 1.0);
        orbit.orbit(0.1, 10.0);
        assert_eq!(orbit.elevation, MAX_ELEVATION);
        for preset in ViewPreset::ALL {
            assert_eq!(ViewPreset::from_name(preset.name()), Some(preset));
        }
    }
}
