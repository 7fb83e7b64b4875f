//! `TiledForwardMode`: depth pre-pass, tile light lists (compute), forward shading with the
//! tile's list.

use crate::camera::ExtractedView;
use crate::render::forward::ForwardKey;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::gpu_types::GpuLight;
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;

use super::cull::{self, TILE_CULL, TILED_FORWARD, TileCuller, TileLists};

/// The light-list culling pass (`cs_cull`): writes per-list-tile lists into storage buffers.
/// Also run on its own by [`super::debug_read_tile_lists`].
pub struct ListCull {
    pub culler: TileCuller,
    /// By depth samples: 1 (built with the cull), and 4 (`MSAA_DEPTH`, requested by the
    /// mode's MSAA check, [`ListCull::msaa_ready`]).
    pipelines: Variants<u32, wgpu::ComputePipeline>,
    transparent: bool,
    write_layout: wgpu::BindGroupLayout,
    read_layout: wgpu::BindGroupLayout,
    /// Lists for the current tile grid, their compute (write) and fragment (read) groups.
    lists: Option<(TileLists, wgpu::BindGroup, wgpu::BindGroup)>,
    /// Light evaluations of the `COUNT_EVALS` permutation (read group, binding 3).
    pub counter: stages::EvalCounter,
    /// This frame's cull pipeline, for its depth samples ([`ListCull::select`]).
    chosen: Option<wgpu::ComputePipeline>,
}

fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

impl ListCull {
    pub fn new(device: &wgpu::Device) -> Self {
        Self::with_bounds(device, false)
    }

    /// `transparent`: lists for the transparent pass (`TRANSPARENT_BOUNDS`: each tile's depth
    /// range starts at the camera's near plane instead of its nearest opaque pixel).
    pub fn with_bounds(device: &wgpu::Device, transparent: bool) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let f = wgpu::ShaderStages::FRAGMENT;
        let write_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tile lists (write) layout"),
            entries: &[
                cull::layout_entry(0, c, cull::storage_ty(false)),
                cull::layout_entry(1, c, cull::storage_ty(false)),
                cull::layout_entry(2, c, cull::storage_ty(false)),
            ],
        });
        let read_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("tile lists (read) layout"),
            entries: &[
                cull::layout_entry(0, f, cull::uniform_ty()),
                cull::layout_entry(1, f, cull::storage_ty(true)),
                cull::layout_entry(2, f, cull::storage_ty(true)),
                cull::layout_entry(3, f, cull::storage_ty(false)),
            ],
        });
        let culler = TileCuller::new(device);
        let pipelines = Variants::exact("tile cull");
        pipelines.build_now(
            1,
            Self::build(device, &culler, &write_layout, transparent, 1),
        );
        Self {
            culler,
            pipelines,
            transparent,
            write_layout,
            read_layout,
            lists: None,
            counter: stages::EvalCounter::new(device),
            chosen: None,
        }
    }

    pub fn read_layout(&self) -> &wgpu::BindGroupLayout {
        &self.read_layout
    }

    /// The tile lists and the fragment-side bind group (group 2 of tiled_forward.wgsl).
    pub fn lists(&self) -> Option<(&TileLists, &wgpu::BindGroup)> {
        self.lists.as_ref().map(|(l, _, g)| (l, g))
    }

    /// The build of the cull pipeline for `samples`-sample depth.
    fn build(
        device: &wgpu::Device,
        culler: &TileCuller,
        write_layout: &wgpu::BindGroupLayout,
        transparent: bool,
        samples: u32,
    ) -> impl FnOnce() -> wgpu::ComputePipeline + Send + 'static {
        let (device, write_layout) = (device.clone(), write_layout.clone());
        let inputs = if samples > 1 {
            culler.layout_msaa.clone()
        } else {
            culler.layout.clone()
        };
        move || {
            let features = cull::cull_features(cull_base(transparent), samples);
            cull::compute_pipeline(
                &device,
                "tile cull",
                cull::compose(TILE_CULL, features),
                "cs_cull",
                &[None, Some(&inputs), Some(&write_layout)],
            )
        }
    }

    /// Whether the cull pipeline for the frame's samples is ready (requests it if not).
    pub fn msaa_ready(&self, ctx: &FrameCtx) -> bool {
        let samples = ctx.msaa_samples;
        let build = Self::build(
            ctx.device,
            &self.culler,
            &self.write_layout,
            self.transparent,
            samples,
        );
        self.pipelines.ready(ctx, samples, build)
    }

    /// The mode's `select` (after the MSAA switch-over): the cull pipeline for the frame's
    /// depth samples, which [`ListCull::record`] then dispatches.
    pub fn select(&mut self, ctx: &FrameCtx) {
        self.chosen = Some(self.pipeline(ctx.device, ctx.msaa_samples));
    }

    /// The cull pipeline for `samples`: ready (1× from creation, 4× once
    /// [`ListCull::msaa_ready`] said so), else built here.
    fn pipeline(&mut self, device: &wgpu::Device, samples: u32) -> wgpu::ComputePipeline {
        let build = Self::build(
            device,
            &self.culler,
            &self.write_layout,
            self.transparent,
            samples,
        );
        self.pipelines.ready_or_build_now(samples, build)
    }

    fn ensure_lists(&mut self, device: &wgpu::Device) {
        let tiles = (2 * self.culler.tiles.0, 2 * self.culler.tiles.1);
        if self.lists.as_ref().is_some_and(|(l, ..)| l.tiles == tiles) {
            return;
        }
        let lists = TileLists::new(device, tiles);
        let write = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tile lists (write)"),
            layout: &self.write_layout,
            entries: &[
                entry(0, &lists.counts),
                entry(1, &lists.lists),
                entry(2, &self.culler.overflow.buffer),
            ],
        });
        let read = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tile lists (read)"),
            layout: &self.read_layout,
            entries: &[
                entry(0, self.culler.params_buffer()),
                entry(1, &lists.counts),
                entry(2, &lists.lists),
                entry(3, &self.counter.buffer),
            ],
        });
        self.lists = Some((lists, write, read));
    }

    /// Records the culling compute pass over the frame's depth (single- or multisampled) as
    /// the frame's pass `name` (`render::pass`), with the pipeline [`ListCull::select`] chose.
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        name: &'static str,
    ) {
        let source = CullSource {
            device: ctx.device,
            queue: ctx.queue,
            view: ctx.input.view,
            lights: &ctx.prepared.lights,
            depth: stages::depth_texture(ctx),
        };
        let chosen = self.chosen.take();
        let (pipeline, inputs) = self.begin(source, encoder, chosen);
        pass::compute(ctx, encoder, name, |pass, _| {
            self.dispatch(pass, &pipeline, &inputs)
        });
        self.culler.overflow.end(encoder);
    }

    /// [`ListCull::record`] outside a frame (the tile-list readback): untimed, not counted.
    pub fn record_outside_frame(&mut self, source: CullSource, encoder: &mut wgpu::CommandEncoder) {
        let labels = pass::Labels::for_device(source.device);
        let (pipeline, inputs) = self.begin(source, encoder, None);
        let mut pass = pass::begin_compute(encoder, labels, "tile cull");
        self.dispatch(&mut pass, &pipeline, &inputs);
        drop(pass);
        self.culler.overflow.end(encoder);
    }

    /// Before the pass: the overflow counter cleared, the inputs, lists and pipeline (`chosen`
    /// by `select` in a frame; outside one, the depth's ready one or built now).
    fn begin(
        &mut self,
        s: CullSource,
        encoder: &mut wgpu::CommandEncoder,
        chosen: Option<wgpu::ComputePipeline>,
    ) -> (wgpu::ComputePipeline, wgpu::BindGroup) {
        self.culler.overflow.begin(s.device, encoder);
        let inputs = self
            .culler
            .prepare(s.device, s.queue, s.view, s.lights, s.depth)
            .clone();
        self.ensure_lists(s.device);
        let pipeline = chosen.unwrap_or_else(|| self.pipeline(s.device, s.depth.sample_count()));
        (pipeline, inputs)
    }

    fn dispatch(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        pipeline: &wgpu::ComputePipeline,
        inputs: &wgpu::BindGroup,
    ) {
        let (_, write, _) = self.lists.as_ref().expect("lists were made in begin");
        pass.set_pipeline(pipeline);
        pass.set_bind_group(1, inputs, &[]);
        pass.set_bind_group(2, write, &[]);
        pass.dispatch_workgroups(self.culler.tiles.0, self.culler.tiles.1, 1);
    }
}

/// What a tile cull reads: the device and queue, the view, its packed lights and the depth
/// buffer (single- or multisampled).
pub struct CullSource<'s> {
    pub device: &'s wgpu::Device,
    pub queue: &'s wgpu::Queue,
    pub view: &'s ExtractedView,
    pub lights: &'s [GpuLight],
    pub depth: &'s wgpu::Texture,
}

/// The transparent pass of both tiled modes: a second tile cull whose tile ranges start at the
/// camera (transparent surfaces lie in front of the opaque depth the first one bounds), then
/// the alpha-blended meshes back to front, each fragment shaded by the directional lights and
/// that list. Built on the first frame with blended draws.
pub struct TransparentTiles {
    cull: ListCull,
    pipelines: crate::render::transparent::TransparentPipelines,
}

impl TransparentTiles {
    pub fn new(device: &wgpu::Device) -> Self {
        Self {
            cull: ListCull::with_bounds(device, true),
            pipelines: Default::default(),
        }
    }

    /// Chooses the `transparent` pass's pipelines (the mode's `select`; the caller checked
    /// that the frame has blended draws).
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let shader = crate::render::transparent::TransparentShader {
            group2: Some(self.cull.read_layout()),
            label,
            source: transparent_source,
        };
        self.pipelines.select(ctx, &shader);
        self.cull.select(ctx);
    }

    /// Records `transparent tile cull` and `transparent` with what
    /// [`TransparentTiles::select`] chose.
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        self.cull.record(ctx, encoder, "transparent tile cull");
        ctx.report.light_list_overflow += self.cull.culler.overflow.last;
        let (_, group) = self.cull.lists().expect("the cull pass made the lists");
        self.pipelines
            .record(ctx, encoder, &|pass| pass.set_bind_group(2, group, &[]));
    }
}

/// Tiled forward: see the module docs of [`super`].
pub struct TiledForwardMode {
    /// Depth pre-pass by MSAA samples (1 built up front, 4 requested by the MSAA check).
    prepass: Variants<u32, wgpu::RenderPipeline>,
    cull: ListCull,
    transparent: Option<TransparentTiles>,
    /// By key, shadow features (`stages::shadow_features`), samples and instrumentation.
    pipelines: Variants<PipelineKey, wgpu::RenderPipeline>,
    /// This frame's depth pre-pass pipeline and opaque pipelines ([`TiledForwardMode::select`];
    /// no pre-pass: nothing drawn).
    chosen: (Option<wgpu::RenderPipeline>, pipeline_variants::Chosen),
}

/// An opaque pipeline's key: permutation, shadow features, MSAA samples, instrumentation.
type PipelineKey = (ForwardKey, ShaderDefs, u32, stages::Instrument);

impl TiledForwardMode {
    /// The `COUNT_EVALS` counter (`Renderer::light_evaluations`).
    pub fn eval_counter(&self) -> &stages::EvalCounter {
        &self.cull.counter
    }

    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts) -> Self {
        let prepass = Variants::exact("tiled forward depth pre-pass");
        prepass.build_now(1, || stages::depth_prepass_pipeline(device, &layouts.frame));
        Self {
            prepass,
            cull: ListCull::new(device),
            transparent: None,
            pipelines: Variants::new(
                "tiled forward",
                |k| stages::with_shadow_features(k.0.features(), k.1),
                |c, k| (c.0.base_color_texture, c.2, c.3) == (k.0.base_color_texture, k.2, k.3),
            ),
            chosen: Default::default(),
        }
    }

    /// The build of one opaque pipeline, to run on the compiling thread.
    fn pipeline_build(
        &self,
        ctx: &FrameCtx,
        (key, shadow, samples, count): PipelineKey,
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let (device, layouts) = (ctx.device.clone(), ctx.layouts.clone());
        let read_layout = self.cull.read_layout().clone();
        move || {
            let shadows = !shadow.is_empty();
            let label = label(key, shadows);
            let material = key.base_color_texture.then_some(&layouts.material_texture);
            let groups = stages::shadowed_layouts(
                &[Some(&layouts.frame), material, Some(&read_layout)],
                shadows,
                &layouts,
            );
            stages::mesh_pipeline_samples(
                &device,
                stages::MeshPipelineDesc {
                    label: &label,
                    source: pipeline_source(key, shadow, count, stages::has_early_depth(&device)),
                    layouts: &groups,
                    fragment: Some("fs_main"),
                    targets: &stages::HDR_OPAQUE_TARGET,
                    depth: Some(stages::depth_state(
                        false,
                        wgpu::CompareFunction::GreaterEqual,
                    )),
                    cull: Some(wgpu::Face::Back),
                },
                samples,
            )
        }
    }

    /// The pipeline of `key`, or a ready superset while it compiles (`.1`: a stand-in).
    fn pipeline(&self, ctx: &FrameCtx, key: PipelineKey) -> Option<(wgpu::RenderPipeline, bool)> {
        self.pipelines.get(ctx, key, self.pipeline_build(ctx, key))
    }

    fn prepass_build(
        ctx: &FrameCtx,
        samples: u32,
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let (device, frame) = (ctx.device.clone(), ctx.layouts.frame.clone());
        move || stages::depth_prepass_pipeline_samples(&device, &frame, samples)
    }

    /// Whether this frame's multisampled pipelines (pre-pass, cull, shading) are ready
    /// (requests them if not).
    fn msaa_ready(&self, ctx: &FrameCtx, shadow: ShaderDefs, count: stages::Instrument) -> bool {
        let samples = ctx.msaa_samples;
        let mut ready = self
            .prepass
            .ready(ctx, samples, Self::prepass_build(ctx, samples));
        ready &= self.cull.msaa_ready(ctx);
        for t in [false, ctx.any_textured()] {
            let key = (
                pipeline_variants::forward_key(ctx, t),
                shadow,
                samples,
                count,
            );
            ready &= self
                .pipelines
                .ready(ctx, key, self.pipeline_build(ctx, key));
        }
        ready
    }

    /// Background compilation of [`pipeline_fallback::warm_keys`] (1×, as `ForwardMode`).
    fn warm(&self, ctx: &FrameCtx) {
        let keys = pipeline_fallback::warm_keys(ctx, ctx.any_textured())
            .map(|(k, f)| (k, f, 1, stages::Instrument::default()));
        self.pipelines
            .warm_once(ctx, keys, |key| self.pipeline_build(ctx, key));
    }

    /// The frame's variant choice, before any pass is recorded: the MSAA switch-over, the
    /// depth pre-pass pipeline for the frame's samples and (when there is one) the plain and
    /// textured opaque pipelines (the lean shadow build when the frame allows it,
    /// `stages::shadow_features`), the warm set, the stand-in count and, when the plain one
    /// compiled, the report's `pipeline_key`.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let shadow = stages::shadow_features(ctx);
        let count = stages::Instrument::of(ctx);
        pipeline_variants::msaa_until_ready(ctx, |ctx| self.msaa_ready(ctx, shadow, count));
        let samples = ctx.msaa_samples;
        let prepass = self
            .prepass
            .pipeline(ctx, samples, Self::prepass_build(ctx, samples));
        if prepass.is_none() {
            self.chosen = Default::default();
            return;
        }
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        let shadows = !shadow.is_empty();
        let plain = self.pipeline(ctx, (key, shadow, samples, count));
        let textured = ctx
            .any_textured()
            .then(|| {
                self.pipeline(
                    ctx,
                    (
                        pipeline_variants::forward_key(ctx, true),
                        shadow,
                        samples,
                        count,
                    ),
                )
            })
            .flatten();
        self.warm(ctx);
        pipeline_variants::count(ctx, [&plain, &textured]);
        if plain.is_some() {
            ctx.report.pipeline_key = label(key, shadows);
        }
        self.chosen = (prepass, pipeline_variants::Chosen { plain, textured });
        self.cull.select(ctx);
        if ctx.any_transparent() {
            self.transparent
                .get_or_insert_with(|| TransparentTiles::new(ctx.device))
                .select(ctx);
        }
    }

    /// The frame, with the pipelines [`TiledForwardMode::select`] chose:
    /// 1. `depth pre-pass`: opaque depth into the shared depth buffer (the multisampled one
    ///    with MSAA);
    /// 2. `tile cull` (compute): per 16×16 tile and then per 8×8 list tile, the punctual
    ///    lights touching it → lists (with MSAA the depth bounds span every sample);
    /// 3. `tiled forward`: meshes again (depth `GreaterEqual`, no write), each fragment shaded
    ///    by the directional lights and its list tile's list (times their shadow visibility
    ///    when the frame has shadows), into HDR (multisampled and resolved with MSAA);
    /// 4. `transparent tile cull` + `transparent` (only with alpha-blended draws): see
    ///    [`TransparentTiles`].
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let (prepass, chosen) = std::mem::take(&mut self.chosen);
        let Some(prepass) = prepass else {
            return;
        };
        stages::record_depth_prepass(ctx, encoder, &prepass);

        self.cull.record(ctx, encoder, "tile cull");
        ctx.report.light_list_overflow = self.cull.culler.overflow.last;
        self.cull.counter.begin(ctx, encoder);
        // A pipeline that failed to compile (reported): nothing drawn.
        let Some((plain, _)) = chosen.plain else {
            return;
        };
        let textured = chosen.textured.map(|(t, _)| t);
        let color = [Some(stages::hdr_attachment(ctx, true))];
        let depth = Some(stages::depth_attachment(ctx, false));
        let (_, lists_group) = self.cull.lists().expect("the cull pass made the lists");
        let spec = RenderPassSpec::new("tiled forward", &color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            pass.set_bind_group(2, lists_group, &[]);
            stages::draw_meshes(pass, ctx, &plain, textured.as_ref())
        });
        crate::render::sky::record_sky(ctx, encoder);
        if let Some(transparent) = self.transparent.as_mut().filter(|_| ctx.any_transparent()) {
            transparent.record(ctx, encoder);
        }
    }
}

pub fn label(key: ForwardKey, shadows: bool) -> String {
    key.label_shadowed(shadows)
        .replacen("forward", "tiled-forward", 1)
}

/// The opaque pass's WGSL as the pipeline cache builds it: `key`, the frame's shadow defs,
/// the instrumentation, and `FORCE_EARLY_DEPTH` on a device with `early_depth_test`.
pub fn pipeline_source(
    key: ForwardKey,
    shadow: ShaderDefs,
    count: stages::Instrument,
    early_depth_test: bool,
) -> ShaderSpec {
    let f = count.apply(stages::with_shadow_features(key.features(), shadow));
    cull::compose(TILED_FORWARD, stages::early_depth_for(f, early_depth_test))
}

/// The tiled forward pass's WGSL (`shadows`: the `SHADOWS` permutation, bind group 3).
pub fn source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    cull::compose(TILED_FORWARD, stages::with_shadows(key.features(), shadows))
}

/// The tile cull's defs before MSAA (`transparent`: it also writes the transparent bounds).
pub fn cull_base(transparent: bool) -> ShaderDefs {
    ShaderDefs::TILE_LISTS.with_if(ShaderDefs::TRANSPARENT_BOUNDS, transparent)
}

/// The transparent pass's WGSL ([`source`] with `TRANSPARENT`).
pub fn transparent_source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    let mut f = stages::with_shadows(key.features(), shadows);
    f.insert(ShaderDefs::TRANSPARENT);
    cull::compose(TILED_FORWARD, f)
}
