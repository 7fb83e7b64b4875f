//! `FrameShadows` → the sampling shaders' plain data (pure; no device).
//!
//! Consumes `FrameShadows`, the frame's light and draw counts and the camera; produces one
//! [`GpuShadowLight`] per `FrameLights` entry (indexed like `lights`), the flat
//! [`GpuShadowView`] list (lights in `FrameShadows` order, views in each light's order), one
//! receiver word per draw and the frame constants.

use glam::Vec3;

use crate::camera::ExtractedView;
use crate::gpu_types::{
    GpuShadowGlobals, GpuShadowLight, GpuShadowView, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT,
    SHADOW_TECHNIQUE_HARD, SHADOW_TECHNIQUE_PCF,
};
use crate::light::FrameLights;
use crate::shadow::{FrameShadows, ShadowLightKind, ShadowTechnique};

/// PCF kernel used in place of the techniques not yet implemented on the GPU.
pub const FALLBACK_PCF_KERNEL: u32 = 3;

/// How the GPU samples a technique: (`SHADOW_TECHNIQUE_*`, kernel, whether it is a fallback).
/// `Hard` and `Pcf` are native; Vsm/Esm/Evsm/Msm/Pcss fall back to PCF 3×3 (not yet
/// implemented on the GPU).
pub fn gpu_technique(t: ShadowTechnique) -> (u32, u32, bool) {
    match t {
        ShadowTechnique::Hard => (SHADOW_TECHNIQUE_HARD, 1, false),
        ShadowTechnique::Pcf { kernel } => (SHADOW_TECHNIQUE_PCF, kernel.clamp(1, 15) | 1, false),
        _ => (SHADOW_TECHNIQUE_PCF, FALLBACK_PCF_KERNEL, true),
    }
}

/// What the sampling bind group holds this frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShadowData {
    pub globals: GpuShadowGlobals,
    pub lights: Vec<GpuShadowLight>,
    pub views: Vec<GpuShadowView>,
    pub receivers: Vec<u32>,
    /// Techniques that fell back to PCF this frame (their names, for the log).
    pub fallbacks: Vec<&'static str>,
}

pub fn pack(
    shadows: &FrameShadows,
    lights: &FrameLights,
    draw_count: usize,
    view: &ExtractedView,
) -> ShadowData {
    let mut out = ShadowData {
        lights: vec![GpuShadowLight::default(); lights.lights.len()],
        receivers: (0..draw_count)
            .map(|i| u32::from(shadows.receives_shadow.get(i).copied().unwrap_or(true)))
            .collect(),
        ..Default::default()
    };
    let size = shadows.atlas_size.max(1) as f32;
    let forward = (-view.world_from_view.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
    out.globals = GpuShadowGlobals {
        camera_position: view.position.to_array(),
        atlas_texel: 1.0 / size,
        camera_forward: forward.to_array(),
        atlas_size: size,
    };
    for light in &shadows.lights {
        let Some(slot) = out.lights.get_mut(light.frame_light as usize) else {
            continue;
        };
        let (technique, kernel, fallback) = gpu_technique(light.technique);
        if fallback {
            out.fallbacks.push(light.technique.name());
        }
        let gpu_light = &lights.lights[light.frame_light as usize];
        *slot = GpuShadowLight {
            position: gpu_light.position,
            kind: match light.kind {
                ShadowLightKind::Directional => LIGHT_DIRECTIONAL,
                ShadowLightKind::Point => LIGHT_POINT,
                ShadowLightKind::Spot => LIGHT_SPOT,
            },
            technique,
            kernel,
            first_view: out.views.len() as u32,
            view_count: light.views.len() as u32,
            normal_offset_texels: light.bias.normal_offset_texels,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        };
        for v in &light.views {
            let (near, far, blend) = v
                .cascade
                .map_or((0.0, 0.0, 0.0), |c| (c.near_m, c.far_m, c.blend_start_m));
            out.views.push(GpuShadowView {
                clip_from_world: v.clip_from_world.to_cols_array_2d(),
                uv_rect: v.uv_rect,
                texel_size_m: v.texel_size_m,
                cascade_near_m: near,
                cascade_far_m: far,
                cascade_blend_start_m: blend,
            });
        }
    }
    out
}
