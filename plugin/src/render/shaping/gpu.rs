//! Shader-layout structs of light shaping, the environment light and the irradiance volumes
//! (`Gpu*`, `#[repr(C)]` + `Pod`), mirroring `render/shaping/shaping.inc.wgsl` field by field
//! (the naga test in `render/shaping/tests.rs` checks every size and offset; change both
//! together), and their packing from the CPU-typed frame data (`LightShape`,
//! `FrameEnvironment`, `FrameVolumes`). Consumed by the renderer's prepare step
//! (`render::prepare`, which rebases the world matrices while packing) and the shaping
//! uploads; nothing outside `render` sees these structs (the CPU reference reads the CPU types).

use bytemuck::{Pod, Zeroable};

use crate::irradiance::{FrameVolumes, MAX_VOLUMES};
use crate::light::shaping::{CookieKind, LightShape};
use crate::light::{EnvironmentDiffuse, FrameEnvironment};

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

/// The frame's volumes as the shader sees them (uniform, 16 + 8 × 96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuIrradianceVolumes {
    /// x: number of volumes.
    pub count: [u32; 4],
    pub volumes: [GpuIrradianceVolume; MAX_VOLUMES],
}

/// One volume (96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuIrradianceVolume {
    /// World → the unit cube [−½, ½]³.
    pub local_from_world: [[f32; 4]; 4],
    /// Probes per axis, then the first probe index.
    pub resolution: [u32; 4],
    /// x: normal offset, metres.
    pub params: [f32; 4],
}

/// One light's shaping record (world matrices as given; `render::prepare` rebases them).
pub fn pack_shape(shape: &LightShape) -> GpuLightShaping {
    let (cookie_kind, cookie_layer) = match shape.cookie {
        None => (COOKIE_NONE, 0),
        Some((CookieKind::Projected, l)) => (COOKIE_PROJECTED, l),
        Some((CookieKind::Cube, l)) => (COOKIE_CUBE, l),
        Some((CookieKind::Tiled, l)) => (COOKIE_TILED, l),
    };
    let (ies_first_row, ies_rows) = shape.ies.unwrap_or((0, 0));
    GpuLightShaping {
        light_from_world: shape.light_from_world.to_cols_array_2d(),
        clip_from_world: shape.clip_from_world.to_cols_array_2d(),
        cookie_kind,
        cookie_layer,
        cookie_texel_at_1m: shape.cookie_texel_at_1m,
        ies_first_row,
        ies_rows,
        _pad: [0; 3],
    }
}

/// The environment light's uniform (SH and ambient scaled by `intensity_scale` here, the
/// irradiance map by the shader).
pub fn pack_environment(env: &FrameEnvironment) -> GpuEnvironment {
    let s = env.light.intensity_scale.max(0.0);
    let d = &env.light.data;
    let mut sh = [[0.0; 4]; 9];
    for (i, c) in d.sh.coeffs.iter().enumerate() {
        sh[i] = (*c * s).extend(0.0).to_array();
    }
    GpuEnvironment {
        sh,
        ambient_irradiance: (d.ambient_irradiance * s).extend(0.0).to_array(),
        mode: match env.light.diffuse {
            EnvironmentDiffuse::Sh9 => ENV_MODE_SH9,
            EnvironmentDiffuse::IrradianceMap => ENV_MODE_MAP,
            EnvironmentDiffuse::Ambient => ENV_MODE_AMBIENT,
        },
        map_width: d.irradiance_map.width(),
        map_height: d.irradiance_map.height(),
        map_scale: s,
    }
}

/// The irradiance volumes' uniform (world matrices as given; `render::prepare` rebases them).
pub fn pack_volume_records(v: &FrameVolumes) -> GpuIrradianceVolumes {
    let mut g = GpuIrradianceVolumes {
        count: [v.volumes.len() as u32, 0, 0, 0],
        ..Default::default()
    };
    for (i, v) in v.volumes.iter().enumerate() {
        let r = v.probes.resolution;
        g.volumes[i] = GpuIrradianceVolume {
            local_from_world: v.local_from_world.to_cols_array_2d(),
            resolution: [r.x, r.y, r.z, v.first_probe],
            params: [v.normal_offset_m, 0.0, 0.0, 0.0],
        };
    }
    g
}
