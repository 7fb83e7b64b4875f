//! Tiled deferred's pipelines: the G-buffer pass's by permutation (its unlit kinds) and
//! shadows, the cull + shade compute pass's by shading kinds, shadow features and
//! instrumentation, both compiled by the renderer's compiler through `pipeline_variants` (a
//! ready superset stands in while a new key compiles; warmed after the mode's first frame).
//!
//! Consumes the frame's context (device, shared layouts, compiler) and the mode's own layouts;
//! produces pipelines. Invariant: a shade pipeline comes with whether it was built for the
//! shaped frame layout, and the pass binds that layout's group; a shaped stand-in only stands
//! in for a shaped key (the shaped group exists only on a shaped frame), an unshaped one for
//! either (the frame without its IES and cookies while the shaped build compiles).

use super::*;

/// A cull + shade pipeline's key: shading kinds, shadow features, instrumentation.
pub(super) type ShadeKey = (LightKinds, ShaderDefs, stages::Instrument);

/// The build of one G-buffer pipeline (`key`: its unlit kinds), on the compiling thread.
pub(super) fn gbuffer_build(
    ctx: &FrameCtx,
    key: ForwardKey,
    shadows: bool,
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts) = (ctx.device.clone(), ctx.layouts.clone());
    move || {
        let label = key
            .label_shadowed(shadows)
            .replacen("forward", "tiled g-buffer", 1);
        let material = key.base_color_texture.then_some(&layouts.material_texture);
        let target = |format: wgpu::TextureFormat| Some(format.into());
        let groups = stages::shadowed_layouts(&[Some(&layouts.frame), material], shadows, &layouts);
        stages::mesh_pipeline(
            &device,
            stages::MeshPipelineDesc {
                label: &label,
                source: gbuffer_source(key, shadows),
                layouts: &groups,
                fragment: Some("fs_main"),
                targets: &[
                    target(HDR_FORMAT),
                    target(BASE_FORMAT),
                    target(NORMAL_FORMAT),
                ],
                depth: Some(stages::depth_state(true, wgpu::CompareFunction::Greater)),
                cull: Some(wgpu::Face::Back),
            },
        )
    }
}

impl TiledDeferredMode {
    /// The G-buffer pipeline of `key` (only its unlit kinds matter) and `shadows`.
    pub(super) fn gbuffer_pipeline(
        &self,
        ctx: &FrameCtx,
        key: ForwardKey,
        shadows: bool,
    ) -> Option<(wgpu::RenderPipeline, bool)> {
        let key = ForwardKey {
            kinds: key.kinds.unlit_only(),
            ..key
        };
        self.gbuffer_pipelines
            .get(ctx, (key, shadows), gbuffer_build(ctx, key, shadows))
    }

    /// The build of one cull + shade pipeline, to run on the compiling thread.
    fn shade_build(
        &self,
        ctx: &FrameCtx,
        (kinds, shadow, count): ShadeKey,
    ) -> impl FnOnce() -> (wgpu::ComputePipeline, bool) + Send + 'static {
        let shadows = !shadow.is_empty();
        let shaped = kinds.light_bindings();
        // Group 1 is the culling inputs in both permutations (never empty), the shadow group
        // (compute-visible) follows the mode's group 2.
        let frame_layout = if shaped {
            &self.shaped_frame_layout
        } else {
            &self.frame_layout
        };
        let mut groups = vec![
            frame_layout.clone(),
            self.culler.layout.clone(),
            self.shade_layout.clone(),
        ];
        if shadows {
            groups.push(ctx.layouts.shadow.clone());
        }
        let device = ctx.device.clone();
        move || {
            let label = if shadows {
                "tile cull + shade+shadows"
            } else {
                "tile cull + shade"
            };
            let source = shade_pipeline_source(kinds, shadow, count);
            let groups: Vec<_> = groups.iter().map(Some).collect();
            let pipeline = cull::compute_pipeline(&device, label, source, "cs_shade", &groups);
            (pipeline, shaped)
        }
    }

    /// The cull + shade pipeline of `kinds` (their `shade_kinds`) with whether it binds the
    /// shaped frame layout, or a ready stand-in (`.1`).
    pub(super) fn shade_pipeline(
        &self,
        ctx: &FrameCtx,
        kinds: LightKinds,
        shadow: ShaderDefs,
        count: stages::Instrument,
    ) -> Option<((wgpu::ComputePipeline, bool), bool)> {
        let key = (shade_kinds(kinds), shadow, count);
        self.shade_pipelines
            .get(ctx, key, self.shade_build(ctx, key))
    }

    /// Background compilation of [`pipeline_fallback::warm_keys`] for both passes (as
    /// `ForwardMode`), and the frame's own shading kinds with the lean shadow build.
    pub(super) fn warm(&self, ctx: &FrameCtx) {
        let keys = pipeline_fallback::warm_keys(ctx, ctx.any_textured());
        let gbuffer = keys.map(|(k, f)| {
            let kinds = k.kinds.unlit_only();
            (ForwardKey { kinds, ..k }, !f.is_empty())
        });
        self.gbuffer_pipelines
            .warm_once(ctx, gbuffer, |(k, s)| gbuffer_build(ctx, k, s));
        let lean = keys[1].1;
        let none = stages::Instrument::default();
        let shade = keys.map(|(k, f)| (shade_kinds(k.kinds), f, none));
        let own = (shade_kinds(ctx.kinds()), lean, none);
        self.shade_pipelines
            .warm_once(ctx, shade.into_iter().chain([own]), |key| {
                self.shade_build(ctx, key)
            });
    }
}
