//! `FrameShadows` → the sampling shaders' plain data (pure; no device).
//!
//! Consumes `FrameShadows` (world space), the frame's packed lights, draw count, camera and
//! render origin (view matrices are rebased while packing); produces one
//! [`GpuShadowLight`] per `FrameLights` entry (indexed like `lights`), the flat
//! [`GpuShadowView`] list (lights in `FrameShadows` order, views in each light's order), one
//! receiver word per draw and the frame constants. A screen-mask light's record has
//! `SHADOW_TECHNIQUE_MASK`, no views, and its mask layer in `first_view`.

use glam::{DVec3, Vec3};

use crate::camera::ExtractedView;
use crate::render::gpu_types::GpuLight;
use crate::render::gpu_types::{
    GpuShadowGlobals, GpuShadowLight, GpuShadowView, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT,
    SHADOW_TECHNIQUE_ESM, SHADOW_TECHNIQUE_EVSM, SHADOW_TECHNIQUE_HARD, SHADOW_TECHNIQUE_MASK,
    SHADOW_TECHNIQUE_MSM, SHADOW_TECHNIQUE_PCF, SHADOW_TECHNIQUE_PCSS, SHADOW_TECHNIQUE_VSM,
};
use crate::render::prepare::rebase_matrix;
use crate::shadow::{FrameShadows, MomentFormat, ShadowLightKind, ShadowTechnique, ShadowView};

/// Minimum variance of the VSM Chebyshev bound, in linear depth² (depth over the view's
/// [near, far]): 1e-6 = a standard deviation of 0.1 % of the range (1.5 cm for a 15 m spot),
/// enough to absorb f32 rounding of `E[d²] − E[d]²` on flat receivers.
pub const VSM_MIN_VARIANCE: f32 = 1e-6;

/// Largest ESM exponent whose moments `exp(c (d − 1))` stay normal (≥ 6.1e-5, e^−9.7) in f16
/// over d ∈ [0, 1]: below that a lit receiver's moment underflows to 0 and reads as shadowed.
pub const ESM_MAX_EXPONENT_F16: f32 = 9.7;

/// How the GPU samples a technique: (`SHADOW_TECHNIQUE_*`, kernel, params; see
/// `GpuShadowLight::param0`). `f16_moments`: the moment atlas is Rgba16Float this frame, so
/// the exponents are clamped to what f16 holds. PCSS's `light_size` must already be resolved
/// (0 = the light's own size is done by the CPU side).
pub fn gpu_technique(t: ShadowTechnique, f16_moments: bool) -> (u32, u32, [f32; 3]) {
    match t.clamped() {
        ShadowTechnique::Hard => (SHADOW_TECHNIQUE_HARD, 1, [0.0; 3]),
        ShadowTechnique::Pcf { kernel } => {
            (SHADOW_TECHNIQUE_PCF, kernel.clamp(1, 15) | 1, [0.0; 3])
        }
        ShadowTechnique::Vsm {
            bleed_reduction, ..
        } => (
            SHADOW_TECHNIQUE_VSM,
            1,
            [bleed_reduction, VSM_MIN_VARIANCE, 0.0],
        ),
        ShadowTechnique::Esm { exponent } => {
            let c = if f16_moments {
                exponent.min(ESM_MAX_EXPONENT_F16)
            } else {
                exponent
            };
            (SHADOW_TECHNIQUE_ESM, 1, [c, 0.0, 0.0])
        }
        ShadowTechnique::Evsm { exponents, .. } => {
            let max = if f16_moments {
                MomentFormat::F16.max_evsm_exponent()
            } else {
                MomentFormat::F32.max_evsm_exponent()
            };
            let [p, n] = exponents.map(|c| c.min(max));
            (SHADOW_TECHNIQUE_EVSM, 1, [p, n, 0.0])
        }
        ShadowTechnique::Msm { moment_bias } => (SHADOW_TECHNIQUE_MSM, 1, [moment_bias, 0.0, 0.0]),
        ShadowTechnique::Pcss {
            light_size,
            blocker_samples,
            filter_samples,
            max_penumbra_texels,
        } => (
            SHADOW_TECHNIQUE_PCSS,
            filter_samples.max(1),
            [
                light_size,
                max_penumbra_texels.max(1) as f32,
                blocker_samples.max(1) as f32,
            ],
        ),
        ShadowTechnique::ScreenMask
        | ShadowTechnique::Planar { .. }
        | ShadowTechnique::Volume
        | ShadowTechnique::Raytraced { .. } => (SHADOW_TECHNIQUE_MASK, 1, [0.0; 3]),
    }
}

/// What the sampling bind group holds this frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShadowData {
    pub globals: GpuShadowGlobals,
    pub lights: Vec<GpuShadowLight>,
    pub views: Vec<GpuShadowView>,
    pub receivers: Vec<u32>,
}

/// Frame options of the sampling data.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PackOptions {
    /// The moment atlas is Rgba16Float (exponents clamped to f16).
    pub f16_moments: bool,
    /// `SHADOW_DEBUG_*`.
    pub debug: u32,
    /// The render origin (`render::prepare`): view matrices are packed relative to it.
    pub origin: DVec3,
}

/// `lights`: the frame's packed lights (`Prepared::lights`, already relative to
/// `options.origin`), indexed like `FrameLights`; `sampled`: the view as its tile holds it
/// (the atlas cache's `Schedule::sampled`: a deferred view's last rendered copy; `|v| v`
/// when every tile holds its view).
pub fn pack<'a>(
    shadows: &'a FrameShadows,
    sampled: impl Fn(&'a ShadowView) -> &'a ShadowView,
    lights: &[GpuLight],
    draw_count: usize,
    view: &ExtractedView,
    options: PackOptions,
) -> ShadowData {
    let mut out = ShadowData {
        lights: vec![GpuShadowLight::default(); lights.len()],
        receivers: (0..draw_count)
            .map(|i| u32::from(shadows.receives_shadow.get(i).copied().unwrap_or(true)))
            .collect(),
        ..Default::default()
    };
    let size = shadows.atlas_extent.map(|e| e.max(1) as f32);
    let forward = (-view.world_from_view.z_axis.truncate()).normalize_or(Vec3::NEG_Z);
    out.globals = GpuShadowGlobals {
        camera_position: view.position.as_vec3().to_array(),
        atlas_texel: size.map(|e| 1.0 / e),
        camera_forward: forward.to_array(),
        atlas_size: size,
        debug: options.debug,
        ..Default::default()
    };
    for light in &shadows.lights {
        let Some(slot) = out.lights.get_mut(light.frame_light as usize) else {
            continue;
        };
        let (technique, kernel, [param0, param1, param2]) =
            gpu_technique(light.technique, options.f16_moments);
        // PCSS's penumbra uses the emitter's diameter (its `light_size` is a radius).
        let param0 =
            if technique == SHADOW_TECHNIQUE_PCSS && light.kind != ShadowLightKind::Directional {
                2.0 * param0
            } else {
                param0
            };
        let gpu_light = &lights[light.frame_light as usize];
        *slot = GpuShadowLight {
            position: gpu_light.position,
            kind: match light.kind {
                ShadowLightKind::Directional => LIGHT_DIRECTIONAL,
                ShadowLightKind::Point => LIGHT_POINT,
                ShadowLightKind::Spot => LIGHT_SPOT,
            },
            technique,
            kernel,
            // Screen-mask lights: `first_view` is the mask layer (no views).
            first_view: light.mask_layer.unwrap_or(out.views.len() as u32),
            view_count: light.views.len() as u32,
            normal_offset_texels: light.bias.normal_offset_texels,
            param0,
            param1,
            param2,
            cascade_far_m: [f32::MAX; 4],
            cascade_blend_start_m: [f32::MAX; 4],
        };
        for (i, c) in light
            .views
            .iter()
            .filter_map(|v| sampled(v).cascade)
            .take(4)
            .enumerate()
        {
            slot.cascade_far_m[i] = c.far_m;
            slot.cascade_blend_start_m[i] = c.blend_start_m;
        }
        for (index, v) in light.views.iter().map(&sampled).enumerate() {
            let (near, far, blend) = v
                .cascade
                .map_or((0.0, 0.0, 0.0), |c| (c.near_m, c.far_m, c.blend_start_m));
            out.views.push(GpuShadowView {
                clip_from_world: rebase_matrix(&v.clip_from_world, options.origin)
                    .to_cols_array_2d(),
                uv_rect: v.uv_rect,
                texel_size_m: v.texel_size_m,
                cascade_near_m: near,
                cascade_far_m: far,
                cascade_blend_start_m: blend,
                depth_near_m: v.near_m,
                depth_far_m: v.far_m,
                orthographic: u32::from(v.orthographic),
                cascade_index: if v.cascade.is_some() { index as u32 } else { 0 },
            });
        }
    }
    out
}
