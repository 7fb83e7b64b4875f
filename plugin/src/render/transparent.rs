//! The transparent pass of every mode: alpha-blended draws after the opaque frame, sorted back
//! to front per draw, depth tested `GreaterEqual` on the opaque depth, not written, blended
//! "over" into HDR (the multisampled target with MSAA).
//!
//! Consumes the frame's draws, HDR target and depth; produces the blended HDR. The modes differ
//! only in the shader (forward's loop over every light, or their own light lists) and the
//! bind group 2 it reads: [`TransparentPipelines`] is the one keyed pipeline cache they share,
//! given a [`TransparentShader`] (group-2 layout, label and source of a permutation).

use crate::render::forward::ForwardKey;
use crate::render::frame::FrameCtx;
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Chosen, Variants};
use crate::render::stages;

/// "Over" blending of a premultiplied-by-nothing colour with its alpha: rgb = α·src +
/// (1 − α)·dst (the transparent pass), alpha = α + (1 − α)·dst.
pub const ALPHA_BLEND: wgpu::BlendState = wgpu::BlendState {
    color: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::SrcAlpha,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
    alpha: wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
        operation: wgpu::BlendOperation::Add,
    },
};

/// The alpha-blended draws, farthest first (by the view distance of each draw's origin,
/// `world_from_local`'s translation; ties keep entity order).
pub fn transparent_order(ctx: &FrameCtx) -> Vec<usize> {
    let eye = ctx.input.view.position_f32();
    let distance = |i: usize| {
        let m = &ctx.prepared.draws[i].world_from_local;
        glam::Vec3::new(m[3][0], m[3][1], m[3][2]).distance_squared(eye)
    };
    let mut order: Vec<usize> = (0..ctx.input.draws.items.len())
        .filter(|&i| ctx.input.draws.items[i].blend)
        .collect();
    order.sort_by(|&a, &b| distance(b).total_cmp(&distance(a)));
    order
}

/// Draws the alpha-blended meshes back to front ([`transparent_order`]). Returns draw calls.
pub fn draw_transparent(
    pass: &mut wgpu::RenderPass<'_>,
    ctx: &FrameCtx,
    plain: &wgpu::RenderPipeline,
    textured: Option<&wgpu::RenderPipeline>,
) -> u32 {
    stages::draw_in_order(pass, ctx, plain, textured, &transparent_order(ctx))
}

/// A pipeline for the transparent pass: depth test `GreaterEqual` on the opaque depth, no
/// depth write, [`ALPHA_BLEND`] into HDR, back faces culled.
pub fn transparent_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: crate::render::shaders::ShaderSpec,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    samples: u32,
) -> wgpu::RenderPipeline {
    stages::mesh_pipeline_samples(
        device,
        stages::MeshPipelineDesc {
            label,
            source,
            layouts,
            fragment: Some("fs_main"),
            targets: &[Some(wgpu::ColorTargetState {
                format: crate::render::targets::HDR_FORMAT,
                blend: Some(ALPHA_BLEND),
                write_mask: wgpu::ColorWrites::ALL,
            })],
            depth: Some(stages::depth_state(
                false,
                wgpu::CompareFunction::GreaterEqual,
            )),
            cull: Some(wgpu::Face::Back),
        },
        samples,
    )
}

/// Records the `transparent` pass (HDR and depth loaded): `bind` sets the mode's groups, then
/// the alpha-blended draws back to front. Skipped when the frame has none.
pub fn record_transparent(
    ctx: &mut FrameCtx,
    encoder: &mut wgpu::CommandEncoder,
    plain: &wgpu::RenderPipeline,
    textured: Option<&wgpu::RenderPipeline>,
    bind: &dyn Fn(&mut wgpu::RenderPass<'_>),
) {
    if !ctx.any_transparent() {
        return;
    }
    let color = [Some(stages::hdr_attachment(ctx, false))];
    let spec = RenderPassSpec::new("transparent", &color, Some(stages::depth_read_only(ctx)));
    pass::render(ctx, encoder, spec, |pass, ctx| {
        stages::bind_frame(pass, ctx);
        bind(pass);
        draw_transparent(pass, ctx, plain, textured)
    });
}

/// What distinguishes a mode's transparent pass: its bind group 2 layout (`None`: none) and the
/// label and WGSL of a permutation (key, shadows).
pub struct TransparentShader<'a> {
    pub group2: Option<&'a wgpu::BindGroupLayout>,
    pub label: fn(ForwardKey, bool) -> String,
    pub source: fn(ForwardKey, bool) -> crate::render::shaders::ShaderSpec,
}

/// A transparent pipeline's key: permutation, shadows on/off, MSAA samples.
type Key = (ForwardKey, bool, u32);

/// Transparent-pass pipelines by (permutation, shadows on/off, MSAA samples), compiled by the
/// renderer's compiler (`pipeline_variants`): the first frame with blended draws waits for its
/// exact pipelines and warms the forward warm set's transparent variants, which stand in for a
/// new light kind, IES profile or cookie where supersets pay.
pub struct TransparentPipelines {
    pipelines: Variants<Key, wgpu::RenderPipeline>,
    /// The frame's pipelines, from `select` to `record`.
    chosen: Chosen,
}

impl Default for TransparentPipelines {
    fn default() -> Self {
        Self {
            pipelines: Variants::new(
                "transparent",
                |k| stages::with_shadows(k.0.features(), k.1),
                |c, k| (c.0.base_color_texture, c.2) == (k.0.base_color_texture, k.2),
            ),
            chosen: Chosen::default(),
        }
    }
}

/// The build of one transparent pipeline, to run on the compiling thread.
fn build(
    ctx: &FrameCtx,
    shader: &TransparentShader,
    (key, shadows, samples): Key,
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts) = (ctx.device.clone(), ctx.layouts.clone());
    let (own, label, source) = (shader.group2.cloned(), shader.label, shader.source);
    move || {
        let material = key.base_color_texture.then_some(&layouts.material_texture);
        let mut base = vec![Some(&layouts.frame), material];
        if let Some(own) = &own {
            base.push(Some(own));
        }
        let groups = stages::shadowed_layouts(&base, shadows, &layouts);
        let label = format!("{}+transparent", label(key, shadows));
        transparent_pipeline(&device, &label, source(key, shadows), &groups, samples)
    }
}

impl TransparentPipelines {
    fn pipeline(
        &self,
        ctx: &FrameCtx,
        shader: &TransparentShader,
        key: ForwardKey,
    ) -> Option<(wgpu::RenderPipeline, bool)> {
        let key = (key, ctx.shadowed(), ctx.msaa_samples);
        self.pipelines.get(ctx, key, build(ctx, shader, key))
    }

    /// Chooses the `transparent` pass's pipelines with `shader`'s permutations (plain, and
    /// textured when the frame has textured draws), before any pass is recorded (the mode's
    /// `select`); requests the warm set and counts stand-ins. Nothing without blended draws.
    pub fn select(&mut self, ctx: &mut FrameCtx, shader: &TransparentShader) {
        self.chosen = Chosen::default();
        if !ctx.any_transparent() {
            return;
        }
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        let plain = self.pipeline(ctx, shader, key);
        let any_textured = ctx.any_textured();
        let textured = any_textured
            .then(|| {
                let key = ForwardKey {
                    base_color_texture: true,
                    ..key
                };
                self.pipeline(ctx, shader, key)
            })
            .flatten();
        let keys =
            pipeline_fallback::warm_keys(ctx, any_textured).map(|(k, f)| (k, !f.is_empty(), 1));
        self.pipelines
            .warm_once(ctx, keys, |key| build(ctx, shader, key));
        pipeline_variants::count(ctx, [&plain, &textured]);
        self.chosen = Chosen { plain, textured };
    }

    /// Records the `transparent` pass with what [`TransparentPipelines::select`] chose; `bind`
    /// sets the mode's group 2. Nothing without blended draws, or when the pipeline failed to
    /// compile (reported).
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        bind: &dyn Fn(&mut wgpu::RenderPass<'_>),
    ) {
        let Chosen { plain, textured } = std::mem::take(&mut self.chosen);
        let Some((plain, _)) = plain else {
            return;
        };
        let textured = textured.map(|(t, _)| t);
        record_transparent(ctx, encoder, &plain, textured.as_ref(), bind);
    }
}
