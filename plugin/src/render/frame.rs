//! What every mode's `record` receives: the device, this frame's plain data, the shared targets
//! and bind groups, uploaded assets and the pass timer.

use crate::light::LightKinds;
use crate::render::assets::GpuAssets;
use crate::render::shadow::ShadowBindings;
use crate::render::targets::Targets;
use crate::render::timing::PassTimer;
use crate::render::{FrameInput, RenderReport};

/// Bind group layouts shared by every geometry pass (groups 0 and 1).
#[derive(Clone)]
pub struct SharedLayouts {
    /// Group 0: view uniform, lights, draws.
    pub frame: wgpu::BindGroupLayout,
    /// Group 1: base-colour texture + sampler (textured permutations only).
    pub material_texture: wgpu::BindGroupLayout,
    /// Group 3: shadow sampling (`SHADOWS` permutations only; see `render::shadow`).
    pub shadow: wgpu::BindGroupLayout,
}

pub struct FrameCtx<'a> {
    pub device: &'a wgpu::Device,
    pub queue: &'a wgpu::Queue,
    pub input: &'a FrameInput<'a>,
    /// This frame's packed GPU data (`render::prepare`): what passes read instead of
    /// decoding `input`'s CPU types; positions are relative to `prepared.origin`, as is
    /// `input.view`.
    pub prepared: &'a crate::render::prepare::Prepared,
    pub targets: &'a Targets,
    /// Bind group 0 (see [`SharedLayouts::frame`]).
    pub frame_group: &'a wgpu::BindGroup,
    /// Bind groups 3 ([`SharedLayouts::shadow`]) and a placeholder for 1, when the frame has
    /// shadowed lights: build the `SHADOWS` permutation and bind them (see `render::shadow`
    /// for the three lines a mode adds).
    pub shadow: Option<ShadowBindings<'a>>,
    /// The frame's shadow features, set right after `ShadowStage::prepare` (before the shadow
    /// stage and the mode record): what the modes' `select` keys their pipelines by
    /// (`stages::shadow_features`). `None`: no shadows.
    pub shadow_defs: Option<crate::render::shadow::ShadowDefs>,
    pub layouts: &'a SharedLayouts,
    pub assets: &'a GpuAssets,
    /// The shaping resources bound at group 0, bindings 3–9 (for passes with their own
    /// group 0, see `ShapingGpu::light_entries`).
    pub shaping: &'a crate::render::shaping::ShapingGpu,
    pub timer: PassTimer<'a>,
    pub report: &'a mut RenderReport,
    /// Whether debug groups and labels reach the driver (`render::pass` decides with it).
    pub labels: crate::render::pass::Labels,
    /// MSAA samples of this frame's forward passes: the renderer's count in modes that
    /// support it (`RenderMode::supports_msaa`), else 1. Above 1, `stages::hdr_attachment` /
    /// `depth_attachment` return the multisampled targets (colour resolved into HDR).
    pub msaa_samples: u32,
    /// Build the culled modes' `COUNT_EVALS` permutations and count light evaluations
    /// (`Renderer::set_count_light_evaluations`, benchmarks only).
    pub count_evals: bool,
    /// The debug view to draw (only ones the mode shows; `None`: the lit image).
    pub debug_view: crate::render::mode::DebugView,
    /// The sky pipeline when the frame draws one (an environment and no debug view); modes
    /// call `sky::record_sky` between their opaque and transparent passes.
    pub sky: Option<wgpu::RenderPipeline>,
    /// The renderer's pipeline compiler (`render::pipeline_cache`): modes look their pipelines
    /// up in their `PipelineCache` with it.
    pub pipelines: &'a crate::render::pipeline_cache::PipelineCompiler,
    /// Whether this frame's `Volume` and planar `Correct` lights are shadowed natively
    /// (forward multi-pass at 1× or deferred, `Renderer::set_native_stencil`;
    /// `render::shadow::native`), set before `select` (deferred's `select` turns it off
    /// while its pipelines compile).
    pub native_stencil: bool,
    /// The natively shadowed lights of both stencil stages, after the shadow stage recorded.
    pub native: crate::render::shadow::native::NativeStencil<'a>,
}

impl FrameCtx<'_> {
    /// The multisampled targets when this frame uses MSAA.
    pub fn msaa(&self) -> Option<&crate::render::targets::MsaaTargets> {
        self.targets.msaa.as_ref().filter(|_| self.msaa_samples > 1)
    }

    pub fn size(&self) -> (u32, u32) {
        self.targets.size
    }

    /// Whether the frame has shadowed lights (known from `ShadowStage::prepare` on).
    pub fn shadowed(&self) -> bool {
        self.shadow_defs.is_some()
    }

    pub fn kinds(&self) -> LightKinds {
        self.input.lights.kinds
    }

    /// Whether the frame has alpha-blended draws (then modes record a `transparent` pass).
    pub fn any_transparent(&self) -> bool {
        self.input.draws.items.iter().any(|d| d.blend)
    }

    /// Whether any draw of the frame has a base-colour texture (its permutation is needed).
    pub fn any_textured(&self) -> bool {
        self.input
            .draws
            .items
            .iter()
            .any(|d| self.assets.uploaded_material(d.mesh, d.textures).is_some())
    }
}
