//! Render targets: the attachments a frame is drawn into (colour, 4×
//! multisampled by default and resolved into a single-sample texture, and
//! depth), and the off-screen target that reads the result back as RGBA.

use super::gpu::{Gpu, RenderError};

/// Samples per pixel of the default (4× MSAA) targets; 1 and 4 are the
/// counts every WebGPU device supports.
pub const DEFAULT_SAMPLES: u32 = 4;
pub const SUPPORTED_SAMPLES: [u32; 2] = [1, 4];
/// The sample count that suits a device: 4× MSAA on a GPU; none on a
/// software rasteriser, where 4× takes about 1.7–2.5× the time of 1× to
/// draw a 1280×720 frame (lavapipe, 2 cores), for 0.3 % of its pixels
/// (the edges) changed by more than 24 levels.
pub fn suggested_samples(gpu: &Gpu) -> u32 {
    if gpu.is_software() {
        1
    } else {
        DEFAULT_SAMPLES
    }
}

/// Depth format of every target.
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Colour format of the off-screen target (sRGB: the PNG holds sRGB bytes).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// The views a frame is drawn into: the colour attachment, the
/// single-sample texture it resolves into when multisampled, and depth.
pub struct TargetViews<'a> {
    pub colour: &'a wgpu::TextureView,
    pub resolve: Option<&'a wgpu::TextureView>,
    pub depth: &'a wgpu::TextureView,
}

/// The multisampled colour (if any) and depth attachments of one size,
/// format and sample count; a window viewer keeps one per surface size and
/// pairs it with each surface texture through [`Attachments::views`].
pub struct Attachments {
    pub width: u32,
    pub height: u32,
    multisampled: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
}

impl Attachments {
    pub fn new(
        gpu: &Gpu,
        width: u32,
        height: u32,
        format: wgpu::TextureFormat,
        samples: u32,
    ) -> Result<Attachments, RenderError> {
        check_size(gpu, width, height)?;
        check_samples(samples)?;
        gpu.checked("creating the frame attachments", || {
            let texture = |label, format| {
                gpu.device
                    .create_texture(&wgpu::TextureDescriptor {
                        label: Some(label),
                        size: extent(width, height),
                        mip_level_count: 1,
                        sample_count: samples,
                        dimension: wgpu::TextureDimension::D2,
                        format,
                        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
                        view_formats: &[],
                    })
                    .create_view(&Default::default())
            };
            Attachments {
                width,
                height,
                multisampled: (samples > 1).then(|| texture("multisampled colour", format)),
                depth: texture("depth", DEPTH_FORMAT),
            }
        })
    }

    /// The views to draw a frame whose final colour lands in `output`.
    pub fn views<'a>(&'a self, output: &'a wgpu::TextureView) -> TargetViews<'a> {
        match &self.multisampled {
            Some(multisampled) => TargetViews { colour: multisampled, resolve: Some(output), depth: &self.depth },
            None => TargetViews { colour: output, resolve: None, depth: &self.depth },
        }
    }
}

/// An off-screen frame: attachments, the resolved texture, and a buffer to
/// read it back through.
pub struct OffscreenTarget {
    pub attachments: Attachments,
    resolved: wgpu::Texture,
    resolved_view: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl OffscreenTarget {
    pub fn new(gpu: &Gpu, width: u32, height: u32, samples: u32) -> Result<OffscreenTarget, RenderError> {
        let attachments = Attachments::new(gpu, width, height, OFFSCREEN_FORMAT, samples)?;
        // Copies to buffers need rows padded to 256 bytes.
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (4 * width).div_ceil(align) * align;
        gpu.checked("creating the off-screen target", || {
            let resolved = gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("resolved colour"),
                size: extent(width, height),
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: OFFSCREEN_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            });
            let resolved_view = resolved.create_view(&Default::default());
            let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("frame readback"),
                size: padded_row as u64 * height as u64,
                usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                mapped_at_creation: false,
            });
            OffscreenTarget { attachments, resolved, resolved_view, readback, padded_row }
        })
    }

    pub fn views(&self) -> TargetViews<'_> {
        self.attachments.views(&self.resolved_view)
    }

    /// The resolved texture, e.g. to show the frame in a UI.
    pub fn texture(&self) -> &wgpu::Texture {
        &self.resolved
    }

    /// Records the copy of the resolved frame into the readback buffer.
    pub fn encode_copy(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.resolved,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.attachments.height),
                },
            },
            extent(self.attachments.width, self.attachments.height),
        );
    }

    /// Waits for the copy and returns the frame, row padding removed.
    pub fn read(&self, gpu: &Gpu) -> Result<image::RgbaImage, RenderError> {
        let (width, height) = (self.attachments.width, self.attachments.height);
        let slice = self.readback.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            let _ = sender.send(result);
        });
        gpu.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Gpu { stage: "waiting for the frame", cause: e.to_string() })?;
        let mapped =
            receiver.recv().map_err(|e| RenderError::Gpu { stage: "reading the frame back", cause: e.to_string() })?;
        mapped.map_err(|e| RenderError::Gpu { stage: "reading the frame back", cause: e.to_string() })?;
        let pixels = {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Gpu { stage: "reading the frame back", cause: e.to_string() })?;
            let row = 4 * width as usize;
            let mut pixels = Vec::with_capacity(row * height as usize);
            for line in data.chunks_exact(self.padded_row as usize) {
                pixels.extend_from_slice(&line[..row]);
            }
            pixels
        };
        self.readback.unmap();
        image::RgbaImage::from_raw(width, height, pixels)
            .ok_or(RenderError::Gpu { stage: "reading the frame back", cause: "short readback buffer".into() })
    }
}

fn extent(width: u32, height: u32) -> wgpu::Extent3d {
    wgpu::Extent3d { width, height, depth_or_array_layers: 1 }
}

pub(super) fn check_samples(samples: u32) -> Result<(), RenderError> {
    if SUPPORTED_SAMPLES.contains(&samples) {
        Ok(())
    } else {
        Err(RenderError::Settings(format!("{samples} samples per pixel: use one of {SUPPORTED_SAMPLES:?}")))
    }
}

fn check_size(gpu: &Gpu, width: u32, height: u32) -> Result<(), RenderError> {
    let max = gpu.max_texture_side();
    if width == 0 || height == 0 || width > max || height > max {
        return Err(RenderError::FrameSize { width, height, max });
    }
    Ok(())
}
