//! Shadow maps, GPU side: renders the views of `FrameShadows` into one depth atlas and binds
//! what the lighting shaders need to sample them (`shadow.inc.wgsl`, bind group 3).
//!
//! Consumes `FrameInput::shadows` (the CPU side's views, matrices, atlas rects, caster lists,
//! `changed` flags, caching settings, receivers), `FrameDraws` (casters are `items` indices),
//! the uploaded meshes and the frame bind group; produces the atlas contents,
//! [`ShadowBindings`] (set as `FrameCtx::shadow`) and `RenderReport::shadow_views_rendered` /
//! `shadow_views_deferred`.
//!
//! ## The atlas
//! One `Depth32Float` texture of `FrameShadows::atlas_extent` texels: the part of the
//! allocator's `atlas_size`² square (from `ShadowConfig::atlas`) that the tiles use
//! (`shadow::atlas::texture_extent`), usage RENDER_ATTACHMENT | TEXTURE_BINDING | COPY_SRC. Each
//! view owns a square tile (`ShadowView::rect`); sampling maps
//! `uv = uv_rect.xy + (ndc.xy·(0.5, −0.5) + 0.5)·uv_rect.zw` (`atlas_texel`, `atlas_size` are
//! per axis). The lights' and views' records the lookups read are textures too ([`table`]).
//! **Reverse-Z depth**: 1 at the view's near plane, 0 at far, cleared to 0, depth test
//! `Greater`, sampled with `GreaterEqual` comparison samplers (1 = lit); the depth ranges are
//! fitted to the casters and receivers (`shadow::views`), so a tiny near plane costs no
//! precision.
//!
//! ## Passes (in `Renderer::render`, before the mode's passes)
//! 1. `shadows` (debug group and timestamp; skipped when no view needs rendering): one render
//!    pass on the atlas with `LoadOp::Load` (`Clear(0.0)` when the atlas was just created, or
//!    when every view is re-rendered and their tiles fill ≥ half the atlas; then no tile
//!    clears). For each view to render: viewport + scissor on its tile; a full-tile triangle
//!    writing depth 0 with compare `Always` clears only that tile (cached tiles survive); then its
//!    casters, one instanced `draw_indexed` per run of consecutive draw indices sharing a mesh
//!    (`depth::caster_runs`), with instance index = draw index (the shared mesh convention) and the view's `clip_from_world` from a 256-byte slot of a dynamic-offset
//!    uniform (`set_bind_group(1, …, &[view · 256])`): no per-view bind groups, no immediates.
//!
//! Which views are rendered is decided in one place, the prepare step's atlas cache
//! (`schedule`): from the CPU side's `changed` flags, the update budget and static caching,
//! and what the atlas holds (new atlas, another world rendered in between — see `invalidate` —
//! another tile drawn over its rect, a moved render origin); static caching needs every frame
//! prepared to be rendered.
//!
//! ## Culling and bias
//! - **No face culling**: both faces are rendered. The reference's shadow rays are blocked by
//!   either side of a triangle, single-sided planes (floors, walls, leaves) must cast, and the
//!   map then stores the surface nearest the light, which is what V_L sees. The acne this
//!   leaves on lit faces is what the bias below removes.
//! - `ShadowBias::constant` and `slope_scaled` are hardware depth bias (wgpu `DepthBiasState`,
//!   constant rounded to an integer), applied negated (reverse-Z: away from the light is toward
//!   0), so positive settings push stored depth away from the light. With a float format the
//!   constant step is relative to the depth (2⁻²³ of its exponent), so its world size follows
//!   the distance. Shadow pipelines are cached per (constant, slope) pair.
//! - `ShadowBias::normal_offset_texels`, in the shader: the receiver moves along its shading
//!   normal by that many texels of the view at the receiver (`texel_size_m · clip.w`: `w` is
//!   the distance along the view axis for perspective views, 1 for cascades).
//!
//! ## Techniques on the GPU
//! - `Hard`: one `textureSampleCompareLevel` tap at the centre of the texel holding the
//!   receiver (a bilinear comparison tap there reads that texel alone): binary, nearest.
//! - `Pcf { kernel }`: the average of kernel × kernel bilinear (hardware 2×2) comparison taps
//!   one texel apart, i.e. a tent over kernel + 1 texels per axis, computed exactly with
//!   ((kernel + 1)/2)² weighted hardware taps (4 for 3×3; each covers two texel pairs, placed
//!   by their weights — 2.3× fewer taps, measured below). Taps are clamped half a texel inside
//!   the tile so they never read a neighbour tile (the CPU side pads tiles for the filter).
//! - `Vsm`, `Esm`, `Evsm`, `Msm`: one bilinear tap of the blurred **moment atlas**
//!   ([`moments`]: same size and tile layout as the depth atlas, Rgba32Float, filled from the
//!   re-rendered depth tiles by a conversion + separable Gaussian pass pair per tile; exists
//!   only while a frame has a moment light, a 1×1 placeholder is bound otherwise). Moments are
//!   of linear depth `(dist − near)/(far − near)` (perspective depth crowds near 1, where f32
//!   `E[d²] − E[d]²` cancels). VSM: Chebyshev bound with minimum variance
//!   [`VSM_MIN_VARIANCE`] and light-bleeding reduction (`(p − b)/(1 − b)`); ESM:
//!   `E[exp(c(d − 1))]·exp(c(1 − z))`, stored ≤ 1 so it never overflows; EVSM: min of the
//!   bounds of the positive and negative warps, exponents clamped for the format (42 / 5.54);
//!   MSM: Hamburger 4MSM (Peters & Klein 2015) with its moment bias.
//! - `Pcss`: blocker search (`blocker_samples` depth loads over a Vogel disc of
//!   `max_penumbra_texels`), penumbra `w = L (z_r − z_b)/z_b` (spot, point: L = 2·radius) or
//!   `θ (z_r − z_b)` (directional: angular diameter) by similar triangles, then
//!   `filter_samples` comparison taps over a disc of radius w/2 (≥ 1 texel).
//! - One code path: the technique is a per-light uniform (`GpuShadowLight::technique`), so
//!   the branches between techniques never diverge within a light, and no other mode needs a
//!   new permutation: moments live in group 3 (bindings 6, 7), the screen-space masks of
//!   `ScreenMask` lights at binding 8 ([`mask`]).
//! - Debug: [`ShadowDebug::Cascades`] (`Renderer::set_shadow_debug`) tints directional
//!   lights' contribution by cascade through `shadow_factor` (a uniform flag in the globals).
//! - View choice: spot = its view; point = the cube face of the major axis of `p − light`;
//!   directional = the first cascade whose view-depth range holds p, blended into the next
//!   over the blend band, unshadowed beyond the last. Outside a view's volume: lit.
//! - Cost: the `SHADOWS` permutation exists only when the frame has a shadowed light. On
//!   llvmpipe nothing is skipped inside it (every branch and one iteration of every loop run
//!   masked), so every shadowed light costs its whole lookup at every pixel: the
//!   `SHADOW_PCF_ONLY` build is straight-line (arithmetic view choice, dithered cascade
//!   blend, gathered PCF). Two more permutations: `SHADOW_PCF3` (every kernel ≤ 3: the
//!   gathers' loops get constant bounds and unroll) and, in Forward and Clustered's opaque
//!   pass, `SHADOW_DEFER` (2 or more shadowed lights, all `FrameLights` entries < 32; in
//!   Clustered a light of a cluster's list marks its `FrameLights` bit the same way): the
//!   light loop marks the shadowed
//!   lights that light each pixel and a second loop looks only those up — a loop's trip count
//!   is the one thing llvmpipe does not run regardless (the most any lane needs).
//! - The lookups read their records from textures ([`table`]) because llvmpipe fetches a
//!   texel for all lanes at once but loads a storage buffer lane by lane.
//!
//! What each of these choices measured, and where a lookup's and the `shadows` pass's time
//! goes, is in `docs/performance.md`.
//!
//! ## Adopting shadows in a mode (Forward does this)
//! ```text
//! shadow = stages::shadow_features(ctx)     // SHADOWS (+ SHADOW_PCF_ONLY, SHADOW_PCF3), or []
//! features = stages::with_shadow_features(features, shadow); key pipelines by `shadow`
//! layouts = shadow::pipeline_layouts(&[frame, material?, mode's group 2?], ctx.layouts)
//! if let Some(s) = ctx.shadow { s.bind(&mut pass) }                   // groups 1 and 3
//! ```
//! and in WGSL: `shade_light_index(i, sp, receives)`, with `receives` (under `#if SHADOWS`) from
//! `shadow_receives(draw)` (deferred modes store that bit in their G-buffer).
//!
//! `pipeline_layouts` always puts the material layout at group 1, and `bind` binds a
//! placeholder material group there (textured draws rebind their own). Layouts differing at
//! group 1 (`None` for untextured, material for textured) would break group 3 when a pass
//! switches pipelines: Vulkan keeps a set bound only while all lower sets' layouts match, and
//! wgpu 30 does not rebind after a `Some → None` change (measured: shadows vanished on the
//! untextured draws after the first textured one).

mod bindings;
pub use bindings::{ShadowBindings, ShadowDefs};
mod data;
mod depth;
mod prepare;
pub use prepare::ShadowPlan;
use prepare::{content_clip, content_of};
pub mod mask;
pub mod moments;
pub mod native;
pub mod planar;
pub mod raytrace;
mod resources;
pub(crate) mod schedule;
pub mod table;
#[cfg(test)]
mod tests;
pub mod volume;
mod warm_draw;

use std::collections::{HashMap, HashSet};

pub use data::{
    ESM_MAX_EXPONENT_F16, PackOptions, ShadowData, VSM_MIN_VARIANCE, gpu_technique, pack,
};
pub use resources::layout;

use resources::{bias_key, buffer, placeholder_material, write_grow};

use crate::render::frame::{FrameCtx, SharedLayouts};
use crate::render::gpu_types::{
    GpuMomentTile, GpuShadowGlobals, GpuShadowPassView, SHADOW_DEBUG_CASCADES, SHADOW_DEBUG_NONE,
};
use crate::render::shaders;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::shadow::{AtlasRect, ShadowLightKind, TileKey};

/// The shader feature of the shadowed permutations.
pub const FEATURE: ShaderDefs = ShaderDefs::SHADOWS;
/// With [`FEATURE`], when every shadowed light of the frame is `Hard` or `Pcf`: compiles the
/// moment and PCSS paths out of `shadow.inc.wgsl` (llvmpipe runs untaken branches masked;
/// they made the PCF forward pass 2.6× slower). Modes get both from [`ShadowBindings::features`].
pub const PCF_ONLY_FEATURE: ShaderDefs = ShaderDefs::SHADOW_PCF_ONLY;
/// Forward's light loop with the shadowed lights' lookups deferred to a second loop over the
/// lights that light each pixel (light_loop.inc.wgsl): chosen when the frame has 2 or more
/// shadowed lights, every one a `FrameLights` entry below [`DEFER_MAX_LIGHTS`] (one bit each).
pub const DEFER_FEATURE: ShaderDefs = ShaderDefs::SHADOW_DEFER;
/// The deferred light loop marks lights in one u32.
pub const DEFER_MAX_LIGHTS: u32 = 32;
/// With [`PCF_ONLY_FEATURE`], when every shadowed light is `Hard` or `Pcf` with kernel ≤ 3:
/// the gathered PCF's loops get constant bounds (unrolled; see `shadow_pcf`).
pub const PCF3_FEATURE: ShaderDefs = ShaderDefs::SHADOW_PCF3;
const FEATURES_ALL: ShaderDefs = FEATURE;
const FEATURES_PCF_ONLY: ShaderDefs = FEATURE.union(PCF_ONLY_FEATURE);
const FEATURES_PCF3: ShaderDefs = FEATURES_PCF_ONLY.union(PCF3_FEATURE);
const FEATURES_ALL_DEFER: ShaderDefs = FEATURE.union(DEFER_FEATURE);
const FEATURES_PCF_ONLY_DEFER: ShaderDefs = FEATURES_PCF_ONLY.union(DEFER_FEATURE);
const FEATURES_PCF3_DEFER: ShaderDefs = FEATURES_PCF3.union(DEFER_FEATURE);
/// Every shadow feature set a frame can ask for (naga validation).
pub const FEATURE_SETS: &[ShaderDefs] = &[
    FEATURES_ALL,
    FEATURES_PCF_ONLY,
    FEATURES_PCF3,
    FEATURES_ALL_DEFER,
    FEATURES_PCF_ONLY_DEFER,
    FEATURES_PCF3_DEFER,
];

/// The bind group index of the sampling resources (see `shadow.inc.wgsl`).
pub const GROUP: u32 = 3;
/// Format of the shadow atlas.
pub const ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Stride of the shadow pass's per-view uniform slots (the dynamic-offset alignment).
const PASS_SLOT: u64 = 256;

/// The pipeline layout of a shadowed permutation: `layouts` with the material layout at
/// group 1 (textured or not, see the module docs), padded with `None` up to group 3, then the
/// shadow layout.
pub fn pipeline_layouts<'a>(
    layouts: &[Option<&'a wgpu::BindGroupLayout>],
    shared: &'a SharedLayouts,
) -> Vec<Option<&'a wgpu::BindGroupLayout>> {
    let mut out = layouts.to_vec();
    out.resize(GROUP as usize, None);
    out[1] = Some(&shared.material_texture);
    out.push(Some(&shared.shadow));
    out
}

/// The shadow pass pipeline's source.
pub fn pass_source() -> ShaderSpec {
    shaders::compose(shaders::SHADOW_PASS, ShaderDefs::empty())
}

struct Atlas {
    size: [u32; 2],
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

/// What the atlas holds for one tile: its rect and the matrix it was rendered with.
type Content = (AtlasRect, [u32; 16]);

/// What the shadow debug view shows ([`ShadowStage::set_debug`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowDebug {
    /// Normal shading.
    #[default]
    Off,
    /// Directional lights' contribution tinted by the cascade each pixel samples: red,
    /// green, blue, yellow for cascades 0–3, magenta beyond the last.
    Cascades,
}

/// The shadow stage's GPU state, kept by the renderer.
pub struct ShadowStage {
    atlas: Option<Atlas>,
    globals: wgpu::Buffer,
    lights: table::RecordTable,
    views: table::RecordTable,
    receivers: wgpu::Buffer,
    pass_views: wgpu::Buffer,
    pass_layout: wgpu::BindGroupLayout,
    pass_group: Option<wgpu::BindGroup>,
    sample_group: Option<wgpu::BindGroup>,
    placeholder: wgpu::BindGroup,
    linear: wgpu::Sampler,
    /// This frame's caster pipelines by bias key (from `caster_cache`).
    casters: HashMap<(i32, u32), wgpu::RenderPipeline>,
    caster_cache: crate::render::pipeline_variants::Variants<(i32, u32), wgpu::RenderPipeline>,
    clear: Option<wgpu::RenderPipeline>,
    clear_cache: crate::render::pipeline_variants::Variants<(), wgpu::RenderPipeline>,
    content: HashMap<TileKey, Content>,
    /// The footprint each tile of `content` was last rendered with (`depth`: which cells of a
    /// re-rendered tile need clearing).
    drawn: HashMap<TileKey, crate::shadow::Footprint>,
    schedule: schedule::Schedule,
    /// The tiles rendered by the last view's plan.
    rendered: Vec<TileKey>,
    moments: moments::MomentStage,
    masks: mask::MaskStage,
    debug: ShadowDebug,
    pcf_only: bool,
    pcf3: bool,
    defer: bool,
    active: bool,
    profile: bool,
    lean: bool,
    defer_allowed: bool,
    /// The caster and clear pipelines were drawn once (`warm_draw`, or the `shadows` pass).
    warm_drawn: bool,
}

impl ShadowStage {
    /// `material_layout`: `SharedLayouts::material_texture` (for the placeholder group).
    pub fn new(device: &wgpu::Device, material_layout: &wgpu::BindGroupLayout) -> Self {
        use wgpu::BufferUsages as U;
        let comparison = |label, filter| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                mag_filter: filter,
                min_filter: filter,
                compare: Some(wgpu::CompareFunction::GreaterEqual),
                ..Default::default()
            })
        };
        let pass_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("antumbra shadow pass view layout"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: wgpu::BufferSize::new(
                        std::mem::size_of::<GpuShadowPassView>() as u64,
                    ),
                },
                count: None,
            }],
        });
        let size = std::mem::size_of::<GpuShadowGlobals>() as u64;
        Self {
            atlas: None,
            globals: buffer(device, "antumbra shadow globals", size, U::UNIFORM),
            lights: table::RecordTable::new(
                device,
                "antumbra shadow light table",
                std::mem::size_of::<crate::render::gpu_types::GpuShadowLightRecord>(),
            ),
            views: table::RecordTable::new(
                device,
                "antumbra shadow view table",
                std::mem::size_of::<crate::render::gpu_types::GpuShadowView>(),
            ),
            receivers: buffer(device, "antumbra shadow receivers", 256, U::STORAGE),
            pass_views: buffer(
                device,
                "antumbra shadow pass views",
                16 * PASS_SLOT,
                U::UNIFORM,
            ),
            pass_layout,
            pass_group: None,
            sample_group: None,
            placeholder: placeholder_material(device, material_layout),
            linear: comparison("antumbra shadow pcf sampler", wgpu::FilterMode::Linear),
            casters: HashMap::new(),
            caster_cache: crate::render::pipeline_variants::Variants::exact("shadow casters")
                .warm_on_cpu(),
            clear: None,
            clear_cache: crate::render::pipeline_variants::Variants::exact("shadow tile clear")
                .warm_on_cpu(),
            content: HashMap::new(),
            drawn: HashMap::new(),
            schedule: schedule::Schedule::default(),
            rendered: Vec::new(),
            moments: moments::MomentStage::new(device),
            masks: mask::MaskStage::new(device),
            debug: ShadowDebug::Off,
            pcf_only: true,
            pcf3: true,
            defer: false,
            active: false,
            profile: false,
            lean: true,
            defer_allowed: true,
            warm_drawn: false,
        }
    }

    /// Forgets what the atlas holds: every view is re-rendered next frame (call when the
    /// `FrameShadows` rendered next come from another world).
    pub fn invalidate(&mut self) {
        self.content.clear();
        self.schedule.clear();
        self.moments.invalidate();
    }

    /// Starts a frame, before its first view's [`ShadowStage::prepare`]: the atlas cache's
    /// budget is per frame (`schedule::Schedule::begin_frame`).
    pub fn begin_frame(&mut self) {
        self.schedule.begin_frame();
        self.rendered.clear();
    }

    /// The tiles rendered this frame, over its views (tests, benchmarks).
    pub fn rendered(&self) -> &[TileKey] {
        &self.rendered
    }

    /// Selects the shadow debug view (applies from the next frame).
    pub fn set_debug(&mut self, debug: ShadowDebug) {
        self.debug = debug;
    }

    /// Profiling (benchmarks): one timed render pass per shadow view's tile clear and per
    /// view's casters, named "shadow clear|casters sun|spot|point N", instead of one
    /// `shadows` pass (from the next frame; costs a pass per part).
    pub fn set_profile(&mut self, on: bool) {
        self.profile = on;
    }

    /// Off: frames of Hard/PCF lights use the general shader too (the tap-by-tap PCF kernel and
    /// linear cascade blending) instead of the `SHADOW_PCF_ONLY` one — tests compare the two,
    /// benchmarks time both. On by default.
    pub fn set_lean(&mut self, on: bool) {
        self.lean = on;
    }

    /// Off: Forward never defers the shadow lookups ([`DEFER_FEATURE`]; tests compare the
    /// two loops). On by default.
    pub fn set_defer(&mut self, on: bool) {
        self.defer_allowed = on;
    }

    /// The moment atlas format, while the frame has a moment-technique light.
    pub fn moment_format(&self) -> Option<wgpu::TextureFormat> {
        self.moments.format()
    }

    /// What modes bind when this frame has shadows.
    pub fn bindings(&self) -> Option<ShadowBindings<'_>> {
        let group = self.sample_group.as_ref().filter(|_| self.active)?;
        Some(ShadowBindings {
            group,
            material_placeholder: &self.placeholder,
            pcf_only: self.pcf_only,
            pcf3: self.pcf3,
            defer: self.defer,
        })
    }

    /// The atlas texture (tests, debug views).
    pub fn atlas(&self) -> Option<&wgpu::Texture> {
        self.atlas.as_ref().map(|a| &a.texture)
    }

    /// The frame's shadow features once [`ShadowStage::prepare`] ran (`None`: no shadows), for
    /// `FrameCtx::shadow_defs`: what the modes choose their variants by before any pass records.
    pub fn defs(&self) -> Option<ShadowDefs> {
        self.bindings().map(|b| ShadowDefs {
            features: b.features(),
            light_loop: b.light_loop_features(),
        })
    }

    /// Records `plan` (from [`ShadowStage::prepare`]): the depth tiles, their moments and the
    /// screen masks. Then [`ShadowStage::bindings`] is `Some`.
    pub fn record(
        &mut self,
        ctx: &mut FrameCtx,
        encoder: &mut wgpu::CommandEncoder,
        plan: ShadowPlan,
    ) {
        let Some(shadows) = ctx.input.shadows else {
            return;
        };
        let (origin, format) = (ctx.prepared.origin, plan.format);
        let todo: Vec<Todo> = plan
            .todo
            .iter()
            .map(|&(flat, l, v, content)| {
                let light = &shadows.lights[l];
                (flat, &light.views[v], light.bias, content, light.kind)
            })
            .collect();
        ctx.report.shadow_views_rendered = todo.len() as u32;
        ctx.report.shadow_views_deferred = plan.deferred;
        self.rendered.extend(todo.iter().map(|t| t.1.key));
        if plan.clear_all {
            self.content.clear();
        }
        // A fresh atlas is cleared even when no view is drawn into it this frame.
        if !todo.is_empty() || plan.clear_all {
            self.render_depth(ctx, encoder, &todo, plan.clear_all);
        }

        // 4. Moments of the moment-technique tiles whose depth changed or that the moment
        // atlas does not hold.
        let rendered: HashSet<TileKey> = todo.iter().map(|t| t.1.key).collect();
        let mut keys = HashSet::new();
        let mut jobs = Vec::new();
        for light in shadows.lights.iter().filter(|l| l.technique.uses_moments()) {
            let (technique, _, params) = gpu_technique(light.technique, data_f16(format));
            for v in light.views.iter().map(|v| self.schedule.sampled(v)) {
                keys.insert(v.key);
                let content = content_of(v, origin);
                if rendered.contains(&v.key) || !self.moments.holds(&v.key, &content) {
                    let radius = moments::blur_radius(&light.technique);
                    jobs.push(moments::MomentJob {
                        view: v,
                        content,
                        tile: GpuMomentTile {
                            rect: [v.rect.x, v.rect.y, v.rect.size, radius],
                            technique,
                            orthographic: u32::from(v.orthographic),
                            depth_near_m: v.near_m,
                            depth_far_m: v.far_m,
                            exponents: [params[0], params[1]],
                            sigma_texels: (radius as f32 + 1.0) * 0.5,
                            _pad: 0.0,
                        },
                    });
                }
            }
        }
        self.moments.retain(&keys);
        if !jobs.is_empty() {
            let atlas = self.atlas.as_ref().expect("atlas created above");
            self.moments.record(ctx, encoder, &atlas.view, &jobs);
        }
        // 5. Screen-space masks: cleared to lit, then written by the mask writers.
        self.masks.record(ctx, encoder, shadows);
    }
}

/// A view to render: (flat index, view, bias, content, its light's kind).
type Todo<'a> = (
    u32,
    &'a crate::shadow::ShadowView,
    crate::shadow::ShadowBias,
    Content,
    ShadowLightKind,
);

fn data_f16(format: Option<wgpu::TextureFormat>) -> bool {
    format == Some(wgpu::TextureFormat::Rgba16Float)
}
