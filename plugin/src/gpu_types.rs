//! Shader-layout structs (`Gpu*`): `#[repr(C)]` + `Pod`, each mirroring the WGSL struct of
//! the same name in `render/shaders/types.inc.wgsl` field by field. A test checks every size
//! and offset against naga's layout of the WGSL. Must match the WGSL: change both together.

use bytemuck::{Pod, Zeroable};

/// `GpuLight::kind` values. Must match `LIGHT_*` in types.inc.wgsl.
pub const LIGHT_DIRECTIONAL: u32 = 0;
pub const LIGHT_POINT: u32 = 1;
pub const LIGHT_SPOT: u32 = 2;

/// `GpuLight::flags` bits. Must match `LIGHT_FLAG_*` in types.inc.wgsl.
pub const LIGHT_FLAG_SPOT_HARD: u32 = 1;

/// One light as the shaders see it (64 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLight {
    /// World-space position, metres (unused for directional lights).
    pub position: [f32; 3],
    /// Range, metres; the window reaches 0 here.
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
    pub _pad: u32,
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
    pub _pad: [f32; 2],
}
