//! The 3D view: the mode renderer drawing off-screen into a texture that
//! egui shows, so the window shows the very pixels a PNG export writes.
//! Drag orbits, right- or middle-drag pans, the wheel zooms.

use std::sync::Arc;

use eframe::egui;
use eframe::egui_wgpu;

use crate::render::frame::{suggested_samples, OFFSCREEN_FORMAT};
use crate::render::{
    colour_bar_fractions, ColourBy, FrameSettings, Gpu, ModeScene, OrbitCamera, RenderError, Renderer, View, ViewPreset,
};

use super::live::Structure;

/// Animation and display settings the user controls.
#[derive(Clone, Debug, PartialEq)]
pub struct Display {
    pub playing: bool,
    /// Cycles of the mode per second of animation.
    pub speed: f64,
    /// Times the automatic amplitude.
    pub amplitude: f64,
    /// Phase θ, radians.
    pub theta: f64,
    pub ghost: bool,
    pub sleepers: bool,
    /// The sleeper supports' springs as coils (drawn only, like the sleepers).
    pub springs: bool,
    pub colour: ColourBy,
    /// Show the growth e^{σt} of an unstable mode over `GROWTH_CYCLES`.
    pub growth: bool,
}

impl Default for Display {
    fn default() -> Self {
        Display {
            playing: true,
            speed: 0.5,
            amplitude: 1.0,
            theta: 0.0,
            ghost: true,
            sleepers: true,
            springs: false,
            colour: ColourBy::Displacement,
            growth: false,
        }
    }
}

/// Cycles shown before the growth display starts again.
pub const GROWTH_CYCLES: f64 = 3.0;

pub struct ModeView {
    renderer: Renderer,
    render_state: egui_wgpu::RenderState,
    texture: Option<egui::TextureId>,
    scene: Option<ModeScene>,
    /// The structure whose geometry the scene holds.
    scene_of: Option<Arc<Structure>>,
    pub orbit: Option<OrbitCamera>,
    /// The camera preset asked for last: the first scene starts in it.
    preset: ViewPreset,
    /// Whether the camera is still that preset, untouched by a drag or zoom:
    /// then it is refitted to the view's shape every frame (a resized panel).
    framed: bool,
    /// σ/ω of the mode shown, for the growth display.
    growth_per_radian: f64,
    pub error: Option<String>,
    /// Size in pixels of the last frame drawn.
    pub last_size: (u32, u32),
}

impl ModeView {
    /// A renderer on eframe's own device, with the sample count that suits
    /// it (`frame::suggested_samples`: no MSAA on a software adapter).
    pub fn new(render_state: &egui_wgpu::RenderState) -> Result<ModeView, RenderError> {
        let gpu = Gpu {
            instance: render_state.instance.clone(),
            adapter: render_state.adapter.clone(),
            device: render_state.device.clone(),
            queue: render_state.queue.clone(),
        };
        let samples = suggested_samples(&gpu);
        let renderer = Renderer::new(gpu, OFFSCREEN_FORMAT, samples)?;
        Ok(ModeView {
            renderer,
            render_state: render_state.clone(),
            texture: None,
            scene: None,
            scene_of: None,
            orbit: None,
            preset: ViewPreset::Wheelset,
            framed: true,
            growth_per_radian: 0.0,
            error: None,
            last_size: (0, 0),
        })
    }

    pub fn adapter(&self) -> String {
        self.renderer.gpu().describe()
    }

    /// Shows `shape` (or the undeformed structure if `None`) of `structure`.
    pub fn show(&mut self, structure: &Arc<Structure>, shape: Option<(&[faer::c64], f64)>) {
        let same = self.scene_of.as_ref().is_some_and(|s| Arc::ptr_eq(s, structure));
        if !same || self.scene.is_none() {
            self.scene = Some(ModeScene::new(structure.geometry.clone()));
            self.scene_of = Some(Arc::clone(structure));
            if self.orbit.is_none() {
                self.preset(self.preset);
            }
        }
        let scene = self.scene.as_mut().expect("set above");
        let result = match shape {
            Some((phi, growth)) => {
                self.growth_per_radian = growth;
                scene.set_mode(phi)
            }
            None => scene.set_mode(&vec![faer::c64::new(0.0, 0.0); scene.geometry().ndof]),
        };
        self.error = result.err().map(|e| e.to_string());
    }

    /// Moves the camera to `preset`, now or, before the first scene, when
    /// it arrives.
    pub fn preset(&mut self, preset: ViewPreset) {
        self.preset = preset;
        self.framed = true;
        let (w, h) = self.last_size;
        self.fit(if w > 0 && h > 0 { w as f32 / h as f32 } else { 16.0 / 9.0 });
    }

    /// The preset's camera for a view of width/height `aspect`.
    fn fit(&mut self, aspect: f32) {
        if let Some(scene) = &self.scene {
            self.orbit = Some(self.preset.orbit(scene.landmarks(), aspect));
        }
    }

    /// The frame settings for a `width` × `height` frame at the display state.
    pub fn settings(&self, display: &Display, width: u32, height: u32) -> Option<FrameSettings> {
        let orbit = self.orbit?;
        Some(FrameSettings {
            theta: display.theta,
            scale_factor: display.amplitude,
            growth_per_radian: if display.growth { self.growth_per_radian } else { 0.0 },
            view: View::Orbit(orbit),
            width,
            height,
            colour: display.colour,
            ghost: display.ghost,
            show_sleepers: display.sleepers,
            show_springs: display.springs,
            ..Default::default()
        })
    }

    /// Draws the view into the space `ui` has left and handles the camera.
    pub fn ui(&mut self, ui: &mut egui::Ui, display: &Display) {
        let size = ui.available_size();
        let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
        self.navigate(ui, &response);
        let ppp = ui.ctx().pixels_per_point();
        let (w, h) = (((size.x * ppp) as u32).max(1), ((size.y * ppp) as u32).max(1));
        if self.framed {
            self.fit(w as f32 / h as f32);
        }
        let (Some(scene), Some(settings)) = (&self.scene, self.settings(display, w, h)) else {
            ui.painter().text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "no model yet",
                Default::default(),
                ui.visuals().text_color(),
            );
            return;
        };
        match self.renderer.draw(scene, &settings) {
            Ok(texture) => {
                let view = texture.create_view(&Default::default());
                let device = &self.render_state.device;
                let mut egui_renderer = self.render_state.renderer.write();
                let id = match self.texture {
                    Some(id) => {
                        egui_renderer.update_egui_texture_from_wgpu_texture(
                            device,
                            &view,
                            wgpu::FilterMode::Linear,
                            id,
                        );
                        id
                    }
                    None => egui_renderer.register_native_texture(device, &view, wgpu::FilterMode::Linear),
                };
                self.texture = Some(id);
                self.last_size = (w, h);
                let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
                ui.painter().image(id, rect, uv, egui::Color32::WHITE);
                colour_bar_labels(ui, rect, w as f32, display.colour);
            }
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn navigate(&mut self, ui: &egui::Ui, response: &egui::Response) {
        let Some(orbit) = &mut self.orbit else { return };
        let delta = response.drag_delta();
        let mut moved = false;
        if response.dragged_by(egui::PointerButton::Primary) {
            orbit.orbit(-delta.x * 0.01, delta.y * 0.01);
            moved = true;
        } else if response.dragged_by(egui::PointerButton::Secondary)
            || response.dragged_by(egui::PointerButton::Middle)
        {
            let per_point = orbit.distance * 0.0015;
            orbit.pan(-delta.x * per_point, delta.y * per_point);
            moved = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                orbit.zoom((-scroll * 0.002).exp());
                moved = true;
            }
        }
        self.framed &= !moved;
    }

    /// Renders the current view off-screen at `width` × `height` for a PNG.
    pub fn snapshot(&mut self, display: &Display, width: u32, height: u32) -> Result<image::RgbaImage, String> {
        let (Some(scene), Some(settings)) = (&self.scene, self.settings(display, width, height)) else {
            return Err("nothing to export yet".into());
        };
        self.renderer.render(scene, &settings).map_err(|e| e.to_string())
    }

    /// Writes one cycle of the mode as a GIF (and its PNG frames into `dir`).
    pub fn export_cycle(
        &mut self,
        display: &Display,
        frames: usize,
        dir: &std::path::Path,
        gif: &std::path::Path,
    ) -> Result<String, String> {
        let (w, h) = self.last_size;
        let (Some(scene), Some(settings)) = (&self.scene, self.settings(display, w.max(16), h.max(16))) else {
            return Err("nothing to export yet".into());
        };
        let report = crate::export::frames::write_frames(&mut self.renderer, scene, &settings, frames, dir, Some(gif))
            .map_err(|e| e.to_string())?;
        Ok(format!("{} frames in {}, GIF {}", report.files.len(), dir.display(), gif.display()))
    }
}

/// The colour bar's scale beside it (1 at the top, 0 at the foot) and what
/// it measures above it, dark text on light panels over the rendered frame
/// (readable on a dark scene as on the sky).
fn colour_bar_labels(ui: &egui::Ui, rect: egui::Rect, width_px: f32, colour: ColourBy) {
    let Some(legend) = colour.legend() else { return };
    let [left, top, right, bottom] = colour_bar_fractions(width_px);
    let at = |fx: f32, fy: f32| rect.min + egui::vec2(fx * rect.width(), fy * rect.height());
    let painter = ui.painter();
    let label = |pos: egui::Pos2, align: egui::Align2, text: &str| {
        let ink = egui::Color32::from_gray(20);
        let galley = painter.layout_no_wrap(text.to_string(), egui::FontId::proportional(13.0), ink);
        let place = align.anchor_size(pos, galley.size());
        painter.rect_filled(place.expand(2.0), 3.0, egui::Color32::from_white_alpha(215));
        painter.galley(place.min, galley, ink);
    };
    label(at(left, top) - egui::vec2(6.0, 0.0), egui::Align2::RIGHT_CENTER, "1");
    label(at(left, bottom) - egui::vec2(6.0, 0.0), egui::Align2::RIGHT_CENTER, "0");
    label(at(right, top) - egui::vec2(0.0, 10.0), egui::Align2::RIGHT_BOTTOM, legend);
}
