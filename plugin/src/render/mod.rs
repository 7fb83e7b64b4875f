//! The wgpu renderer a game owns.
//!
//! Consumes the plugin's plain-data frame resources (`ExtractedView`, `FrameLights`,
//! `FrameDraws`) and the asset stores — never ECS queries; produces an image in a texture view
//! the game provides (its swapchain, or an offscreen texture), plus `FrameStats`.
//!
//! Every view of the frame (each active `Camera`, see [`views`]), as recorded by
//! [`Renderer::render`]:
//! 0. [`prepare`]: the view's GPU structs packed camera-relative (lights, draws, shaping);
//! 1. upload: view constants always; lights and draws only when their resources changed;
//! 2. `shadows`: the shadow views that need it into the shadow atlas ([`shadow`]), when the
//!    frame has shadowed lights; modes then find the sampling groups in `FrameCtx::shadow`;
//! 3. the [`RenderMode`]'s passes (each mode's `record` lists them) into the HDR target, with
//!    the pipelines its `select` chose (`Modes::select`: after the shadow prepare, before the
//!    shadow stage records; `FrameCtx::shadow_defs` gives the frame's shadow defs);
//! 4. `tonemap`: exposed HDR → PBR Neutral → the view's rectangle of its target.
//!
//! The shadow atlas is shared: spot and point views are rendered once per frame (by the first
//! view), cascades per view.

pub mod assets;
pub mod clustered;
pub mod context;
pub mod deferred;
pub mod deferred_lighting;
pub mod forward;
pub mod frame;
mod frame_io;
pub mod gpu_types;
pub mod material;
pub mod memory;
pub mod mode;
mod modes;
pub mod multipass;
pub mod pass;
mod pipeline_api;
pub mod pipeline_cache;
pub mod pipeline_fallback;
pub mod pipeline_variants;
pub mod prepare;
pub mod readback;
mod readback_api;
pub mod shaders;
pub mod shadow;
pub mod shaping;
pub mod sky;
pub mod stages;
pub mod targets;
pub mod tiled;
pub mod timing;
pub mod tonemap;
pub mod transparent;
mod upload;
pub mod variants;
pub mod views;
pub mod workarounds;

#[cfg(test)]
mod tests;

use std::sync::{Arc, Mutex};

use bevy_ecs::prelude::*;
use glam::Mat4;

use crate::camera::{ExtractedView, ViewportRect};
use crate::draws::FrameDraws;
use crate::light::FrameLights;
use crate::mesh::{MeshStore, TextureStore};
use crate::shadow::FrameShadows;

pub use context::{ContextError, GpuContext, NO_ADAPTER_HELP};
pub use frame_io::{FrameInput, HdrImage, RenderError, RenderReport};
pub use mode::{DebugView, DebugViewError, MsaaError, RenderMode};

pub struct Renderer {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    /// Set when the renderer created its own device.
    pub context: Option<GpuContext>,
    output_format: wgpu::TextureFormat,
    targets: Option<targets::Targets>,
    frame: upload::FrameBuffers,
    /// This frame's packed, camera-relative GPU data ([`prepare`]).
    prepared: prepare::Prepared,
    assets: assets::GpuAssets,
    layouts: frame::SharedLayouts,
    modes: modes::Modes,
    mode: RenderMode,
    shadow: shadow::ShadowStage,
    /// Cookies, IES atlas and environment resources (frame bindings 3–9).
    shaping: shaping::ShapingGpu,
    /// The world whose shadow views the atlas holds (another world invalidates it).
    shadow_world: Option<bevy_ecs::world::WorldId>,
    tonemap: tonemap::TonemapPass,
    sky: sky::SkyPass,
    sampler: wgpu::Sampler,
    timer: Option<timing::GpuTimer>,
    last_exposure: f32,
    /// Change ticks of the last uploaded `FrameLights` / `FrameDraws`, with their world.
    lights_tick: Option<(bevy_ecs::world::WorldId, bevy_ecs::change_detection::Tick)>,
    draws_tick: Option<(bevy_ecs::world::WorldId, bevy_ecs::change_detection::Tick)>,
    /// The offscreen target used by `render_world_to_image`.
    offscreen: Option<wgpu::Texture>,
    /// `set_msaa`'s sample count (1 = off).
    msaa: u32,
    msaa_warned: bool,
    /// `set_count_light_evaluations`.
    count_evals: bool,
    /// `set_debug_view`.
    debug_view: mode::DebugView,
    /// The driver workarounds the modes are built with, and the probe that chose them.
    workarounds: workarounds::Workarounds,
    blend_probe: Option<workarounds::BlendProbe>,
    /// The size-dependent state of every view but the frame's first (which uses the fields
    /// above), by camera entity.
    view_states: std::collections::HashMap<Entity, views::ViewState>,
    /// Offscreen camera targets (`CameraTarget::Offscreen`), by camera entity.
    camera_targets: std::collections::HashMap<Entity, wgpu::Texture>,
    /// Bumped whenever the shared shaping resources are replaced (each view's
    /// `FrameBuffers::shaping_generation` says which it built its bind group with).
    shaping_generation: u64,
    /// The render origin the shaping records were last packed for.
    shaping_origin: Option<glam::DVec3>,
    /// Compiles the modes' pipelines (`set_pipeline_compilation`).
    pipelines: pipeline_cache::PipelineCompiler,
    /// Whether debug groups and labels reach the driver (`pass::Labels`).
    labels: pass::Labels,
}

impl Renderer {
    /// A renderer on the game's device, drawing into targets of `output_format`. Probes the
    /// device's f16 blending first (`workarounds::Workarounds::probe`: one tiny pass).
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        output_format: wgpu::TextureFormat,
    ) -> Self {
        Self::new_with(device, queue, output_format, true)
    }

    /// `shaping_bindings: false` builds the frame layout without bindings 3–9, as it was
    /// before light shaping existed: only for scenes without cookies, IES, environment or
    /// volumes (their permutations would not match), to measure what the bindings cost.
    fn new_with(
        device: wgpu::Device,
        queue: wgpu::Queue,
        output_format: wgpu::TextureFormat,
        shaping_bindings: bool,
    ) -> Self {
        let layouts = frame::SharedLayouts {
            frame: forward::frame_layout_with(&device, shaping_bindings),
            material_texture: forward::material_texture_layout(&device),
            shadow: shadow::layout(&device),
        };
        // The environment's DFG table (the same for every environment) is computed at load on
        // a worker, not on the frame an environment first appears on (4–8 ms on lavapipe's
        // machine, docs/pipeline-compilation.md); that frame only uploads it.
        std::thread::Builder::new()
            .name("antumbra dfg table".into())
            .spawn(|| {
                crate::environment::specular::DfgTable::shared();
            })
            .ok();
        let mut shaping = shaping::ShapingGpu::new(&device);
        if !shaping_bindings {
            shaping = shaping.unbound();
        }
        let frame = upload::FrameBuffers::new(&device, &layouts.frame, &shaping);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("antumbra material sampler"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let shadow = shadow::ShadowStage::new(&device, &layouts.material_texture);
        let (workarounds, blend_probe) = workarounds::Workarounds::probe(&device, &queue);
        let pipelines = pipeline_cache::PipelineCompiler::for_device(&device);
        // Keyed by target format only: the output format's is built here, at creation.
        let mut tonemap = tonemap::TonemapPass::new(&device);
        tonemap.pipeline(&device, output_format);
        Self {
            labels: pass::Labels::for_device(&device),
            timer: timing::GpuTimer::new(&device, &queue),
            tonemap,
            sky: Default::default(),
            device,
            queue,
            context: None,
            output_format,
            targets: None,
            frame,
            prepared: Default::default(),
            assets: Default::default(),
            layouts,
            modes: modes::Modes::new(workarounds),
            mode: RenderMode::default(),
            shadow,
            shaping,
            shadow_world: None,
            sampler,
            last_exposure: 1.0,
            lights_tick: None,
            draws_tick: None,
            offscreen: None,
            msaa: 1,
            msaa_warned: false,
            count_evals: false,
            debug_view: mode::DebugView::None,
            workarounds,
            blend_probe,
            view_states: Default::default(),
            camera_targets: Default::default(),
            shaping_generation: 0,
            shaping_origin: None,
            pipelines,
        }
    }

    /// A renderer on its own headless device, drawing into `Rgba8UnormSrgb` targets.
    pub fn headless() -> Result<Self, RenderError> {
        Self::headless_with(true)
    }

    /// A headless renderer whose frame layout lacks the light-shaping bindings 3–9 (the
    /// layout before they existed). For `bench lights` only: it renders scenes without
    /// cookies, IES, environment and irradiance volumes; others fail validation.
    #[doc(hidden)]
    pub fn headless_without_shaping_bindings() -> Result<Self, RenderError> {
        Self::headless_with(false)
    }

    fn headless_with(shaping_bindings: bool) -> Result<Self, RenderError> {
        let context = GpuContext::new_headless()?;
        let mut r = Self::new_with(
            context.device.clone(),
            context.queue.clone(),
            wgpu::TextureFormat::Rgba8UnormSrgb,
            shaping_bindings,
        );
        r.pipelines
            .set_compilation(pipeline_cache::Compilation::Synchronous);
        r.pipelines.report_errors_to(context.errors.clone());
        r.context = Some(context);
        Ok(r)
    }

    pub fn output_format(&self) -> wgpu::TextureFormat {
        self.output_format
    }

    /// Adapter name, when the renderer created its own device.
    pub fn adapter_name(&self) -> String {
        self.context
            .as_ref()
            .map(|c| c.adapter.get_info().name)
            .unwrap_or_else(|| "external".into())
    }

    /// wgpu errors caught since creation (only for renderers with their own device).
    pub fn validation_errors(&self) -> Arc<Mutex<Vec<String>>> {
        self.context
            .as_ref()
            .map(|c| c.errors.clone())
            .unwrap_or_default()
    }

    /// wgpu's reason, once the renderer's own device was lost (None for external devices: the
    /// game that made the device registers its own `set_device_lost_callback`).
    pub fn device_lost(&self) -> Option<String> {
        self.context.as_ref()?.lost.lock().ok()?.clone()
    }

    fn ensure_targets(&mut self, width: u32, height: u32, samples: u32) {
        let want = ((width.max(1), height.max(1)), samples);
        if self.targets.as_ref().map(|t| (t.size, t.samples())) != Some(want) {
            self.targets = Some(targets::Targets::with_samples(
                &self.device,
                width,
                height,
                samples,
            ));
        }
    }

    /// MSAA: 1 (off, the default) or 4 samples per pixel, from the next frame on, in the
    /// single-pass forward modes (`Forward`, `Clustered`, `Auto`): their forward and
    /// transparent passes draw into 4× targets resolved into the HDR target. Refused with
    /// [`MsaaError::Mode`] while the current mode cannot (deferred modes shade a single-sample
    /// G-buffer; see `RenderMode::msaa_refusal`), and for other counts. Switching to such a
    /// mode afterwards keeps the setting but draws 1×: `FrameStats::msaa_samples` and
    /// `RenderReport::msaa_samples` say 1, and a warning is logged once.
    pub fn set_msaa(&mut self, samples: u32) -> Result<(), MsaaError> {
        if samples != 1 && samples != 4 {
            return Err(MsaaError::SampleCount(samples));
        }
        if samples > 1
            && let Some(reason) = self.mode.msaa_refusal()
        {
            return Err(MsaaError::Mode {
                mode: self.mode,
                reason,
            });
        }
        self.msaa = samples;
        Ok(())
    }

    /// Benchmarks: from the next frame on, the culled modes (tiled-forward, tiled-deferred,
    /// clustered) use their `COUNT_EVALS` permutations, which count on the GPU how many
    /// (fragment, punctual light) evaluations they make; read with
    /// [`Renderer::light_evaluations`]. Costs one atomic per shaded fragment.
    pub fn set_count_light_evaluations(&mut self, on: bool) {
        self.count_evals = on;
    }

    /// The last frame's (fragment, punctual light) evaluations, when counting is on and the
    /// current mode counts (blocks until the GPU is done).
    pub fn light_evaluations(&self) -> Option<u64> {
        if !self.count_evals {
            return None;
        }
        let counter = self.modes.eval_counter(self.mode)?;
        counter.read(&self.device, &self.queue).ok()
    }

    /// Shows `view` instead of the lit image from the next frame on (`DebugView::None`: the
    /// lit image). Refused with a message listing the modes that show it when the current
    /// mode cannot (`Auto` only takes `None`); switching to such a mode later draws the lit
    /// image.
    pub fn set_debug_view(&mut self, view: mode::DebugView) -> Result<(), DebugViewError> {
        if !view.available_in(self.mode) {
            let modes: Vec<_> = view.modes().iter().map(|m| m.name()).collect();
            return Err(DebugViewError {
                view,
                mode: self.mode,
                modes: modes.join(", "),
            });
        }
        self.debug_view = view;
        Ok(())
    }

    pub fn debug_view(&self) -> mode::DebugView {
        self.debug_view
    }

    /// The MSAA sample count set with [`Renderer::set_msaa`].
    pub fn msaa(&self) -> u32 {
        self.msaa
    }

    /// Records and submits one frame into `target` (which must be `output_format` and
    /// `width × height`).
    pub fn render(
        &mut self,
        input: &FrameInput,
        target: &wgpu::TextureView,
        width: u32,
        height: u32,
    ) -> RenderReport {
        let rect = ViewportRect::new(0, 0, width, height);
        self.render_view(input, target, rect, views::ViewOrder::First)
    }

    /// Records and submits one view into `rect` of `target`: the first view of a frame also
    /// uploads the light shaping, clears the target and is timed; a later one loads the target
    /// (and `Load`s it when it shares the first one's) — see [`views::ViewOrder`].
    fn render_view(
        &mut self,
        input: &FrameInput,
        target: &wgpu::TextureView,
        rect: ViewportRect,
        order: views::ViewOrder,
    ) -> RenderReport {
        let (width, height) = (rect.width, rect.height);
        let first = order == views::ViewOrder::First;
        let mode = self.mode.resolve(input.lights.lights.len());
        let samples = if mode.supports_msaa() { self.msaa } else { 1 };
        if samples < self.msaa && !self.msaa_warned {
            self.msaa_warned = true;
            log::warn!(
                "MSAA {}x is not available in {mode} mode ({}): drawing 1x",
                self.msaa,
                mode.msaa_refusal().unwrap_or("")
            );
        }
        self.ensure_targets(width, height, samples);
        // Prepare: the view's GPU structs, camera-relative, into persistent lists.
        let mut prepared = std::mem::take(&mut self.prepared);
        prepared.prepare(input);
        let input = &FrameInput {
            view: &prepared.view,
            lights_changed: prepared.lights_changed,
            draws_changed: prepared.draws_changed,
            ..*input
        };
        if let Some(timer) = self.timer.as_mut().filter(|_| first) {
            timer.collect(&self.device, false);
        }
        let mut report = RenderReport::default();
        self.last_exposure = input.view.exposure;
        report.mode = mode;
        report.msaa_samples = samples;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("antumbra frame"),
            });

        // 1. Upload: view always, lights (and their shaping) and draws when they changed;
        // meshes/textures once.
        // The shaping is shared by the views: the first uploads it when it changed, a later view
        // again when its render origin differs (its records are origin-relative); a view's
        // bind group is rebuilt when the shaping's buffers were replaced since it was built.
        let origin_differs = self.shaping_origin != Some(prepared.origin);
        if (first && (input.lights_changed || self.frame.is_stale())) || origin_differs {
            self.shaping_origin = Some(prepared.origin);
            if self
                .shaping
                .upload(&self.device, &self.queue, &input.lights.shaping, &prepared)
            {
                self.shaping_generation += 1;
            }
        }
        let shaping_replaced = self.frame.shaping_generation != self.shaping_generation;
        self.frame.shaping_generation = self.shaping_generation;
        report.lights_uploaded = self.frame.upload(
            &self.device,
            &self.queue,
            &self.layouts.frame,
            input,
            &prepared,
            (width, height),
            &self.shaping,
            shaping_replaced,
        );
        self.upload_assets(input);
        // 2. Shadow maps, then 3. the mode's passes, into the HDR target.
        self.modes.retain_only(mode);
        let debug_view = if self.debug_view.available_in(mode) {
            self.debug_view
        } else {
            mode::DebugView::None
        };
        let wants_sky = input.lights.kinds.environment.is_some()
            && debug_view == mode::DebugView::None
            && !self.shaping.is_unbound();
        let native_stencil = matches!(mode, RenderMode::ForwardMultiPass | RenderMode::Deferred)
            && samples == 1
            && self.shadow.volume_stage().native_allowed()
            && input
                .shadows
                .is_some_and(|s| s.lights.iter().any(|l| l.technique.native_stencil()));
        let names = {
            let mut ctx = frame::FrameCtx {
                device: &self.device,
                queue: &self.queue,
                input,
                prepared: &prepared,
                targets: self
                    .targets
                    .as_ref()
                    .expect("targets exist after ensure_targets"),
                frame_group: self.frame.bind_group(),
                shadow: None,
                shadow_defs: None,
                layouts: &self.layouts,
                assets: &self.assets,
                shaping: &self.shaping,
                timer: self
                    .timer
                    .as_ref()
                    .filter(|_| first)
                    .map(|t| t.frame())
                    .unwrap_or_else(timing::PassTimer::none),
                report: &mut report,
                labels: self.labels,
                msaa_samples: samples,
                count_evals: self.count_evals,
                debug_view,
                sky: None,
                pipelines: &self.pipelines,
                native_stencil,
                native: Default::default(),
            };
            // The sky's pipeline (chosen before the mode records, for the frame's samples),
            // and what the next first-use features need, compiled in the background.
            if wants_sky {
                ctx.sky = self.sky.pipeline(&mut ctx, samples);
            }
            self.sky.warm(&ctx);
            self.shadow.warm(&ctx);
            // Prepare (mode light lists, shadow data and plan), select, then record.
            self.modes.prepare(mode, &ctx);
            if first {
                self.shadow.begin_frame();
            }
            let plan = self.shadow.prepare(&ctx);
            ctx.shadow_defs = self.shadow.defs();
            // The mode's pipeline variants (and MSAA switch-over), chosen before any pass.
            self.modes.select(mode, &mut ctx);
            // Where the first draw compiles: the warmed caster pipeline drawn once, off the
            // frame that first renders a shadow view (`shadow::warm_draw`).
            self.shadow.warm_draw(&mut ctx, &mut encoder);
            if let Some(plan) = plan {
                self.shadow.record(&mut ctx, &mut encoder, plan);
                ctx.shadow = self.shadow.bindings();
                if ctx.native_stencil {
                    ctx.native = self.shadow.native();
                }
            }
            self.modes.record(mode, &mut ctx, &mut encoder);
            self.sky.warm_draw(&mut ctx, &mut encoder, wants_sky);
            // 4. Tonemap: exposed HDR → the game's target.
            let clear = order != views::ViewOrder::SharedTarget;
            self.tonemap.record(
                &mut ctx,
                &mut encoder,
                target,
                self.output_format,
                (rect, clear),
            );
            std::mem::take(&mut ctx.timer.names)
        };
        if let Some(timer) = self.timer.as_mut().filter(|_| first) {
            timer.resolve(&mut encoder, names);
        }
        self.queue.submit([encoder.finish()]);
        if let Some(timer) = self.timer.as_mut().filter(|_| first) {
            timer.after_submit();
        }
        self.prepared = prepared;
        report.views = 1;
        report
    }

    /// Uploads every mesh and texture the frame draws (once per store).
    fn upload_assets(&mut self, input: &FrameInput) {
        self.assets.bind_stores(input.meshes, input.textures);
        self.assets
            .ensure_placeholder(&self.device, &self.layouts.material_texture);
        for item in &input.draws.items {
            self.assets.mesh(&self.device, input.meshes, item.mesh);
            if let Some(set) = item.textures {
                self.assets.material(
                    &self.device,
                    &self.queue,
                    input.meshes,
                    input.textures,
                    &self.layouts.material_texture,
                    &self.sampler,
                    item.mesh,
                    set,
                );
            }
        }
    }

    /// The lighting pipeline used from the next frame on. Resources only other modes need are
    /// released on that frame.
    pub fn set_mode(&mut self, mode: RenderMode) {
        self.mode = mode;
    }

    pub fn mode(&self) -> RenderMode {
        self.mode
    }
}

/// `world_from_clip` for a view (used by screen-space passes).
pub fn world_from_clip(view: &ExtractedView) -> Mat4 {
    view.clip_from_world.inverse()
}
