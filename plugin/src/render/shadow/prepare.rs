//! The shadow stage's prepare step: what the frame's shadow passes need, decided and uploaded
//! before any pass is recorded.
//!
//! Consumes `FrameShadows` (world space), the prepared lights and render origin
//! (`render::prepare`) and what the atlas holds; produces the atlas (re)allocation, the shader
//! variant flags (`pcf_only`, `pcf3`, `defer`), the uploaded sampling data (`data::pack`, view
//! matrices rebased while packing, deferred views on the matrices their tile holds) and a
//! [`ShadowPlan`]: which views to render — decided here, once, by the atlas cache
//! ([`super::schedule`]: static caching, the update budget and what the atlas holds) — and
//! whether to clear the whole atlas. Invariant: a tile's recorded content is its rect and the
//! rebased matrix it is rendered with, so a moved origin re-renders.

use super::*;
use crate::render::pipeline_cache::Compilation;

/// Never-rendered shadow views a frame of a game's renderer renders (the rest wait for the
/// next frames, their light unshadowed meanwhile; `schedule::Schedule::set_new_view_limit`):
/// a new point light's six faces over three frames.
pub const NEW_VIEWS_PER_FRAME: u32 = 2;

/// What [`ShadowStage::prepare`] decided: the moment format and the views to render.
pub struct ShadowPlan {
    pub(super) format: Option<wgpu::TextureFormat>,
    /// (flat view index, light index in `FrameShadows::lights`, view index, content) of each
    /// view to render.
    pub(super) todo: Vec<(u32, usize, usize, Content)>,
    /// One clear of the whole atlas instead of per-tile clears.
    pub(super) clear_all: bool,
    /// Stale views the update budget left for a later frame.
    pub(super) deferred: u32,
}

/// What a tile holds once `v` is rendered: its rect and its matrix as sampled, relative to
/// the render origin (the depth pass draws with exactly this matrix).
pub(super) fn content_of(v: &crate::shadow::ShadowView, origin: glam::DVec3) -> Content {
    let clip = crate::render::prepare::rebase_matrix(&v.clip_from_world, origin);
    (v.rect, clip.to_cols_array().map(f32::to_bits))
}

/// The clip matrix a tile's content was rendered with.
pub(super) fn content_clip(content: &Content) -> glam::Mat4 {
    glam::Mat4::from_cols_array(&content.1.map(f32::from_bits))
}

/// Scissored tile clears are used only while they cover less than 1/this of the atlas, else
/// one `LoadOp::Clear` of it: on the shadowed bench scene the clears were not faster at 35 %
/// coverage and took half the whole clear's time at 18 % (the measurements are in
/// docs/performance.md, "The shadowed scene in `auto`").
const CLEAR_ALL_RATIO: u64 = 3;

impl ShadowStage {
    /// The prepare step (before any pass is recorded): the atlas, the shader variant, the
    /// sampling data (packed relative to the render origin) uploaded, and which views to
    /// render. `None`: the frame has no shadows. Then [`ShadowStage::record`] the plan.
    pub fn prepare(&mut self, ctx: &FrameCtx) -> Option<ShadowPlan> {
        self.active = false;
        let shadows = ctx.input.shadows.filter(|s| s.any_shadowed())?;
        let (device, queue) = (ctx.device, ctx.queue);
        let size = shadows.atlas_extent.map(|e| e.max(1));
        let fresh = self.atlas.as_ref().map(|a| a.size) != Some(size);
        if fresh {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("antumbra shadow atlas"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: ATLAS_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&Default::default());
            self.atlas = Some(Atlas {
                size,
                texture,
                view,
            });
            self.content.clear();
            self.sample_group = None;
        }
        // Which views to render (the one decision about the atlas cache, `schedule`). A
        // game's renderer (`Compilation::Background`) spreads a new light's first views over
        // frames; headless renderers draw every frame complete.
        // The frame that creates the atlas only clears it (a full-texture clear costs about
        // as much as the views on a software rasterizer, docs/pipeline-compilation.md), and
        // the new views start on the next frame.
        let spread = ctx.pipelines.compilation() == Compilation::Background;
        let new_views = if fresh { 0 } else { NEW_VIEWS_PER_FRAME };
        self.schedule
            .set_new_view_limit(spread.then_some(new_views));
        let origin = ctx.prepared.origin;
        let scheduled = self.schedule.plan(shadows, &self.content, origin);

        // The lean shader also leaves the cascade debug view out (see `shadow_factor`).
        self.pcf_only = self.lean
            && self.debug == ShadowDebug::Off
            && shadows.lights.iter().all(|l| {
                matches!(
                    l.technique,
                    crate::shadow::ShadowTechnique::Hard
                        | crate::shadow::ShadowTechnique::Pcf { .. }
                        | crate::shadow::ShadowTechnique::ScreenMask
                        | crate::shadow::ShadowTechnique::Planar { .. }
                        | crate::shadow::ShadowTechnique::Volume
                        | crate::shadow::ShadowTechnique::Raytraced { .. }
                )
            });
        self.pcf3 = shadows.lights.iter().all(|l| match l.technique {
            crate::shadow::ShadowTechnique::Pcf { kernel } => kernel <= 3,
            _ => true,
        });
        // Deferring pays for itself from two shadowed lights on (one: the second loop's
        // bookkeeping and second BRDF evaluation cost more than nothing skipped; measured in
        // "Cost" above).
        let shadowed: Vec<u32> = shadows
            .lights
            .iter()
            .filter(|l| !l.views.is_empty() || l.mask_layer.is_some())
            .map(|l| l.frame_light)
            .collect();
        self.defer = self.defer_allowed
            && shadowed.len() >= 2
            && shadowed.iter().all(|&i| i < DEFER_MAX_LIGHTS);
        // The moment atlas, only while a light uses moments.
        let techniques = || shadows.lights.iter().map(|l| &l.technique);
        let format = moments::moment_format(techniques(), self.moments.f32_filterable);
        let wants_f32 =
            moments::moment_format(techniques(), true) == Some(wgpu::TextureFormat::Rgba32Float);
        let mut regroup = self.sample_group.is_none();
        regroup |= self.moments.ensure(device, format, size, wants_f32);
        self.moments.select(ctx);
        regroup |= self
            .masks
            .ensure(device, ctx.size(), shadows.mask_layer_count());

        // 1. Sampling data, every frame (a few hundred bytes).
        let schedule = &self.schedule;
        let mut data = pack(
            shadows,
            |v| schedule.sampled(v),
            &ctx.prepared.lights,
            ctx.input.draws.items.len(),
            ctx.input.view,
            PackOptions {
                origin: ctx.prepared.origin,
                f16_moments: data_f16(format),
                debug: match self.debug {
                    ShadowDebug::Off => SHADOW_DEBUG_NONE,
                    ShadowDebug::Cascades => SHADOW_DEBUG_CASCADES,
                },
            },
        );
        // A light whose first views are still to come is drawn unshadowed (an empty record).
        for light in shadows.lights.iter().filter(|l| !schedule.complete(l)) {
            if let Some(slot) = data.lights.get_mut(light.frame_light as usize) {
                *slot = Default::default();
            }
        }
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&data.globals));
        let records: Vec<crate::render::gpu_types::GpuShadowLightRecord> = data
            .lights
            .iter()
            .zip(&ctx.prepared.lights)
            .map(
                |(&shadow, &light)| crate::render::gpu_types::GpuShadowLightRecord {
                    shadow,
                    light,
                },
            )
            .collect();
        regroup |= self
            .lights
            .write(device, queue, bytemuck::cast_slice(&records));
        regroup |= self
            .views
            .write(device, queue, bytemuck::cast_slice(&data.views));
        write_grow(
            device,
            queue,
            &mut self.receivers,
            bytemuck::cast_slice(&data.receivers),
            &mut regroup,
        );
        if regroup {
            self.sample_group = Some(self.make_sample_group(device, &ctx.layouts.shadow));
        }
        self.active = true;

        // 2. The views the schedule renders.
        let mut todo = Vec::new();
        let mut flat = 0u32;
        let mut decisions = scheduled.decisions.iter();
        for (l, light) in shadows.lights.iter().enumerate() {
            for (i, v) in light.views.iter().enumerate() {
                if decisions.next() == Some(&super::schedule::Decision::Render) {
                    todo.push((flat, l, i, content_of(v, origin)));
                }
                flat += 1;
            }
        }
        // When every view is re-rendered and the texels their tiles' clears would cover (the
        // cells of the last and this footprint, `clear_cells`, plus a fixed cost per clear
        // draw; the whole tile when unknown) reach 1/CLEAR_ALL_RATIO of the atlas, one
        // `LoadOp::Clear` of the whole atlas replaces the per-tile clear triangles.
        let tiles: u64 = todo
            .iter()
            .map(|&(_, l, i, _)| self.clear_texels(&shadows.lights[l].views[i]))
            .sum();
        let clear_all = fresh
            || (todo.len() == flat as usize
                && CLEAR_ALL_RATIO * tiles >= u64::from(size[0]) * u64::from(size[1]));
        // The pipelines the `shadows` pass draws with, looked up before any pass is recorded.
        for &(_, l, _, _) in &todo {
            self.caster_pipeline(ctx, shadows.lights[l].bias);
        }
        if !clear_all && !todo.is_empty() && self.clear.is_none() {
            self.clear = self.clear_pipeline(ctx);
        }
        Some(ShadowPlan {
            format,
            todo,
            clear_all,
            deferred: scheduled.deferred,
        })
    }
}
