//! Stage functions shared by the render modes: pipeline builders, drawing every mesh, the depth
//! pre-pass and full-screen passes. Modes compose these; none of them knows about modes.

use crate::light::LightKinds;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::targets::DEPTH_FORMAT;
use crate::render::{shaders, shadow};

/// Shader defs of the light kinds present (for `#if` permutations).
pub fn light_features(kinds: LightKinds) -> ShaderDefs {
    let mut f = ShaderDefs::empty();
    for (on, def) in [
        (kinds.ambient, ShaderDefs::AMBIENT),
        (kinds.directional, ShaderDefs::LIGHT_DIRECTIONAL),
        (kinds.point, ShaderDefs::LIGHT_POINT),
        (kinds.spot, ShaderDefs::LIGHT_SPOT),
        (kinds.area, ShaderDefs::AREA_LIGHTS),
    ] {
        f.set(def, on);
    }
    f | crate::render::shaping::features(kinds)
}

/// `features` plus `SHADOWS` when the frame has shadowed lights (see `render::shadow`).
pub fn with_shadows(features: ShaderDefs, shadows: bool) -> ShaderDefs {
    features.with_if(shadow::FEATURE, shadows)
}

/// The frame's shadow features (`ShadowBindings::features`: `SHADOWS`, plus the lean build's
/// when every shadowed light allows it); empty without shadows. Key pipelines by this slice,
/// not by a bool, so a frame that needs the general build never gets a lean pipeline.
pub fn shadow_features(ctx: &FrameCtx) -> ShaderDefs {
    ctx.shadow_defs.map_or(ShaderDefs::empty(), |s| s.features)
}

/// `features` plus `shadow` (from [`shadow_features`]).
pub fn with_shadow_features(features: ShaderDefs, shadow: ShaderDefs) -> ShaderDefs {
    features | shadow
}

/// The bind group layouts of a permutation: `base` as it is, or with the shadow group at 3 and
/// the material layout at 1 when `shadows` (`shadow::pipeline_layouts`: group 1 must stay the
/// same layout for every pipeline of a pass, or wgpu 30 loses group 3 on a switch).
pub fn shadowed_layouts<'a>(
    base: &[Option<&'a wgpu::BindGroupLayout>],
    shadows: bool,
    shared: &'a SharedLayouts,
) -> Vec<Option<&'a wgpu::BindGroupLayout>> {
    if shadows {
        shadow::pipeline_layouts(base, shared)
    } else {
        base.to_vec()
    }
}

/// Binds the placeholder material group at 1 and the shadow group at 3 when the frame has
/// shadows (textured draws rebind 1 themselves in [`draw_meshes`]).
pub fn bind_shadows(pass: &mut wgpu::RenderPass<'_>, ctx: &FrameCtx) {
    if let Some(s) = ctx.shadow {
        s.bind(pass);
    }
}

/// Binds the frame group at 0 and, when the frame has shadows, the shadow groups
/// ([`bind_shadows`]): what every geometry pass binds first.
pub fn bind_frame(pass: &mut wgpu::RenderPass<'_>, ctx: &FrameCtx) {
    pass.set_bind_group(0, ctx.frame_group, &[]);
    bind_shadows(pass, ctx);
}

/// Every combination of light kinds, then each light-shaping feature with all kinds (for naga
/// validation of all permutations).
pub fn all_light_kinds() -> Vec<LightKinds> {
    let mut all: Vec<LightKinds> = (0..16u32)
        .map(|b| LightKinds {
            ambient: b & 1 != 0,
            directional: b & 2 != 0,
            point: b & 4 != 0,
            spot: b & 8 != 0,
            ..Default::default()
        })
        .collect();
    all.extend(crate::render::shaping::validation_kinds());
    all
}

/// The colour target of an opaque lighting pass: the HDR target, no blending.
pub const HDR_OPAQUE_TARGET: [Option<wgpu::ColorTargetState>; 1] = [Some(wgpu::ColorTargetState {
    format: crate::render::targets::HDR_FORMAT,
    blend: None,
    write_mask: wgpu::ColorWrites::ALL,
})];

/// Reverse-Z depth state: `Greater` passes (`GreaterEqual` for passes after a pre-pass).
pub fn depth_state(write: bool, compare: wgpu::CompareFunction) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: DEPTH_FORMAT,
        depth_write_enabled: Some(write),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

pub struct MeshPipelineDesc<'a> {
    pub label: &'a str,
    pub source: ShaderSpec,
    pub layouts: &'a [Option<&'a wgpu::BindGroupLayout>],
    /// `None`: depth only.
    pub fragment: Option<&'a str>,
    pub targets: &'a [Option<wgpu::ColorTargetState>],
    pub depth: Option<wgpu::DepthStencilState>,
    pub cull: Option<wgpu::Face>,
}

/// A pipeline drawing meshes with the standard vertex layout and `vs_main`.
pub fn mesh_pipeline(device: &wgpu::Device, desc: MeshPipelineDesc) -> wgpu::RenderPipeline {
    mesh_pipeline_samples(device, desc, 1)
}

/// [`mesh_pipeline`] for `samples`-sample targets (MSAA).
pub fn mesh_pipeline_samples(
    device: &wgpu::Device,
    desc: MeshPipelineDesc,
    samples: u32,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(desc.label),
        source: desc.source.wgpu_source(),
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(desc.label),
        bind_group_layouts: desc.layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(desc.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(crate::render::forward::vertex_layout())],
        },
        primitive: wgpu::PrimitiveState {
            cull_mode: desc.cull,
            ..Default::default()
        },
        depth_stencil: desc.depth,
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: desc.fragment.map(|entry| wgpu::FragmentState {
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            targets: desc.targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A full-screen triangle pipeline (`vs_fullscreen` must be in `source`).
pub fn fullscreen_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: ShaderSpec,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    targets: &[Option<wgpu::ColorTargetState>],
) -> wgpu::RenderPipeline {
    fullscreen_pipeline_samples(device, label, source, layouts, targets, 1)
}

/// [`fullscreen_pipeline`] for `samples`-sample targets (every sample gets the pixel's value).
pub fn fullscreen_pipeline_samples(
    device: &wgpu::Device,
    label: &str,
    source: ShaderSpec,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    targets: &[Option<wgpu::ColorTargetState>],
    samples: u32,
) -> wgpu::RenderPipeline {
    fullscreen_pipeline_from(
        device,
        label,
        source.wgpu_source(),
        layouts,
        targets,
        samples,
    )
}

/// [`fullscreen_pipeline_samples`] from a ready wgpu shader source (the adapter probe's
/// generated WGSL, `render::workarounds`).
pub fn fullscreen_pipeline_from(
    device: &wgpu::Device,
    label: &str,
    source: wgpu::ShaderSource<'static>,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    targets: &[Option<wgpu::ColorTargetState>],
    samples: u32,
) -> wgpu::RenderPipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source,
    });
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fullscreen"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: wgpu::MultisampleState {
            count: samples,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Additive blending (for accumulating one light at a time).
pub const ADDITIVE: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    },
};

/// Draws every opaque mesh of the frame (instance index = draw index), switching to `textured`
/// for draws with a base-colour texture; alpha-blended draws are left to
/// `render::transparent`. Group 0 must be set by the caller. Returns draw calls.
pub fn draw_meshes(
    pass: &mut wgpu::RenderPass<'_>,
    ctx: &FrameCtx,
    plain: &wgpu::RenderPipeline,
    textured: Option<&wgpu::RenderPipeline>,
) -> u32 {
    let order: Vec<usize> = (0..ctx.input.draws.items.len())
        .filter(|&i| !ctx.input.draws.items[i].blend)
        .collect();
    draw_in_order(pass, ctx, plain, textured, &order)
}

/// Draws `order`'s draws (indices into the frame's draws). Returns draw calls.
pub(crate) fn draw_in_order(
    pass: &mut wgpu::RenderPass<'_>,
    ctx: &FrameCtx,
    plain: &wgpu::RenderPipeline,
    textured: Option<&wgpu::RenderPipeline>,
    order: &[usize],
) -> u32 {
    let mut calls = 0;
    let mut current: Option<bool> = None;
    for &i in order {
        let item = &ctx.input.draws.items[i];
        let Some(mesh) = ctx.assets.uploaded_mesh(item.mesh) else {
            continue;
        };
        let texture = textured.and(ctx.assets.uploaded_material(item.mesh, item.textures));
        let is_textured = texture.is_some();
        if current != Some(is_textured) {
            pass.set_pipeline(if is_textured {
                textured.unwrap_or(plain)
            } else {
                plain
            });
            current = Some(is_textured);
        }
        if let Some(group) = texture {
            pass.set_bind_group(1, group, &[]);
        }
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.index_count, 0, i as u32..i as u32 + 1);
        calls += 1;
    }
    calls
}

/// Depth pre-pass pipeline (writes depth only; later passes test `Equal`/`GreaterEqual`).
pub fn depth_prepass_pipeline(
    device: &wgpu::Device,
    frame_layout: &wgpu::BindGroupLayout,
) -> wgpu::RenderPipeline {
    depth_prepass_pipeline_samples(device, frame_layout, 1)
}

/// [`depth_prepass_pipeline`] for a `samples`-sample depth buffer.
pub fn depth_prepass_pipeline_samples(
    device: &wgpu::Device,
    frame_layout: &wgpu::BindGroupLayout,
    samples: u32,
) -> wgpu::RenderPipeline {
    mesh_pipeline_samples(
        device,
        MeshPipelineDesc {
            label: "depth pre-pass",
            source: shaders::compose(shaders::DEPTH_PREPASS, ShaderDefs::empty()),
            layouts: &[Some(frame_layout)],
            fragment: None,
            targets: &[],
            depth: Some(depth_state(true, wgpu::CompareFunction::Greater)),
            cull: Some(wgpu::Face::Back),
        },
        samples,
    )
}

/// The depth texture this frame's geometry passes use: the multisampled one with MSAA.
pub fn depth_texture<'a>(ctx: &FrameCtx<'a>) -> &'a wgpu::Texture {
    let targets: &'a crate::render::targets::Targets = ctx.targets;
    match targets.msaa.as_ref().filter(|_| ctx.msaa_samples > 1) {
        Some(m) => &m.depth,
        None => &targets.depth,
    }
}

/// Records the depth pre-pass into the shared depth buffer (cleared to 0 = infinitely far;
/// the multisampled one with MSAA this frame).
pub fn record_depth_prepass(
    ctx: &mut FrameCtx,
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::RenderPipeline,
) {
    let spec = RenderPassSpec::new("depth pre-pass", &[], Some(depth_attachment(ctx, true)));
    pass::render(ctx, encoder, spec, |pass, ctx| {
        pass.set_bind_group(0, ctx.frame_group, &[]);
        draw_meshes(pass, ctx, pipeline, None)
    });
}

/// Records a full-screen triangle into the HDR target (cleared or loaded) with `group` at 0,
/// as the pass `name` (`render::pass`: debug group, timestamp, one pass and one draw call).
pub fn record_fullscreen_to_hdr(
    ctx: &mut FrameCtx,
    encoder: &mut wgpu::CommandEncoder,
    name: &'static str,
    pipeline: &wgpu::RenderPipeline,
    group: &wgpu::BindGroup,
    clear: bool,
) {
    let color = [Some(hdr_attachment(ctx, clear))];
    pass::render(
        ctx,
        encoder,
        RenderPassSpec::new(name, &color, None),
        |pass, _| {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
            1
        },
    );
}

/// A colour attachment on the HDR target, cleared to black or loaded. With MSAA this frame
/// (`FrameCtx::msaa`), the multisampled target, resolved into HDR at the end of the pass.
pub fn hdr_attachment<'a>(ctx: &FrameCtx<'a>, clear: bool) -> wgpu::RenderPassColorAttachment<'a> {
    let targets: &'a crate::render::targets::Targets = ctx.targets;
    let msaa = targets.msaa.as_ref().filter(|_| ctx.msaa_samples > 1);
    let (view, resolve_target) = match msaa {
        Some(m) => (&m.hdr_view, Some(&targets.hdr_view)),
        None => (&targets.hdr_view, None),
    };
    wgpu::RenderPassColorAttachment {
        resolve_target,
        ..pass::color(view, clear.then_some(wgpu::Color::BLACK))
    }
}

/// The shared depth buffer as attachment, cleared (to 0 = infinitely far) or loaded (the
/// multisampled one with MSAA this frame).
pub fn depth_attachment<'a>(
    ctx: &FrameCtx<'a>,
    clear: bool,
) -> wgpu::RenderPassDepthStencilAttachment<'a> {
    let targets: &'a crate::render::targets::Targets = ctx.targets;
    let msaa = targets.msaa.as_ref().filter(|_| ctx.msaa_samples > 1);
    wgpu::RenderPassDepthStencilAttachment {
        view: msaa.map_or(&targets.depth_view, |m| &m.depth_view),
        depth_ops: Some(wgpu::Operations {
            load: if clear {
                wgpu::LoadOp::Clear(0.0)
            } else {
                wgpu::LoadOp::Load
            },
            store: wgpu::StoreOp::Store,
        }),
        stencil_ops: None,
    }
}

/// The shared depth buffer, read-only (tested, not written: sky, transparent; the
/// multisampled one with MSAA this frame).
pub fn depth_read_only<'a>(ctx: &FrameCtx<'a>) -> wgpu::RenderPassDepthStencilAttachment<'a> {
    let targets: &'a crate::render::targets::Targets = ctx.targets;
    let msaa = targets.msaa.as_ref().filter(|_| ctx.msaa_samples > 1);
    wgpu::RenderPassDepthStencilAttachment {
        view: msaa.map_or(&targets.depth_view, |m| &m.depth_view),
        depth_ops: None,
        stencil_ops: None,
    }
}

/// The GPU counter of (fragment, punctual light) evaluations of the culled modes' counting
/// permutations (`COUNT_EVALS`, benchmarks only: `Renderer::set_count_light_evaluations`).
/// A 4-byte storage buffer, bound in the mode's group 2 (unused by the normal permutations),
/// cleared at the start of each counted frame; each shaded fragment adds the length of the
/// light list it loops over (one atomic per fragment, not per light).
pub struct EvalCounter {
    pub buffer: wgpu::Buffer,
}

impl EvalCounter {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("antumbra light evaluation counter"),
                size: 4,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Zeroes the counter when this frame counts.
    pub fn begin(&self, ctx: &FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        if ctx.count_evals {
            encoder.clear_buffer(&self.buffer, 0, None);
        }
    }

    /// Blocks until the GPU is done and returns the last counted frame's evaluations.
    pub fn read(&self, device: &wgpu::Device, queue: &wgpu::Queue) -> Result<u64, String> {
        let staging = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("antumbra light evaluation readback"),
            size: 4,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.copy_buffer_to_buffer(&self.buffer, 0, &staging, 0, 4);
        queue.submit([encoder.finish()]);
        let bytes = crate::render::readback::read_buffer(device, &staging)?;
        Ok(u32::from_le_bytes(bytes[..4].try_into().map_err(|_| "short read")?) as u64)
    }
}

/// `features` plus `COUNT_EVALS` when the frame counts light evaluations.
pub fn with_counting(features: ShaderDefs, count: bool) -> ShaderDefs {
    features.with_if(ShaderDefs::COUNT_EVALS, count)
}

/// Whether `device` has `SHADER_EARLY_DEPTH_TEST` (see [`early_depth_for`]).
pub fn has_early_depth(device: &wgpu::Device) -> bool {
    device
        .features()
        .contains(wgpu::Features::SHADER_EARLY_DEPTH_TEST)
}

/// `features` plus `FORCE_EARLY_DEPTH` for a fragment-stage counting permutation on a device
/// with `SHADER_EARLY_DEPTH_TEST` (`early_depth_test`): a fragment shader with atomics otherwise runs its depth
/// test late (measured on lavapipe: tiled-forward counted 17 % more evaluations than the
/// early-tested shader makes), so the count would include occluded fragments.
pub fn early_depth_for(features: ShaderDefs, early_depth_test: bool) -> ShaderDefs {
    features.with_if(
        ShaderDefs::FORCE_EARLY_DEPTH,
        features.contains(ShaderDefs::COUNT_EVALS) && early_depth_test,
    )
}

/// The culled modes' instrumented permutations: `COUNT_EVALS` (benchmark counter) and
/// `DEBUG_HEATMAP` (the light-count debug views: the list length instead of shading).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Instrument {
    pub count: bool,
    pub heat: bool,
}

impl Instrument {
    pub fn of(ctx: &FrameCtx) -> Self {
        use crate::render::mode::DebugView;
        Self {
            count: ctx.count_evals,
            heat: matches!(
                ctx.debug_view,
                DebugView::TileLightCount | DebugView::ClusterLightCount
            ),
        }
    }

    /// `features` with this permutation's flags.
    pub fn apply(self, features: ShaderDefs) -> ShaderDefs {
        with_counting(features, self.count).with_if(ShaderDefs::DEBUG_HEATMAP, self.heat)
    }

    /// Every permutation (for the reachable set).
    pub const ALL: [Instrument; 4] = [
        Instrument {
            count: false,
            heat: false,
        },
        Instrument {
            count: true,
            heat: false,
        },
        Instrument {
            count: false,
            heat: true,
        },
        Instrument {
            count: true,
            heat: true,
        },
    ];
}

/// A read-only storage buffer binding (light lists, pairs, tangents, IES rows…).
pub fn storage_entry(binding: u32, visibility: wgpu::ShaderStages) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only: true },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}
