//! Shader-layout structs (`Gpu*`): `#[repr(C)]` + `Pod`, each mirroring the WGSL struct of
//! the same name in `render/shaders/types.inc.wgsl` field by field. A test checks every size
//! and offset against naga's layout of the WGSL. Must match the WGSL: change both together.

use bytemuck::{Pod, Zeroable};

/// One mesh vertex as uploaded (32 bytes): `mesh::Vertex` packed by `GpuAssets::mesh`; the
/// vertex layout is `forward::VERTEX_ATTRIBUTES` (a test checks the offsets).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuVertex {
    pub position: [f32; 3],
    pub normal: [f32; 3],
    pub uv: [f32; 2],
}

impl From<&crate::mesh::Vertex> for GpuVertex {
    fn from(v: &crate::mesh::Vertex) -> Self {
        Self {
            position: v.position,
            normal: v.normal,
            uv: v.uv,
        }
    }
}

/// `GpuLight::kind` values. Must match `LIGHT_*` in types.inc.wgsl.
pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;
/// Area lights (`light::area`): the `spot_cos_outer, spot_cos_inner, radius` slots hold the
/// emitter's local X scaled by its half width (a disk: by its radius) and `shaping` the bits
/// of its half height (a disk: its radius), see [`GpuLight::area_half_x`]. An area light has no
/// shaping, so the 64-byte layout stays and frames without area lights pay nothing.
pub const LIGHT_RECT: u32 = 3;
pub const LIGHT_DISK: u32 = 4;

/// `GpuLight::flags` bits. Must match `LIGHT_FLAG_*` in types.inc.wgsl.
pub const LIGHT_FLAG_SPOT_HARD: u32 = 1;
/// The light has no range window (its range is infinite, e.g. a glTF light without `range`):
/// pure inverse-square, and `range` holds its finite culling radius
/// (`shading::unbounded_cull_radius_m`). (Bit 2 is `light::shaping::LIGHT_FLAG_SHAPED`.)
pub const LIGHT_FLAG_UNBOUNDED: u32 = 4;

/// One light as the shaders see it (64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// World-space position, metres (unused for directional lights).
    pub position: [f32; 3],
    /// Range, metres; the window reaches 0 here. Always finite: with `LIGHT_FLAG_UNBOUNDED`
    /// there is no window and this is the culling radius.
    pub range: f32,
    /// Unit direction the light travels (spot axis d; for directional lights, from the sun).
    pub direction: [f32; 3],
    pub kind: u32,
    /// Linear colour × intensity: candela for point/spot, lux for directional.
    pub intensity: [f32; 3],
    pub spot_cos_outer: f32,
    pub spot_cos_inner: f32,
    /// Source radius, metres (the r → 0 clamp).
    pub radius: f32,
    pub flags: u32,
    /// Index of the light's `GpuLightShaping` record when `flags` has `LIGHT_FLAG_SHAPED`
    /// (render/shaping/gpu.rs), else 0.
    pub shaping: u32,
}

impl GpuLight {
    /// An area light's local X × half width (`LIGHT_RECT` / `LIGHT_DISK` only).
    pub fn area_half_x(&self) -> [f32; 3] {
        [self.spot_cos_outer, self.spot_cos_inner, self.radius]
    }
    /// An area light's half height (a disk: its radius).
    pub fn area_half_y(&self) -> f32 {
        f32::from_bits(self.shaping)
    }
    pub fn is_area(&self) -> bool {
        self.kind == LIGHT_RECT || self.kind == LIGHT_DISK
    }
    /// Culling sphere of an area light: its centre, range + half-diagonal (`None` otherwise).
    pub fn area_sphere(&self) -> Option<(glam::Vec3, f32)> {
        if !self.is_area() {
            return None;
        }
        let hx = glam::Vec3::from_array(self.area_half_x()).length();
        let extent = if self.kind == LIGHT_DISK {
            hx
        } else {
            hx.hypot(self.area_half_y())
        };
        Some((glam::Vec3::from_array(self.position), self.range + extent))
    }
}

/// Per-frame view constants (uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuView {
    pub clip_from_world: [[f32; 4]; 4],
    pub world_from_clip: [[f32; 4]; 4],
    /// Camera position, metres.
    pub camera_position: [f32; 3],
    /// Radiance → exposed value scale.
    pub exposure: f32,
    /// Sum of ambient colour × intensity, nits.
    pub ambient: [f32; 3],
    pub light_count: u32,
    /// Width, height, 1/width, 1/height of the target.
    pub viewport: [f32; 4],
}

/// Per-draw constants (one slot of a dynamic-offset uniform buffer).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuDraw {
    pub world_from_local: [[f32; 4]; 4],
    /// Inverse-transpose of the upper 3×3, as three padded columns.
    pub normal_from_local: [[f32; 4]; 3],
    /// Linear RGBA base colour.
    pub base_color: [f32; 4],
    /// Emitted luminance, nits.
    pub emissive: [f32; 3],
    pub metallic: f32,
    pub perceptual_roughness: f32,
    pub reflectance: f32,
    /// glTF `normalTexture.scale`; 0 when the material has no normal map (the shader's
    /// perturbation then returns the interpolated normal exactly).
    pub normal_scale: f32,
    pub _pad: f32,
}

/// `GpuShadowLight::technique` values. Must match `SHADOW_TECHNIQUE_*` in shadow_types.inc.wgsl.
pub const SHADOW_TECHNIQUE_HARD: u32 = 0;
pub const SHADOW_TECHNIQUE_PCF: u32 = 1;
pub const SHADOW_TECHNIQUE_VSM: u32 = 2;
pub const SHADOW_TECHNIQUE_ESM: u32 = 3;
pub const SHADOW_TECHNIQUE_EVSM: u32 = 4;
pub const SHADOW_TECHNIQUE_MSM: u32 = 5;
pub const SHADOW_TECHNIQUE_PCSS: u32 = 6;
/// Visibility from the screen-space shadow mask (layer in `GpuShadowLight::first_view`).
pub const SHADOW_TECHNIQUE_MASK: u32 = 7;

/// Shadow record of one `FrameLights` entry (48 bytes; storage array indexed like `lights`).
/// `view_count == 0`: the light is not shadowed this frame (visibility 1, no lookup), unless
/// `technique == SHADOW_TECHNIQUE_MASK` (visibility from its screen-mask layer).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowLight {
    /// World-space light position (point lights pick their cube face from it).
    pub position: [f32; 3],
    /// `LIGHT_*` kind.
    pub kind: u32,
    /// `SHADOW_TECHNIQUE_*` as sampled on the GPU (after fallbacks).
    pub technique: u32,
    /// PCF kernel edge (odd); 1 for `Hard`; PCSS: filter taps.
    pub kernel: u32,
    /// Index of the light's first view in the shadow view array; `SHADOW_TECHNIQUE_MASK`:
    /// the light's layer of the screen-space shadow mask.
    pub first_view: u32,
    /// 1 spot, 6 point (cube faces in `shadow::views::CUBE_FACES` order), N cascades.
    pub view_count: u32,
    /// `ShadowBias::normal_offset_texels`.
    pub normal_offset_texels: f32,
    /// Technique parameters (see `render::shadow::data::gpu_technique`): VSM (bleed
    /// reduction, min variance, -); ESM (exponent, -, -); EVSM (c⁺, c⁻, bleed reduction);
    /// MSM (moment bias, -, -); PCSS (light size m or rad, max penumbra texels, blocker taps).
    pub param0: f32,
    pub param1: f32,
    pub param2: f32,
    /// Directional: each cascade's far bound, metres of view depth (`f32::MAX` past the last
    /// cascade); spot and point: all `f32::MAX`. The cascade of p is the number of bounds
    /// before it (branch-free, see `light_visibility` in shadow.inc.wgsl).
    pub cascade_far_m: [f32; 4],
    /// Directional: where each cascade's blend band starts (`== cascade_far_m` for the last).
    pub cascade_blend_start_m: [f32; 4],
}

/// One shadow view as the sampling shaders see it (96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowView {
    /// Reverse-Z depth (1 at the near plane, 0 at far); `w` is the distance along the view axis for
    /// perspective views and 1 for cascades.
    pub clip_from_world: [[f32; 4]; 4],
    /// Tile in atlas UV: (u0, v0, width, height).
    pub uv_rect: [f32; 4],
    /// World size of a texel at `clip.w == 1` (cascades: absolute), metres.
    pub texel_size_m: f32,
    /// Cascades only (0 otherwise): view-depth range and blend start, metres.
    pub cascade_near_m: f32,
    pub cascade_far_m: f32,
    pub cascade_blend_start_m: f32,
    /// The view's near and far planes, metres (linear depth for moments and PCSS).
    pub depth_near_m: f32,
    pub depth_far_m: f32,
    /// 1 for orthographic views (cascades), 0 for perspective.
    pub orthographic: u32,
    /// Cascade index (debug tint), 0 for spot and point views.
    pub cascade_index: u32,
}

/// `GpuShadowGlobals::debug` values. Must match `SHADOW_DEBUG_*` in shadow_types.inc.wgsl.
pub const SHADOW_DEBUG_NONE: u32 = 0;
pub const SHADOW_DEBUG_CASCADES: u32 = 1;

/// One record of the shadow light table (render/shadow/table.rs), read texel by texel in
/// shadow.inc.wgsl: texels 0–4 the light's [`GpuShadowLight`], 5–8 a copy of its
/// [`GpuLight`], so that Forward's deferred shadowed loop (`SHADOW_DEFER`), which evaluates
/// a shadowed light a second time, fetches it as 4 texels instead of 16 storage loads per lane.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowLightRecord {
    pub shadow: GpuShadowLight,
    pub light: GpuLight,
}

/// Frame-wide shadow constants (uniform, 48 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowGlobals {
    pub camera_position: [f32; 3],
    /// `SHADOW_DEBUG_*`: cascades = tint each pixel by the cascade it samples.
    pub debug: u32,
    /// Unit camera forward (cascade selection by view depth).
    pub camera_forward: [f32; 3],
    pub _pad0: u32,
    /// 1 / atlas texture width, height.
    pub atlas_texel: [f32; 2],
    /// Atlas texture width, height, texels (`FrameShadows::atlas_extent`).
    pub atlas_size: [f32; 2],
}

/// One moment-tile pass's uniform (one 256-byte dynamic-offset slot per tile): converts the
/// depth tile at `rect` into moments and blurs them (`render/shadow/moments.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMomentTile {
    /// The tile in the atlas, texels: x, y, size, blur radius.
    pub rect: [u32; 4],
    /// `SHADOW_TECHNIQUE_*` of the light (VSM, ESM, EVSM or MSM).
    pub technique: u32,
    /// 1 for orthographic views (depth already linear).
    pub orthographic: u32,
    pub depth_near_m: f32,
    pub depth_far_m: f32,
    /// ESM: exponent; EVSM: c⁺, c⁻.
    pub exponents: [f32; 2],
    /// Gaussian σ of the blur, texels.
    pub sigma_texels: f32,
    pub _pad: f32,
}

/// The shadow pass's per-view uniform (one 256-byte dynamic-offset slot each; 64 bytes used).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuShadowPassView {
    pub clip_from_world: [[f32; 4]; 4],
}
