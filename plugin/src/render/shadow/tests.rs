//! Without a GPU: every shadowed permutation validates with naga, the shadow structs match
//! their WGSL twins, and `FrameShadows` packs into the records the shaders index.

use glam::{Mat4, Vec3};

use super::*;
use crate::camera::ExtractedView;
use crate::render::forward::ForwardKey;
use crate::render::gpu_types::*;
use crate::render::shaders::{ShaderDefs, ShaderSpec};
use crate::render::tests::validate;
use crate::shadow::{
    CascadeRange, FrameShadows, ShadowLightKind, ShadowTechnique, ShadowView, ShadowedLight,
};

#[test]
fn every_shadowed_forward_permutation_validates() {
    for key in ForwardKey::all() {
        let src = key.source_shadowed(true);
        assert!(src.contains("fn light_visibility"), "{}", key.label());
        validate(&key.label_shadowed(true), &src);
        // Unshadowed permutations carry no shadow binding at all.
        assert!(!key.source_shadowed(false).contains("shadow_atlas"));
        // The PCF-only variant has no moment or PCSS sampling.
        let fast = key.source_with(FEATURE | PCF_ONLY_FEATURE);
        validate(&format!("{}+pcf-only", key.label()), &fast);
        assert!(src.contains("= shadow_pcss(") && !fast.contains("= shadow_pcss("));
        // Every other feature set a frame can ask for (deferred light loop, PCF 3×3 build).
        for &extra in FEATURE_SETS {
            let source = key.source_with(extra);
            validate(&format!("{}+{extra:?}", key.label()), &source);
            let deferred = source.contains("fn shade_deferred_lights(");
            assert_eq!(deferred, extra.contains(DEFER_FEATURE), "{extra:?}");
        }
        assert!(!src.contains("shade_deferred_lights"));
    }
}

#[test]
fn shadow_pass_validates() {
    let module = validate("shadow pass", &pass_source());
    for entry in ["vs_main", "vs_clear"] {
        assert!(
            module.entry_points.iter().any(|e| e.name == entry),
            "{entry}"
        );
    }
}

#[test]
fn shadow_include_validates_with_every_light_kind() {
    // The include on its own (as other modes will use it), without the forward shader.
    for kinds in crate::render::stages::all_light_kinds() {
        let mut f = crate::render::stages::light_features(kinds);
        f.insert(FEATURE);
        let src = shaders::compose(
            "#import antumbra::shadow::{light_visibility}\n@fragment fn fs(@location(0) p: vec3<f32>) -> @location(0) vec4<f32> { return vec4<f32>(light_visibility(0u, p, vec3<f32>(0.0, 1.0, 0.0))); }",
            f,
        );
        validate("shadow.inc", &src);
    }
}

fn view(cascade: Option<CascadeRange>, x: u32) -> ShadowView {
    ShadowView {
        key: crate::shadow::TileKey {
            light: bevy_ecs::entity::Entity::from_raw_u32(1).unwrap(),
            view: x,
        },
        clip_from_world: Mat4::from_translation(Vec3::splat(x as f32)),
        light_from_world: Mat4::IDENTITY,
        near_m: 0.1,
        far_m: 10.0,
        orthographic: cascade.is_some(),
        texel_size_m: 0.01,
        rect: crate::shadow::AtlasRect {
            x: x * 64,
            y: 0,
            size: 64,
        },
        uv_rect: [x as f32 * 0.25, 0.0, 0.25, 0.25],
        cascade,
        camera: None,
        casters: vec![0],
        footprint: crate::shadow::Footprint::FULL,
        changed: true,
    }
}

#[test]
fn pack_indexes_records_by_frame_light_and_packs_technique_parameters() {
    let lights = vec![
        GpuLight {
            kind: LIGHT_DIRECTIONAL,
            ..Default::default()
        },
        GpuLight {
            kind: LIGHT_POINT,
            position: [1.0, 2.0, 3.0],
            ..Default::default()
        },
        GpuLight {
            kind: LIGHT_SPOT,
            ..Default::default()
        },
    ];
    let cascade = CascadeRange {
        near_m: 0.1,
        far_m: 5.0,
        blend_start_m: 4.5,
    };
    let light = |frame_light, kind, technique, views| ShadowedLight {
        entity: bevy_ecs::entity::Entity::from_raw_u32(frame_light + 1).unwrap(),
        frame_light,
        kind,
        technique,
        bias: Default::default(),
        importance: 1.0,
        views,
        mask_layer: None,
        source_size: 0.0,
    };
    let shadows = FrameShadows {
        atlas_size: 256,
        atlas_extent: [256, 256],
        lights: vec![
            light(
                0,
                ShadowLightKind::Directional,
                ShadowTechnique::Hard,
                vec![view(Some(cascade), 0), view(Some(cascade), 1)],
            ),
            light(
                2,
                ShadowLightKind::Spot,
                ShadowTechnique::Vsm {
                    blur_radius: 2,
                    bleed_reduction: 0.2,
                },
                vec![view(None, 2)],
            ),
        ],
        light_shadow: vec![Some(0), None, Some(1)],
        receives_shadow: vec![true, false],
        ..Default::default()
    };
    let d = pack(
        &shadows,
        |v| v,
        &lights,
        3,
        &ExtractedView::default(),
        PackOptions::default(),
    );
    assert_eq!(d.lights.len(), 3);
    assert_eq!((d.lights[0].first_view, d.lights[0].view_count), (0, 2));
    assert_eq!(d.lights[0].technique, SHADOW_TECHNIQUE_HARD);
    assert_eq!(d.lights[1].view_count, 0, "the point light is not shadowed");
    assert_eq!((d.lights[2].first_view, d.lights[2].view_count), (2, 1));
    assert_eq!(d.lights[2].kind, LIGHT_SPOT);
    assert_eq!(d.lights[2].technique, SHADOW_TECHNIQUE_VSM);
    assert_eq!(
        (d.lights[2].param0, d.lights[2].param1),
        (0.2, VSM_MIN_VARIANCE)
    );
    assert_eq!(d.views[0].cascade_index, 0);
    assert_eq!(d.views[1].cascade_index, 1);
    assert_eq!(
        (d.views[2].depth_near_m, d.views[2].depth_far_m),
        (0.1, 10.0)
    );
    assert_eq!(d.views[1].orthographic, 1);
    assert_eq!(d.views.len(), 3);
    assert_eq!(d.views[1].cascade_blend_start_m, 4.5);
    assert_eq!(d.views[2].uv_rect, [0.5, 0.0, 0.25, 0.25]);
    // A missing receiver entry defaults to receiving.
    assert_eq!(d.receivers, vec![1, 0, 1]);
    assert_eq!(d.globals.atlas_texel, [1.0 / 256.0; 2]);
    assert_eq!(
        gpu_technique(ShadowTechnique::Pcf { kernel: 5 }, false),
        (SHADOW_TECHNIQUE_PCF, 5, [0.0; 3])
    );
}

#[test]
fn exponents_are_clamped_for_the_moment_format() {
    let evsm = ShadowTechnique::Evsm {
        exponents: [100.0, 30.0],
        format: crate::shadow::MomentFormat::F32,
    };
    assert_eq!(gpu_technique(evsm, false).2, [42.0, 30.0, 0.0]);
    assert_eq!(gpu_technique(evsm, true).2, [5.54, 5.54, 0.0]);
    let esm = ShadowTechnique::Esm { exponent: 80.0 };
    assert_eq!(gpu_technique(esm, false).2[0], 80.0);
    assert_eq!(gpu_technique(esm, true).2[0], ESM_MAX_EXPONENT_F16);
    // f16's smallest normal is 2^-14: exp(−c) stays normal at the clamp.
    assert!((-ESM_MAX_EXPONENT_F16).exp() >= 2f32.powi(-14));
}

#[test]
fn moment_format_is_f32_unless_only_f16_evsm_or_unfilterable() {
    use crate::shadow::MomentFormat;
    use wgpu::TextureFormat::{Rgba16Float, Rgba32Float};
    let vsm = ShadowTechnique::Vsm {
        blur_radius: 2,
        bleed_reduction: 0.2,
    };
    let evsm16 = ShadowTechnique::Evsm {
        exponents: [5.0, 5.0],
        format: MomentFormat::F16,
    };
    let pcf = ShadowTechnique::Pcf { kernel: 3 };
    assert_eq!(moments::moment_format([&pcf], true), None);
    assert_eq!(
        moments::moment_format([&pcf, &vsm], true),
        Some(Rgba32Float)
    );
    assert_eq!(moments::moment_format([&evsm16], true), Some(Rgba16Float));
    assert_eq!(
        moments::moment_format([&evsm16, &vsm], true),
        Some(Rgba32Float)
    );
    assert_eq!(moments::moment_format([&vsm], false), Some(Rgba16Float));
}

#[test]
fn moment_pass_validates() {
    let module = validate("moment pass", &moments::pass_source());
    for entry in ["vs_tile", "fs_horizontal", "fs_vertical"] {
        assert!(
            module.entry_points.iter().any(|e| e.name == entry),
            "{entry}"
        );
    }
}

/// A frame whose shadowed lights are all Hard/PCF (`ShadowBindings::features` with
/// `SHADOW_PCF_ONLY`) compiles no moment, PCSS or cascade-debug code into the forward shader;
/// without the feature every technique is there.
#[test]
fn pcf_only_forward_shader_has_no_moment_code() {
    use crate::render::forward::ForwardKey;
    let key = ForwardKey {
        kinds: crate::light::LightKinds {
            directional: true,
            point: true,
            spot: true,
            ..Default::default()
        },
        base_color_texture: false,
    };
    let general = [
        "shadow_moment_visibility",
        "shadow_msm",
        "shadow_pcss",
        "shadow_cascade_tint",
        "textureSampleLevel(shadow_moment_atlas",
    ];
    // Code only: comments may name anything.
    let code = |src: ShaderSpec| -> String {
        src.text()
            .lines()
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let lean = code(key.source_with(super::FEATURE | super::PCF_ONLY_FEATURE));
    let full = code(key.source_with(super::FEATURE));
    for name in general {
        assert!(!lean.contains(name), "lean shader has {name}");
        assert!(full.contains(name), "general shader lacks {name}");
    }
    assert!(lean.contains("textureGatherCompare"));
}

/// The other modes' shadowed shaders with every feature set they can get from
/// `stages::shadow_features` (the lean builds included): multi-pass, the light volumes of
/// deferred and deferred lighting, tiled forward and the tiled-deferred shading pass.
#[test]
fn every_mode_validates_with_the_lean_builds() {
    use crate::render::deferred::volumes::{LightVolumes, VolumeDraw};
    use crate::render::stages::{light_features, with_shadow_features};
    use crate::render::tiled::cull;
    let sets = [FEATURES_ALL, FEATURES_PCF_ONLY, FEATURES_PCF3];
    for set in sets {
        for key in ForwardKey::all() {
            let label = format!("{}{set:?}", key.label());
            validate(
                &format!("multipass {label}"),
                &crate::render::multipass::source_with(key, set),
            );
            let tiled = cull::compose(
                cull::TILED_FORWARD,
                with_shadow_features(key.features(), set),
            );
            validate(&format!("tiled forward {label}"), &tiled);
            let clustered = crate::render::clustered::features_with(key, set);
            validate(
                &format!("clustered {label}"),
                &crate::render::clustered::compose_features(clustered),
            );
        }
        for kinds in crate::render::stages::all_light_kinds() {
            let f = with_shadow_features(light_features(kinds), set);
            validate(
                &format!("tiled deferred {kinds:?}{set:?}"),
                &cull::compose(cull::TILED_DEFERRED, f),
            );
        }
        for draw in VolumeDraw::ALL {
            for compose in [
                crate::render::deferred::light_source as fn(ShaderDefs) -> ShaderSpec,
                crate::render::deferred_lighting::accumulate_source,
            ] {
                let source = LightVolumes::source_with(compose, draw, set, Default::default());
                validate(&format!("light volume {draw:?}{set:?}"), &source);
                assert_eq!(
                    source.contains("fn shadow_cascade_tint"),
                    !set.contains(PCF_ONLY_FEATURE),
                    "{draw:?}{set:?}"
                );
            }
        }
    }
}

#[test]
fn casters_of_one_mesh_at_consecutive_draws_become_one_instanced_draw() {
    use crate::draws::DrawItem;
    use crate::mesh::MeshId;
    use bevy_ecs::entity::Entity;
    let item = |mesh| DrawItem {
        entity: Entity::PLACEHOLDER,
        mesh: MeshId(mesh),
        textures: None,
        blend: false,
        world_from_local: Default::default(),
        factors: Default::default(),
    };
    // Draws 0..3 share mesh 1, draw 3 is mesh 2, draw 4 mesh 1 again.
    let items: Vec<DrawItem> = [1, 1, 1, 2, 1].into_iter().map(item).collect();
    let runs = depth::caster_runs(&[0, 1, 2, 3, 4, 9], &items);
    let got: Vec<(u32, std::ops::Range<u32>)> =
        runs.into_iter().map(|r| (r.mesh.0, r.draws)).collect();
    // A gap in the indices splits a run; an index past the items is skipped.
    assert_eq!(got, vec![(1, 0..3), (2, 3..4), (1, 4..5)]);
    let runs = depth::caster_runs(&[0, 2], &items);
    assert_eq!(runs.len(), 2, "draw 1 is not a caster: no run may cover it");
}

#[test]
fn record_tables_match_their_wgsl_readers() {
    // The shader reads records as whole Rgba32Uint texels at these strides.
    let light = std::mem::size_of::<GpuShadowLightRecord>();
    let view = std::mem::size_of::<GpuShadowView>();
    assert_eq!((light % 16, view % 16), (0, 0));
    let src = crate::render::shaders::compose::module_source("shadow").unwrap();
    for line in [
        format!(
            "const SHADOW_TABLE_RECORDS_PER_ROW: u32 = {}u;",
            table::RECORDS_PER_ROW
        ),
        format!("const SHADOW_LIGHT_TEXELS: u32 = {}u;", light / 16),
        format!("const SHADOW_VIEW_TEXELS: u32 = {}u;", view / 16),
    ] {
        assert!(src.contains(&line), "shadow.inc.wgsl lacks `{line}`");
    }
    // The widest table row fits wgpu's default texture limit.
    assert!(
        (light.max(view) / 16) as u32 * table::RECORDS_PER_ROW
            <= wgpu::Limits::default().max_texture_dimension_2d
    );
}

#[test]
fn table_uploads_cover_every_record_once() {
    use table::{RECORDS_PER_ROW as R, row_writes};
    assert!(row_writes(0).is_empty());
    for records in [1, R - 1, R, R + 1, 3 * R + 17, 98 * R] {
        let writes = row_writes(records);
        let mut next = 0;
        for w in &writes {
            // Consecutive, in order, each starting its own row.
            assert_eq!(w.first_record, next, "{records}: {writes:?}");
            assert_eq!(w.first_record, w.y * R, "{records}: {writes:?}");
            assert!(w.height >= 1 && (1..=R).contains(&w.per_row));
            assert!(w.height == 1 || w.per_row == R, "only whole rows span rows");
            next += w.height * w.per_row;
        }
        assert_eq!(next, records, "{writes:?}");
        assert!(writes.len() <= 2);
    }
}

#[test]
fn screen_mask_lights_get_layers_in_order_and_pack_them() {
    let light = |frame_light, technique| ShadowedLight {
        entity: bevy_ecs::entity::Entity::from_raw_u32(frame_light + 1).unwrap(),
        frame_light,
        kind: ShadowLightKind::Spot,
        technique,
        bias: Default::default(),
        importance: 1.0,
        views: Vec::new(),
        // A stale layer is overwritten.
        mask_layer: Some(9),
        source_size: 0.0,
    };
    let mut lights = vec![
        light(0, ShadowTechnique::ScreenMask),
        light(1, ShadowTechnique::Hard),
        light(2, ShadowTechnique::ScreenMask),
    ];
    assert_eq!(crate::shadow::assign_mask_layers(&mut lights), 2);
    let layers: Vec<_> = lights.iter().map(|l| l.mask_layer).collect();
    assert_eq!(layers, [Some(0), None, Some(1)]);
    assert_eq!(crate::shadow::assign_mask_layers(&mut []), 0);
    let shadows = FrameShadows {
        lights,
        light_shadow: vec![Some(0), Some(1), Some(2)],
        ..Default::default()
    };
    assert_eq!(shadows.mask_layer_count(), 2);
    assert!(shadows.any_shadowed());
    let frame = vec![GpuLight::default(); 3];
    let d = pack(
        &shadows,
        |v| v,
        &frame,
        0,
        &ExtractedView::default(),
        PackOptions::default(),
    );
    let record = |i: usize| {
        (
            d.lights[i].technique,
            d.lights[i].first_view,
            d.lights[i].view_count,
        )
    };
    assert_eq!(record(0), (SHADOW_TECHNIQUE_MASK, 0, 0));
    assert_eq!(record(2), (SHADOW_TECHNIQUE_MASK, 1, 0));
    // The Hard light without views stays unshadowed: no mask, no views.
    assert_eq!(record(1), (SHADOW_TECHNIQUE_HARD, 0, 0));
    assert!(d.views.is_empty());
    // Without any masked or mapped light there is nothing to look up.
    let mut unmasked = vec![light(1, ShadowTechnique::Hard)];
    crate::shadow::assign_mask_layers(&mut unmasked);
    let none = FrameShadows {
        lights: unmasked,
        ..Default::default()
    };
    assert_eq!(none.mask_layer_count(), 0);
    assert!(!none.any_shadowed());
}
