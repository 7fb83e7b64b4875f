//! Every WGSL permutation of the tiled modes parses and validates with naga; the params struct
//! matches naga's layout.

use super::cull::{self, GpuTileParams};
use super::{deferred, forward};
use crate::render::forward::ForwardKey;
use crate::render::shaders::ShaderDefs;
use crate::render::stages;

fn validate(label: &str, source: &crate::render::shaders::ShaderSpec) -> naga::Module {
    crate::render::tests::validate(label, source)
}

#[test]
fn every_tiled_permutation_validates() {
    for key in ForwardKey::all() {
        for shadows in [false, true] {
            let source = forward::source(key, shadows);
            validate(&forward::label(key, shadows), &source);
            assert_eq!(source.contains("shadow_atlas"), shadows);
            validate(
                &format!("tiled g-buffer {} shadows={shadows}", key.label()),
                &deferred::gbuffer_source(key, shadows),
            );
        }
    }
    for kinds in stages::all_light_kinds() {
        for shadows in [false, true] {
            let source = deferred::shade_source(kinds, shadows);
            validate(
                &format!("tiled deferred {kinds:?} shadows={shadows}"),
                &source,
            );
            assert_eq!(source.contains("shadow_factor(i"), shadows);
        }
    }
    validate(
        "tile cull",
        &cull::compose(cull::TILE_CULL, ShaderDefs::TILE_LISTS),
    );
    for key in ForwardKey::all() {
        let mut f = stages::with_counting(key.features(), true);
        f.insert(ShaderDefs::FORCE_EARLY_DEPTH);
        let counting = cull::compose(cull::TILED_FORWARD, f);
        assert!(
            counting
                .module()
                .entry_points
                .iter()
                .any(|e| e.early_depth_test.is_some())
        );
        validate(
            &format!("tiled forward counting {}", key.label()),
            &counting,
        );
        assert!(counting.contains("atomicAdd((&eval_count"));
        assert!(!forward::source(key, false).contains("eval_count"));
    }
    for kinds in stages::all_light_kinds() {
        let counting = deferred::shade_source_with(kinds, false, true);
        validate(&format!("tiled deferred counting {kinds:?}"), &counting);
        assert!(counting.contains("atomicAdd((&eval_count"));
    }
    let transparent = cull::compose(
        cull::TILE_CULL,
        ShaderDefs::TILE_LISTS | ShaderDefs::TRANSPARENT_BOUNDS,
    );
    validate("tile cull (transparent bounds)", &transparent);
    assert!(transparent.contains("tile_frustum(lo, hi, 1f"));
    for base in [
        ShaderDefs::TILE_LISTS,
        ShaderDefs::TILE_LISTS | ShaderDefs::TRANSPARENT_BOUNDS,
    ] {
        let msaa = cull::compose(cull::TILE_CULL, cull::cull_features(base, 4));
        validate(&format!("tile cull msaa {base:?}"), &msaa);
        assert!(msaa.contains("texture_depth_multisampled_2d"));
    }
    validate(
        "tiled deferred copy",
        &cull::compose(cull::BLIT, ShaderDefs::empty()),
    );
}

#[test]
fn tile_params_match_the_wgsl_layout() {
    let module = validate(
        "tile cull",
        &cull::compose(cull::TILE_CULL, ShaderDefs::TILE_LISTS),
    );
    let mut layouter = naga::proc::Layouter::default();
    layouter.update(module.to_ctx()).unwrap();
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| {
            t.name
                .as_deref()
                .map(crate::render::shaders::compose::undecorate)
                .as_deref()
                == Some("TileParams")
        })
        .expect("TileParams");
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("not a struct")
    };
    assert_eq!(*span as usize, size_of::<GpuTileParams>());
    assert_eq!(layouter[handle].size as usize, size_of::<GpuTileParams>());
    let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
    assert_eq!(offsets, [0, 64, 128, 136, 144, 148, 152, 160]);
    assert_eq!(std::mem::offset_of!(GpuTileParams, first_punctual), 144);
    assert_eq!(std::mem::offset_of!(GpuTileParams, list_capacity), 160);
}

#[test]
fn light_lists_fit_one_storage_binding_at_any_target_size() {
    for size in [
        (1, 1),
        (960, 540),
        (1920, 1080),
        (3840, 2160),
        (4096, 4096),
        (16384, 16384),
    ] {
        let lists = cull::list_grid(size);
        let cap = cull::list_capacity(lists);
        let bytes = u64::from(lists.0 * lists.1) * u64::from(cap) * 4;
        assert!(
            bytes <= cull::LIST_BUFFER_MAX_BYTES,
            "{size:?}: {bytes} bytes"
        );
        assert!((1..=cull::TILE_CAPACITY).contains(&cap), "{size:?}: {cap}");
    }
    // Full capacity up to 1920×1080; 4096² gets half.
    assert_eq!(
        cull::list_capacity(cull::list_grid((1920, 1080))),
        cull::TILE_CAPACITY
    );
    assert_eq!(cull::list_capacity(cull::list_grid((4096, 4096))), 128);
}

#[test]
fn wgsl_constants_match_rust() {
    let inc = crate::render::shaders::compose::module_source("tiled").unwrap();
    assert!(inc.contains(&format!("const TILE_SIZE: u32 = {}u;", cull::TILE_SIZE)));
    assert!(inc.contains(&format!(
        "const LIST_TILE_SIZE: u32 = {}u;",
        cull::LIST_TILE_SIZE
    )));
    assert_eq!(
        cull::TILE_SIZE,
        2 * cull::LIST_TILE_SIZE,
        "2×2 list tiles per tile"
    );
    assert!(inc.contains(&format!(
        "const TILE_CAPACITY: u32 = {}u;",
        cull::TILE_CAPACITY
    )));
}

#[test]
fn spot_spheres_and_directional_split() {
    use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
    let lights = [
        GpuLight {
            kind: LIGHT_DIRECTIONAL,
            ..Default::default()
        },
        GpuLight {
            kind: LIGHT_POINT,
            position: [1.0, 2.0, 3.0],
            range: 4.0,
            ..Default::default()
        },
        GpuLight {
            kind: LIGHT_SPOT,
            direction: [0.0, 0.0, -1.0],
            range: 10.0,
            spot_cos_outer: 30f32.to_radians().cos(),
            ..Default::default()
        },
    ];
    assert_eq!(cull::first_punctual(&lights), 1);
    let s = cull::cull_spheres(&lights, glam::Mat4::IDENTITY);
    assert_eq!(s.len(), 2);
    assert_eq!(s[0], [1.0, 2.0, 3.0, 4.0]);
    // Narrow cone: the sphere through apex and rim, r = range / (2 cos θ).
    let r = 10.0 / (2.0 * 30f32.to_radians().cos());
    assert!((s[1][3] - r).abs() < 1e-4 && (s[1][2] + r).abs() < 1e-4);
    assert_eq!(cull::tile_grid((960, 540)), (60, 34));
    assert_eq!(cull::list_grid((960, 540)), (120, 68));
}
