//! Deferred lighting (light pre-pass): a thin G-buffer, per-light accumulation of diffuse
//! irradiance and specular into a light buffer, then the meshes again apply their materials.
//! Cost O(m + n) draws (2m mesh draws + one instanced volume draw per light kind); shading
//! O(Σ pixels covered per light), like Deferred, from a thinner G-buffer (12 B/px with depth
//! against 20: materials are applied by the second mesh pass, not stored).
//!
//! Consumes the frame bind group (view, lights, draws), GPU meshes and textures; produces
//! exposed HDR radiance in the HDR target and reverse-Z depth in the shared depth buffer.
//!
//! Targets (size-dependent: recreated when the target size changes, released with the mode):
//! | target | format | contents | B/px |
//! | --- | --- | --- | --- |
//! | thin G-buffer | `Rgba16Float` | octahedral normal xy, perceptual roughness, Y(F0) (its sign: receives shadows, `deferred/receives.inc.wgsl`) | 8 |
//! | depth | `Depth32Float` (shared) | reverse-Z depth; world position from `world_from_clip` | 4 |
//! | light buffer 0 | `Rgba16Float` | rgb = Σ E_L·(n·l), a = Y(Σ S_L), exposed | 8 |
//! | light buffer 1 | `Rg16Float` | Σ S_L red, blue (green follows from the luminance) | 4 |
//!
//! with S_L = E_L·D·V·F_y(v·h)·(n·l), F_y Schlick's Fresnel for the grey F0 = Y(F0). The
//! material pass adds diffuse_colour/π · rgb + tint · S + unlit, tint = F(n·v)/Y(F(n·v)).
//! Light volumes are Deferred's (`deferred::volumes`: back faces, `LessEqual`, see there).
//!
//! Approximation: Fresnel is per light but for a grey F0; the colour of a metal's F0 is applied
//! once, at n·v (exact for dielectrics, whose F0 is grey). Light buffer values clamp at the
//! f16 maximum (exposed, so only for extreme highlights). Measured against Forward
//! (tests/modes.rs, lavapipe): showcase FLIP mean 0.0031, HDR rel p99 0.0016; many_lights_256
//! 0.0062 / 0.0043 (mostly the adapter's truncating f16 blends: −0.13 % mean luminance);
//! camera inside volumes 0.0055 / 0.0024. Against the unshadowed CPU reference (showcase
//! 192×128, edges masked) 0.0078 / 0.0021, Forward's own being 0.0042 / 0.0011.
//!
//! The classic 8 B/px light buffer (a = Σ Y(E_L)·D·V·(n·l) without F; specular coloured by
//! the chroma of Σ E_L·(n·l); F_schlick(F0, n·v) in the material pass) measured FLIP 0.031 /
//! p99 0.19 (showcase: F at n·v overshoots at grazing views of rough surfaces) and 0.027 / 0.056
//! (many_lights_256: the summed-diffuse chroma is wrong where coloured lights overlap), both
//! over the 0.02 FLIP bound; per-light F_y and the 4 B/px red/blue target remove both errors.

#[cfg(test)]
mod tests;

use crate::light::LightKinds;
use crate::render::deferred::common::{
    additive, cleared, load_entry, pipeline_key, read_only_depth, screen_views, views_group,
};
use crate::render::deferred::volumes::LightVolumes;
use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::pass::{self, RenderPassSpec};
use crate::render::pipeline_variants::{self, Variants};
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::stages;

pub const NORMALS_SOURCE: &str = include_str!("dl_normals.wgsl");
/// The accumulation pass with Deferred's light-volume entry points appended (see there).
pub const ACCUMULATE_SOURCE: &str = concat!(
    include_str!("dl_accumulate.wgsl"),
    include_str!("../deferred/light_volume_entries.wgsl")
);
pub const MATERIAL_SOURCE: &str = include_str!("dl_material.wgsl");
/// Thin G-buffer: octahedral normal, perceptual roughness.
pub const THIN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Light buffer: diffuse irradiance rgb, monochrome specular a.
pub const LIGHT_BUFFER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// Light buffer 1: specular red and blue.
pub const LIGHT_RB_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg16Float;

pub use crate::render::shaders::compose;

/// The accumulation pass's WGSL for one light-kind feature set.
pub fn accumulate_source(features: ShaderDefs) -> ShaderSpec {
    compose(ACCUMULATE_SOURCE, features)
}

/// Features of the normals pass: `BASE_COLOR_TEXTURE`, `SHADOWS` (reads the receives bit).
pub fn normals_features(textured: bool, shadows: bool) -> ShaderDefs {
    let f = ShaderDefs::empty().with_if(ShaderDefs::BASE_COLOR_TEXTURE, textured);
    stages::with_shadows(f, shadows)
}

/// Which permutation of the material pass to build: the unlit kinds
/// (`LightKinds::unlit_only`: ambient, environment, irradiance volumes, evaluated here per
/// pixel at the mesh's position and normal) and the base-colour texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct MaterialKey {
    pub unlit: LightKinds,
    pub base_color_texture: bool,
}

impl MaterialKey {
    pub fn all() -> Vec<MaterialKey> {
        let unlit = crate::render::deferred::unlit_kinds_to_validate();
        [false, true]
            .into_iter()
            .flat_map(|t| {
                unlit.iter().map(move |&unlit| MaterialKey {
                    unlit,
                    base_color_texture: t,
                })
            })
            .collect()
    }

    pub fn features(&self) -> ShaderDefs {
        let mut f = stages::light_features(self.unlit);
        if self.base_color_texture {
            f.insert(ShaderDefs::BASE_COLOR_TEXTURE);
        }
        f
    }

    pub fn source(&self) -> ShaderSpec {
        compose(MATERIAL_SOURCE, self.features())
    }
}

/// A 1×1 texture + sampler in the material-texture layout, bound at group 1 for plain draws
/// (their shader reads nothing there).
fn placeholder_material_group(device: &wgpu::Device, layouts: &SharedLayouts) -> wgpu::BindGroup {
    crate::render::material::placeholder_group(device, &layouts.material_texture)
}

/// The size-dependent targets and the bind groups that read them.
struct Buffers {
    /// The shared depth texture `thin_group` binds (the renderer recreates it on resize).
    depth: wgpu::Texture,
    size: (u32, u32),
    thin: wgpu::TextureView,
    light: wgpu::TextureView,
    light_rb: wgpu::TextureView,
    /// Accumulation pass, group 1: thin G-buffer + depth.
    thin_group: wgpu::BindGroup,
    /// Material pass, group 2: light buffer.
    light_group: wgpu::BindGroup,
}

/// The build of one normals pipeline (textured, shadows), on the compiling thread.
fn normals_build(
    ctx: &FrameCtx,
    (textured, shadows): (bool, bool),
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts) = (ctx.device.clone(), ctx.layouts.clone());
    move || {
        let features = normals_features(textured, shadows);
        let groups = [Some(&layouts.frame), Some(&layouts.material_texture)];
        let groups = stages::shadowed_layouts(
            if textured { &groups } else { &groups[..1] },
            shadows,
            &layouts,
        );
        stages::mesh_pipeline(
            &device,
            stages::MeshPipelineDesc {
                label: &format!("deferred lighting normals {features:?}"),
                source: compose(NORMALS_SOURCE, features),
                layouts: &groups,
                fragment: Some("fs_main"),
                targets: &[Some(wgpu::ColorTargetState {
                    format: THIN_FORMAT,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
                depth: Some(stages::depth_state(true, wgpu::CompareFunction::Greater)),
                cull: Some(wgpu::Face::Back),
            },
        )
    }
}

/// The build of one material pipeline, on the compiling thread.
fn material_build(
    ctx: &FrameCtx,
    light_layout: &wgpu::BindGroupLayout,
    key: MaterialKey,
) -> impl FnOnce() -> wgpu::RenderPipeline + Send + 'static {
    let (device, layouts, light_layout) = (
        ctx.device.clone(),
        ctx.layouts.clone(),
        light_layout.clone(),
    );
    move || {
        // Both permutations take group 1 (plain draws bind a placeholder): with a gap
        // there, wgpu 30 does not re-bind group 2 after a textured → plain switch (its
        // Vulkan backend fills the gap with an empty set layout, which disturbs set 2),
        // and plain meshes read the last material texture instead of the light buffer.
        let groups = [
            Some(&layouts.frame),
            Some(&layouts.material_texture),
            Some(&light_layout),
        ];
        stages::mesh_pipeline(
            &device,
            stages::MeshPipelineDesc {
                label: &format!("deferred lighting material {:?}", key.features()),
                source: key.source(),
                layouts: &groups,
                fragment: Some("fs_main"),
                targets: &stages::HDR_OPAQUE_TARGET,
                // The same vertex stage as the normals pass gives the same depth.
                depth: Some(stages::depth_state(false, wgpu::CompareFunction::Equal)),
                cull: Some(wgpu::Face::Back),
            },
        )
    }
}

pub struct DeferredLightingMode {
    /// Normals-pass pipelines by (`BASE_COLOR_TEXTURE` (metals' F0 is their base colour),
    /// `SHADOWS` (the receives bit)).
    normals: Variants<(bool, bool), wgpu::RenderPipeline>,
    thin_layout: wgpu::BindGroupLayout,
    light_layout: wgpu::BindGroupLayout,
    /// Group 1 of plain material draws (see [`DeferredLightingMode::material`]).
    no_texture: wgpu::BindGroup,
    volumes: LightVolumes,
    materials: Variants<MaterialKey, wgpu::RenderPipeline>,
    buffers: Option<Buffers>,
    /// Alpha-blended draws: forward over every light after the material pass.
    transparent: crate::render::forward::transparent::ForwardTransparent,
    /// The thin G-buffer's debug views (normal, roughness, depth).
    debug: crate::render::deferred::debug::GBufferDebug,
    /// This frame's pipelines ([`DeferredLightingMode::select`]).
    chosen: Chosen,
}

/// The pipelines one frame draws with, chosen before any pass is recorded (`None`: failed to
/// compile, nothing drawn).
#[derive(Default)]
struct Chosen {
    /// The material pass's, plain and textured.
    material: pipeline_variants::Chosen,
    /// The normals pass's, plain and textured.
    normals: Option<wgpu::RenderPipeline>,
    normals_textured: Option<wgpu::RenderPipeline>,
}

impl DeferredLightingMode {
    /// The thin G-buffer and the light buffers, once a frame was drawn.
    pub fn screen_textures(&self) -> Vec<wgpu::Texture> {
        self.buffers
            .iter()
            .flat_map(|b| [&b.thin, &b.light, &b.light_rb].map(|v| v.texture().clone()))
            .collect()
    }

    pub fn new(device: &wgpu::Device, layouts: &SharedLayouts) -> Self {
        let float = wgpu::TextureSampleType::Float { filterable: false };
        let thin_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deferred lighting thin G-buffer layout"),
            entries: &[
                load_entry(0, float),
                load_entry(1, wgpu::TextureSampleType::Depth),
            ],
        });
        let light_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deferred lighting light buffer layout"),
            entries: &[load_entry(0, float), load_entry(1, float)],
        });
        let volumes = LightVolumes::new(
            device,
            "deferred lighting accumulation",
            accumulate_source,
            &[Some(&layouts.frame), Some(&thin_layout)],
            &layouts.shadow,
            vec![additive(LIGHT_BUFFER_FORMAT), additive(LIGHT_RB_FORMAT)],
        );
        let no_texture = placeholder_material_group(device, layouts);
        Self {
            // Unshadowed normals stand in for shadowed ones (every draw receives shadows
            // until the exact pipeline is ready, `pipeline_fallback::subset_cost`).
            normals: Variants::new(
                "deferred lighting normals",
                |&(textured, shadows)| normals_features(textured, shadows),
                |c, k| c.0 == k.0,
            ),
            thin_layout,
            light_layout,
            no_texture,
            volumes,
            materials: Variants::new(
                "deferred lighting material",
                MaterialKey::features,
                |c, k| c.base_color_texture == k.base_color_texture,
            ),
            buffers: None,
            transparent: Default::default(),
            debug: Default::default(),
            chosen: Default::default(),
        }
    }

    /// The normals pipeline, or the unshadowed one while the shadowed one compiles.
    fn normals(
        &self,
        ctx: &FrameCtx,
        textured: bool,
        shadows: bool,
    ) -> Option<wgpu::RenderPipeline> {
        let key = (textured, shadows);
        self.normals.pipeline(ctx, key, normals_build(ctx, key))
    }

    /// The material pipeline of `key`, or a ready `AMBIENT` superset while it compiles.
    fn material(&self, ctx: &FrameCtx, key: MaterialKey) -> Option<(wgpu::RenderPipeline, bool)> {
        self.materials
            .get(ctx, key, material_build(ctx, &self.light_layout, key))
    }

    /// Background compilation after the first frame: the normals pipelines with shadows (a
    /// first shadowed light) and the textured ones; the textured material.
    fn warm(&self, ctx: &FrameCtx, key: MaterialKey) {
        let normals = [(false, true), (true, false), (true, true)];
        self.normals
            .warm_once(ctx, normals, |k| normals_build(ctx, k));
        let textured = MaterialKey {
            base_color_texture: true,
            ..key
        };
        self.materials.warm_once(ctx, [textured], |k| {
            material_build(ctx, &self.light_layout, k)
        });
    }

    /// (Re)creates the targets when the size (or the shared depth texture) changed.
    fn ensure_buffers(&mut self, ctx: &FrameCtx) {
        let fresh = |b: &Buffers| b.size == ctx.size() && b.depth == ctx.targets.depth;
        if self.buffers.as_ref().is_some_and(fresh) {
            return;
        }
        let [thin, light, light_rb] = screen_views(
            ctx,
            [
                ("deferred lighting thin G-buffer", THIN_FORMAT),
                ("deferred lighting light buffer", LIGHT_BUFFER_FORMAT),
                ("deferred lighting specular r,b", LIGHT_RB_FORMAT),
            ],
        );
        let depth = &ctx.targets.depth_view;
        let thin_group = views_group(
            ctx.device,
            "deferred lighting thin G-buffer",
            &self.thin_layout,
            &[&thin, depth],
        );
        let light_group = views_group(
            ctx.device,
            "deferred lighting light buffer",
            &self.light_layout,
            &[&light, &light_rb],
        );
        self.buffers = Some(Buffers {
            depth: ctx.targets.depth.clone(),
            size: ctx.size(),
            thin,
            light,
            light_rb,
            thin_group,
            light_group,
        });
    }

    /// The frame's variant choice, before any pass is recorded: the material and normals
    /// pipelines (plain and textured), the light volumes' (`LightVolumes::select`), the warm
    /// set, the stand-in count and, when every pass can draw, the report's `pipeline_key`.
    pub fn select(&mut self, ctx: &mut FrameCtx) {
        let kinds = ctx.kinds();
        let key = MaterialKey {
            unlit: kinds.unlit_only(),
            base_color_texture: false,
        };
        let plain = self.material(ctx, key);
        let textured = ctx
            .any_textured()
            .then(|| {
                self.material(
                    ctx,
                    MaterialKey {
                        base_color_texture: true,
                        ..key
                    },
                )
            })
            .flatten();
        let shadows = ctx.shadowed();
        let normals = self.normals(ctx, false, shadows);
        let normals_textured = ctx
            .any_textured()
            .then(|| self.normals(ctx, true, shadows))
            .flatten();
        let shadow = stages::shadow_features(ctx);
        self.volumes.select(ctx, shadow, kinds);
        self.warm(ctx, key);
        pipeline_variants::count(ctx, [&plain, &textured]);
        if plain.is_some() && normals.is_some() {
            ctx.report.pipeline_key = pipeline_key("deferred-lighting", kinds, shadows);
        }
        self.chosen = Chosen {
            material: pipeline_variants::Chosen { plain, textured },
            normals,
            normals_textured,
        };
        self.transparent.select(ctx);
        self.debug.select(ctx, &self.thin_layout, true);
    }

    /// The frame, with the pipelines [`DeferredLightingMode::select`] chose:
    /// 1. `normals`: every mesh → depth + thin G-buffer (+ the receives-shadows bit in the
    ///    sign of Y(F0));
    /// 2. `light accumulation`: per light kind one instanced volume draw, additive into the
    ///    light buffer (cleared; drawn even without lights, so the buffer is zero), each light
    ///    times its shadow visibility on receivers when the frame has shadows;
    /// 3. `material`: every mesh again, depth `Equal`, light buffer × material + unlit → HDR;
    /// 4. `transparent`: alpha-blended meshes, forward over every light, back to front.
    pub fn record(&mut self, ctx: &mut FrameCtx, encoder: &mut wgpu::CommandEncoder) {
        let kinds = ctx.kinds();
        let chosen = std::mem::take(&mut self.chosen);
        let normals_textured = chosen.normals_textured;
        // A pipeline that failed to compile (reported): nothing drawn.
        let (Some((plain, _)), Some(normals)) = (chosen.material.plain, chosen.normals) else {
            return;
        };
        let textured = chosen.material.textured.map(|(t, _)| t);
        self.ensure_buffers(ctx);
        let b = self
            .buffers
            .as_ref()
            .expect("buffers exist after ensure_buffers");

        let color = [Some(cleared(&b.thin))];
        let depth = Some(stages::depth_attachment(ctx, true));
        let spec = RenderPassSpec::new("normals", &color, depth);
        pass::render(ctx, encoder, spec, |pass, ctx| {
            stages::bind_frame(pass, ctx);
            stages::draw_meshes(pass, ctx, &normals, normals_textured.as_ref())
        });

        let color = [Some(cleared(&b.light)), Some(cleared(&b.light_rb))];
        let spec = RenderPassSpec::new("light accumulation", &color, Some(read_only_depth(ctx)));
        let volumes = &mut self.volumes;
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, &b.thin_group, &[]);
            if let Some(s) = ctx.shadow {
                pass.set_bind_group(crate::render::shadow::GROUP, s.group, &[]);
            }
            // The lean shadow build when the frame allows it.
            volumes.draw(
                ctx.device,
                pass,
                &ctx.prepared.lights,
                stages::shadow_features(ctx),
                kinds,
            )
        });

        let color = [Some(stages::hdr_attachment(ctx, true))];
        let spec = RenderPassSpec::new("material", &color, Some(read_only_depth(ctx)));
        let no_texture = &self.no_texture;
        pass::render(ctx, encoder, spec, |pass, ctx| {
            pass.set_bind_group(0, ctx.frame_group, &[]);
            pass.set_bind_group(1, no_texture, &[]);
            pass.set_bind_group(2, &b.light_group, &[]);
            stages::draw_meshes(pass, ctx, &plain, textured.as_ref())
        });
        crate::render::sky::record_sky(ctx, encoder);
        self.transparent.record(ctx, encoder);
        // 5. `gbuffer debug` (only with a G-buffer `DebugView`).
        let b = self.buffers.as_ref().expect("buffers exist");
        self.debug.record(ctx, encoder, &b.thin_group);
    }
}
