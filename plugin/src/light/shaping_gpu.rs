//! Shader-layout structs of light shaping and the environment light (`Gpu*`, `#[repr(C)]` +
//! `Pod`), mirroring `render/shaping/shaping.inc.wgsl` field by field; a naga test checks every
//! size and offset. Must match the WGSL: change both together.

use bytemuck::{Pod, Zeroable};

/// `GpuLight::flags` bit: the light has a `GpuLightShaping` record at `GpuLight::shaping`.
/// Must match `LIGHT_FLAG_SHAPED` in shaping.inc.wgsl.
pub const LIGHT_FLAG_SHAPED: u32 = 2;

/// `GpuLightShaping::cookie_kind` values. Must match `COOKIE_*` in shaping.inc.wgsl.
pub const COOKIE_NONE: u32 = 0;
pub const COOKIE_PROJECTED: u32 = 1;
pub const COOKIE_CUBE: u32 = 2;
pub const COOKIE_TILED: u32 = 3;

/// `GpuEnvironment::mode` values. Must match `ENV_MODE_*` in shaping.inc.wgsl.
pub const ENV_MODE_SH9: u32 = 0;
pub const ENV_MODE_MAP: u32 = 1;
pub const ENV_MODE_AMBIENT: u32 = 2;

/// Per-light shaping record (160 bytes; storage array indexed by `GpuLight::shaping`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLightShaping {
    /// Rigid light-local from world (IES angles, cube-cookie directions).
    pub light_from_world: [[f32; 4]; 4],
    /// Spot projector, world → clip (projected cookies); light-space uv from world (tiled).
    pub clip_from_world: [[f32; 4]; 4],
    /// `COOKIE_*`.
    pub cookie_kind: u32,
    /// First layer in the cookie array.
    pub cookie_layer: u32,
    /// World size of a cookie texel 1 m from the light, metres (mip selection).
    pub cookie_texel_at_1m: f32,
    /// First row in the IES atlas.
    pub ies_first_row: u32,
    /// Rows of the IES table; 0 = no profile.
    pub ies_rows: u32,
    pub _pad: [u32; 3],
}

/// The environment light's diffuse data (uniform, 176 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuEnvironment {
    /// Radiance SH coefficients L_lm (nits), `SH_LM` order, rgb + unused w.
    pub sh: [[f32; 4]; 9],
    /// Constant irradiance (lux) of the ambient mode, rgb + unused w.
    pub ambient_irradiance: [f32; 4],
    /// `ENV_MODE_*`.
    pub mode: u32,
    /// Irradiance map size, texels.
    pub map_width: u32,
    pub map_height: u32,
    /// `intensity_scale`, applied to the irradiance map in the shader (SH and ambient are
    /// scaled on upload).
    pub map_scale: f32,
}
