#define_import_path antumbra::shadow_types

// Shader-side mirrors of the Gpu*Shadow* structs of plugin/src/gpu_types.rs (a test checks
// sizes and offsets with naga). Included by shadow.inc.wgsl, the shadow pass and the moment
// pass.

const SHADOW_TECHNIQUE_HARD: u32 = 0u;
const SHADOW_TECHNIQUE_PCF: u32 = 1u;
const SHADOW_TECHNIQUE_VSM: u32 = 2u;
const SHADOW_TECHNIQUE_ESM: u32 = 3u;
const SHADOW_TECHNIQUE_EVSM: u32 = 4u;
const SHADOW_TECHNIQUE_MSM: u32 = 5u;
const SHADOW_TECHNIQUE_PCSS: u32 = 6u;
// The screen-space shadow mask (layer in `first_view`, no views).
const SHADOW_TECHNIQUE_MASK: u32 = 7u;

const SHADOW_DEBUG_NONE: u32 = 0u;
const SHADOW_DEBUG_CASCADES: u32 = 1u;

struct GpuShadowLight {
    position: vec3<f32>,
    kind: u32,
    technique: u32,
    kernel: u32,
    first_view: u32,
    view_count: u32,
    normal_offset_texels: f32,
    param0_m: f32,
    param1_m: f32,
    param2_m: f32,
    cascade_far_m: vec4<f32>,
    cascade_blend_start_m: vec4<f32>,
}

struct GpuShadowView {
    clip_from_world: mat4x4<f32>,
    uv_rect: vec4<f32>,
    texel_size_m: f32,
    cascade_near_m: f32,
    cascade_far_m: f32,
    cascade_blend_start_m: f32,
    depth_near_m: f32,
    depth_far_m: f32,
    orthographic: u32,
    cascade_index: u32,
}

struct GpuShadowGlobals {
    camera_position: vec3<f32>,
    debug: u32,
    camera_forward: vec3<f32>,
    _pad0_m: u32,
    atlas_texel: vec2<f32>,
    atlas_size: vec2<f32>,
}

struct GpuShadowPassView {
    clip_from_world: mat4x4<f32>,
}

struct GpuMomentTile {
    rect: vec4<u32>,
    technique: u32,
    orthographic: u32,
    depth_near_m: f32,
    depth_far_m: f32,
    exponents: vec2<f32>,
    sigma_texels: f32,
    _pad: f32,
}

// Linear depth in [0, 1] over [near, far] from a stored reverse-Z depth d (perspective:
// d = n (f − z) / ((f − n) z), so z = f n / (n + d (f − n)); orthographic: d = 1 − linear).
fn shadow_linear_depth(d: f32, near: f32, far: f32, ortho: bool) -> f32 {
    let z = far * near / max(near + d * (far - near), 1e-30);
    return select((z - near) / (far - near), 1.0 - d, ortho);
}

// The moments technique t stores for linear depth z ∈ [0, 1] (blurred, then sampled by
// shadow_moment_visibility): VSM (z, z², −, −); ESM (exp(c (z − 1)), −, −, −), in (0, 1] so
// it never overflows; EVSM (p, p², n, n²) with p = exp(c⁺ w), n = −exp(−c⁻ w), w = 2z − 1;
// MSM (z, z², z³, z⁴).
fn shadow_moments(t: u32, z: f32, c: vec2<f32>) -> vec4<f32> {
    if t == SHADOW_TECHNIQUE_VSM {
        return vec4<f32>(z, z * z, 0.0, 0.0);
    }
    if t == SHADOW_TECHNIQUE_ESM {
        return vec4<f32>(exp(c.x * (z - 1.0)), 0.0, 0.0, 0.0);
    }
    if t == SHADOW_TECHNIQUE_EVSM {
        let w = 2.0 * z - 1.0;
        let p = exp(c.x * w);
        let n = -exp(-c.y * w);
        return vec4<f32>(p, p * p, n, n * n);
    }
    let z2 = z * z;
    return vec4<f32>(z, z2, z2 * z, z2 * z2);
}
