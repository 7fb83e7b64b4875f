//! Forward multi-pass: the classic O(meshes × lights) loop. A base pass draws every mesh with
//! its emitted + ambient radiance and writes depth; then, for every mesh and every visible
//! light whose bounds touch the mesh's world bounds, one draw adds that light's radiance
//! (additive blending, depth test `Equal` on the base pass's depth, no depth write).
//!
//! Per-object light lists are built on the CPU ([`pairs::object_light_pairs`]): the mesh's
//! local AABB (`MeshData::aabb`, cached per mesh) transformed by the draw's `world_from_local`,
//! against each point/spot light's bounding sphere; directional lights touch every mesh. The
//! (draw, light) pairs go to a storage buffer (8 B per pair, grown by powers of two); the
//! light-pass vertex shader reads pair `instance_index` (each draw uses instance range
//! `[k, k+1)`) to find its draw and light. Pairs are rebuilt only when lights or draws changed.
//! Both passes share one `@invariant` vertex function, so `Equal` holds.
//!
//! **Native stencil shadow volumes** (`render::shadow::volume::native`, 1× frames with a
//! `Volume` light): those lights' pairs leave the `lights` pass; per such light the volume
//! stage's stencil pass, then its pairs drawn with the key's `light_stencil` pipelines against
//! the volume stage's depth-stencil (depth `Equal` on its pre-pass depth, stencil `Equal 0`)
//! — `light_pass.rs`. The image equals the mask path's (tests/shadows/native.rs).
//!
//! **Accumulation.** lavapipe's f16 blending truncates: summing every light into the one
//! `Rgba16Float` HDR target came out 0.16 % dark on average on many_lights N = 256 (FLIP mean
//! 0.0056 against Forward, over the 0.005 bound). So light `i` adds into accumulator `i mod 4`
//! (four `Rgba16Float` layers, one MRT pass, the pipeline's write mask picks the layer), the base
//! pass writes layer 0, and `resolve` sums the layers in f32 into HDR: fewer adds per layer on
//! smaller partial sums. Measured (`accumulation_bias_against_forward`, modes tests): mean
//! bias −0.16 % → −0.07 %, FLIP mean 0.0056 → 0.0035 (showcase 0.0020). Memory: 32 B/px (16.6 MB at
//! 960×540). With `FLOAT32_BLENDABLE` enabled on the device one `Rgba32Float` accumulator
//! would do (the device is created without it today). The accumulators exist only where
//! `Workarounds::multipass_accumulators` is on (`render::workarounds`: an adapter whose f16
//! blends truncate); without it the base and light passes draw straight into HDR (no resolve,
//! no accumulator memory).
//!
//! **MSAA** (`Renderer::set_msaa(4)`): the base and light passes draw into four 4× accumulators
//! (one texture each: multisampled textures cannot be arrays) and the multisampled depth, and
//! `resolve` runs per sample, summing the four accumulators' sample into the same sample of the
//! multisampled HDR target, which is resolved into HDR; the transparent pass then blends per
//! sample as in `Forward`. (Resolving each accumulator into a layer of the single-sample array
//! instead came out black on lavapipe: its resolves into array layers do not land.) Memory
//! with MSAA: 4 × 4 × 8 B = 128 B/px instead of the 32 B/px single-sample accumulators.
//!
//! Cost: draws = meshes + pairs (many_lights N = 256 at 480×270: 65 + 1217 draws); each light
//! draw re-rasterises its mesh and reshades one light, and the floor is touched by every light
//! (measured times: `docs/benchmarks.md`, `bench modes`).

mod light_pass;
pub mod pairs;
mod pairs_gpu;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use glam::Vec3;

use crate::mesh::MeshId;
use crate::render::forward::ForwardKey;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{self, ShaderDefs, ShaderSpec};
use crate::render::shadow::volume::native::NativeVolumes;
use crate::render::stages;
use crate::render::targets::HDR_FORMAT;
use pairs_gpu::pairs_buffer;

pub const MULTIPASS_WGSL: &str = include_str!("multipass.wgsl");
pub const RESOLVE_WGSL: &str = include_str!("resolve.wgsl");
/// f16 accumulators (layers); 4 × 8 B is the default limit of colour bytes per sample.
pub const ACCUMULATORS: usize = 4;

/// The WGSL of a permutation (`shadows`: the `SHADOWS` one, bind group 3).
pub fn source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    source_with(key, stages::with_shadows(ShaderDefs::empty(), shadows))
}

/// [`source`] with the frame's shadow features (`stages::shadow_features`: the lean build when
/// the frame allows it).
pub fn source_with(key: ForwardKey, shadow: ShaderDefs) -> ShaderSpec {
    let features = stages::with_shadow_features(key.features(), shadow);
    shaders::compose(MULTIPASS_WGSL, features)
}

/// The resolve pass's WGSL for `samples`-sample accumulators (`MSAA`: per-sample sums).
pub fn resolve_source(samples: u32) -> ShaderSpec {
    let features = ShaderDefs::empty().with_if(ShaderDefs::MSAA, samples > 1);
    shaders::compose(RESOLVE_WGSL, features)
}

pub fn label(key: ForwardKey, shadows: bool) -> String {
    let features = stages::with_shadows(key.features(), shadows);
    format!("forward-multi-pass[{}]", features.label())
}

/// A pipeline key: permutation, shadow features, MSAA samples, and whether the set has the
/// native volume lights' stencil-testing light pipelines (`FrameCtx::native_stencil`).
type PipelineKey = (ForwardKey, ShaderDefs, u32, bool);

#[derive(Clone)]
struct Pipelines {
    base: wgpu::RenderPipeline,
    /// One per accumulator (the only layer its write mask lets through).
    light: Vec<wgpu::RenderPipeline>,
    /// `light` with the native volume lights' depth-stencil state
    /// (`NativeVolumes::light_depth_stencil`); empty unless the key asks for them.
    light_stencil: Vec<wgpu::RenderPipeline>,
}

/// The accumulator layers and what reads them.
struct Accumulators {
    size: (u32, u32),
    samples: u32,
    /// The single-sample layers, or with MSAA the four multisampled accumulators.
    layers: Vec<wgpu::TextureView>,
    resolve_group: wgpu::BindGroup,
}

pub struct ForwardMultiPassMode {
    /// Accumulators the lights are spread over: [`ACCUMULATORS`] with
    /// `Workarounds::multipass_accumulators`, else 1, which is the HDR target itself.
    slots: usize,
    /// Group 2: the (draw, light) pairs.
    layout: wgpu::BindGroupLayout,
    pairs_buffer: wgpu::Buffer,
    group: wgpu::BindGroup,
    /// By permutation, shadow features (`stages::shadow_features`) and MSAA samples.
    pipelines: Variants<PipelineKey, Pipelines>,
    /// For 1 and 4 samples (a 2D array; four multisampled textures).
    resolve_layouts: [wgpu::BindGroupLayout; 2],
    /// By MSAA samples (1 built up front).
    resolve: Variants<u32, wgpu::RenderPipeline>,
    accumulators: Option<Accumulators>,
    /// Accumulator-major, then draw, then light.
    pairs: Vec<[u32; 2]>,
    /// Local AABBs by (mesh store, mesh).
    aabbs: HashMap<(u64, MeshId), (Vec3, Vec3)>,
    built: bool,
    /// Alpha-blended draws: one forward pass over every light after the resolve (additive
    /// per-light passes cannot blend "over").
    transparent: crate::render::forward::transparent::ForwardTransparent,
    /// This frame's plain, textured and resolve pipelines ([`ForwardMultiPassMode::select`]).
    chosen: Chosen,
}

type Set = Option<(Pipelines, bool)>;
type Chosen = (Set, Set, Option<wgpu::RenderPipeline>);

fn target(
    blend: Option<wgpu::BlendState>,
    write_mask: wgpu::ColorWrites,
) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format: HDR_FORMAT,
        blend,
        write_mask,
    })
}

impl ForwardMultiPassMode {
    pub fn new(
        device: &wgpu::Device,
        _layouts: &SharedLayouts,
        workarounds: crate::render::workarounds::Workarounds,
    ) -> Self {
        let slots = if workarounds.multipass_accumulators {
            ACCUMULATORS
        } else {
            1
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("multipass pairs layout"),
            entries: &[stages::storage_entry(0, wgpu::ShaderStages::VERTEX)],
        });
        let resolve_layout = |dimension, multisampled, count| {
            let entries: Vec<_> = (0..count)
                .map(|binding| wgpu::BindGroupLayoutEntry {
                    binding,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: dimension,
                        multisampled,
                    },
                    count: None,
                })
                .collect();
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("multipass resolve layout"),
                entries: &entries,
            })
        };
        let resolve_layouts = [
            resolve_layout(wgpu::TextureViewDimension::D2Array, false, 1),
            resolve_layout(wgpu::TextureViewDimension::D2, true, ACCUMULATORS as u32),
        ];
        let resolve = Variants::exact("multipass resolve");
        if slots > 1 {
            // Built up front (the mode's creation), as before.
            let (d, layouts) = (device.clone(), resolve_layouts.clone());
            resolve.build_now(1, move || Self::resolve_pipeline(&d, &layouts, 1));
        }
        let pairs_buffer = pairs_buffer(device, 4096);
        let group = Self::make_group(device, &layout, &pairs_buffer);
        Self {
            slots,
            layout,
            pairs_buffer,
            group,
            pipelines: Variants::new(
                "multipass",
                |k| k.0.features() | k.1,
                |c, k| (c.0.base_color_texture, c.2) == (k.0.base_color_texture, k.2),
            ),
            resolve_layouts,
            resolve,
            accumulators: None,
            pairs: Vec::new(),
            aabbs: HashMap::new(),
            built: false,
            transparent: Default::default(),
            chosen: Default::default(),
        }
    }

    fn resolve_pipeline(
        device: &wgpu::Device,
        layouts: &[wgpu::BindGroupLayout; 2],
        samples: u32,
    ) -> wgpu::RenderPipeline {
        let msaa = samples > 1;
        stages::fullscreen_pipeline_samples(
            device,
            "multipass resolve",
            resolve_source(samples),
            &[Some(&layouts[msaa as usize])],
            &[target(None, wgpu::ColorWrites::ALL)],
            samples,
        )
    }

    fn make_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        buffer: &wgpu::Buffer,
    ) -> wgpu::BindGroup {
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("multipass pairs"),
            layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: buffer.as_entire_binding(),
            }],
        })
    }

    /// The accumulator textures, once a frame was drawn (none without the workaround).
    pub fn screen_textures(&self) -> Vec<wgpu::Texture> {
        let mut textures: Vec<wgpu::Texture> = Vec::new();
        for view in self.accumulators.iter().flat_map(|a| &a.layers) {
            if !textures.contains(view.texture()) {
                textures.push(view.texture().clone());
            }
        }
        textures
    }

    fn ensure_accumulators(&mut self, device: &wgpu::Device, size: (u32, u32), samples: u32) {
        if self.accumulators.as_ref().map(|a| (a.size, a.samples)) == Some((size, samples)) {
            return;
        }
        let texture = |label, layers, samples| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: layers,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format: HDR_FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
        };
        let (layers, resolve_group) = if samples > 1 {
            let layers: Vec<_> = (0..ACCUMULATORS)
                .map(|_| {
                    texture("multipass msaa accumulator", 1, samples)
                        .create_view(&Default::default())
                })
                .collect();
            let views: Vec<&wgpu::TextureView> = layers.iter().collect();
            let group = crate::render::deferred::common::views_group(
                device,
                "multipass resolve",
                &self.resolve_layouts[1],
                &views,
            );
            (layers, group)
        } else {
            let texture = texture("multipass accumulators", ACCUMULATORS as u32, 1);
            let layers = (0..ACCUMULATORS as u32)
                .map(|i| {
                    texture.create_view(&wgpu::TextureViewDescriptor {
                        dimension: Some(wgpu::TextureViewDimension::D2),
                        base_array_layer: i,
                        array_layer_count: Some(1),
                        ..Default::default()
                    })
                })
                .collect();
            let array = texture.create_view(&wgpu::TextureViewDescriptor {
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            });
            let group = crate::render::deferred::common::views_group(
                device,
                "multipass resolve",
                &self.resolve_layouts[0],
                &[&array],
            );
            (layers, group)
        };
        self.accumulators = Some(Accumulators {
            size,
            samples,
            layers,
            resolve_group,
        });
    }

    /// The build of one key's base and light pipelines, to run on the compiling thread.
    fn pipelines_build(
        &self,
        ctx: &FrameCtx,
        (key, shadow, samples, native): PipelineKey,
    ) -> impl FnOnce() -> Pipelines + Send + 'static {
        let (device, layouts) = (ctx.device.clone(), ctx.layouts.clone());
        let (own, slots) = (self.layout.clone(), self.slots);
        move || {
            let shadows = !shadow.is_empty();
            let label = label(key, shadows);
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&label),
                source: source_with(key, shadow).wgpu_source(),
            });
            // Group 1 is the material layout for plain pipelines too (bound to a
            // placeholder): its draws alternate plain and textured pipelines, and a layout
            // change at 1 lost group 2 for the plain draws before the first textured one
            // (measured).
            let texture = Some(&layouts.material_texture);
            let groups = stages::shadowed_layouts(
                &[Some(&layouts.frame), texture, Some(&own)],
                shadows,
                &layouts,
            );
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(&label),
                bind_group_layouts: &groups,
                immediate_size: 0,
            });
            let make = |vs: &str, fs: &str, targets: &[Option<wgpu::ColorTargetState>], depth| {
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(&format!("{label} {fs}")),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some(vs),
                        compilation_options: Default::default(),
                        buffers: &[Some(crate::render::forward::vertex_layout())],
                    },
                    primitive: wgpu::PrimitiveState {
                        cull_mode: Some(wgpu::Face::Back),
                        ..Default::default()
                    },
                    depth_stencil: Some(depth),
                    multisample: wgpu::MultisampleState {
                        count: samples,
                        ..Default::default()
                    },
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(fs),
                        compilation_options: Default::default(),
                        targets,
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            };
            let base_depth = stages::depth_state(true, wgpu::CompareFunction::Greater);
            let lights = |depth: &wgpu::DepthStencilState| -> Vec<wgpu::RenderPipeline> {
                (0..slots)
                    .map(|slot| {
                        let targets: Vec<_> = (0..slots)
                            .map(|i| {
                                let mask = if i == slot {
                                    wgpu::ColorWrites::COLOR
                                } else {
                                    wgpu::ColorWrites::empty()
                                };
                                target(Some(stages::ADDITIVE), mask)
                            })
                            .collect();
                        make("vs_light", "fs_light", &targets, depth.clone())
                    })
                    .collect()
            };
            let light = lights(&stages::depth_state(false, wgpu::CompareFunction::Equal));
            let light_stencil = if native {
                let format = crate::render::shadow::volume::gpu::depth_stencil_format(&device);
                lights(&NativeVolumes::light_depth_stencil(format))
            } else {
                Vec::new()
            };
            Pipelines {
                base: make(
                    "vs_base",
                    "fs_base",
                    &[target(None, wgpu::ColorWrites::ALL)],
                    base_depth,
                ),
                light,
                light_stencil,
            }
        }
    }

    /// The base and light pipelines of `key`, or a ready superset while they compile.
    fn pipelines(&self, ctx: &FrameCtx, key: PipelineKey) -> Option<(Pipelines, bool)> {
        self.pipelines.get(ctx, key, self.pipelines_build(ctx, key))
    }

    /// The resolve pipeline for `samples` (exact: keyed by samples only).
    fn resolve(&self, ctx: &FrameCtx, samples: u32) -> Option<wgpu::RenderPipeline> {
        let (device, layouts) = (ctx.device.clone(), self.resolve_layouts.clone());
        let build = move || Self::resolve_pipeline(&device, &layouts, samples);
        self.resolve.pipeline(ctx, samples, build)
    }

    /// Background compilation of [`pipeline_fallback::warm_keys`] (1×, as `ForwardMode`).
    fn warm(&self, ctx: &FrameCtx, textured: bool) {
        let keys = pipeline_fallback::warm_keys(ctx, textured).map(|(k, f)| (k, f, 1, false));
        self.pipelines
            .warm_once(ctx, keys, |key| self.pipelines_build(ctx, key));
    }

    /// Whether the exact multisampled pipelines of this frame are ready (requests them).
    fn msaa_ready(&self, ctx: &FrameCtx, shadow: ShaderDefs, textured: bool) -> bool {
        let samples = ctx.msaa_samples;
        let mut ready = self.slots == 1 || {
            let (device, layouts) = (ctx.device.clone(), self.resolve_layouts.clone());
            let build = move || Self::resolve_pipeline(&device, &layouts, samples);
            self.resolve.ready(ctx, samples, build)
        };
        for t in [false, textured] {
            let key = (
                pipeline_variants::forward_key(ctx, t),
                shadow,
                samples,
                false,
            );
            ready &= self
                .pipelines
                .ready(ctx, key, self.pipelines_build(ctx, key));
        }
        ready
    }

    /// The frame's variant choice, before any pass is recorded: the MSAA switch-over, the
    /// plain and textured pipeline sets (the lean shadow build when the frame allows it), the
    /// resolve's, the warm set, and the report's `pipeline_key` and stand-in count.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let shadow = stages::shadow_features(ctx);
        let any_textured = ctx.any_textured();
        pipeline_variants::msaa_until_ready(ctx, |ctx| self.msaa_ready(ctx, shadow, any_textured));
        let samples = ctx.msaa_samples;
        let native = ctx.native_stencil && samples == 1;
        let key = pipeline_variants::forward_key(ctx, false);
        let plain = self.pipelines(ctx, (key, shadow, samples, native));
        let textured = any_textured
            .then(|| {
                let key = pipeline_variants::forward_key(ctx, true);
                self.pipelines(ctx, (key, shadow, samples, native))
            })
            .flatten();
        self.warm(ctx, any_textured);
        pipeline_variants::count(ctx, [&plain, &textured]);
        ctx.report.pipeline_key = label(key, !shadow.is_empty());
        let resolve = (self.slots > 1)
            .then(|| self.resolve(ctx, samples))
            .flatten();
        self.chosen = (plain, textured, resolve);
        self.transparent.select(ctx);
    }

    /// The frame, with the pipelines [`ForwardMultiPassMode::select`] chose:
    /// 1. `base`: every mesh, emitted + ambient, into accumulator 0; writes depth;
    /// 2. `lights`: one additive draw per (mesh, light touching it) into accumulator
    ///    `light mod 4`, depth `Equal`, no write (multisampled with MSAA);
    /// 3. `resolve`: the accumulators' sum into HDR (with MSAA per sample, into the MSAA HDR
    ///    target resolved into HDR);
    /// 4. `transparent`: alpha-blended meshes, forward over every light, back to front.
    ///
    /// Without `Workarounds::multipass_accumulators` the one "accumulator" is the HDR target
    /// (through the MSAA target with MSAA) and there is no `resolve`.
    ///
    /// The pairs are built before (`prepare`, from `Modes::prepare`).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let (plain, textured, resolve) = std::mem::take(&mut self.chosen);
        let direct = self.slots == 1;
        if !direct {
            self.ensure_accumulators(ctx.device, ctx.size(), ctx.msaa_samples);
        }
        // A pipeline that failed to compile (reported): nothing drawn.
        let Some((plain, _)) = plain else {
            return;
        };
        let textured = textured.map(|(p, _)| p);
        // Native volume lights, when the chosen sets have their pipelines (a stand-in without
        // them draws those lights through the mask, which then reads 1: unshadowed).
        let native = Some(ctx.native).filter(|n| {
            n.any()
                && !plain.light_stencil.is_empty()
                && textured
                    .as_ref()
                    .is_none_or(|t| !t.light_stencil.is_empty())
        });
        let acc = self.accumulators.as_ref().filter(|_| !direct);
        let hdr = [false, true].map(|clear| stages::hdr_attachment(ctx, clear));
        let layer = |i: usize, clear: bool| {
            let Some(acc) = acc else {
                return Some(hdr[clear as usize].clone());
            };
            Some(pass::color(
                &acc.layers[i],
                clear.then_some(wgpu::Color::BLACK),
            ))
        };

        let group = &self.group;
        let bind = |pass: &mut wgpu::RenderPass<'_>, ctx: &FrameCtx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            if let Some(p) = ctx.assets.placeholder_material() {
                pass.set_bind_group(1, p, &[]); // keeps slot 1 bound: see `placeholder_material`
            }
            stages::bind_shadows(pass, ctx);
            pass.set_bind_group(2, group, &[]);
        };
        let base = [layer(0, true)];
        let depth = Some(stages::depth_attachment(ctx, true));
        pass::render(
            ctx,
            encoder,
            RenderPassSpec::new("base", &base, depth),
            |pass, ctx| {
                bind(pass, ctx);
                stages::draw_meshes(pass, ctx, &plain.base, textured.as_ref().map(|t| &t.base))
            },
        );

        let attachments: Vec<_> = (0..self.slots).map(|i| layer(i, i > 0)).collect();
        let depth = Some(stages::depth_attachment(ctx, false));
        let pairs = &self.pairs;
        let sets = (&plain, textured.as_ref());
        let spec = RenderPassSpec::new("lights", &attachments, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            bind(pass, ctx);
            let keep = |l: u32| native.is_none_or(|n| !n.has(l));
            light_pass::draw_pairs(pass, ctx, pairs, sets, light_pass::Kind::Light, &keep)
        });
        if native.is_some() {
            let loaded: Vec<_> = (0..self.slots).map(|i| layer(i, false)).collect();
            light_pass::record_native(ctx, encoder, &loaded, pairs, sets, &bind);
        }

        if let (Some(resolve), Some(acc)) = (&resolve, acc) {
            stages::record_fullscreen_to_hdr(
                ctx,
                encoder,
                "resolve",
                resolve,
                &acc.resolve_group,
                false,
            );
        }
        crate::render::sky::record_sky(ctx, encoder);
        self.transparent.record(ctx, encoder);
    }
}
