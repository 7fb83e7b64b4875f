//! Clustered forward shading: z-binned light lists built on the CPU, and one forward pass in
//! which each fragment shades the directional lights and only the point/spot/area lights of
//! its screen tile and depth bin.
//!
//! **Grid.** 16×16-pixel screen tiles (60 × 34 at 960×540; the last row and column cut by the
//! edge) × 512 exponential depth bins. Larger targets get tiles of a multiple of 16 px so the
//! grid stays within 60 × 34 (1920×1080: 32-px tiles): the CPU cost and memory do not grow
//! with the resolution. Bins are exponential in view depth: bin k covers
//! `start·(far/start)^(k/512) … start·(far/start)^((k+1)/512)`, the range fitted to the
//! lights each frame: `far` is the deepest and `start` the nearest (≥ camera near) reach of
//! any light's bounding sphere. Beyond `far` and before `start` no punctual light reaches, so
//! depths past `far` fall into the last bin and depths before `start` into the first at no
//! loss.
//!
//! **Light lists: z-binning** ([`zbin`], CPU; Drobot, SIGGRAPH 2017). The depth slices
//! above are only where the fragment looks up its *depth bin* ([`zbin::ZBINS`] of them): the
//! point/spot/area lights are sorted by view depth, each bin keeps the first and last sorted
//! light whose depth range touches it, and each 2D screen tile keeps one bit per sorted light
//! whose sphere (an area light's also its range box) touches the tile's frustum. A fragment
//! walks its tile's words between its bin's first and last light, shading the set bits
//! (exact zeros for lights in range of neither): every light reaching it is shaded, at any
//! light count. Memory is `4 · tiles · ⌈lights / 32⌉` bytes of bits plus 8 B per bin and 4 B
//! per light (10,000 lights at 960×540: 2.5 MiB), independent of how much the lights
//! overlap, grown by powers of two; nothing is dropped (the froxel lists this replaced, at most
//! 2^23 entries, dropped 9.2 M of 17.6 M at 10,000 lights). CPU work is per (light, tile row)
//! run, by 32-light word in parallel. The froxel assignment (`assign`, `binning.rs`) stays as
//! the tests' oracle: every light of a froxel's list is in what its fragments walk.
//! Directional lights lead the frame's light list and are in no list: the shader loops over
//! them for every fragment. Lists are rebuilt and uploaded only when `FrameLights` changed
//! (`FrameInput::lights_changed`), the view did (view matrix, projection, near) or the target
//! size did.
//!
//! **Memory.** Bits as above, bins 4 KiB, order 4 B per light, 32 B of parameters; on the CPU
//! the mode keeps the last lists (the same sizes) and the binner's scratch, so a rebuild
//! allocates nothing once they have grown. The bits are one storage binding: past the
//! device's `max_storage_buffer_binding_size` (128 MiB by default: 500,000 lights at 960×540)
//! the last lights are left out and counted in `RenderReport::light_list_overflow`.
//!
//! **CPU or GPU assignment.** Only CPU binning is implemented: it runs only when lights or
//! the view change (measured in `docs/performance.md`, `bench cpu`). A depth pre-pass
//! (`ANTUMBRA_CLUSTERED_PREPASS=1`) did not help on the bench scenes (little overdraw, and a
//! rasterizer rejects occluded fragments before shading), so it is off by default
//! ([`DEPTH_PREPASS_DEFAULT`]).

pub mod area_bounds;
pub mod assign;
mod binning;
#[cfg(test)]
pub(crate) mod tests;
pub mod zbin;

use bytemuck::{Pod, Zeroable};

use crate::render::forward::ForwardKey;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{self, ShaderDefs, ShaderSpec};
use crate::render::stages;
use assign::{ClusterGrid, ClusterView};

pub const CLUSTERED_WGSL: &str = include_str!("clustered.wgsl");

/// Whether the depth pre-pass runs when `ANTUMBRA_CLUSTERED_PREPASS` is unset (see the docs).
pub const DEPTH_PREPASS_DEFAULT: bool = false;

/// The shader's `ClusterParams` (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuClusterParams {
    /// Screen tiles x, y, depth bins, and the number of leading directional lights.
    pub grid: [u32; 4],
    /// `bins / ln(far / start)`.
    pub slice_scale: f32,
    /// `ln(near / start) · slice_scale` (bin 0 starts at `start`).
    pub slice_bias: f32,
    /// 1 / (tile width, height) in pixels: a fragment's tile is `floor(position.xy · this)`.
    pub inv_tile_px: [f32; 2],
}

/// Feature set of a permutation: the forward one plus `PUNCTUAL` when point or spot lights
/// are present, plus `SHADOWS` when `shadows` (bind group 3).
pub fn features(key: ForwardKey, shadows: bool) -> ShaderDefs {
    features_with(key, stages::with_shadows(ShaderDefs::empty(), shadows))
}

/// [`features`] with the frame's shadow features (`stages::shadow_features`: the lean build's
/// when the frame allows it).
pub fn features_with(key: ForwardKey, shadow: ShaderDefs) -> ShaderDefs {
    let mut f = stages::with_shadow_features(key.features(), shadow);
    if key.kinds.point || key.kinds.spot || key.kinds.area {
        f.insert(ShaderDefs::PUNCTUAL);
    }
    f
}

pub fn source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    source_with(key, shadows, false)
}

/// [`source`], with `COUNT_EVALS` (the benchmark's light-evaluation counter) when `count`.
pub fn source_with(key: ForwardKey, shadows: bool, count: bool) -> ShaderSpec {
    compose_features(stages::with_counting(features(key, shadows), count))
}

/// The opaque pass's WGSL as `pipeline` builds it: `key`, the frame's shadow defs, the
/// instrumentation, and `FORCE_EARLY_DEPTH` on a device with `early_depth_test`.
pub fn pipeline_source(
    key: ForwardKey,
    shadow: ShaderDefs,
    count: stages::Instrument,
    early_depth_test: bool,
) -> ShaderSpec {
    let f = count.apply(features_with(key, shadow));
    compose_features(stages::early_depth_for(f, early_depth_test))
}

pub(crate) fn compose_features(features: ShaderDefs) -> ShaderSpec {
    shaders::compose(CLUSTERED_WGSL, features)
}

/// The transparent pass's WGSL: [`source`]'s shader with `TRANSPARENT` (alpha out; the
/// fragment's cluster list as for opaque fragments — clusters span every depth, so they hold
/// the lights of surfaces in front of the opaque ones too).
pub fn transparent_source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    compose_features(features(key, shadows) | ShaderDefs::TRANSPARENT)
}

pub fn label(key: ForwardKey, shadows: bool) -> String {
    format!("clustered[{}]", features(key, shadows).label())
}

fn buffer(
    device: &wgpu::Device,
    label: &str,
    size: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size,
        usage: usage | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// An opaque pipeline's key: permutation, shadow features, MSAA samples, instrumentation.
type PipelineKey = (ForwardKey, ShaderDefs, u32, stages::Instrument);

pub struct ClusteredMode {
    /// Group 2: parameters, depth bins, tile bits, (counter), sorted order.
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    bins: wgpu::Buffer,
    bits: wgpu::Buffer,
    order: wgpu::Buffer,
    group: wgpu::BindGroup,
    /// By permutation, shadow features (`stages::shadow_features`), MSAA samples and counting.
    pipelines: Variants<PipelineKey, wgpu::RenderPipeline>,
    /// Light evaluations of the `COUNT_EVALS` permutation (group 2, binding 3).
    counter: stages::EvalCounter,
    /// The transparent pass's.
    transparent: crate::render::transparent::TransparentPipelines,
    prepass: Option<wgpu::RenderPipeline>,
    /// This frame's pipelines ([`ClusteredMode::select`]).
    chosen: pipeline_variants::Chosen,
    /// The view the uploaded lists were built for (`None`: nothing uploaded yet).
    /// The view and target size the uploaded lists were built for.
    built_for: Option<(ClusterView, glam::UVec2)>,
    overflow: u32,
    /// The binning's scratch and its last lists, kept so a rebuild allocates nothing.
    binner: zbin::ZBinner,
    lists: zbin::ZBinLists,
}

impl ClusteredMode {
    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts) -> Self {
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::FRAGMENT,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let storage = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("clustered lists layout"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, storage),
                entry(2, storage),
                entry(3, wgpu::BufferBindingType::Storage { read_only: false }),
                entry(4, storage),
            ],
        });
        let params = buffer(
            device,
            "clustered params",
            std::mem::size_of::<GpuClusterParams>() as u64,
            wgpu::BufferUsages::UNIFORM,
        );
        let storage_buffer = |label| buffer(device, label, 4096, wgpu::BufferUsages::STORAGE);
        let (bins, bits, order) = (
            storage_buffer("clustered depth bins"),
            storage_buffer("clustered tile bits"),
            storage_buffer("clustered light order"),
        );
        let counter = stages::EvalCounter::new(device);
        let group = Self::make_group(
            device,
            &layout,
            [&params, &bins, &bits, &counter.buffer, &order],
        );
        let prepass_on = std::env::var("ANTUMBRA_CLUSTERED_PREPASS")
            .map(|v| v == "1")
            .unwrap_or(DEPTH_PREPASS_DEFAULT);
        Self {
            prepass: prepass_on.then(|| stages::depth_prepass_pipeline(device, &layouts.frame)),
            layout,
            params,
            bins,
            bits,
            order,
            group,
            pipelines: Variants::<PipelineKey, _>::new(
                "clustered",
                |k| features_with(k.0, k.1),
                |c, k| (c.0.base_color_texture, c.2, c.3) == (k.0.base_color_texture, k.2, k.3),
            )
            .warm_on_cpu(),
            counter,
            transparent: Default::default(),
            built_for: None,
            overflow: 0,
            chosen: Default::default(),
            binner: Default::default(),
            lists: Default::default(),
        }
    }

    fn make_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffers: [&wgpu::Buffer; 5],
    ) -> wgpu::BindGroup {
        let entries: Vec<_> = buffers
            .iter()
            .enumerate()
            .map(|(i, b)| wgpu::BindGroupEntry {
                binding: i as u32,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("clustered lists"),
            layout,
            entries: &entries,
        })
    }

    /// The build of one opaque pipeline, to run on the compiling thread.
    fn pipeline_build(
        &self,
        ctx: &FrameCtx,
        key: PipelineKey,
    ) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
        let (key, shadow, samples, count) = key;
        let prepass = self.prepass.is_some() && samples == 1;
        let (device, layouts, own) = (ctx.device.clone(), ctx.layouts.clone(), self.layout.clone());
        let early = stages::has_early_depth(ctx.device);
        move || {
            let shadows = !shadow.is_empty();
            let texture = key.base_color_texture.then_some(&layouts.material_texture);
            let groups = stages::shadowed_layouts(
                &[Some(&layouts.frame), texture, Some(&own)],
                shadows,
                &layouts,
            );
            stages::mesh_pipeline_samples(
                &device,
                stages::MeshPipelineDesc {
                    label: &label(key, shadows),
                    source: pipeline_source(key, shadow, count, early),
                    layouts: &groups,
                    fragment: Some("fs_main"),
                    targets: &stages::HDR_OPAQUE_TARGET,
                    depth: Some(if prepass {
                        stages::depth_state(false, wgpu::CompareFunction::GreaterEqual)
                    } else {
                        stages::depth_state(true, wgpu::CompareFunction::Greater)
                    }),
                    cull: Some(wgpu::Face::Back),
                },
                samples,
            )
        }
    }

    /// The pipeline of `key`, or a ready superset while it compiles (`.1`: a fallback).
    fn pipeline(&self, ctx: &FrameCtx, key: PipelineKey) -> Option<(wgpu::RenderPipeline, bool)> {
        let build = self.pipeline_build(ctx, key);
        self.pipelines.get(ctx, key, build)
    }

    /// Background compilation of [`pipeline_fallback::warm_keys`] (1×, not counting; as
    /// `ForwardMode::warm`).
    fn warm(&self, ctx: &FrameCtx, textured: bool) {
        let keys = pipeline_fallback::warm_keys(ctx, textured)
            .map(|(k, f)| (k, f, 1, stages::Instrument::default()));
        self.pipelines
            .warm_once(ctx, keys, |key| self.pipeline_build(ctx, key));
    }

    /// The prepare step of this mode (`Modes::prepare`, before any pass is recorded):
    /// rebuilds and uploads the cluster lists when the lights or the view changed.
    pub fn prepare(&mut self, ctx: &FrameCtx) {
        let view = ClusterView::new(ctx.input.view);
        let size = glam::UVec2::new(ctx.targets.size.0, ctx.targets.size.1);
        let grid = ClusterGrid::for_viewport(size);
        if !ctx.input.lights_changed && self.built_for == Some((view, size)) {
            return;
        }
        let lights = &ctx.prepared.lights;
        self.binner.bin(&view, lights, &grid, &mut self.lists);
        let lists = &mut self.lists;
        // The bits are one binding: past the device's limit the last lights are left out.
        let limit = ctx.device.limits().max_storage_buffer_binding_size as usize;
        let tiles = lists.tiles.max(1) as usize;
        let fit = (limit / 4 / tiles * 32).min(lists.order.len());
        self.overflow = (lists.order.len() - fit) as u32;
        if fit < lists.order.len() {
            lists.order.truncate(fit);
            lists.words.truncate(fit.div_ceil(32) * tiles);
            for b in &mut lists.bins {
                b[1] = b[1].min(fit.saturating_sub(1) as u32);
                if fit == 0 {
                    *b = [u32::MAX, 0];
                }
            }
        }
        let mut grown = false;
        for (buf, label, bytes) in [
            (&mut self.bins, "clustered depth bins", lists.bins.len() * 8),
            (&mut self.bits, "clustered tile bits", lists.words.len() * 4),
            (
                &mut self.order,
                "clustered light order",
                lists.order.len() * 4,
            ),
        ] {
            if bytes as u64 > buf.size() {
                let size = (bytes as u64).next_power_of_two().min(limit as u64);
                *buf = buffer(ctx.device, label, size, wgpu::BufferUsages::STORAGE);
                grown = true;
            }
        }
        if grown {
            self.group = Self::make_group(
                ctx.device,
                &self.layout,
                [
                    &self.params,
                    &self.bins,
                    &self.bits,
                    &self.counter.buffer,
                    &self.order,
                ],
            );
        }
        let [gx, gy, _] = grid.dims;
        let inv_tile_px = grid.tile_ndc * size.as_vec2() * 0.5;
        let scale = lists.bin_scale();
        let params = GpuClusterParams {
            grid: [gx, gy, zbin::ZBINS, lists.directional],
            slice_scale: scale,
            slice_bias: (view.near / lists.start).ln() * scale,
            inv_tile_px: inv_tile_px.recip().to_array(),
        };
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        ctx.queue
            .write_buffer(&self.bins, 0, bytemuck::cast_slice(&lists.bins));
        for (buf, data) in [(&self.bits, &lists.words), (&self.order, &lists.order)] {
            if !data.is_empty() {
                ctx.queue.write_buffer(buf, 0, bytemuck::cast_slice(data));
            }
        }
        self.built_for = Some((view, size));
    }

    /// The frame's variant choice, before any pass is recorded: the MSAA switch-over (its
    /// pipelines still compiling: this frame draws 1×), the plain and textured pipelines for
    /// the frame's light kinds, shadow features (the lean build when the frame allows it,
    /// `stages::shadow_features`), samples and instrumentation, the warm set, and the report's
    /// `pipeline_key` and stand-in count.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        // Forward's light-loop set: with SHADOW_DEFER when the frame allows it (the shadowed
        // lights' lookups only where they light the pixel; the transparent pass never defers).
        let shadow = ctx
            .shadow_defs
            .map_or(ShaderDefs::empty(), |s| s.light_loop);
        let shadows = !shadow.is_empty();
        let count = stages::Instrument::of(ctx);
        let any_textured = ctx.any_textured();
        pipeline_variants::msaa_until_ready(ctx, |ctx| {
            // Both requested (no short cut).
            [false, any_textured]
                .map(|t| {
                    let k = (
                        pipeline_variants::forward_key(ctx, t),
                        shadow,
                        ctx.msaa_samples,
                        count,
                    );
                    self.pipelines.ready(ctx, k, self.pipeline_build(ctx, k))
                })
                .into_iter()
                .all(|ready| ready)
        });
        let samples = ctx.msaa_samples;
        let plain = self.pipeline(ctx, (key, shadow, samples, count));
        let textured = if any_textured {
            let t = ForwardKey {
                base_color_texture: true,
                ..key
            };
            self.pipeline(ctx, (t, shadow, samples, count))
        } else {
            None
        };
        self.warm(ctx, any_textured);
        pipeline_variants::count(ctx, [&plain, &textured]);
        ctx.report.pipeline_key = label(key, shadows);
        if shadow.contains(crate::render::shadow::DEFER_FEATURE) {
            ctx.report.pipeline_key.push_str("+defer");
        }
        self.chosen = pipeline_variants::Chosen { plain, textured };
        let shader = crate::render::transparent::TransparentShader {
            group2: Some(&self.layout),
            label,
            source: transparent_source,
        };
        self.transparent.select(ctx, &shader);
    }

    /// The frame, with the pipelines [`ClusteredMode::select`] chose:
    /// 1. `zbin` (CPU, in [`ClusteredMode::prepare`] before any pass is recorded): z-binned
    ///    light lists, rebuilt and uploaded only when lights/view moved;
    /// 2. `depth pre-pass` (only with `ANTUMBRA_CLUSTERED_PREPASS=1`);
    /// 3. `clustered`: opaque meshes, each fragment shaded by its cluster's lights (times their
    ///    shadow visibility when the frame has shadows), into HDR;
    /// 4. `transparent`: alpha-blended meshes, back to front, with the same cluster lists.
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        ctx.report.light_list_overflow += self.overflow;
        let pipeline_variants::Chosen { plain, textured } = std::mem::take(&mut self.chosen);
        // The pre-pass writes the single-sample depth: not with MSAA.
        let samples = ctx.msaa_samples;
        let prepass = self.prepass.as_ref().filter(|_| samples == 1);
        if let Some(prepass) = prepass {
            stages::record_depth_prepass(ctx, encoder, prepass);
        }
        let prepassed = prepass.is_some();
        self.counter.begin(ctx, encoder);
        let color = [Some(stages::hdr_attachment(ctx, true))];
        let depth = Some(stages::depth_attachment(ctx, !prepassed));
        let group = &self.group;
        let spec = RenderPassSpec::new("clustered", &color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            pass.set_bind_group(2, group, &[]);
            match &plain {
                Some((plain, _)) => {
                    stages::draw_meshes(pass, ctx, plain, textured.as_ref().map(|t| &t.0))
                }
                None => 0,
            }
        });

        crate::render::sky::record_sky(ctx, encoder);
        self.transparent
            .record(ctx, encoder, &|pass| pass.set_bind_group(2, group, &[]));
    }

    /// The `COUNT_EVALS` counter (`Renderer::light_evaluations`).
    pub fn eval_counter(&self) -> &stages::EvalCounter {
        &self.counter
    }
}
