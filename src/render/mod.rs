//! GPU renderer of animated complex mode shapes (wgpu), on screen and off-screen.
//!
//! [`surface`] makes a model drawable ([`surface::SceneGeometry`]: the
//! wheelset's solid boundary faces, both rails swept along their beams,
//! sleepers, ground and the sleeper supports' springs as optional glyphs,
//! each vertex with its interpolation from the model's DOFs); it is the only
//! part that reads the finite element model. A [`ModeScene`] holds that
//! surface and, per vertex, the Re and Im parts of a complex mode's
//! displacement and of its surface derivatives ([`primitives`]). The [`Renderer`] animates
//! u(θ) = s Re(φ e^{iθ}) in the vertex shader, so a frame costs one draw and
//! no mesh rebuild, and lights the deformed surface through deformed
//! tangents. The same pipelines draw into a window surface (a format and
//! sample count chosen by the caller: [`Renderer::new`], then
//! [`Renderer::encode`] into [`frame::Attachments::views`] of the surface
//! texture) or into the off-screen target, 4× MSAA, read back as RGBA
//! ([`Renderer::render`]); `crate::export::frames` writes PNG sequences
//! and GIFs of a cycle. Parts of the scene outside the camera's view are culled per chunk.
//! Text (a caption, [`caption::caption_panel`]) comes in as an overlay image,
//! [`FrameSettings::overlay`].
//!
//! ```no_run
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! use railmodes::render::surface::SceneGeometry;
//! use railmodes::render::{FrameSettings, ModeScene, Renderer, View, ViewPreset};
//! # let model: railmodes::solver::model::Model = unimplemented!();
//! # let shape: Vec<faer::c64> = unimplemented!();
//! let mut scene = ModeScene::new(SceneGeometry::new(&model));
//! scene.set_mode(&shape)?;
//! let mut renderer = Renderer::headless()?;
//! let settings = FrameSettings { view: View::Preset(ViewPreset::ContactLeft), ..Default::default() };
//! renderer.render(&scene, &settings)?.save("frame.png")?;
//! # Ok(()) }
//! ```
pub mod camera;
pub mod caption;
pub mod frame;
pub mod gpu;
pub mod primitives;
pub mod renderer;
pub mod scene;
pub mod surface;

pub use camera::{Camera, OrbitCamera, View, ViewPreset};
pub use gpu::{Gpu, RenderError};
pub use renderer::{colour_bar_fractions, ColourBy, FrameSettings, Renderer};
pub use scene::ModeScene;
