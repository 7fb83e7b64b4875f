//! Single-pass forward shading: one render pass draws every opaque mesh, and each fragment
//! loops over the frame's visible lights (cost O(pixels × lights) for shading, O(meshes) draws).
//!
//! Consumes the frame bind group (view, lights, draws), GPU meshes and textures; produces
//! exposed HDR radiance in the HDR target and depth in the reverse-Z depth buffer.
//! Pipelines are compiled per [`ForwardKey`] (the light kinds present, whether the
//! material is textured, whether the frame has shadows) off the frame by the renderer's
//! pipeline compiler (`render::pipeline_cache`; a superset variant stands in meanwhile). With shadows, the
//! `SHADOWS` permutation binds `FrameCtx::shadow_group` at group 3 and multiplies each light by
//! its shadow-map visibility on draws that receive shadows (see `render::shadow`).

pub mod transparent;

use crate::light::LightKinds;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::gpu_types::GpuVertex;
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::ShaderDefs;
use crate::render::shaders::{self, ShaderSpec, compose};
use crate::render::shadow;
use crate::render::stages;

/// Which permutation of `forward.wgsl` to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct ForwardKey {
    pub kinds: LightKinds,
    pub base_color_texture: bool,
}

impl ForwardKey {
    pub fn features(&self) -> ShaderDefs {
        let mut f = stages::light_features(self.kinds);
        if self.base_color_texture {
            f.insert(ShaderDefs::BASE_COLOR_TEXTURE);
        }
        f
    }

    /// Every permutation (for validation tests).
    pub fn all() -> Vec<ForwardKey> {
        let kinds = stages::all_light_kinds();
        [false, true]
            .into_iter()
            .flat_map(|t| kinds.iter().map(move |&k| (k, t)))
            .map(|(kinds, base_color_texture)| ForwardKey {
                kinds,
                base_color_texture,
            })
            .collect()
    }

    pub fn label(&self) -> String {
        format!("forward[{}]", self.features().label())
    }

    pub fn source(&self) -> ShaderSpec {
        compose(shaders::FORWARD, self.features())
    }

    /// The `SHADOWS` permutation of [`ForwardKey::source`] when `shadows` (bind group 3).
    pub fn source_shadowed(&self, shadows: bool) -> ShaderSpec {
        self.source_with(ShaderDefs::empty().with_if(shadow::FEATURE, shadows))
    }

    /// [`ForwardKey::source`] with extra features (`shadow::features`).
    pub fn source_with(&self, extra: ShaderDefs) -> ShaderSpec {
        compose(shaders::FORWARD, self.features() | extra)
    }

    pub fn label_shadowed(&self, shadows: bool) -> String {
        if shadows {
            format!("{}+shadows", self.label())
        } else {
            self.label()
        }
    }
}

pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];

pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<GpuVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// Layout of bind group 0 shared by the geometry passes: view uniform, lights, draws.
pub fn frame_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    frame_layout_with(device, true)
}

/// [`frame_layout`], optionally without the shaping bindings 3–9 (the layout before light
/// shaping existed: `Renderer::headless_without_shaping_bindings`, for `bench lights`).
pub fn frame_layout_with(device: &wgpu::Device, shaping: bool) -> wgpu::BindGroupLayout {
    let storage = |binding| stages::storage_entry(binding, wgpu::ShaderStages::VERTEX_FRAGMENT);
    let mut entries = vec![
        wgpu::BindGroupLayoutEntry {
            binding: 0,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Uniform,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        },
        storage(1),
        storage(2),
    ];
    // Bindings 3–9: light shaping and the environment (placeholders when unused).
    if shaping {
        entries.extend(crate::render::shaping::layout_entries(
            wgpu::ShaderStages::VERTEX_FRAGMENT,
        ));
    }
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("antumbra frame layout"),
        entries: &entries,
    })
}

/// Layout of bind group 1, the material (see `render::material`).
pub fn material_texture_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    crate::render::material::layout(device)
}

/// A forward pipeline's key: permutation, shadow features (`ShadowBindings::light_loop_features`)
/// and MSAA samples.
pub type PipelineKey = (ForwardKey, ShaderDefs, u32);

/// The build of one forward pipeline, to run on the compiling thread.
pub fn pipeline_build(
    device: &wgpu::Device,
    layouts: &SharedLayouts,
    (key, shadow_features, samples): PipelineKey,
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts) = (device.clone(), layouts.clone());
    move || {
        let shadows = !shadow_features.is_empty();
        let label = key.label_shadowed(shadows);
        let with_texture = [Some(&layouts.frame), Some(&layouts.material_texture)];
        let base = if key.base_color_texture {
            &with_texture[..]
        } else {
            &with_texture[..1]
        };
        let groups = if shadows {
            shadow::pipeline_layouts(base, &layouts)
        } else {
            base.to_vec()
        };
        stages::mesh_pipeline_samples(
            &device,
            stages::MeshPipelineDesc {
                label: &label,
                source: key.source_with(shadow_features),
                layouts: &groups,
                fragment: Some("fs_main"),
                targets: &stages::HDR_OPAQUE_TARGET,
                depth: Some(stages::depth_state(true, wgpu::CompareFunction::Greater)),
                cull: Some(wgpu::Face::Back),
            },
            samples,
        )
    }
}

/// The single-pass forward mode: pipelines compiled by the renderer's pipeline compiler per
/// [`PipelineKey`]. While a new key compiles, a ready superset variant draws
/// (`pipeline_variants`): the per-light superset is warmed on the mode's first frame.
pub struct ForwardMode {
    pipelines: Variants<PipelineKey, wgpu::RenderPipeline>,
    transparent: transparent::ForwardTransparent,
    /// This frame's pipelines ([`ForwardMode::select`]).
    chosen: pipeline_variants::Chosen,
}

impl Default for ForwardMode {
    fn default() -> Self {
        Self {
            pipelines: variants(),
            transparent: Default::default(),
            chosen: Default::default(),
        }
    }
}

/// Forward's variants: a stand-in must match the material and the samples.
fn variants() -> Variants<PipelineKey, wgpu::RenderPipeline> {
    Variants::<PipelineKey, _>::new(
        "forward",
        |k| k.0.features() | k.1,
        |c, k| (c.0.base_color_texture, c.2) == (k.0.base_color_texture, k.2),
    )
    .warm_on_cpu()
}

impl ForwardMode {
    /// The pipeline of `key`, or a ready superset while it compiles (`.1`: a fallback).
    pub fn pipeline(
        &self,
        ctx: &FrameCtx,
        key: PipelineKey,
    ) -> Option<(wgpu::RenderPipeline, bool)> {
        let build = pipeline_build(ctx.device, ctx.layouts, key);
        self.pipelines.get(ctx, key, build)
    }

    /// Background compilation of [`pipeline_fallback::warm_keys`] (1×), so a new light kind,
    /// IES profile, cookie or shadowed light finds a ready pipeline.
    fn warm(&self, ctx: &FrameCtx, textured: bool) {
        let keys = pipeline_fallback::warm_keys(ctx, textured).map(|(k, f)| (k, f, 1));
        self.pipelines.warm_once(ctx, keys, |key| {
            pipeline_build(ctx.device, ctx.layouts, key)
        });
    }

    /// Whether the exact `samples`× pipelines of this frame are ready (requests them if not).
    fn msaa_ready(&self, ctx: &FrameCtx, features: ShaderDefs, textured: bool) -> bool {
        let mut ready = true;
        for t in [false, textured] {
            let key = (
                pipeline_variants::forward_key(ctx, t),
                features,
                ctx.msaa_samples,
            );
            let build = pipeline_build(ctx.device, ctx.layouts, key);
            ready &= self.pipelines.ready(ctx, key, build);
        }
        ready
    }

    /// The frame's variant choice, before any pass is recorded: the MSAA switch-over (when
    /// the frame switches MSAA on and its multisampled pipelines are still compiling, it
    /// draws 1×: no fallback draws into 4× targets; the sky, chosen before, must then be
    /// absent, else it waits), the plain and textured pipelines for the frame's light kinds and
    /// shadow features, the warm set, and the report's `pipeline_key` and stand-in count.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        let shadows = ctx.shadowed();
        let features = ctx
            .shadow_defs
            .map_or(ShaderDefs::empty(), |s| s.light_loop);
        let any_textured = ctx.any_textured();
        pipeline_variants::msaa_until_ready(ctx, |ctx| {
            self.msaa_ready(ctx, features, any_textured)
        });
        let samples = ctx.msaa_samples;
        let plain = self.pipeline(ctx, (key, features, samples));
        let textured = if any_textured {
            let t = ForwardKey {
                base_color_texture: true,
                ..key
            };
            self.pipeline(ctx, (t, features, samples))
        } else {
            None
        };
        self.warm(ctx, any_textured);
        pipeline_variants::count(ctx, [&plain, &textured]);
        ctx.report.pipeline_key = key.label_shadowed(shadows);
        if features.contains(shadow::DEFER_FEATURE) {
            ctx.report.pipeline_key.push_str("+defer");
        }
        self.chosen = pipeline_variants::Chosen { plain, textured };
        self.transparent.select(ctx);
    }

    /// The frame, with the pipelines [`ForwardMode::select`] chose:
    /// 1. `forward`: opaque meshes, each fragment shaded by every visible light (times its
    ///    shadow visibility when the frame has shadows), into HDR;
    /// 2. `transparent`: alpha-blended meshes, back to front ([`transparent`]).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let pipeline_variants::Chosen { plain, textured } = std::mem::take(&mut self.chosen);
        let color = [Some(stages::hdr_attachment(ctx, true))];
        let depth = Some(stages::depth_attachment(ctx, true));
        let spec = RenderPassSpec::new("forward", &color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            match &plain {
                Some((plain, _)) => {
                    stages::draw_meshes(pass, ctx, plain, textured.as_ref().map(|t| &t.0))
                }
                None => 0,
            }
        });
        crate::render::sky::record_sky(ctx, encoder);
        self.transparent.record(ctx, encoder);
    }
}
