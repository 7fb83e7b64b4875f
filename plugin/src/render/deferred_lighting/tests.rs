//! Shader validation without a GPU (every permutation through naga) and on the GPU: the camera
//! inside light volumes matches Forward.

use super::*;
#[cfg(all(feature = "scene", feature = "metrics"))]
use crate::render::RenderMode;
use crate::render::deferred::tests::validate;
use crate::render::deferred::volumes::VolumeDraw;

#[test]
fn every_deferred_lighting_permutation_validates() {
    for (textured, shadows) in [(false, false), (true, false), (false, true), (true, true)] {
        let features = normals_features(textured, shadows);
        validate(
            &format!("deferred lighting normals {features:?}"),
            &compose(NORMALS_SOURCE, features),
        );
    }
    for kinds in crate::render::shaping::validation_kinds() {
        for draw in VolumeDraw::ALL {
            let source = LightVolumes::source_of(accumulate_source, draw, true, kinds);
            validate(
                &format!("deferred lighting accumulation {draw:?} {kinds:?}"),
                &source,
            );
            let shaped = draw.shaping_of(kinds).shaped();
            assert_eq!(source.contains("= light_shaping_factor("), shaped);
        }
    }
    for draw in VolumeDraw::ALL {
        for shadows in [false, true] {
            let source =
                LightVolumes::source_of(accumulate_source, draw, shadows, Default::default());
            validate(
                &format!("deferred lighting accumulation {draw:?} shadows={shadows}"),
                &source,
            );
            assert_eq!(source.contains("shadow_factor(in.light"), shadows);
        }
    }
    for key in MaterialKey::all() {
        validate(
            &format!("deferred lighting material {:?}", key.features()),
            &key.source(),
        );
    }
}

#[cfg(all(feature = "scene", feature = "metrics"))]
#[test]
fn deferred_lighting_camera_inside_volumes_matches_forward() {
    // Measured 0.0055 / 0.0024 (metal tint at n·v, f16 truncation in the light buffer).
    crate::render::deferred::tests::inside_volumes_match_forward(
        RenderMode::DeferredLighting,
        0.01,
        0.01,
    );
}
