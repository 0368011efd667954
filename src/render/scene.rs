//! A model's drawable scene and the complex mode shown on it.

use std::sync::atomic::{AtomicU64, Ordering};

use faer::c64;
use glam::Vec3;

use super::gpu::RenderError;
use super::primitives::{envelope, Landmarks, ModalVertex};
use super::surface::SceneGeometry;

/// The automatic amplitude: the largest drawn displacement is this fraction
/// of the wheel's rolling radius (before the user's factor).
pub const AUTO_AMPLITUDE_FRACTION: f64 = 0.05;

/// Identity of scenes, so a renderer knows when its GPU copy is stale.
static NEXT_SCENE: AtomicU64 = AtomicU64::new(1);

/// Static geometry of a model plus the per-vertex data of one complex mode.
/// Setting a mode interpolates it onto the vertices once; animating it is
/// then the GPU's work.
pub struct ModeScene {
    id: u64,
    version: u64,
    geometry: SceneGeometry,
    modal: Vec<ModalVertex>,
    peak: f64,
}

impl ModeScene {
    /// The scene of a model's surface ([`SceneGeometry::new`]), showing no
    /// mode (undeformed) until [`set_mode`](Self::set_mode).
    pub fn new(geometry: SceneGeometry) -> ModeScene {
        let modal = vec![ModalVertex::default(); geometry.vertices.len()];
        ModeScene { id: NEXT_SCENE.fetch_add(1, Ordering::Relaxed), version: 0, geometry, modal, peak: 0.0 }
    }

    /// Shows the mode φ (`model.ndof` entries in the model's DOF numbering).
    pub fn set_mode(&mut self, shape: &[c64]) -> Result<(), RenderError> {
        if shape.len() != self.geometry.ndof {
            return Err(RenderError::ShapeLength { expected: self.geometry.ndof, got: shape.len() });
        }
        if let Some(dof) = shape.iter().position(|z| !(z.re.is_finite() && z.im.is_finite())) {
            return Err(RenderError::Settings(format!("mode shape entry {dof} is not finite")));
        }
        let re: Vec<f64> = shape.iter().map(|z| z.re).collect();
        let im: Vec<f64> = shape.iter().map(|z| z.im).collect();
        self.modal = self.geometry.modal_vertices(&re, &im);
        self.peak = self
            .modal
            .iter()
            .map(|m| envelope(Vec3::from_array(m.re_u), Vec3::from_array(m.im_u)) as f64)
            .fold(0.0, f64::max);
        self.version += 1;
        Ok(())
    }

    pub fn geometry(&self) -> &SceneGeometry {
        &self.geometry
    }

    pub fn landmarks(&self) -> &Landmarks {
        &self.geometry.landmarks
    }

    pub fn modal(&self) -> &[ModalVertex] {
        &self.modal
    }

    /// Largest displacement of a drawn point over a cycle, per unit of φ.
    pub fn peak_displacement(&self) -> f64 {
        self.peak
    }

    /// Metres of displacement per unit of φ: the automatic amplitude times
    /// `factor`; zero when no mode (or a zero one) is set.
    pub fn displacement_scale(&self, factor: f64) -> f64 {
        if self.peak > 0.0 {
            factor * AUTO_AMPLITUDE_FRACTION * self.geometry.landmarks.wheel_radius / self.peak
        } else {
            0.0
        }
    }

    /// Where vertex `index` is drawn at phase θ with displacement scale `scale`:
    /// x + s (Re u cos θ − Im u sin θ), as the vertex shader computes it.
    pub fn displaced_position(&self, index: usize, theta: f64, scale: f64) -> Vec3 {
        let m = &self.modal[index];
        let (sin, cos) = (theta as f32).sin_cos();
        let u = Vec3::from_array(m.re_u) * cos - Vec3::from_array(m.im_u) * sin;
        self.geometry.position(index) + scale as f32 * u
    }

    pub(super) fn id(&self) -> u64 {
        self.id
    }

    pub(super) fn version(&self) -> u64 {
        self.version
    }
}
