//! Which compiled variant may stand in for another while the exact one compiles
//! (`render::pipeline_cache`): the superset rule over [`ShaderDefs`].
//!
//! Consumes the defs a frame needs and those of a ready candidate; produces the candidate's
//! cost (defs it compiles in beyond the need) or `None` when it would draw a different image.
//! A def may be compiled in unused only where the shader tests the light's own data before
//! using it, so an unused branch costs time, not correctness ([`SUPERSET_SAFE`], checked def by
//! def in docs/pipeline-compilation.md). Everything else must match exactly: the environment
//! and irradiance-volume defs (their uniforms keep the last environment's values when it is
//! gone), material and pass defs (other bind groups), instrumentation, debug views. Shadows: a
//! frame with shadows needs a shadowed candidate whose build is at least as general (the full
//! build ⊒ `SHADOW_PCF_ONLY` ⊒ `SHADOW_PCF3`; the deferred-lookup loop and the plain loop are
//! both correct), a frame without shadows an unshadowed one (group 3 is not bound).

use crate::light::LightKinds;
use crate::render::shaders::ShaderDefs;

/// Defs that are correct compiled in and unused: each branches on the light's kind, its
/// `LIGHT_FLAG_SHAPED` flag, its IES row count or its cookie kind; `AMBIENT` adds
/// `view.ambient`, zero without ambient lights; `SHAPING_ANY` only declares bindings 3–9,
/// which every frame layout with shaping has.
pub const SUPERSET_SAFE: ShaderDefs = ShaderDefs::AMBIENT
    .union(ShaderDefs::LIGHT_DIRECTIONAL)
    .union(ShaderDefs::LIGHT_POINT)
    .union(ShaderDefs::LIGHT_SPOT)
    .union(ShaderDefs::LIGHT_SHAPING)
    .union(ShaderDefs::IES)
    .union(ShaderDefs::COOKIES)
    .union(ShaderDefs::COOKIE_TILED)
    .union(ShaderDefs::COOKIE_PROJECTED)
    .union(ShaderDefs::COOKIE_CUBE)
    .union(ShaderDefs::SHAPING_ANY);

const SHADOW_DEFS: ShaderDefs = ShaderDefs::SHADOWS
    .union(ShaderDefs::SHADOW_PCF_ONLY)
    .union(ShaderDefs::SHADOW_PCF3)
    .union(ShaderDefs::SHADOW_DEFER);

/// How lean a shadow build is: 0 the full build, 1 PCF only, 2 PCF with kernel ≤ 3.
fn leanness(defs: ShaderDefs) -> u32 {
    if defs.contains(ShaderDefs::SHADOW_PCF3) {
        2
    } else if defs.contains(ShaderDefs::SHADOW_PCF_ONLY) {
        1
    } else {
        0
    }
}

/// The cost of drawing a frame that needs `needed` with the variant `candidate` (defs compiled
/// in beyond the need, plus the shadow build's extra generality), or `None` when the image
/// would differ.
pub fn superset_cost(candidate: ShaderDefs, needed: ShaderDefs) -> Option<u32> {
    let (c, n) = (candidate - SHADOW_DEFS, needed - SHADOW_DEFS);
    if !c.contains(n) || !SUPERSET_SAFE.contains(c - n) {
        return None;
    }
    let (cs, ns) = (candidate & SHADOW_DEFS, needed & SHADOW_DEFS);
    let shadow_cost = match (
        cs.contains(ShaderDefs::SHADOWS),
        ns.contains(ShaderDefs::SHADOWS),
    ) {
        (false, false) => 0,
        (true, true) if leanness(cs) <= leanness(ns) => {
            leanness(ns) - leanness(cs)
                + u32::from(
                    cs.contains(ShaderDefs::SHADOW_DEFER) != ns.contains(ShaderDefs::SHADOW_DEFER),
                )
        }
        _ => return None,
    };
    Some((c - n).bits().count_ones() + shadow_cost)
}

/// Whether superset variants pay as stand-ins on this adapter: not on a CPU rasterizer
/// (lavapipe/llvmpipe runs never-taken uniform branches masked, so each extra def costs
/// 26–40 % of a Forward frame — docs/shader-variants.md — and the per-light superset drew the
/// `bench hitch` frames 4–6× slower than waiting for the compile, docs/pipeline-compilation.md).
/// There, a frame waits for its exact variant, and the warm set is the exact variants a frame
/// is likely to need next (the frame's key with shadows).
pub fn supersets_pay(adapter: &wgpu::AdapterInfo) -> bool {
    adapter.device_type != wgpu::DeviceType::Cpu
}

/// [`superset_cost`] where `supersets` (the adapter's [`supersets_pay`]), else only builds
/// that cost nothing extra (an equivalent shadow loop).
pub fn stand_in_cost(supersets: bool, candidate: ShaderDefs, needed: ShaderDefs) -> Option<u32> {
    superset_cost(candidate, needed).filter(|&cost| supersets || cost == 0)
}

/// The forward-family variants worth compiling in the background after a mode's first
/// frame: the frame's light kinds (their superset where [`supersets_pay`] said so),
/// unshadowed and with the lean shadow build a default `ShadowSettings` light uses, plain and
/// (when the frame draws textures) textured — so a new light kind, IES profile, cookie or
/// shadowed light finds a ready pipeline.
pub fn warm_keys(
    ctx: &crate::render::frame::FrameCtx,
    textured: bool,
) -> [(crate::render::forward::ForwardKey, ShaderDefs); 3] {
    use crate::render::shadow::{FEATURE, PCF_ONLY_FEATURE, PCF3_FEATURE};
    let kinds = if ctx.pipelines.supersets() {
        superset_kinds(ctx.kinds())
    } else {
        ctx.kinds()
    };
    let key = |base_color_texture| crate::render::forward::ForwardKey {
        kinds,
        base_color_texture,
    };
    let lean = FEATURE | PCF_ONLY_FEATURE | PCF3_FEATURE;
    [
        (key(false), ShaderDefs::empty()),
        (key(false), lean),
        (key(textured), ShaderDefs::empty()),
    ]
}

/// `kinds` with every per-light def a frame may add without a new environment or volume:
/// every light kind, IES and each cookie kind (the variant warmed as the fallback).
pub fn superset_kinds(kinds: LightKinds) -> LightKinds {
    LightKinds {
        ambient: true,
        directional: true,
        point: true,
        spot: true,
        ies: true,
        cookie_projected: true,
        cookie_cube: true,
        cookie_tiled: true,
        ..kinds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::shadow::FEATURE_SETS;
    use crate::render::stages::light_features;

    #[test]
    fn a_superset_of_safe_defs_covers_and_costs_its_extra_defs() {
        let point = light_features(LightKinds {
            point: true,
            ..Default::default()
        });
        let all = light_features(superset_kinds(LightKinds::default()));
        assert_eq!(superset_cost(point, point), Some(0));
        let cost = superset_cost(all, point).expect("the superset covers");
        assert!(cost >= 8, "{cost}");
        assert_eq!(superset_cost(point, all), None, "a subset does not cover");
    }

    #[test]
    fn environment_material_and_shadow_presence_must_match() {
        let env = light_features(LightKinds {
            environment: Some(crate::light::EnvironmentDiffuse::Sh9),
            ..Default::default()
        });
        let none = ShaderDefs::empty();
        assert_eq!(superset_cost(env, none), None, "stale environment uniforms");
        let textured = ShaderDefs::BASE_COLOR_TEXTURE;
        assert_eq!(superset_cost(textured, none), None, "another bind group 1");
        assert_eq!(
            superset_cost(ShaderDefs::SHADOWS, none),
            None,
            "group 3 unbound"
        );
        assert_eq!(
            superset_cost(none, ShaderDefs::SHADOWS),
            None,
            "no shadows drawn"
        );
    }

    #[test]
    fn a_more_general_shadow_build_covers_a_leaner_one() {
        let full = ShaderDefs::SHADOWS;
        for &set in FEATURE_SETS {
            assert!(superset_cost(full, set).is_some(), "{set:?}");
            assert_eq!(superset_cost(set, set), Some(0));
        }
        let pcf3 = ShaderDefs::SHADOWS | ShaderDefs::SHADOW_PCF_ONLY | ShaderDefs::SHADOW_PCF3;
        assert_eq!(
            superset_cost(pcf3, full),
            None,
            "the lean build lacks moments and PCSS"
        );
    }
}
