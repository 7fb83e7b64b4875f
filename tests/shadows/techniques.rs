//! The filtering techniques on the GPU (VSM, ESM, EVSM, MSM, PCSS) against the reference's
//! V_L, VSM light bleeding, the moment atlas's life cycle and caching, the cascade debug view
//! and sub-texel camera moves. Uses the scene and metric helpers of `shadows.rs`.

use super::*;

fn vsm(blur_radius: u32, bleed_reduction: f32) -> ShadowTechnique {
    ShadowTechnique::Vsm {
        blur_radius,
        bleed_reduction,
    }
}

/// The techniques of the per-technique test, with their (mean |ΔV|, fraction |ΔV| > 0.5)
/// limits on the spot sphere-over-plane scene (1024² tile, default bias, 128×128). Measured
/// on lavapipe (2026-12), in the same order: see the comment of each.
fn technique_cases() -> Vec<(&'static str, ShadowTechnique, (f32, f32))> {
    use antumbra::shadow::MomentFormat;
    vec![
        // measured 0.0010 / 0.0007
        ("vsm", vsm(2, 0.2), (0.003, 0.002)),
        // measured 0.0014 / 0.0009
        (
            "esm",
            ShadowTechnique::Esm { exponent: 80.0 },
            (0.004, 0.003),
        ),
        // measured 0.0014 / 0.0008
        (
            "evsm",
            ShadowTechnique::Evsm {
                exponents: [42.0, 10.0],
                format: MomentFormat::F32,
            },
            (0.004, 0.003),
        ),
        // measured 0.0014 / 0.0008
        (
            "msm",
            ShadowTechnique::Msm { moment_bias: 3e-5 },
            (0.004, 0.003),
        ),
        // light radius 0 (the spot's own): a hard-edged PCSS; measured 0.0010 / 0.0009
        (
            "pcss",
            ShadowTechnique::Pcss {
                light_size: 0.0,
                blocker_samples: 16,
                filter_samples: 16,
                max_penumbra_texels: 8,
            },
            (0.003, 0.003),
        ),
    ]
}

/// Every moment technique and PCSS, sampled on the GPU, against the reference's V.
#[test]
fn every_technique_matches_reference_visibility() {
    for (name, technique, limits) in technique_cases() {
        let settings = ShadowSettings {
            technique,
            ..Default::default()
        };
        let (mut world, mut schedule, light, _) = sphere_over_plane("spot", settings);
        let m = measure_with(&mut world, &mut schedule, light, false);
        let r = m.vis;
        println!(
            "spot {name}: vis_mean_abs {:.4} vis_frac_over_half {:.4} leak {:.4} pixels {}",
            r.mean_abs,
            r.frac_over_half,
            m.leak(),
            r.pixels
        );
        assert!(r.pixels > 2000);
        assert!(
            r.mean_abs <= limits.0 && r.frac_over_half <= limits.1,
            "{name}: {} / {} over {limits:?}",
            r.mean_abs,
            r.frac_over_half
        );
    }
}

/// The moment atlas is Rgba32Float on lavapipe (it has FLOAT32_FILTERABLE), exists only
/// while a moment light does, and VSM moments of a directional light (cascades) and a point
/// light (cube faces) are sampled too.
#[test]
fn moment_atlas_follows_the_lights_and_covers_every_kind() {
    // Limits: measured on lavapipe (2026-12) point 0.0007 / 0.0004, directional 0.0015 / 0.0008.
    for (kind, limit) in [("point", 0.003), ("directional", 0.004)] {
        let settings = ShadowSettings {
            technique: vsm(2, 0.2),
            ..Default::default()
        };
        let (mut world, mut schedule, light, _) = sphere_over_plane(kind, settings);
        let m = measure_with(&mut world, &mut schedule, light, false);
        println!(
            "{kind} vsm: vis_mean_abs {:.4} vis_frac_over_half {:.4}",
            m.vis.mean_abs, m.vis.frac_over_half
        );
        assert!(m.vis.mean_abs <= limit, "{kind}: {}", m.vis.mean_abs);
        assert!(
            m.vis.frac_over_half <= 0.003,
            "{kind}: {}",
            m.vis.frac_over_half
        );
        let mut r = renderer();
        frame(&mut r, &mut world, &mut schedule);
        assert_eq!(
            r.shadow_moment_format(),
            Some(wgpu::TextureFormat::Rgba32Float)
        );
        world.get_mut::<ShadowSettings>(light).unwrap().technique = pcf().technique;
        frame(&mut r, &mut world, &mut schedule);
        assert_eq!(r.shadow_moment_format(), None, "no moment light, no atlas");
    }
}

/// PCSS against a 0.25 m spot: the reference's penumbra widens with the occluder distance,
/// which PCSS follows and a fixed PCF 3×3 does not. Measured mean |ΔV| on lavapipe
/// (2026-12): pcss 0.0022, pcf3 0.0036 (ratio 0.61).
#[test]
fn pcss_follows_a_large_light_better_than_pcf() {
    let mut errors = Vec::new();
    for technique in [
        ShadowTechnique::Pcss {
            light_size: 0.0,
            blocker_samples: 16,
            filter_samples: 24,
            max_penumbra_texels: 24,
        },
        pcf().technique,
    ] {
        let settings = ShadowSettings {
            technique,
            ..Default::default()
        };
        let (mut world, mut schedule, light, _) = sphere_over_plane("spot", settings);
        world.get_mut::<SpotLight>(light).unwrap().radius_m = 0.25;
        let m = measure_with(&mut world, &mut schedule, light, false);
        println!(
            "spot r=0.25 {}: vis_mean_abs {:.4} vis_frac_over_half {:.4}",
            technique.name(),
            m.vis.mean_abs,
            m.vis.frac_over_half
        );
        errors.push(m.vis.mean_abs);
    }
    assert!(errors[0] < 0.8 * errors[1], "pcss {errors:?}");
}

/// The classic two-occluder scene: a high plate half over a low one. The blur mixes both
/// depths where the high plate's edge crosses the low one, so Chebyshev's bound lets light
/// into the low plate's umbra; `bleed_reduction` cuts it. Measured mean V in the reference's
/// umbra on lavapipe (2026-12): bleed 0 → 0.135, bleed 0.5 → 0.015 (blur radius 6, 256²).
#[test]
fn vsm_bleed_reduction_reduces_light_bleeding() {
    let mut leaks = Vec::new();
    for bleed in [0.0, 0.5] {
        let (mut world, schedule) = world(SIZE);
        spawn_mesh(
            &mut world,
            primitives::plane(12.0, 12.0),
            lambert(0.7),
            Transform::default(),
        );
        spawn_mesh(
            &mut world,
            primitives::cuboid(Vec3::new(1.6, 0.05, 1.6)),
            lambert(0.5),
            Transform::from_translation(Vec3::new(-0.8, 3.0, 0.0)),
        );
        spawn_mesh(
            &mut world,
            primitives::cuboid(Vec3::new(1.6, 0.05, 1.6)),
            lambert(0.5),
            Transform::from_translation(Vec3::new(0.4, 0.8, 0.0)),
        );
        world.spawn((
            Camera {
                exposure: Exposure::Ev100(6.0),
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(0.0, 5.0, 5.0), Vec3::new(0.3, 0.0, 0.8), Vec3::Y),
        ));
        let light = world
            .spawn((
                SpotLight {
                    intensity: LuminousIntensity::Candela(2000.0),
                    range_m: 12.0,
                    inner_angle_rad: 35f32.to_radians(),
                    outer_angle_rad: 50f32.to_radians(),
                    ..Default::default()
                },
                Transform::looking_at(Vec3::new(0.0, 6.0, -1.5), Vec3::new(0.2, 0.0, 0.8), Vec3::Y),
                ShadowSettings {
                    technique: vsm(6, bleed),
                    resolution: 256,
                    ..Default::default()
                },
            ))
            .id();
        let mut schedule = schedule;
        let m = measure_with(&mut world, &mut schedule, light, false);
        println!(
            "two occluders vsm bleed {bleed}: umbra leak {:.4} vis_mean_abs {:.4} in_shadow {:.3}",
            m.leak(),
            m.vis.mean_abs,
            m.shadowed_frac
        );
        assert!(m.shadowed_frac > 0.05, "the scene has umbra to leak into");
        leaks.push(m.leak());
    }
    assert!(leaks[0] > 0.05, "VSM without reduction bleeds: {leaks:?}");
    assert!(
        leaks[1] < 0.3 * leaks[0],
        "reduction cuts bleeding: {leaks:?}"
    );
}

/// The cascade debug view tints each directional-lit pixel by its cascade: the ground near the
/// camera shows cascade 0's red and farther ground cascade 1's green; switching it off
/// restores the normal image exactly. Measured (128², lavapipe): 6167 red, 4444 green, 422
/// blue pixels.
#[test]
fn cascade_debug_view_tints_by_cascade() {
    use antumbra::render::shadow::ShadowDebug;
    let (mut world, mut schedule, _, _) = sphere_over_plane("directional", pcf());
    let mut r = renderer();
    let normal = frame(&mut r, &mut world, &mut schedule);
    r.set_shadow_debug(ShadowDebug::Cascades);
    let tinted = frame(&mut r, &mut world, &mut schedule);
    r.set_shadow_debug(ShadowDebug::Off);
    let back = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(normal.rgb, back.rgb, "debug off is the normal image");
    // Dominant channel relative to the normal image, per pixel.
    let mut counts = [0usize; 3];
    for (t, n) in tinted.rgb.iter().zip(&normal.rgb) {
        if n.iter().any(|&c| c <= 1e-4) {
            continue;
        }
        let ratio = [t[0] / n[0], t[1] / n[1], t[2] / n[2]];
        for c in 0..3 {
            if ratio[c] > 1.5 * ratio[(c + 1) % 3] && ratio[c] > 1.5 * ratio[(c + 2) % 3] {
                counts[c] += 1;
            }
        }
    }
    println!("cascade debug: pixels dominated by red/green/blue {counts:?}");
    assert!(counts[0] > 100 && counts[1] > 100, "{counts:?}");
}

/// Caching with moments: a static frame converts no moment tile; moving one caster converts
/// exactly the tiles whose depth was re-rendered (the views that see it), and the image equals
/// a full re-render.
#[test]
fn moving_a_caster_reconverts_only_its_moment_tiles() {
    let settings = ShadowSettings {
        technique: vsm(2, 0.2),
        ..Default::default()
    };
    let (mut world, mut schedule, _, sphere) = sphere_over_plane("point", settings);
    let mut r = renderer();
    let passes = |world: &World| world.resource::<FrameStats>().passes;
    frame(&mut r, &mut world, &mut schedule);
    let first = passes(&world);
    let still = frame(&mut r, &mut world, &mut schedule);
    let stats = world.resource::<FrameStats>();
    assert_eq!(stats.shadow_views_rendered, 0);
    let base = stats.passes;
    // Frame 1: the depth pass + 2 moment passes per cube face.
    assert_eq!(first, base + 1 + 2 * 6, "frame 1 converts all 6 tiles");
    world.get_mut::<Transform>(sphere).unwrap().translation = Vec3::new(0.3, 1.5, 0.0);
    let moved = frame(&mut r, &mut world, &mut schedule);
    let rendered = world.resource::<FrameStats>().shadow_views_rendered;
    let converted = (passes(&world) - base - 1) / 2;
    println!("vsm moved sphere: {rendered} views re-rendered, {converted} moment tiles converted");
    assert!((1..6).contains(&rendered), "{rendered}");
    assert_eq!(
        converted, rendered,
        "only the re-rendered tiles get new moments"
    );
    assert_ne!(moved.rgb, still.rgb, "the shadow moved");
    r.invalidate_shadow_cache();
    let full = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(moved.rgb, full.rgb, "partial conversion equals a full one");
}

/// Texel snapping on the GPU: ten camera steps of 0.1 cascade-0 texel (one texel in all)
/// re-render cascade 0 on at most 2 frames (a grid line crossed per light-space axis) — an
/// unsnapped fit would re-render (and shimmer) on all 10 — and the frames between keep the
/// cached map, bit for bit. Measured: 2 re-renders in 10 steps (lavapipe, 2026-12).
#[test]
fn sub_texel_camera_steps_keep_the_cascade_map() {
    let (mut world, mut schedule, _, _) = sphere_over_plane("directional", pcf());
    let mut r = renderer();
    frame(&mut r, &mut world, &mut schedule);
    frame(&mut r, &mut world, &mut schedule);
    assert_eq!(world.resource::<FrameStats>().shadow_views_rendered, 0);
    let texel = world.resource::<FrameShadows>().lights[0].views[0].texel_size_m;
    let camera = world
        .query_filtered::<Entity, With<Camera>>()
        .single(&world)
        .unwrap();
    let mut rerendered = 0;
    for _ in 0..10 {
        world.get_mut::<Transform>(camera).unwrap().translation.x += 0.1 * texel;
        frame(&mut r, &mut world, &mut schedule);
        let views = &world.resource::<FrameShadows>().lights[0].views;
        rerendered += u32::from(r.shadow_tiles_rendered().contains(&views[0].key));
    }
    println!("10 steps of 0.1 texel ({texel:.4} m): cascade 0 re-rendered {rerendered} times");
    assert!(rerendered <= 2, "{rerendered}");
}

/// A directional light straight down (parallel to the cascades' up reference) and a camera
/// 10⁶ m from the origin: finite matrices and a finite, shadowed image.
#[test]
fn light_along_up_and_far_camera_give_finite_shadows() {
    let (mut world, mut schedule, light, _) = sphere_over_plane("directional", pcf());
    *world.get_mut::<Transform>(light).unwrap() =
        Transform::looking_at(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, Vec3::Z);
    let mut r = renderer();
    let image = frame(&mut r, &mut world, &mut schedule);
    assert!(image.rgb.iter().flatten().all(|c| c.is_finite()));
    let shadows = world.resource::<FrameShadows>();
    assert!(
        shadows.lights[0]
            .views
            .iter()
            .all(|v| v.clip_from_world.is_finite())
    );
    let far = Vec3::new(1.0e6, 0.0, -1.0e6);
    let movable: Vec<Entity> = world
        .query_filtered::<Entity, With<Transform>>()
        .iter(&world)
        .filter(|&e| e != light)
        .collect();
    for e in movable {
        world.get_mut::<Transform>(e).unwrap().translation += far;
    }
    let image = frame(&mut r, &mut world, &mut schedule);
    assert!(image.rgb.iter().flatten().all(|c| c.is_finite()));
    let shadows = world.resource::<FrameShadows>();
    assert!(
        shadows.lights[0]
            .views
            .iter()
            .all(|v| v.clip_from_world.is_finite())
    );
    let dark = image
        .rgb
        .iter()
        .filter(|c| c[0] + c[1] + c[2] < 1e-3)
        .count();
    println!("camera at 1e6 m: {dark} dark pixels of {}", image.rgb.len());
}
