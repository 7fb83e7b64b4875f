//! Deferred shading: a G-buffer pass stores each pixel's surface, then one light volume per
//! light shades the pixels it covers, with the same `shade_*` functions as Forward.
//! Cost O(m + n) draws (m meshes, one instanced volume draw per light kind); shading
//! O(Σ pixels covered per light) instead of Forward's O(pixels × lights).
//!
//! Consumes the frame bind group (view, lights, draws), GPU meshes and textures; produces
//! exposed HDR radiance in the HDR target and reverse-Z depth in the shared depth buffer.
//!
//! Targets (size-dependent: recreated when the target size changes, released with the mode):
//! | target | format | contents | B/px |
//! | --- | --- | --- | --- |
//! | RT0 | `Rgba16Float` | base colour rgb, metallic | 8 |
//! | RT1 | `Rgba16Float` | octahedral world normal xy, perceptual roughness, reflectance (its sign: receives shadows, `receives.inc.wgsl`) | 8 |
//! | depth | `Depth32Float` (shared) | reverse-Z depth; world position from `world_from_clip` | 4 |
//! | HDR | `Rgba16Float` (shared) | MRT 2: exposed emitted + ambient radiance, then + lights | 8 |
//! | remainder | `Rgba16Float` | MRT 3: the split sums' small parts (`split_sum.inc.wgsl`); only with `Workarounds::deferred_remainder` | 8 |
//!
//! 20 B/px of G-buffer proper (RT0 + RT1 + depth) + 8 B/px remainder; the G-buffer pass writes
//! 36 B/px, each light fragment reads 20 B/px and blends 16. The remainder target (and the
//! resolve) exist only where `Workarounds::deferred_remainder` is on (`render::workarounds`: an
//! adapter whose f16 blends truncate); without it the `NO_REMAINDER` permutations add the
//! whole sums into HDR (28 B/px, the light fragments blend 8). Ambient has no pass of its own: it
//! is part of `unlit_radiance`, written by the G-buffer pass, so the light passes only add.
//! The environment light and irradiance volumes are unlit too (`diffuse_irradiance` at the
//! mesh's own position and normal, so no G-buffer rounding enters them): the G-buffer pass's
//! permutation adds them. Cookies and IES are per light: the light-volume modules add the
//! shaping factor their kind can have (`VolumeDraw::shaping_of`).
//!
//! Why not 4-byte `Rgba8UnormSrgb` for RT0: its rounding of the base colour alone measured FLIP
//! 0.0096 (showcase) and 0.0061 (many_lights_256) against Forward, over the 0.005 of
//! `tests/modes.rs`; `Rgba16Float` (values rounded to the nearest f16 in the shader, as this
//! adapter's stores truncate) leaves 0.0010 / 0.0020. Why the remainder target: the adapter
//! truncates every f16 blend result, so n additive lights lose ~n/2 ulp (−0.12 % mean, FLIP 0.006
//! on many_lights_256); the split keeps the HDR sum exact and adds the remainder once.
//!
//! Measured against Forward (tests/modes.rs, lavapipe): showcase FLIP mean 0.00095, HDR rel
//! p99 0.00068; many_lights_256 0.00199 / 0.00080. Against the unshadowed CPU reference
//! (showcase 192×128, edges masked) 0.0043 / 0.0013, Forward's own being 0.0042 / 0.0011.

pub(crate) mod common;
pub mod debug;
pub(crate) mod volumes;

#[cfg(test)]
pub(crate) mod tests;

use crate::light::LightKinds;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::gpu_types::GpuLight;
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;
use crate::render::targets::HDR_FORMAT;
use common::*;
use volumes::LightVolumes;

pub const GBUFFER_SOURCE: &str = include_str!("deferred_gbuffer.wgsl");
/// The light pass with the shared light-volume entry points appended (see there).
pub const LIGHT_SOURCE: &str = concat!(
    include_str!("deferred_light.wgsl"),
    include_str!("light_volume_entries.wgsl")
);
pub const RESOLVE_SOURCE: &str = include_str!("deferred_resolve.wgsl");
/// RT0: base colour + metallic.
pub const BASE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// RT1: octahedral normal, perceptual roughness, reflectance.
pub const NORMAL_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The remainder target of the split sums (`split_sum.inc.wgsl`).
pub const LO_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The feature of the G-buffer and light shaders without the remainder target (whole sums
/// into HDR, no resolve): adapters whose f16 blends round (`Workarounds::deferred_remainder`).
pub const NO_REMAINDER: ShaderDefs = ShaderDefs::NO_REMAINDER;

/// Which permutation of the G-buffer shader to build: of the kinds only the unlit ones
/// (`LightKinds::unlit_only`: ambient, environment, irradiance volumes) affect it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct GBufferKey {
    pub unlit: LightKinds,
    pub base_color_texture: bool,
    /// `SHADOWS`: the receives-shadows bit is read from group 3 and stored in RT1's sign.
    pub shadows: bool,
    /// [`NO_REMAINDER`]: no remainder target (`Workarounds::deferred_remainder` off).
    pub no_remainder: bool,
}

impl GBufferKey {
    pub fn all() -> Vec<GBufferKey> {
        let unlit = unlit_kinds_to_validate();
        (0..8u32)
            .flat_map(|b| {
                unlit.iter().map(move |&unlit| GBufferKey {
                    unlit,
                    base_color_texture: b & 1 != 0,
                    shadows: b & 2 != 0,
                    no_remainder: b & 4 != 0,
                })
            })
            .collect()
    }

    pub fn features(&self) -> ShaderDefs {
        let mut f = stages::with_shadows(stages::light_features(self.unlit), self.shadows);
        if self.base_color_texture {
            f.insert(ShaderDefs::BASE_COLOR_TEXTURE);
        }
        if self.no_remainder {
            f.insert(NO_REMAINDER);
        }
        f
    }

    pub fn source(&self) -> ShaderSpec {
        volumes::compose(GBUFFER_SOURCE, self.features())
    }
}

/// The distinct unlit permutations (for validation): none, ambient, each environment mode,
/// a volume, and everything.
pub fn unlit_kinds_to_validate() -> Vec<LightKinds> {
    let mut v: Vec<LightKinds> = vec![
        LightKinds::default(),
        LightKinds {
            ambient: true,
            ..Default::default()
        },
    ];
    v.extend(
        crate::render::shaping::validation_kinds()
            .into_iter()
            .map(LightKinds::unlit_only),
    );
    v.dedup();
    v
}

/// The light pass's WGSL for one light-kind feature set.
pub fn light_source(features: ShaderDefs) -> ShaderSpec {
    volumes::compose(LIGHT_SOURCE, features)
}

/// [`light_source`] with [`NO_REMAINDER`]: the whole sum into HDR.
pub fn light_source_no_remainder(features: ShaderDefs) -> ShaderSpec {
    volumes::compose(LIGHT_SOURCE, features | NO_REMAINDER)
}

/// The size-dependent textures and the bind group (group 1) the light pass reads them through.
struct GBuffer {
    /// The shared depth texture the group binds (the renderer recreates it on resize).
    depth: wgpu::Texture,
    size: (u32, u32),
    base: wgpu::TextureView,
    normal: wgpu::TextureView,
    /// The remainder target and the resolve's read of it (with `deferred_remainder` only).
    lo: Option<(wgpu::TextureView, wgpu::BindGroup)>,
    group: wgpu::BindGroup,
}

/// The build of one G-buffer pipeline, to run on the compiling thread.
fn gbuffer_build(
    device: &wgpu::Device,
    layouts: &SharedLayouts,
    key: GBufferKey,
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts) = (device.clone(), layouts.clone());
    move || {
        let with_texture = [Some(&layouts.frame), Some(&layouts.material_texture)];
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let base = if key.base_color_texture {
            &with_texture[..]
        } else {
            &with_texture[..1]
        };
        let groups = stages::shadowed_layouts(base, key.shadows, &layouts);
        let mut targets = vec![
            target(BASE_FORMAT),
            target(NORMAL_FORMAT),
            target(HDR_FORMAT),
        ];
        if !key.no_remainder {
            targets.push(target(LO_FORMAT));
        }
        stages::mesh_pipeline(
            &device,
            stages::MeshPipelineDesc {
                label: &format!("deferred gbuffer {:?}", key.features()),
                source: key.source(),
                layouts: &groups,
                fragment: Some("fs_main"),
                targets: &targets,
                depth: Some(stages::depth_state(true, wgpu::CompareFunction::Greater)),
                cull: Some(wgpu::Face::Back),
            },
        )
    }
}

/// The G-buffer keys worth compiling in the background after the mode's first frame: the
/// frame's with and without shadows (a first shadowed light), plain and textured.
fn gbuffer_warm(key: GBufferKey) -> impl Iterator<Item = GBufferKey> {
    [false, true].into_iter().flat_map(move |shadows| {
        [false, true].map(|base_color_texture| GBufferKey {
            shadows,
            base_color_texture,
            ..key
        })
    })
}

pub struct DeferredMode {
    gbuffer_layout: wgpu::BindGroupLayout,
    gbuffer_pipelines: Variants<GBufferKey, wgpu::RenderPipeline>,
    volumes: LightVolumes,
    resolve_layout: wgpu::BindGroupLayout,
    resolve: wgpu::RenderPipeline,
    gbuffer: Option<GBuffer>,
    /// `Workarounds::deferred_remainder`: the split sums, their remainder target and resolve.
    remainder: bool,
    /// Alpha-blended draws: forward over every light after the resolve.
    transparent: crate::render::forward::transparent::ForwardTransparent,
    /// The G-buffer debug views.
    debug: debug::GBufferDebug,
    /// This frame's G-buffer pipelines ([`DeferredMode::select`]).
    chosen: pipeline_variants::Chosen,
}

impl DeferredMode {
    pub fn new(
        device: &wgpu::Device,
        layouts: &SharedLayouts,
        workarounds: crate::render::workarounds::Workarounds,
    ) -> Self {
        let remainder = workarounds.deferred_remainder;
        let gbuffer_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deferred G-buffer layout"),
            entries: &[
                load_entry(0, wgpu::TextureSampleType::Float { filterable: false }),
                load_entry(1, wgpu::TextureSampleType::Float { filterable: false }),
                load_entry(2, wgpu::TextureSampleType::Depth),
            ],
        });
        let (compose, targets) = if remainder {
            (
                light_source as fn(ShaderDefs) -> ShaderSpec,
                vec![additive(HDR_FORMAT), additive(LO_FORMAT)],
            )
        } else {
            (light_source_no_remainder as _, vec![additive(HDR_FORMAT)])
        };
        let volumes = LightVolumes::new(
            device,
            "deferred lights",
            compose,
            &[Some(&layouts.frame), Some(&gbuffer_layout)],
            &layouts.shadow,
            targets,
        );
        let resolve_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deferred resolve layout"),
            entries: &[load_entry(
                0,
                wgpu::TextureSampleType::Float { filterable: false },
            )],
        });
        let resolve = stages::fullscreen_pipeline(
            device,
            "deferred resolve",
            crate::render::shaders::compose(RESOLVE_SOURCE, ShaderDefs::empty()),
            &[Some(&resolve_layout)],
            &[additive(HDR_FORMAT)],
        );
        Self {
            gbuffer_layout,
            gbuffer_pipelines: Variants::new("deferred gbuffer", GBufferKey::features, |c, k| {
                (c.base_color_texture, c.no_remainder) == (k.base_color_texture, k.no_remainder)
            }),
            volumes,
            resolve_layout,
            resolve,
            gbuffer: None,
            remainder,
            transparent: Default::default(),
            debug: Default::default(),
            chosen: Default::default(),
        }
    }

    /// The G-buffer pipeline of `key`, or a ready stand-in while it compiles (only an
    /// `AMBIENT` superset can: every other G-buffer def must match).
    fn gbuffer_pipeline(
        &self,
        ctx: &FrameCtx,
        key: GBufferKey,
    ) -> Option<(wgpu::RenderPipeline, bool)> {
        self.gbuffer_pipelines
            .get(ctx, key, gbuffer_build(ctx.device, ctx.layouts, key))
    }

    /// (Re)creates the G-buffer when the target size (or the shared depth texture) changed.
    fn ensure_gbuffer(&mut self, ctx: &FrameCtx) {
        let fresh = |g: &GBuffer| g.size == ctx.size() && g.depth == ctx.targets.depth;
        if self.gbuffer.as_ref().is_some_and(fresh) {
            return;
        }
        let [base, normal] = common::screen_views(
            ctx,
            [
                ("deferred RT0 base+metallic", BASE_FORMAT),
                ("deferred RT1 normal+roughness", NORMAL_FORMAT),
            ],
        );
        let device = ctx.device;
        let lo = self.remainder.then(|| {
            let [lo] = common::screen_views(ctx, [("deferred split-sum remainder", LO_FORMAT)]);
            let group =
                common::views_group(device, "deferred resolve", &self.resolve_layout, &[&lo]);
            (lo, group)
        });
        let depth = &ctx.targets.depth_view;
        let group = common::views_group(
            device,
            "deferred G-buffer",
            &self.gbuffer_layout,
            &[&base, &normal, depth],
        );
        self.gbuffer = Some(GBuffer {
            depth: ctx.targets.depth.clone(),
            size: ctx.size(),
            base,
            normal,
            lo,
            group,
        });
    }

    /// The G-buffer's own textures (RT0, RT1, the remainder), once a frame was drawn.
    pub fn screen_textures(&self) -> Vec<wgpu::Texture> {
        let Some(g) = &self.gbuffer else {
            return Vec::new();
        };
        let lo = g.lo.iter().map(|(v, _)| v.texture().clone());
        [g.base.texture().clone(), g.normal.texture().clone()]
            .into_iter()
            .chain(lo)
            .collect()
    }

    /// The frame's variant choice, before any pass is recorded: the report's `pipeline_key`,
    /// the plain and textured G-buffer pipelines (stand-ins counted) and their warm set, and,
    /// with lights, the light volumes' pipelines (`LightVolumes::select`).
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        ctx.report.pipeline_key = pipeline_key("deferred", ctx.kinds(), ctx.shadowed());
        let key = GBufferKey {
            unlit: ctx.kinds().unlit_only(),
            base_color_texture: false,
            shadows: ctx.shadowed(),
            no_remainder: !self.remainder,
        };
        let plain = self.gbuffer_pipeline(ctx, key);
        let textured = ctx
            .any_textured()
            .then(|| {
                self.gbuffer_pipeline(
                    ctx,
                    GBufferKey {
                        base_color_texture: true,
                        ..key
                    },
                )
            })
            .flatten();
        self.gbuffer_pipelines
            .warm_once(ctx, gbuffer_warm(key), |k| {
                gbuffer_build(ctx.device, ctx.layouts, k)
            });
        pipeline_variants::count(ctx, [&plain, &textured]);
        self.chosen = pipeline_variants::Chosen { plain, textured };
        if !ctx.prepared.lights.as_slice().is_empty() {
            let kinds = ctx.kinds();
            let shadow = stages::shadow_features(ctx);
            self.volumes.select(ctx, shadow, kinds);
            self.volumes.select_native(ctx, shadow, kinds);
        } else {
            ctx.native_stencil = false;
        }
        self.transparent.select(ctx);
        self.debug.select(ctx, &self.gbuffer_layout, false);
    }

    /// The frame, with the pipelines [`DeferredMode::select`] chose:
    /// 1. `gbuffer`: every mesh → RT0, RT1 (+ the receives-shadows bit in RT1.a's sign),
    ///    depth, and unlit radiance into HDR (cleared);
    /// 2. `lights`: per light kind one instanced volume draw, additive into HDR + remainder,
    ///    reading the G-buffer at the pixel, times the light's shadow visibility on receivers
    ///    when the frame has shadows (skipped without lights); a native `Volume` light
    ///    (`volumes/native.rs`) leaves its kind's draw: at its place, `shadow volume stencil`
    ///    then `lights stencil` (its volume alone, stencil `Equal 0`), then `lights` resumes;
    /// 3. `resolve`: full-screen, adds the split-sum remainder to HDR once (with
    ///    `Workarounds::deferred_remainder` only);
    /// 4. `transparent`: alpha-blended meshes, forward over every light, back to front.
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        self.ensure_gbuffer(ctx);
        self.record_gbuffer(ctx, encoder);
        let lights = ctx.prepared.lights.as_slice();
        if !lights.is_empty() {
            self.record_lights(ctx, encoder, lights);
        }
        if self.remainder {
            self.record_resolve(ctx, encoder);
        }
        crate::render::sky::record_sky(ctx, encoder);
        self.transparent.record(ctx, encoder);
        // 5. `gbuffer debug` (only with a G-buffer `DebugView`): the channel over HDR.
        let g = self.gbuffer.as_ref().expect("G-buffer exists");
        self.debug.record(ctx, encoder, &g.group);
    }

    fn record_gbuffer(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let pipeline_variants::Chosen { plain, textured } = std::mem::take(&mut self.chosen);
        // A pipeline that failed to compile (reported): nothing drawn.
        let Some((plain, _)) = plain else {
            return;
        };
        let textured = textured.map(|(t, _)| t);
        let g = self
            .gbuffer
            .as_ref()
            .expect("G-buffer exists after ensure_gbuffer");
        let color = [
            Some(cleared(&g.base)),
            Some(cleared(&g.normal)),
            Some(stages::hdr_attachment(ctx, true)),
            g.lo.as_ref().map(|(lo, _)| cleared(lo)),
        ];
        let color = &color[..3 + g.lo.is_some() as usize];
        let depth = Some(stages::depth_attachment(ctx, true));
        let spec = RenderPassSpec::new("gbuffer", color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            stages::draw_meshes(pass, ctx, &plain, textured.as_ref())
        });
    }

    fn record_lights(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        lights: &[GpuLight],
    ) {
        let g = self
            .gbuffer
            .as_ref()
            .expect("G-buffer exists after ensure_gbuffer");
        let color = [
            Some(stages::hdr_attachment(ctx, false)),
            g.lo.as_ref().map(|(lo, _)| loaded(lo)),
        ];
        let color = &color[..1 + g.lo.is_some() as usize];
        // Read-only: the volumes test against it while the shader loads it.
        let depth = Some(read_only_depth(ctx));
        let volumes = &self.volumes;
        let bind = |pass: &mut wgpu::RenderPass<'_>, ctx: &FrameCtx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, &g.group, &[]);
            if let Some(s) = ctx.shadow {
                pass.set_bind_group(crate::render::shadow::GROUP, s.group, &[]);
            }
        };
        // Native `Volume` lights (`volumes/native.rs`): each drawn alone after its stencil
        // pass, at its place in the mask path's order (the plain lights around it in `lights`
        // passes, resumed after it), so the sums round alike.
        let Some(native) = Some(ctx.native).filter(|n| n.any() && volumes.has_native()) else {
            let spec = RenderPassSpec::new("lights", color, depth);
            pass::render(ctx, encoder, spec, |pass, ctx| {
                bind(pass, ctx);
                // The lean shadow build when the frame allows it.
                let shadow = stages::shadow_features(ctx);
                volumes.draw(ctx.device, pass, lights, shadow, ctx.kinds())
            });
            return;
        };
        let mut skip: Vec<u32> = native.lights().collect();
        skip.sort_unstable();
        let steps = volumes::plan(lights, &skip);
        let mut rest = steps.as_slice();
        let mut first = true;
        loop {
            let n = rest
                .iter()
                .position(|s| matches!(s, volumes::Step::Native(..)))
                .unwrap_or(rest.len());
            let (batches, after) = rest.split_at(n);
            if first || !batches.is_empty() {
                let depth = Some(read_only_depth(ctx));
                let spec = RenderPassSpec::new("lights", color, depth);
                pass::render(ctx, encoder, spec, |pass, ctx| {
                    bind(pass, ctx);
                    volumes.draw_batches(pass, batches)
                });
            }
            first = false;
            let Some(&volumes::Step::Native(light, draw)) = after.first() else {
                break;
            };
            rest = &after[1..];
            let Some(stencil) = native.record_stencil(ctx, encoder, light) else {
                continue;
            };
            let spec = RenderPassSpec::new("lights stencil", color, Some(stencil));
            pass::render(ctx, encoder, spec, |pass, ctx| {
                bind(pass, ctx);
                pass.set_stencil_reference(0);
                volumes.draw_native(pass, light, draw)
            });
        }
    }

    fn record_resolve(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let g = self
            .gbuffer
            .as_ref()
            .expect("G-buffer exists after ensure_gbuffer");
        let (_, lo_group) = g.lo.as_ref().expect("remainder target exists");
        stages::record_fullscreen_to_hdr(ctx, encoder, "resolve", &self.resolve, lo_group, false);
    }
}
