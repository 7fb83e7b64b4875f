#define_import_path antumbra::types

// Shader-side mirrors of plugin/src/gpu_types.rs. Must match the Rust structs field by field;
// a test checks sizes and offsets with naga.

const LIGHT_DIRECTIONAL: u32 = 0u;
const LIGHT_POINT: u32 = 1u;
const LIGHT_SPOT: u32 = 2u;
// Area lights (area.inc.wgsl; layout in gpu_types.rs LIGHT_RECT).
const LIGHT_RECT: u32 = 3u;
const LIGHT_DISK: u32 = 4u;
const LIGHT_FLAG_SPOT_HARD: u32 = 1u;
// No range window (an infinite range); `range` is then the culling radius. Bit 2 is
// LIGHT_FLAG_SHAPED (shaping.inc.wgsl).
const LIGHT_FLAG_UNBOUNDED: u32 = 4u;

struct GpuLight {
    position: vec3<f32>,
    range: f32,
    direction: vec3<f32>,
    kind: u32,
    intensity: vec3<f32>,
    spot_cos_outer: f32,
    spot_cos_inner: f32,
    radius: f32,
    flags: u32,
    shaping: u32,
}

struct GpuView {
    clip_from_world: mat4x4<f32>,
    world_from_clip: mat4x4<f32>,
    camera_position: vec3<f32>,
    exposure: f32,
    ambient: vec3<f32>,
    light_count: u32,
    viewport: vec4<f32>,
}

struct GpuDraw {
    world_from_local: mat4x4<f32>,
    normal_from_local: mat3x3<f32>,
    base_color: vec4<f32>,
    emissive: vec3<f32>,
    metallic: f32,
    perceptual_roughness: f32,
    reflectance: f32,
    normal_scale: f32,
    _pad: f32,
}
