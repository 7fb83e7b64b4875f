//! Shadows of area lights (`RectLight`, `DiskLight`) and the ray-tracing switch.
//!
//! Consumes a light's `ShadowSettings` technique and `ShadowConfig::raytracing`; produces the
//! technique the frame uses ([`frame_technique`]) and, for area lights, whether that technique
//! can shadow them ([`area_technique_supported`]) and the wide perspective view their shadow
//! maps are rendered with ([`AREA_SHADOW_HALF_ANGLE_RAD`]).
//!
//! Why: an area light's V is the fraction of its emitter a point sees. `Raytraced` evaluates
//! it directly (rays to stratified points of the emitter, `render::shadow::raytrace`). Where a
//! frame turns ray tracing off (`ShadowConfig::raytracing = false`: a quality setting, or an
//! adapter without the compute tracer, `Renderer::supports_raytraced_shadows`), `Raytraced`
//! becomes PCSS with the light's own size: for an area light a shadow map rendered from the
//! emitter's centre through a wide frustum facing its emission direction, filtered with the
//! emitter's extent (half diagonal, a disk's radius) as the light size. Every shadow-map
//! technique works the same way on area lights; the other screen-mask techniques (planar,
//! volumes, external masks) do not know an emitter and are refused with a warning.
//!
//! Invariant: the substitution depends on the settings and the switch only, so a light's
//! technique is stable from frame to frame while neither changes.

use super::ShadowTechnique;

/// Half angle of an area light's shadow-map frustum around its emission direction (65°: a
/// 130° view). Receivers beyond it are unshadowed; there the emitter is seen at more than
/// 65° from its normal, and its radiance carries `cos θ_e` < 0.42.
pub const AREA_SHADOW_HALF_ANGLE_RAD: f32 = 65.0 * std::f32::consts::PI / 180.0;

/// The PCSS a `Raytraced` light falls back to when ray tracing is off (`light_size` 0: the
/// light's own size, `view_geometry::resolve_light_size`).
pub const RAYTRACE_FALLBACK: ShadowTechnique = ShadowTechnique::Pcss {
    light_size: 0.0,
    blocker_samples: 16,
    filter_samples: 16,
    max_penumbra_texels: 16,
};

/// The technique this frame uses for a light set to `t`: `Raytraced` becomes
/// [`RAYTRACE_FALLBACK`] where `raytracing` is off; everything else is unchanged.
pub fn frame_technique(t: ShadowTechnique, raytracing: bool) -> ShadowTechnique {
    match t {
        ShadowTechnique::Raytraced { .. } if !raytracing => RAYTRACE_FALLBACK,
        other => other,
    }
}

/// Can `t` (after [`frame_technique`]) shadow an area light? `Raytraced` and the shadow-map
/// techniques can; the other screen-mask techniques cannot.
pub fn area_technique_supported(t: ShadowTechnique) -> bool {
    matches!(t, ShadowTechnique::Raytraced { .. }) || !t.uses_screen_mask()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raytraced_falls_back_to_pcss_only_when_ray_tracing_is_off() {
        let rt = ShadowTechnique::Raytraced {
            rays: 8,
            denoise: true,
        };
        assert_eq!(frame_technique(rt, true), rt);
        assert_eq!(frame_technique(rt, false), RAYTRACE_FALLBACK);
        let pcf = ShadowTechnique::Pcf { kernel: 3 };
        assert_eq!(frame_technique(pcf, false), pcf);
        assert!(area_technique_supported(rt));
        assert!(area_technique_supported(RAYTRACE_FALLBACK));
        assert!(!area_technique_supported(ShadowTechnique::Volume));
        assert!(!area_technique_supported(ShadowTechnique::ScreenMask));
    }
}
