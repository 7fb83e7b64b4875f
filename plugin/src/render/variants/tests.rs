//! The reachable set is what the modes request, and every variant of it validates.

use super::*;

/// The reachable variants of the covering light kinds (every other key dimension complete)
/// compose and validate with both capability sets; `example_game variants` validates the whole
/// reachable set (too large for the suite: counts and times in docs/shader-variants.md).
#[test]
fn every_covering_variant_validates_with_lavapipe_and_downlevel_capabilities() {
    let t = std::time::Instant::now();
    let variants = reachable_with(&covering_light_kinds());
    let composed = t.elapsed();
    let report = validate_all(&variants);
    let n = report.reachable.max(1) as f64;
    eprintln!(
        "covering variants: {} enumerated in {composed:?}, composed + validated in {:?} \
         (per variant, summed over threads: compose {:.3} ms, validate x2 {:.3} ms)",
        report.reachable,
        t.elapsed() - composed,
        report.compose_time.as_secs_f64() * 1e3 / n,
        report.validate_time.as_secs_f64() * 1e3 / n,
    );
    assert!(report.errors.is_empty(), "{:#?}", report.errors);
    assert_eq!(report.validated, report.reachable);
}

#[test]
fn covering_kinds_are_reachable_and_cover_every_light_and_unlit_combination() {
    let all: HashSet<_> = reachable_light_kinds().into_iter().collect();
    let cover = covering_light_kinds();
    assert!(cover.iter().all(|k| all.contains(k)));
    // Per-light combinations other than the area flag (which rides on every other entry).
    let no_area = |k: &LightKinds| LightKinds {
        area: false,
        ..k.lights_only()
    };
    let lights: HashSet<_> = all.iter().map(no_area).collect();
    let unlit: HashSet<_> = all.iter().map(|k| k.unlit_only()).collect();
    assert_eq!((lights.len(), unlit.len()), (51, 16));
    for l in &lights {
        assert!(cover.iter().any(|k| no_area(k) == *l));
    }
    for u in &unlit {
        assert!(cover.iter().any(|k| k.unlit_only() == *u));
    }
    assert!(cover.iter().filter(|k| k.area).count() >= 26);
    assert_eq!(cover.len(), 52);
}

#[test]
fn reachable_light_kinds_respect_what_a_frame_can_have() {
    let kinds = reachable_light_kinds();
    // 16 unlit combinations × (3 × 3 × 3 light states, IES doubling the 24 with a point or
    // spot light) × area lights absent / present: 16 × (3 + 24 × 2) × 2 = 1632.
    assert_eq!(kinds.len(), 1632);
    let distinct: HashSet<_> = kinds.iter().collect();
    assert_eq!(distinct.len(), kinds.len());
    for k in &kinds {
        assert!(!k.cookie_tiled || k.directional, "{k:?}");
        assert!(!k.cookie_cube || k.point, "{k:?}");
        assert!(!k.cookie_projected || k.spot, "{k:?}");
        assert!(!k.ies || k.point || k.spot, "{k:?}");
    }
    // The old validation list is inside the reachable set.
    for k in crate::render::stages::all_light_kinds() {
        assert!(distinct.contains(&k), "{k:?}");
    }
}

#[test]
fn reachable_set_has_every_pipeline_kind_and_no_duplicate_source() {
    let variants = reachable_with(&covering_light_kinds());
    let sources: HashSet<ShaderSpec> = variants.iter().map(|v| v.source).collect();
    assert_eq!(sources.len(), variants.len());
    let kinds: HashSet<&str> = variants.iter().map(|v| v.pipeline).collect();
    for kind in [
        "forward",
        "forward/transparent",
        "clustered",
        "tiled-forward",
        "tiled/cull",
        "tiled-deferred/shade",
        "forward-multi-pass",
        "forward-multi-pass/resolve",
        "deferred/gbuffer",
        "deferred/light",
        "deferred-lighting/accumulate",
        "deferred/debug",
        "sky",
        "planar shadows",
        "shadow volumes/extrude",
        "shadow volumes/stencil",
        "tonemap",
    ] {
        assert!(kinds.contains(kind), "{kind} missing from {kinds:?}");
    }
    // Each def the shaders test appears in some reachable variant (a def no variant turns on
    // is dead code in the shaders).
    let mut used = ShaderDefs::empty();
    for v in &variants {
        if let Ok(defs) = v.key.split(',').try_fold(ShaderDefs::empty(), |acc, n| {
            ShaderDefs::from_name(n).map(|d| acc | d).ok_or(())
        }) {
            used |= defs;
        }
    }
    assert!(used.contains(ShaderDefs::FORCE_EARLY_DEPTH | ShaderDefs::SHADOW_DEFER));
}

#[test]
fn the_downlevel_set_is_the_smaller_one() {
    let (full, low) = (lavapipe_capabilities(), downlevel_capabilities());
    assert!(full.contains(low) && full != low);
    assert!(full.contains(naga::valid::Capabilities::EARLY_DEPTH_TEST));
    assert!(!low.contains(naga::valid::Capabilities::CUBE_ARRAY_TEXTURES));
}
