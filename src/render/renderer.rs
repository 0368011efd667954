//! The renderer: pipelines for the deformed surface, the undeformed ghost
//! wireframe and the colour bar, drawing a [`ModeScene`] into any target of
//! its colour format — a window surface or the off-screen texture.

use std::ops::Range;
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

use super::camera::{Camera, View, ViewPreset};
use super::frame::{check_samples, OffscreenTarget, TargetViews, DEFAULT_SAMPLES, DEPTH_FORMAT, OFFSCREEN_FORMAT};
use super::gpu::{Gpu, RenderError};
use super::primitives::{Chunk, Layer, ModalVertex, StaticVertex};
use super::scene::ModeScene;

/// What the modal surfaces are coloured by.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColourBy {
    /// |u(θ)|, the displacement at the frame's phase.
    Displacement,
    /// |φ| (the envelope max over θ of |u|), fixed over the cycle.
    Amplitude,
    /// Plain steel: the shape alone.
    Plain,
}

impl ColourBy {
    /// What the colour bar measures, for its labels: both colourings are
    /// relative to the largest displacement of a drawn point over the cycle
    /// (0 at the bar's foot, 1 at its top); None for plain steel.
    pub fn legend(self) -> Option<&'static str> {
        match self {
            ColourBy::Displacement => Some("|u(θ)| / largest |u| over the cycle"),
            ColourBy::Amplitude => Some("|φ| envelope / its largest"),
            ColourBy::Plain => None,
        }
    }
}

/// Where the colour bar sits in a frame `width` pixels wide, as fractions of
/// the frame from its top left: [left, top, right, bottom] (the shader's
/// rectangle, for labels drawn beside it).
pub fn colour_bar_fractions(width: f32) -> [f32; 4] {
    let right = 1.0 - BAR_MARGIN_PX / width;
    [right - BAR_WIDTH_PX / width, (1.0 - BAR_HEIGHT) / 2.0, right, (1.0 + BAR_HEIGHT) / 2.0]
}

/// Everything that decides one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameSettings {
    /// Phase θ, radians: u(θ) = s Re(φ e^{iθ}).
    pub theta: f64,
    /// Times the automatic amplitude (largest displacement 5 % of the wheel radius).
    pub scale_factor: f64,
    /// Growth per radian of phase, σ/ω for an eigenvalue σ + iω: the drawn
    /// amplitude is multiplied by e^{(σ/ω) θ} (0: a steady cycle).
    pub growth_per_radian: f64,
    pub view: View,
    pub width: u32,
    pub height: u32,
    pub colour: ColourBy,
    /// Draw the undeformed shape as a wireframe.
    pub ghost: bool,
    /// Draw the colour bar (0 at the bottom to the largest |u| at the top).
    pub colour_bar: bool,
    /// Draw the sleeper blocks.
    pub show_sleepers: bool,
    /// Draw the sleeper supports' springs as coils, moving with the rails;
    /// the sleepers are then drawn lower, to make room for them.
    pub show_springs: bool,
    /// Background, sRGB components in [0, 1].
    pub background: [f64; 3],
    /// An sRGB image (straight alpha) drawn pixel for pixel over the frame's
    /// top-left corner, e.g. a caption panel. Kept on the GPU while the same
    /// `Arc` is passed frame after frame.
    pub overlay: Option<Arc<image::RgbaImage>>,
}

impl Default for FrameSettings {
    fn default() -> Self {
        FrameSettings {
            theta: 0.0,
            scale_factor: 1.0,
            growth_per_radian: 0.0,
            view: View::Preset(ViewPreset::Wheelset),
            width: 1280,
            height: 720,
            colour: ColourBy::Displacement,
            ghost: true,
            colour_bar: true,
            show_sleepers: true,
            show_springs: false,
            background: [0.93, 0.94, 0.96],
            overlay: None,
        }
    }
}

impl FrameSettings {
    fn validate(&self) -> Result<(), RenderError> {
        let finite =
            [("theta", self.theta), ("scale_factor", self.scale_factor), ("growth_per_radian", self.growth_per_radian)];
        if let Some((name, value)) = finite.iter().find(|(_, v)| !v.is_finite()) {
            return Err(RenderError::Settings(format!("{name} = {value} is not finite")));
        }
        if self.background.iter().any(|c| !(0.0..=1.0).contains(c)) {
            return Err(RenderError::Settings(format!("background {:?} is not in [0, 1]", self.background)));
        }
        Ok(())
    }

    /// Metres drawn per unit of φ at this frame's phase, growth included.
    pub fn displacement_scale(&self, scene: &ModeScene) -> f64 {
        scene.displacement_scale(self.scale_factor) * (self.growth_per_radian * self.theta).exp()
    }

    /// The camera of this frame.
    pub fn camera(&self, scene: &ModeScene) -> Camera {
        self.view.camera(scene.landmarks(), self.width as f32 / self.height.max(1) as f32)
    }

    /// Whether this frame draws the chunks of `layer`.
    pub fn shows(&self, layer: Layer) -> bool {
        match layer {
            Layer::Always => true,
            Layer::Sleepers => self.show_sleepers && !self.show_springs,
            Layer::SprungSleepers => self.show_sleepers && self.show_springs,
            Layer::Springs => self.show_springs,
        }
    }
}

/// Uniform block, laid out as `Frame` in shaders/mode.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FrameUniforms {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light: [f32; 4],
    motion: [f32; 4],
    style: [u32; 4],
    bar: [f32; 4],
    ghost_colour: [f32; 4],
    viewport: [f32; 4],
    overlay: [f32; 4],
}

/// Colour bar size and place, pixels: width, height as a fraction of the
/// frame, distance from the right edge.
const BAR_WIDTH_PX: f32 = 16.0;
const BAR_HEIGHT: f32 = 0.5;
const BAR_MARGIN_PX: f32 = 36.0;
/// Distance of the overlay image from the frame's top-left corner, pixels.
const OVERLAY_MARGIN_PX: f32 = 16.0;
/// Ghost wireframe: near black at 35 % opacity (linear light), visible on
/// the light background and on every colour of the map.
const GHOST_COLOUR: [f32; 4] = [0.05, 0.05, 0.06, 0.35];

/// A scene's vertex and index buffers on the GPU, and which scene and mode
/// they hold.
struct SceneBuffers {
    scene: u64,
    version: u64,
    statics: wgpu::Buffer,
    modal: wgpu::Buffer,
    triangles: wgpu::Buffer,
    edges: wgpu::Buffer,
}

/// Draws mode scenes. Keeps the last scene's buffers, the overlay and the
/// off-screen target on the GPU between frames, so animating costs one
/// uniform write and one draw per frame.
pub struct Renderer {
    gpu: Gpu,
    format: wgpu::TextureFormat,
    samples: u32,
    pipelines: Pipelines,
    uniforms: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    buffers: Option<SceneBuffers>,
    overlay: Option<OverlayTexture>,
    offscreen: Option<OffscreenTarget>,
}

/// The render pipelines, all of one colour format and sample count.
struct Pipelines {
    surface: wgpu::RenderPipeline,
    ghost: wgpu::RenderPipeline,
    bar: wgpu::RenderPipeline,
    overlay: wgpu::RenderPipeline,
    overlay_layout: wgpu::BindGroupLayout,
}

/// The overlay image on the GPU, and which image it holds.
struct OverlayTexture {
    image: Arc<image::RgbaImage>,
    bind_group: wgpu::BindGroup,
}

impl Pipelines {
    fn new(
        device: &wgpu::Device,
        frame_layout: &wgpu::BindGroupLayout,
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> Pipelines {
        let shader = device.create_shader_module(wgpu::include_wgsl!("../../shaders/mode.wgsl"));
        let overlay_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("overlay image"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let layout = |groups: &[Option<&wgpu::BindGroupLayout>]| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("mode"),
                bind_group_layouts: groups,
                immediate_size: 0,
            })
        };
        let scene_layout = layout(&[Some(frame_layout)]);
        let overlay_pipeline_layout = layout(&[Some(frame_layout), Some(&overlay_layout)]);
        let make = |spec: PipelineSpec| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(spec.label),
                layout: Some(spec.layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some(spec.vertex),
                    compilation_options: Default::default(),
                    buffers: spec.buffers,
                },
                primitive: wgpu::PrimitiveState { topology: spec.topology, cull_mode: spec.cull, ..Default::default() },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(spec.depth_write),
                    depth_compare: Some(spec.depth_compare),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some(spec.fragment),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        // Screen-space layers: drawn over everything, no depth.
        let screen = |label, vertex, fragment, layout| PipelineSpec {
            label,
            layout,
            vertex,
            fragment,
            buffers: &[],
            topology: wgpu::PrimitiveTopology::TriangleList,
            cull: None,
            depth_write: false,
            depth_compare: wgpu::CompareFunction::Always,
        };
        Pipelines {
            surface: make(PipelineSpec {
                label: "deformed surface",
                layout: &scene_layout,
                vertex: "vs_surface",
                fragment: "fs_surface",
                buffers: &[Some(static_layout()), Some(modal_layout())],
                topology: wgpu::PrimitiveTopology::TriangleList,
                // Closed surfaces, counter-clockwise outside: back faces are never seen.
                cull: Some(wgpu::Face::Back),
                depth_write: true,
                depth_compare: wgpu::CompareFunction::Less,
            }),
            ghost: make(PipelineSpec {
                label: "ghost wireframe",
                layout: &scene_layout,
                vertex: "vs_ghost",
                fragment: "fs_ghost",
                buffers: &[Some(static_layout())],
                topology: wgpu::PrimitiveTopology::LineList,
                cull: None,
                depth_write: false,
                depth_compare: wgpu::CompareFunction::LessEqual,
            }),
            bar: make(screen("colour bar", "vs_bar", "fs_bar", &scene_layout)),
            overlay: make(screen("overlay", "vs_overlay", "fs_overlay", &overlay_pipeline_layout)),
            overlay_layout,
        }
    }
}

impl Renderer {
    /// A renderer on a headless device for off-screen frames, 4× MSAA.
    pub fn headless() -> Result<Renderer, RenderError> {
        Self::new(Gpu::headless()?, OFFSCREEN_FORMAT, DEFAULT_SAMPLES)
    }

    /// A renderer drawing into targets of colour format `format` (for a
    /// window, its surface format) with `samples` per pixel (1 or 4).
    /// Off-screen frames need [`OFFSCREEN_FORMAT`]. On a software device 4×
    /// MSAA costs about 2.3× the frame time of 1×.
    pub fn new(gpu: Gpu, format: wgpu::TextureFormat, samples: u32) -> Result<Renderer, RenderError> {
        check_samples(samples)?;
        let device = &gpu.device;
        let (pipelines, uniforms, bind_group) = gpu.checked("creating the render pipelines", || {
            let frame_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("frame uniforms"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                }],
            });
            let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("frame uniforms"),
                size: std::mem::size_of::<FrameUniforms>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("frame uniforms"),
                layout: &frame_layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() }],
            });
            (Pipelines::new(device, &frame_layout, format, samples), uniforms, bind_group)
        })?;
        Ok(Renderer {
            gpu,
            format,
            samples,
            pipelines,
            uniforms,
            bind_group,
            buffers: None,
            overlay: None,
            offscreen: None,
        })
    }

    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Samples per pixel the pipelines draw with; targets must match.
    pub fn samples(&self) -> u32 {
        self.samples
    }

    /// Records the frame into `target` (`settings.width` × `settings.height`,
    /// the renderer's format and sample count): uploads the scene's buffers
    /// if they changed, then clears and draws surface, ghost and colour bar.
    pub fn encode(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        target: TargetViews<'_>,
        scene: &ModeScene,
        settings: &FrameSettings,
    ) -> Result<(), RenderError> {
        settings.validate()?;
        let scale = settings.displacement_scale(scene);
        if !scale.is_finite() {
            return Err(RenderError::Settings(format!(
                "displacement scale {scale} (growth e^({} × {})) is not finite",
                settings.growth_per_radian, settings.theta
            )));
        }
        self.upload(scene)?;
        if let Some(image) = &settings.overlay {
            self.upload_overlay(image)?;
        }
        let overlay = settings.overlay.as_ref().and(self.overlay.as_ref()).map(|o| &o.bind_group);
        let uniforms = self.uniforms_for(scene, settings);
        let view_proj = Mat4::from_cols_array_2d(&uniforms.view_proj);
        // Chunks hold undeformed bounds; the drawn shape is within the peak displacement of them.
        let margin = (scene.peak_displacement() * scale.abs()) as f32;
        let chunks = &scene.geometry().chunks;
        let shown: Vec<&Chunk> = chunks.iter().filter(|c| settings.shows(c.layer)).collect();
        let triangles = visible_ranges(&shown, &view_proj, margin, |c| c.triangles.clone());
        let edges = visible_ranges(&shown, &view_proj, margin, |c| c.edges.clone());
        let buffers = self.buffers.as_ref().expect("upload leaves the scene's buffers");
        // The clear colour is written as given: linear light for an sRGB target.
        let [r, g, b] = settings.background.map(|c| if self.format.is_srgb() { srgb_to_linear(c) } else { c });
        self.gpu.checked("drawing the frame", || {
            self.gpu.queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("mode frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target.colour,
                    depth_slice: None,
                    resolve_target: target.resolve,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        // Only the resolved colour is kept when multisampling.
                        store: if target.resolve.is_some() { wgpu::StoreOp::Discard } else { wgpu::StoreOp::Store },
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: target.depth,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Discard }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_pipeline(&self.pipelines.surface);
            pass.set_vertex_buffer(0, buffers.statics.slice(..));
            pass.set_vertex_buffer(1, buffers.modal.slice(..));
            pass.set_index_buffer(buffers.triangles.slice(..), wgpu::IndexFormat::Uint32);
            for range in triangles {
                pass.draw_indexed(range, 0, 0..1);
            }
            if settings.ghost {
                pass.set_pipeline(&self.pipelines.ghost);
                pass.set_index_buffer(buffers.edges.slice(..), wgpu::IndexFormat::Uint32);
                for range in edges {
                    pass.draw_indexed(range, 0, 0..1);
                }
            }
            if settings.colour_bar && settings.colour != ColourBy::Plain {
                pass.set_pipeline(&self.pipelines.bar);
                pass.draw(0..12, 0..1);
            }
            if let Some(overlay) = overlay {
                pass.set_pipeline(&self.pipelines.overlay);
                pass.set_bind_group(1, overlay, &[]);
                pass.draw(0..6, 0..1);
            }
        })
    }

    /// Renders one frame off-screen and reads it back as sRGB RGBA.
    pub fn render(&mut self, scene: &ModeScene, settings: &FrameSettings) -> Result<image::RgbaImage, RenderError> {
        self.draw_offscreen(scene, settings, true)?;
        let target = self.offscreen.as_ref().expect("draw_offscreen leaves the target");
        target.read(&self.gpu)
    }

    /// Renders one frame off-screen without reading it back, for a UI that
    /// shows the returned texture ([`OFFSCREEN_FORMAT`], single-sampled), so
    /// that the window shows exactly the pixels an export writes.
    pub fn draw(&mut self, scene: &ModeScene, settings: &FrameSettings) -> Result<&wgpu::Texture, RenderError> {
        self.draw_offscreen(scene, settings, false)?;
        Ok(self.offscreen.as_ref().expect("draw_offscreen leaves the target").texture())
    }

    /// Draws into the off-screen target (resized to the settings) and
    /// submits, with the copy into the readback buffer if `copy`.
    fn draw_offscreen(&mut self, scene: &ModeScene, settings: &FrameSettings, copy: bool) -> Result<(), RenderError> {
        if self.format != OFFSCREEN_FORMAT {
            return Err(RenderError::Settings(format!(
                "off-screen frames need a renderer made for {OFFSCREEN_FORMAT:?}, this one draws {:?}",
                self.format
            )));
        }
        let size = (settings.width, settings.height);
        if self.offscreen.as_ref().is_none_or(|t| (t.attachments.width, t.attachments.height) != size) {
            self.offscreen = Some(OffscreenTarget::new(&self.gpu, size.0, size.1, self.samples)?);
        }
        let target = self.offscreen.take().expect("just made");
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let drawn = self.encode(&mut encoder, target.views(), scene, settings);
        let result = drawn.and_then(|()| {
            self.gpu.checked("submitting the frame", || {
                if copy {
                    target.encode_copy(&mut encoder);
                }
                self.gpu.queue.submit([encoder.finish()]);
            })
        });
        self.offscreen = Some(target);
        result
    }

    /// Uploads the scene's buffers when the scene changed, the mode data
    /// alone when only the mode did.
    fn upload(&mut self, scene: &ModeScene) -> Result<(), RenderError> {
        match &mut self.buffers {
            Some(b) if b.scene == scene.id() => {
                if b.version != scene.version() {
                    self.gpu.checked("uploading the mode", || {
                        self.gpu.queue.write_buffer(&b.modal, 0, bytemuck::cast_slice::<ModalVertex, u8>(scene.modal()))
                    })?;
                    b.version = scene.version();
                }
            }
            _ => self.buffers = Some(scene_buffers(&self.gpu, scene)?),
        }
        Ok(())
    }

    /// Uploads the overlay image unless it is the one already on the GPU.
    fn upload_overlay(&mut self, image: &Arc<image::RgbaImage>) -> Result<(), RenderError> {
        if self.overlay.as_ref().is_some_and(|o| Arc::ptr_eq(&o.image, image)) {
            return Ok(());
        }
        let (width, height) = image.dimensions();
        let max = self.gpu.max_texture_side();
        if width == 0 || height == 0 || width > max || height > max {
            return Err(RenderError::Settings(format!("overlay image of {width}×{height} pixels (1 to {max} a side)")));
        }
        let gpu = &self.gpu;
        let bind_group = gpu.checked("uploading the overlay", || {
            let texture = gpu.device.create_texture_with_data(
                &gpu.queue,
                &wgpu::TextureDescriptor {
                    label: Some("overlay image"),
                    size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: wgpu::TextureFormat::Rgba8UnormSrgb,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                },
                wgpu::util::TextureDataOrder::LayerMajor,
                image.as_raw(),
            );
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("overlay image"),
                layout: &self.pipelines.overlay_layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&texture.create_view(&Default::default())),
                }],
            })
        })?;
        self.overlay = Some(OverlayTexture { image: Arc::clone(image), bind_group });
        Ok(())
    }

    fn uniforms_for(&self, scene: &ModeScene, settings: &FrameSettings) -> FrameUniforms {
        let (width, height) = (settings.width as f32, settings.height as f32);
        let camera = settings.camera(scene);
        let forward = (camera.target - camera.eye).normalize();
        let right = forward.cross(Vec3::Z).normalize_or(Vec3::X);
        let up = right.cross(forward);
        // Key light above, left of and behind the eye, so every view is lit from the front.
        let light = (0.75 * up - 0.35 * right - 0.55 * forward).normalize();
        let peak = scene.peak_displacement();
        let (sin, cos) = settings.theta.sin_cos();
        let colour_mode = match settings.colour {
            ColourBy::Displacement => 0,
            ColourBy::Amplitude => 1,
            ColourBy::Plain => 2,
        };
        let bar_x1 = 1.0 - 2.0 * BAR_MARGIN_PX / width;
        let bar_x0 = bar_x1 - 2.0 * BAR_WIDTH_PX / width;
        FrameUniforms {
            view_proj: camera.view_projection(width / height).to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
            light: light.extend(0.0).to_array(),
            motion: [
                cos as f32,
                sin as f32,
                settings.displacement_scale(scene) as f32,
                if peak > 0.0 { (1.0 / peak) as f32 } else { 0.0 },
            ],
            style: [colour_mode, u32::from(!self.format.is_srgb()), 0, 0],
            bar: [bar_x0, -BAR_HEIGHT, bar_x1, BAR_HEIGHT],
            ghost_colour: GHOST_COLOUR,
            viewport: [width, height, 0.0, 0.0],
            overlay: match &settings.overlay {
                Some(image) => [OVERLAY_MARGIN_PX, OVERLAY_MARGIN_PX, image.width() as f32, image.height() as f32],
                None => [0.0; 4],
            },
        }
    }
}

fn scene_buffers(gpu: &Gpu, scene: &ModeScene) -> Result<SceneBuffers, RenderError> {
    let geometry = scene.geometry();
    let init = |label, contents: &[u8], usage| {
        gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
    };
    // Index buffers are never empty (a zero-size binding is invalid).
    let indices = |list: &[u32]| if list.is_empty() { vec![0u32] } else { list.to_vec() };
    gpu.checked("uploading the scene", || SceneBuffers {
        scene: scene.id(),
        version: scene.version(),
        statics: init(
            "static vertices",
            bytemuck::cast_slice::<StaticVertex, u8>(&geometry.vertices),
            wgpu::BufferUsages::VERTEX,
        ),
        modal: init(
            "mode vertices",
            bytemuck::cast_slice::<ModalVertex, u8>(scene.modal()),
            wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        ),
        triangles: init("triangles", bytemuck::cast_slice(&indices(&geometry.triangles)), wgpu::BufferUsages::INDEX),
        edges: init("ghost edges", bytemuck::cast_slice(&indices(&geometry.edges)), wgpu::BufferUsages::INDEX),
    })
}

/// Index ranges of the chunks that may be in view (their bounds grown by
/// `margin`), adjacent ranges merged into one draw.
fn visible_ranges(
    chunks: &[&Chunk],
    view_proj: &Mat4,
    margin: f32,
    range: impl Fn(&Chunk) -> Range<u32>,
) -> Vec<Range<u32>> {
    let mut out: Vec<Range<u32>> = Vec::new();
    for chunk in chunks.iter().filter(|c| !outside_frustum(view_proj, c.low - margin, c.high + margin)) {
        let r = range(chunk);
        match out.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ if !r.is_empty() => out.push(r),
            _ => {}
        }
    }
    out
}

/// True when the box lies wholly outside one clip plane (depth in [0, w]).
fn outside_frustum(view_proj: &Mat4, low: Vec3, high: Vec3) -> bool {
    let corners: [Vec4; 8] = std::array::from_fn(|k| {
        let pick = |bit: usize, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
        *view_proj * Vec4::new(pick(1, low.x, high.x), pick(2, low.y, high.y), pick(4, low.z, high.z), 1.0)
    });
    let planes: [fn(&Vec4) -> f32; 6] =
        [|c| c.w + c.x, |c| c.w - c.x, |c| c.w + c.y, |c| c.w - c.y, |c| c.z, |c| c.w - c.z];
    planes.iter().any(|plane| corners.iter().all(|c| plane(c) < 0.0))
}

/// One pipeline's entry points and fixed state.
struct PipelineSpec<'a> {
    label: &'static str,
    layout: &'a wgpu::PipelineLayout,
    vertex: &'static str,
    fragment: &'static str,
    buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    topology: wgpu::PrimitiveTopology,
    cull: Option<wgpu::Face>,
    depth_write: bool,
    depth_compare: wgpu::CompareFunction,
}

fn static_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 4] =
        wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Uint32];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<StaticVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

fn modal_layout() -> wgpu::VertexBufferLayout<'static> {
    const ATTRIBUTES: [wgpu::VertexAttribute; 6] = wgpu::vertex_attr_array![
        4 => Float32x3, 5 => Float32x3, 6 => Float32x3, 7 => Float32x3, 8 => Float32x3, 9 => Float32x3
    ];
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<ModalVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &ATTRIBUTES,
    }
}

fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::OrbitCamera;

    /// Frustum culling against boxes placed by hand around a camera on +x
    /// looking at the origin: a box at the target is kept; boxes behind the
    /// eye, beyond the far plane or far off to the side are culled; a box
    /// straddling the eye is kept.
    #[test]
    fn frustum_culling_keeps_visible_boxes_only() {
        let orbit = OrbitCamera { target: Vec3::ZERO, distance: 5.0, azimuth: 0.0, elevation: 0.0, fov_y: 0.8 };
        let camera = orbit.camera();
        let vp = camera.view_projection(16.0 / 9.0);
        let unit = Vec3::splat(0.5);
        let outside = |centre: Vec3| outside_frustum(&vp, centre - unit, centre + unit);
        assert!(!outside(Vec3::ZERO));
        assert!(outside(Vec3::new(8.0, 0.0, 0.0)), "behind the eye");
        assert!(outside(Vec3::new(-(camera.far + 10.0), 0.0, 0.0)), "beyond the far plane");
        assert!(outside(Vec3::new(0.0, 30.0, 0.0)), "far to the side");
        assert!(!outside(camera.eye), "around the eye");
        let chunks = [Vec3::ZERO, Vec3::new(0.0, 30.0, 0.0), Vec3::new(0.0, 0.0, 1.0)].map(|c| Chunk {
            triangles: 0..0,
            edges: 0..0,
            low: c - unit,
            high: c + unit,
            layer: Layer::Always,
        });
        let mut chunks = chunks.to_vec();
        for (k, c) in chunks.iter_mut().enumerate() {
            c.triangles = (3 * k as u32)..(3 * k as u32 + 3);
        }
        // The middle chunk is culled, so the other two cannot merge.
        let chunks: Vec<&Chunk> = chunks.iter().collect();
        assert_eq!(visible_ranges(&chunks, &vp, 0.0, |c| c.triangles.clone()), vec![0..3, 6..9]);
        // A margin large enough brings it back and all three merge.
        assert_eq!(visible_ranges(&chunks, &vp, 30.0, |c| c.triangles.clone()), vec![0..9]);
    }
}
