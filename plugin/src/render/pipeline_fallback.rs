//! Which compiled variant may stand in for another while the exact one compiles
//! (`render::pipeline_cache`): the superset rule, then the subset rule, over [`ShaderDefs`].
//!
//! Consumes the defs a frame needs and those of a ready candidate; produces the candidate's
//! cost or `None` when it may not stand in. **Superset** (same image): a def may be compiled
//! in unused only where the shader tests the light's own data before using it, so an unused
//! branch costs time, not correctness ([`SUPERSET_SAFE`], checked def by def in
//! docs/pipeline-compilation.md); the environment and irradiance-volume defs must not be extra
//! (their uniforms keep the last environment's values when it is gone). Shadows: a shadowed
//! candidate's build must be at least as general (the full build ⊒ `SHADOW_PCF_ONLY` ⊒
//! `SHADOW_PCF3`; the deferred-lookup loop and the plain loop are both correct).
//! **Subset** (render with what is ready, the feature a few frames late): a candidate may
//! *lack* defs of [`DROPPABLE`] — a light kind (those lights not drawn yet), IES or cookies
//! (the light unshaped), the environment, ambient or irradiance volume (that term missing),
//! shadows (the lights unshadowed; group 3 stays bound, which a pipeline without it ignores).
//! A subset always costs more than any superset ([`SUBSET_COST`] per missing def), so it
//! draws only when no same-image stand-in is ready. Everything else must match exactly:
//! material and pass defs (other bind groups), `PUNCTUAL`, instrumentation, debug views.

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

/// Defs a stand-in may lack (the subset rule): without them a shader skips a term whose data
/// it would read from bindings every frame layout has (frame group 0's shaping and
/// environment bindings, shadow group 3), so the frame draws the scene without that feature.
pub const DROPPABLE: ShaderDefs = SUPERSET_SAFE
    .union(ShaderDefs::ENVIRONMENT)
    .union(ShaderDefs::ENV_SH9)
    .union(ShaderDefs::ENV_MAP)
    .union(ShaderDefs::ENV_AMBIENT)
    .union(ShaderDefs::IRRADIANCE_VOLUME)
    .union(ShaderDefs::DIFFUSE_GI);

/// The cost of each def a subset stand-in lacks: more than any superset's extra defs.
pub const SUBSET_COST: u32 = 1000;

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

/// Whether the driver compiles part of a pipeline on its first draw rather than at creation:
/// a CPU rasterizer (lavapipe/llvmpipe builds its fragment code for the pipeline's state on
/// first use; the sky's first draw measured 10–15 ms against 2 ms steady on lavapipe,
/// docs/pipeline-compilation.md). GPU drivers compile at pipeline creation.
pub fn first_draw_compiles(adapter: &wgpu::AdapterInfo) -> bool {
    adapter.device_type == wgpu::DeviceType::Cpu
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

/// The cost of drawing a frame that needs `needed` with `candidate`, which lacks some
/// [`DROPPABLE`] defs (and, where `supersets`, may compile in extra superset-safe ones):
/// [`SUBSET_COST`] per lacking def (shadows count one) plus the extra defs; `None` when it
/// lacks another def, has an extra one that is not safe, or a shadow build less general than
/// the need's.
pub fn subset_cost(supersets: bool, candidate: ShaderDefs, needed: ShaderDefs) -> Option<u32> {
    let (c, n) = (candidate - SHADOW_DEFS, needed - SHADOW_DEFS);
    let (missing, extra) = (n - c, c - n);
    if !DROPPABLE.contains(missing) || !SUPERSET_SAFE.contains(extra) {
        return None;
    }
    let (cs, ns) = (candidate & SHADOW_DEFS, needed & SHADOW_DEFS);
    let (shadows_dropped, shadow_extra) = match (
        cs.contains(ShaderDefs::SHADOWS),
        ns.contains(ShaderDefs::SHADOWS),
    ) {
        (false, needs) if cs.is_empty() => (u32::from(needs), 0),
        (true, true) => (0, superset_cost(cs, ns)?),
        _ => return None,
    };
    let dropped = missing.bits().count_ones() + shadows_dropped;
    let extra = extra.bits().count_ones() + shadow_extra;
    if dropped == 0 || (!supersets && extra > 0) {
        return None;
    }
    Some(SUBSET_COST * dropped + extra)
}

/// The cost of `candidate` standing in for `needed`: [`superset_cost`] where `supersets`
/// (the adapter's [`supersets_pay`]), else only builds that cost nothing extra (an equivalent
/// shadow loop); failing that, [`subset_cost`] (the frame without the features the candidate
/// lacks).
pub fn stand_in_cost(supersets: bool, candidate: ShaderDefs, needed: ShaderDefs) -> Option<u32> {
    superset_cost(candidate, needed)
        .filter(|&cost| supersets || cost == 0)
        .or_else(|| subset_cost(supersets, candidate, needed))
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
    fn a_subset_stands_in_without_droppable_features_only() {
        let point = light_features(LightKinds {
            point: true,
            ..Default::default()
        });
        let ies = light_features(LightKinds {
            point: true,
            ies: true,
            ..Default::default()
        });
        let env = light_features(LightKinds {
            point: true,
            environment: Some(crate::light::EnvironmentDiffuse::Sh9),
            ..Default::default()
        });
        let lean = ShaderDefs::SHADOWS | ShaderDefs::SHADOW_PCF_ONLY | ShaderDefs::SHADOW_PCF3;
        // IES and the environment drop; so do shadows (one def).
        let cost = stand_in_cost(false, point, ies).expect("unshaped stands in");
        assert!(cost >= SUBSET_COST, "{cost}");
        assert!(stand_in_cost(false, point, env).is_some());
        assert_eq!(
            stand_in_cost(false, point, point | lean),
            Some(SUBSET_COST),
            "unshadowed"
        );
        // A same-image superset is always cheaper than a subset.
        let superset = stand_in_cost(true, ies, point).expect("superset");
        assert!(superset < SUBSET_COST);
        // Not: a missing material def, a leaner shadow build than needed, an extra def on a
        // CPU adapter, an extra environment, or nothing missing at all.
        let textured = point | ShaderDefs::BASE_COLOR_TEXTURE;
        assert_eq!(subset_cost(false, point, textured), None, "bind group 1");
        assert_eq!(
            subset_cost(false, point | lean, ies | ShaderDefs::SHADOWS),
            None,
            "the lean build lacks moments and PCSS"
        );
        assert_eq!(
            subset_cost(false, ies, env),
            None,
            "extra IES on a CPU adapter"
        );
        assert!(subset_cost(true, ies, env).is_some(), "extra IES on a GPU");
        assert_eq!(
            subset_cost(true, env, ies),
            None,
            "stale environment uniforms"
        );
        assert_eq!(subset_cost(true, point, point), None, "nothing dropped");
        let map = light_features(LightKinds {
            point: true,
            environment: Some(crate::light::EnvironmentDiffuse::IrradianceMap),
            ..Default::default()
        });
        assert_eq!(subset_cost(true, env, map), None, "another diffuse mode");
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
