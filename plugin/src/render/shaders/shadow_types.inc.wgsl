// Shader-side mirrors of the Gpu*Shadow* structs of plugin/src/gpu_types.rs (a test checks
// sizes and offsets with naga). Included by shadow.inc.wgsl and the shadow pass.

const SHADOW_TECHNIQUE_HARD: u32 = 0u;
const SHADOW_TECHNIQUE_PCF: u32 = 1u;

struct GpuShadowLight {
    position: vec3<f32>,
    kind: u32,
    technique: u32,
    kernel: u32,
    first_view: u32,
    view_count: u32,
    normal_offset_texels: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct GpuShadowView {
    clip_from_world: mat4x4<f32>,
    uv_rect: vec4<f32>,
    texel_size_m: f32,
    cascade_near_m: f32,
    cascade_far_m: f32,
    cascade_blend_start_m: f32,
}

struct GpuShadowGlobals {
    camera_position: vec3<f32>,
    atlas_texel: f32,
    camera_forward: vec3<f32>,
    atlas_size: f32,
}

struct GpuShadowPassView {
    clip_from_world: mat4x4<f32>,
}
