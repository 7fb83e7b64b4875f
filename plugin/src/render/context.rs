//! Creating a wgpu device when the game has none (headless renders, tests, tools).
//!
//! Consumes nothing; produces a `GpuContext` (instance, adapter, device, queue) with the
//! optional features Antumbra can use (timestamp queries) enabled when the adapter has them.
//! Fails with a message that says how to install a driver when no adapter exists.

use std::sync::{Arc, Mutex};

/// What to do when there is no GPU adapter (the message tests and tools print).
pub const NO_ADAPTER_HELP: &str = "no wgpu adapter found. Antumbra needs a Vulkan (or Metal/DX12) \
driver. On machines without a GPU install Mesa's software Vulkan driver (lavapipe): \
`sudo apt-get install -y mesa-vulkan-drivers libvulkan1`";

/// Instance flags before the adapter is known: the build's defaults without `DEBUG` (debug
/// labels), then the `WGPU_*` environment variables. Mesa 22.3's lavapipe crashes inside
/// vkCmdBeginDebugUtilsLabelEXT (`workarounds::debug_labels_crash`), so until the adapter is
/// known pass labels and debug groups reach the driver only when `WGPU_DEBUG=1` asks for them;
/// [`GpuContext::new_headless`] then turns them on for every other adapter.
pub fn instance_flags() -> wgpu::InstanceFlags {
    instance_flags_for(true)
}

/// Instance flags for an adapter whose driver crashes on debug labels (`labels_crash`) or not.
pub fn instance_flags_for(labels_crash: bool) -> wgpu::InstanceFlags {
    let defaults = wgpu::InstanceFlags::default();
    if labels_crash {
        (defaults - wgpu::InstanceFlags::DEBUG).with_env()
    } else {
        defaults.with_env()
    }
}

#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    #[error("{NO_ADAPTER_HELP} ({0})")]
    NoAdapter(String),
    #[error("could not create a wgpu device: {0}")]
    Device(String),
}

/// A device and queue created by Antumbra, with an error sink that counts validation errors.
pub struct GpuContext {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Uncaptured wgpu errors (validation, out-of-memory) seen since creation.
    pub errors: Arc<Mutex<Vec<String>>>,
    /// Set (with wgpu's reason) once the device is lost; `Renderer::render_world` then returns
    /// `RenderError::DeviceLost` instead of recording on a dead device.
    pub lost: Arc<Mutex<Option<String>>>,
}

/// The optional device features the renderer asks for (those the adapter has).
/// FLOAT32_FILTERABLE: the shadow moment atlas is Rgba32Float where it is (see
/// render/shadow/moments.rs), Rgba16Float otherwise.
/// SHADER_EARLY_DEPTH_TEST: the benchmark's light-evaluation counting permutations
/// (`stages::EvalCounter`) keep the early depth test their atomics would disable.
pub const WANTED_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS)
    .union(wgpu::Features::FLOAT32_FILTERABLE)
    .union(wgpu::Features::SHADER_EARLY_DEPTH_TEST)
    // Shadow volumes' depth-stencil texture at the scene depth's precision (else D24S8).
    .union(wgpu::Features::DEPTH32FLOAT_STENCIL8);

impl GpuContext {
    /// Creates a headless context on the best available adapter (`WGPU_BACKEND` and
    /// `WGPU_ADAPTER_NAME` are honoured). The instance starts without debug labels; when the
    /// adapter's driver does not crash on them (`workarounds::debug_labels_crash`) and the
    /// build wants them, the context is made again on an instance that has them.
    pub fn new_headless() -> Result<Self, ContextError> {
        let make = |flags| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
            desc.flags = flags;
            desc.backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
            wgpu::Instance::new(desc)
        };
        let safe = instance_flags_for(true);
        let context = Self::from_instance(make(safe), None)?;
        let crash = crate::render::workarounds::debug_labels_crash(&context.adapter.get_info());
        let wanted = instance_flags_for(crash);
        if wanted == safe {
            return Ok(context);
        }
        drop(context);
        Self::from_instance(make(wanted), None)
    }

    /// Creates a context whose adapter can present to `surface`.
    pub fn from_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, ContextError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| ContextError::NoAdapter(e.to_string()))?;
        let required_features = adapter.features() & WANTED_FEATURES;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("antumbra device"),
            required_features,
            required_limits: required_limits(&adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| ContextError::Device(e.to_string()))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            log::error!("wgpu: {e}");
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let lost = Arc::new(Mutex::new(None));
        let lost_sink = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            log::error!("wgpu device lost ({reason:?}): {message}");
            if let Ok(mut l) = lost_sink.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            errors,
            lost,
        })
    }

    pub fn error_count(&self) -> usize {
        self.errors.lock().map(|v| v.len()).unwrap_or(0)
    }
}

/// wgpu's defaults, with the adapter's texture sizes and up to [`STORAGE_BUFFERS_PER_STAGE`]
/// storage buffers per stage.
///
/// The default of 8 storage buffers per stage is too few for the richest permutations: a
/// shadowed tiled-forward or clustered fragment stage reads 3 in group 0 (lights, draws,
/// light-shaping records), 3 in group 2 (lists and the evaluation counter) and 3 in group 3
/// (shadow lights, views, receivers). Every Vulkan, Metal and D3D12 desktop adapter (and
/// lavapipe) allows at least 16.
pub fn required_limits(adapter: &wgpu::Limits) -> wgpu::Limits {
    let mut limits = wgpu::Limits::default().using_resolution(adapter.clone());
    limits.max_storage_buffers_per_shader_stage =
        adapter.max_storage_buffers_per_shader_stage.clamp(
            limits.max_storage_buffers_per_shader_stage,
            STORAGE_BUFFERS_PER_STAGE,
        );
    limits
}

/// The most storage buffers per stage Antumbra asks for (see [`required_limits`]).
pub const STORAGE_BUFFERS_PER_STAGE: u32 = 16;
