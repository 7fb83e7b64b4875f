//! `TiledDeferredMode`: G-buffer (MRT), one compute pass that culls per tile and shades the
//! tile's pixels, then a copy of the result into the HDR target.

use crate::light::LightKinds;
use crate::render::deferred::common::views_group;
use crate::render::forward::ForwardKey;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::gpu_types::{GpuLight, GpuView};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_fallback;
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;
use crate::render::targets::HDR_FORMAT;

use super::cull::{self, BLIT, GBUFFER, TILED_DEFERRED, TileCuller};

#[path = "deferred_pipelines.rs"]
mod pipelines;
use pipelines::ShadeKey;

/// Base colour + metallic. `Rgba16Float`, not `Rgba8UnormSrgb`: the 8-bit sRGB quantization of
/// base colour (up to ≈ 0.5 % per channel) alone gave FLIP mean 0.0125 against `Forward` on the
/// showcase (0.0061 on many_lights_256), over the 0.005 bound; with `Rgba16Float` 0.0017.
pub const BASE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

/// Size-dependent textures: G-buffer (base+metallic, normal+roughness+reflectance) and the
/// compute pass's output. 24 B/px (8 + 8 + 8), e.g. 12.4 MB at 960×540.
struct Textures {
    size: (u32, u32),
    base: wgpu::TextureView,
    normal: wgpu::TextureView,
    /// The compute pass's output (bound through the groups below).
    lit: wgpu::Texture,
    /// The bind groups: compute group 2 (reads the HDR target it was made for) and the copy's.
    hdr: wgpu::Texture,
    shade_group: wgpu::BindGroup,
    blit_group: wgpu::BindGroup,
    /// The G-buffer debug views' read (base, normal, depth; fragment stage).
    debug_group: wgpu::BindGroup,
}

/// This mode's compute-visible copies of the view uniform and lights (the shared frame group
/// is vertex/fragment only). Lights are rewritten only when they changed.
struct FrameCopy {
    view: wgpu::Buffer,
    lights: wgpu::Buffer,
    group: wgpu::BindGroup,
    /// The same plus the shaping records, IES atlas and cookies (bindings 3–5), for frames
    /// with shaped lights, tagged with the `ShapingGpu::generation` it was made for.
    shaped: Option<(u64, wgpu::BindGroup)>,
    stale: bool,
}

pub struct TiledDeferredMode {
    culler: TileCuller,
    frame_layout: wgpu::BindGroupLayout,
    /// `frame_layout` + shaping bindings 3–5 (`LIGHT_SHAPING` permutations only).
    shaped_frame_layout: wgpu::BindGroupLayout,
    shade_layout: wgpu::BindGroupLayout,
    blit_layout: wgpu::BindGroupLayout,
    frame: Option<FrameCopy>,
    textures: Option<Textures>,
    /// By permutation (its unlit kinds) and whether the frame has shadows.
    gbuffer_pipelines: Variants<(ForwardKey, bool), wgpu::RenderPipeline>,
    /// By light kinds, shadow features (`stages::shadow_features`) and instrumentation.
    /// With whether each binds the shaped frame layout.
    shade_pipelines: Variants<ShadeKey, (wgpu::ComputePipeline, bool)>,
    /// Light evaluations of the `COUNT_EVALS` permutation (group 2, binding 5).
    counter: stages::EvalCounter,
    blit: wgpu::RenderPipeline,
    /// Alpha-blended draws: tiled forward with lists culled from the camera (built on the
    /// first frame that has them).
    transparent: Option<super::forward::TransparentTiles>,
    debug_layout: wgpu::BindGroupLayout,
    debug: crate::render::deferred::debug::GBufferDebug,
    /// This frame's G-buffer pipelines and shading pipeline (`.1`: built for the shaped frame
    /// group), chosen by [`TiledDeferredMode::select`].
    chosen: (
        pipeline_variants::Chosen,
        Option<((wgpu::ComputePipeline, bool), bool)>,
    ),
}

/// The tiled G-buffer pass's WGSL (only the unlit kinds matter: ambient, environment,
/// volumes; `SHADOWS`: group 3).
pub fn gbuffer_source(key: ForwardKey, shadows: bool) -> ShaderSpec {
    cull::compose(GBUFFER, stages::with_shadows(key.features(), shadows))
}

/// The cull + shade compute pass's WGSL (`SHADOWS`: group 3).
pub fn shade_source(kinds: LightKinds, shadows: bool) -> ShaderSpec {
    shade_source_with(kinds, shadows, false)
}

/// [`shade_source`], with `COUNT_EVALS` (the benchmark's light-evaluation counter).
pub fn shade_source_with(kinds: LightKinds, shadows: bool, count: bool) -> ShaderSpec {
    let f = stages::with_shadows(stages::light_features(shade_kinds(kinds)), shadows);
    cull::compose(TILED_DEFERRED, stages::with_counting(f, count))
}

/// The compute pass's WGSL as its pipeline cache builds it: the frame's `kinds` (of which
/// `shade_kinds` matter), shadow defs and instrumentation.
pub fn shade_pipeline_source(
    kinds: LightKinds,
    shadow: ShaderDefs,
    count: stages::Instrument,
) -> ShaderSpec {
    let f = stages::with_shadow_features(stages::light_features(shade_kinds(kinds)), shadow);
    cull::compose(TILED_DEFERRED, count.apply(f))
}

/// The kinds the compute pass evaluates: the per-light ones with their IES / cookies (its
/// group 0 then has bindings 3–5); the unlit term (ambient, environment, volumes) comes from
/// the G-buffer pass through the HDR target.
fn shade_kinds(kinds: LightKinds) -> LightKinds {
    kinds.lights_only()
}

impl TiledDeferredMode {
    /// The G-buffer and the lit texture, once a frame was drawn.
    pub fn screen_textures(&self) -> Vec<wgpu::Texture> {
        self.textures
            .iter()
            .flat_map(|t| {
                [
                    t.base.texture().clone(),
                    t.normal.texture().clone(),
                    t.lit.clone(),
                ]
            })
            .collect()
    }

    /// The `COUNT_EVALS` counter (`Renderer::light_evaluations`).
    pub fn eval_counter(&self) -> &stages::EvalCounter {
        &self.counter
    }

    pub fn new(device: &wgpu::Device, _layouts: &SharedLayouts) -> Self {
        let c = wgpu::ShaderStages::COMPUTE;
        let float = wgpu::TextureSampleType::Float { filterable: false };
        let layout = |label, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let frame_entries = [
            cull::layout_entry(0, c, cull::uniform_ty()),
            cull::layout_entry(1, c, cull::storage_ty(true)),
        ];
        let frame_layout = layout("tiled deferred frame layout", &frame_entries);
        let mut shaped_entries = frame_entries.to_vec();
        shaped_entries.extend(crate::render::shaping::light_layout_entries(c));
        let shaped_frame_layout = layout("tiled deferred shaped frame layout", &shaped_entries);
        let shade_layout = layout(
            "tiled deferred g-buffer layout",
            &[
                cull::layout_entry(0, c, cull::texture_ty(float)),
                cull::layout_entry(1, c, cull::texture_ty(float)),
                cull::layout_entry(2, c, cull::texture_ty(float)),
                cull::layout_entry(
                    3,
                    c,
                    wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: HDR_FORMAT,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                ),
                cull::layout_entry(4, c, cull::storage_ty(false)),
                cull::layout_entry(5, c, cull::storage_ty(false)),
            ],
        );
        let blit_layout = layout(
            "tiled deferred copy layout",
            &[cull::layout_entry(
                0,
                wgpu::ShaderStages::FRAGMENT,
                cull::texture_ty(float),
            )],
        );
        let debug_layout = {
            use crate::render::deferred::common::load_entry;
            layout(
                "tiled deferred g-buffer debug layout",
                &[
                    load_entry(0, float),
                    load_entry(1, float),
                    load_entry(2, wgpu::TextureSampleType::Depth),
                ],
            )
        };
        let blit = stages::fullscreen_pipeline(
            device,
            "tiled deferred copy",
            cull::compose(BLIT, ShaderDefs::empty()),
            &[Some(&blit_layout)],
            &[Some(HDR_FORMAT.into())],
        );
        Self {
            culler: TileCuller::new(device),
            frame_layout,
            shaped_frame_layout,
            shade_layout,
            blit_layout,
            frame: None,
            textures: None,
            gbuffer_pipelines: Variants::new(
                "tiled g-buffer",
                |k| stages::with_shadows(k.0.features(), k.1),
                |c, k| c.0.base_color_texture == k.0.base_color_texture,
            ),
            // A shaped stand-in needs a shaped frame (its group exists only then); the pass
            // binds the frame layout the pipeline was built for.
            shade_pipelines: Variants::new(
                "tile cull + shade",
                |k| stages::with_shadow_features(stages::light_features(k.0), k.1),
                |c, k| c.2 == k.2 && (!c.0.light_bindings() || k.0.light_bindings()),
            ),
            counter: stages::EvalCounter::new(device),
            blit,
            transparent: None,
            debug_layout,
            debug: Default::default(),
            chosen: Default::default(),
        }
    }

    /// Uploads the view (every frame) and the lights (when changed) into this mode's copies.
    fn upload_frame(&mut self, ctx: &FrameCtx) {
        let lights = &ctx.prepared.lights;
        let bytes = (std::mem::size_of_val(lights.as_slice()) as u64)
            .max(64 * size_of::<GpuLight>() as u64);
        if self.frame.as_ref().is_none_or(|f| f.lights.size() < bytes) {
            let u = wgpu::BufferUsages::COPY_DST;
            let view = cull::buffer(
                ctx.device,
                "tiled deferred view",
                size_of::<GpuView>() as u64,
                wgpu::BufferUsages::UNIFORM | u,
            );
            let lights = cull::buffer(
                ctx.device,
                "tiled deferred lights",
                bytes.next_power_of_two(),
                wgpu::BufferUsages::STORAGE | u,
            );
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tiled deferred frame"),
                layout: &self.frame_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: view.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: lights.as_entire_binding(),
                    },
                ],
            });
            self.frame = Some(FrameCopy {
                view,
                lights,
                group,
                shaped: None,
                stale: true,
            });
        }
        let frame = self.frame.as_mut().expect("frame copy was just made");
        let generation = ctx.shaping.generation();
        if shade_kinds(ctx.kinds()).light_bindings()
            && frame.shaped.as_ref().is_none_or(|(g, _)| *g != generation)
        {
            let mut entries = vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: frame.view.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: frame.lights.as_entire_binding(),
                },
            ];
            entries.extend(ctx.shaping.light_entries());
            let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("tiled deferred shaped frame"),
                layout: &self.shaped_frame_layout,
                entries: &entries,
            });
            frame.shaped = Some((generation, group));
        }
        let v = ctx.input.view;
        let (w, h) = (ctx.size().0 as f32, ctx.size().1 as f32);
        let gpu_view = GpuView {
            clip_from_world: v.clip_from_world.to_cols_array_2d(),
            world_from_clip: v.clip_from_world.inverse().to_cols_array_2d(),
            camera_position: v.position.as_vec3().to_array(),
            exposure: v.exposure,
            ambient: ctx.input.lights.ambient_nits.to_array(),
            light_count: lights.len() as u32,
            viewport: [w, h, 1.0 / w, 1.0 / h],
        };
        ctx.queue
            .write_buffer(&frame.view, 0, bytemuck::bytes_of(&gpu_view));
        if (ctx.input.lights_changed || frame.stale) && !lights.is_empty() {
            ctx.queue
                .write_buffer(&frame.lights, 0, bytemuck::cast_slice(lights));
        }
        frame.stale = false;
    }

    fn ensure_textures(&mut self, ctx: &FrameCtx) {
        let size = ctx.size();
        if self
            .textures
            .as_ref()
            .is_some_and(|t| t.size == size && t.hdr == ctx.targets.hdr)
        {
            return;
        }
        let make = |label, format, usage: wgpu::TextureUsages| {
            ctx.device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: size.0,
                        height: size.1,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: usage | wgpu::TextureUsages::TEXTURE_BINDING,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let rt = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let base = make("tiled g-buffer base+metallic", BASE_FORMAT, rt);
        let normal = make(
            "tiled g-buffer normal+roughness+reflectance",
            NORMAL_FORMAT,
            rt,
        );
        let lit = make(
            "tiled deferred lit",
            HDR_FORMAT,
            wgpu::TextureUsages::STORAGE_BINDING,
        );
        let view = wgpu::BindingResource::TextureView;
        let overflow = self.culler.overflow.buffer.as_entire_binding();
        let shade_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("tiled deferred g-buffer"),
            layout: &self.shade_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: view(&base),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: view(&normal),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: view(&ctx.targets.hdr_view),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: view(&lit),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: overflow,
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: self.counter.buffer.as_entire_binding(),
                },
            ],
        });
        let blit_group = views_group(
            ctx.device,
            "tiled deferred copy",
            &self.blit_layout,
            &[&lit],
        );
        let debug_group = views_group(
            ctx.device,
            "tiled deferred g-buffer debug",
            &self.debug_layout,
            &[&base, &normal, &ctx.targets.depth_view],
        );
        self.textures = Some(Textures {
            size,
            base,
            normal,
            lit: lit.texture().clone(),
            hdr: ctx.targets.hdr.clone(),
            shade_group,
            blit_group,
            debug_group,
        });
    }

    /// The frame's variant choice, before any pass is recorded: the plain and textured
    /// G-buffer pipelines, the tile cull + shade pipeline (the lean shadow build when the
    /// frame allows it), the warm set, the stand-in count and, when both passes can run, the
    /// report's `pipeline_key`.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let key = ForwardKey {
            kinds: ctx.kinds(),
            base_color_texture: false,
        };
        let shadows = ctx.shadowed();
        let plain = self.gbuffer_pipeline(ctx, key, shadows);
        let textured = ctx
            .any_textured()
            .then(|| self.gbuffer_pipeline(ctx, pipeline_variants::forward_key(ctx, true), shadows))
            .flatten();
        // The lean shadow build when the frame allows it.
        let shade = self.shade_pipeline(
            ctx,
            key.kinds,
            stages::shadow_features(ctx),
            stages::Instrument::of(ctx),
        );
        self.warm(ctx);
        pipeline_variants::count(ctx, [&plain, &textured]);
        pipeline_variants::count(ctx, [&shade]);
        if plain.is_some() && shade.is_some() {
            ctx.report.pipeline_key =
                key.label_shadowed(shadows)
                    .replacen("forward", "tiled-deferred", 1);
        }
        self.chosen = (pipeline_variants::Chosen { plain, textured }, shade);
        if ctx.any_transparent() {
            self.transparent
                .get_or_insert_with(|| super::forward::TransparentTiles::new(ctx.device))
                .select(ctx);
        }
        self.debug.select(ctx, &self.debug_layout, false);
    }

    /// The frame, with the pipelines [`TiledDeferredMode::select`] chose:
    /// 1. `tiled g-buffer`: meshes → base+metallic, normal+roughness+reflectance, depth, and
    ///    exposed emitted + ambient radiance into the HDR target (MRT);
    /// 2. `tile cull + shade` (compute): per 16×16 tile, cull the punctual lights into
    ///    workgroup memory, then shade the tile's pixels (HDR + lights, each times its shadow
    ///    visibility on receivers when the frame has shadows) → lit texture;
    /// 3. `tiled deferred copy`: lit texture → HDR target (full-screen triangle);
    /// 4. `transparent tile cull` + `transparent` (only with alpha-blended draws): tiled
    ///    forward over lists culled from the camera (`forward::TransparentTiles`).
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        self.upload_frame(ctx);
        self.ensure_textures(ctx);
        let (chosen, shade) = std::mem::take(&mut self.chosen);
        // A pipeline that failed to compile (reported): nothing drawn.
        let (Some((plain, _)), Some((shade, _))) = (chosen.plain, shade) else {
            return;
        };
        let textured = chosen.textured.map(|(t, _)| t);
        self.counter.begin(ctx, encoder);
        let textures = self.textures.as_ref().expect("textures were just made");

        let clear = |view| pass::color(view, Some(wgpu::Color::TRANSPARENT));
        let color = [
            Some(stages::hdr_attachment(ctx, true)),
            Some(clear(&textures.base)),
            Some(clear(&textures.normal)),
        ];
        let depth = Some(stages::depth_attachment(ctx, true));
        let spec = RenderPassSpec::new("tiled g-buffer", &color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            stages::draw_meshes(pass, ctx, &plain, textured.as_ref())
        });

        self.culler.overflow.begin(ctx.device, encoder);
        let lights = &ctx.prepared.lights;
        let inputs = self
            .culler
            .prepare(
                ctx.device,
                ctx.queue,
                ctx.input.view,
                lights,
                &ctx.targets.depth,
            )
            .clone();
        let frame = self.frame.as_ref().expect("uploaded");
        let (shade, shaped) = shade;
        let frame_group = match &frame.shaped {
            Some((_, g)) if shaped => g,
            _ => &frame.group,
        };
        let tiles = self.culler.tiles;
        pass::compute(ctx, encoder, "tile cull + shade", |pass, ctx| {
            pass.set_pipeline(&shade);
            pass.set_bind_group(0, frame_group, &[]);
            pass.set_bind_group(1, &inputs, &[]);
            pass.set_bind_group(2, &textures.shade_group, &[]);
            if let Some(s) = ctx.shadow {
                pass.set_bind_group(crate::render::shadow::GROUP, s.group, &[]);
            }
            pass.dispatch_workgroups(tiles.0, tiles.1, 1);
        });
        self.culler.overflow.end(encoder);
        ctx.report.light_list_overflow = self.culler.overflow.last;

        stages::record_fullscreen_to_hdr(
            ctx,
            encoder,
            "tiled deferred copy",
            &self.blit,
            &textures.blit_group,
            true,
        );
        crate::render::sky::record_sky(ctx, encoder);
        if let Some(transparent) = self.transparent.as_mut().filter(|_| ctx.any_transparent()) {
            transparent.record(ctx, encoder);
        }
        // 5. `gbuffer debug` (only with a G-buffer `DebugView`).
        let textures = self.textures.as_ref().expect("textures exist");
        self.debug.record(ctx, encoder, &textures.debug_group);
    }
}
