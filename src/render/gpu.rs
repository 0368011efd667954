//! The GPU device the renderer draws with, and the errors of rendering.
//!
//! wgpu reports validation and out-of-memory errors asynchronously and, by
//! default, panics on them; here every GPU operation runs inside an error
//! scope ([`Gpu::checked`]) so that a failure becomes a [`RenderError`].

use std::sync::Arc;

/// Why a frame could not be rendered or exported.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error(
        "no GPU adapter found ({0}). For headless rendering install a software Vulkan driver \
         (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers libvulkan1`) or a GPU driver; \
         WGPU_BACKEND=vulkan|gl picks a backend"
    )]
    NoAdapter(String),
    #[error("GPU device request failed on {adapter}: {cause}")]
    Device { adapter: String, cause: String },
    #[error("GPU error while {stage}: {cause}")]
    Gpu { stage: &'static str, cause: String },
    #[error("frame size {width}×{height} is not drawable (1 to {max} pixels a side)")]
    FrameSize { width: u32, height: u32, max: u32 },
    #[error("mode shape has {got} entries, the model has {expected} DOFs")]
    ShapeLength { expected: usize, got: usize },
    #[error("invalid frame settings: {0}")]
    Settings(String),
}

/// An adapter, device and queue. Cheap to clone; a window viewer creates
/// its surface from `instance` and hands the same device to the renderer.
#[derive(Clone)]
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device without a window: Vulkan or GL (lavapipe/llvmpipe in CI),
    /// or what `WGPU_BACKEND` names.
    pub fn headless() -> Result<Gpu, RenderError> {
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
        descriptor.backends = wgpu::Backends::VULKAN | wgpu::Backends::GL;
        let instance = wgpu::Instance::new(descriptor.with_env());
        let options = wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options))
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        Self::from_adapter(instance, adapter)
    }

    /// Opens the device of an adapter chosen by the caller (a window viewer
    /// picks one compatible with its surface).
    pub fn from_adapter(instance: wgpu::Instance, adapter: wgpu::Adapter) -> Result<Gpu, RenderError> {
        let info = adapter.get_info();
        let descriptor = wgpu::DeviceDescriptor {
            label: Some("railmodes renderer"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&descriptor)).map_err(|e| {
            RenderError::Device { adapter: format!("{} ({:?})", info.name, info.backend), cause: e.to_string() }
        })?;
        // Errors outside a `checked` scope would otherwise panic; they are
        // reported, and the next checked operation fails with its own error.
        device.on_uncaptured_error(Arc::new(|e| eprintln!("railmodes renderer: uncaptured GPU error: {e}")));
        Ok(Gpu { instance, adapter, device, queue })
    }

    /// Adapter name and backend, for reports.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{:?} {:?} '{}'", info.backend, info.device_type, info.name)
    }

    /// Runs `f` inside validation and out-of-memory error scopes and turns
    /// the first error caught into [`RenderError::Gpu`].
    pub fn checked<T>(&self, stage: &'static str, f: impl FnOnce() -> T) -> Result<T, RenderError> {
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        let errors = [pollster::block_on(validation.pop()), pollster::block_on(memory.pop())];
        match errors.into_iter().flatten().next() {
            Some(e) => Err(RenderError::Gpu { stage, cause: e.to_string() }),
            None => Ok(value),
        }
    }

    /// Whether the adapter is a CPU rasteriser (lavapipe, llvmpipe, WARP).
    pub fn is_software(&self) -> bool {
        self.adapter.get_info().device_type == wgpu::DeviceType::Cpu
    }

    /// Largest texture side the device allows.
    pub fn max_texture_side(&self) -> u32 {
        self.device.limits().max_texture_dimension_2d
    }
}
