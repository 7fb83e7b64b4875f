//! GPU shadow maps (Forward mode, lavapipe) against the reference's ray-traced V_L.
//!
//! GPU visibility per pixel = luminance shadowed / luminance unshadowed (the same frame drawn
//! with the light's `ShadowSettings` disabled), 1 where the light contributes nothing, as the
//! reference defines V. Metrics (`metrics::visibility_error`) exclude the reference's edge mask
//! (silhouettes) and pixels the light leaves dark. Thresholds sit above the values measured
//! on lavapipe, recorded next to each.

use antumbra::mesh::primitives;
use antumbra::metrics::{self, VisibilityReport};
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::{HdrImage, Renderer};
use antumbra::shadow::{FrameShadows, ShadowConfig};
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

#[path = "shadows/area.rs"]
mod area;
#[path = "shadows/clears.rs"]
mod clears;
#[path = "shadows/lean.rs"]
mod lean;
#[path = "shadows/mask.rs"]
mod mask;
#[path = "shadows/native.rs"]
mod native;
#[path = "shadows/native_planar.rs"]
mod native_planar;
#[path = "shadows/planar.rs"]
mod planar;
#[path = "shadows/range.rs"]
mod range;
#[path = "shadows/raytraced.rs"]
mod raytraced;
#[path = "shadows/techniques.rs"]
mod techniques;
#[path = "shadows/volumes.rs"]
mod volumes;
#[path = "shadows/writer_pipelines.rs"]
mod writer_pipelines;

const SIZE: UVec2 = UVec2::new(128, 128);

/// Upper bounds of (mean |ΔV|, fraction |ΔV| > 0.5) per light kind, PCF 3×3, 1024² tiles,
/// default bias, 128×128 image. Measured on lavapipe (2026-12): spot 0.0013 / 0.0008 (6.2 %
/// of the pixels in shadow), directional (4 cascades) 0.0016 / 0.0007 (2.7 %), point (6 cube
/// faces) 0.0009 / 0.0007 (5.0 %); spot `Hard` 0.0009 / 0.0009.
const SPOT_LIMITS: (f32, f32) = (0.004, 0.003);
const DIRECTIONAL_LIMITS: (f32, f32) = (0.005, 0.003);
const POINT_LIMITS: (f32, f32) = (0.004, 0.003);

fn pcf() -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Pcf { kernel: 3 },
        ..Default::default()
    }
}

/// A sphere floating over a plane (and a cube beside it), lit by one shadowed light of `kind`.
/// Returns the world, its schedule, the light and the sphere.
fn sphere_over_plane(kind: &str, settings: ShadowSettings) -> (World, Schedule, Entity, Entity) {
    let (mut world, schedule) = world(SIZE);
    let sphere = spawn_sphere_and_cube_over_plane(&mut world, (64, 32));
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    let above = Transform::looking_at(Vec3::new(1.5, 5.0, 1.0), Vec3::ZERO, Vec3::Y);
    let light = match kind {
        // `above` is the stage spot's transform.
        "spot" => world.spawn((stage_spot(), settings)),
        "point" => world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(12000.0),
                range_m: 14.0,
                ..Default::default()
            },
            above,
            settings,
        )),
        "directional" => world.spawn((
            DirectionalLight {
                illuminance_lux: 300.0,
                ..Default::default()
            },
            // Lower than the others: a longer shadow across several cascades.
            Transform::looking_at(Vec3::new(3.0, 2.5, 0.5), Vec3::ZERO, Vec3::Y),
            settings,
        )),
        _ => unreachable!(),
    }
    .id();
    (world, schedule, light, sphere)
}

/// One frame on a renderer the caller holds (tests that need consecutive frames hold the lock).
fn frame(r: &mut Renderer, world: &mut World, schedule: &mut Schedule) -> HdrImage {
    schedule.run(world);
    r.set_mode(antumbra::render::RenderMode::Forward);
    r.render_world_to_image(world, SIZE.x, SIZE.y)
        .expect("render");
    r.read_hdr().expect("hdr readback")
}

fn set_shadows(world: &mut World, light: Entity, enabled: bool) {
    world
        .get_mut::<ShadowSettings>(light)
        .expect("light has ShadowSettings")
        .enabled = enabled;
}

/// Median GPU ms of `pass` over `frames` frames (after 2 warm-up frames) at `size`.
fn median_pass_ms(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    pass: &str,
    size: UVec2,
) -> f64 {
    let mut ms: Vec<f64> = (0..8)
        .filter_map(|_| {
            schedule.run(world);
            r.render_world_to_image(world, size.x, size.y).unwrap();
            r.wait_idle()
                .into_iter()
                .find(|(n, _)| n == pass)
                .map(|t| t.1)
        })
        .skip(2)
        .collect();
    ms.sort_by(f64::total_cmp);
    ms.get(ms.len() / 2).copied().unwrap_or(f64::NAN)
}

/// What [`measure`] found.
struct Measured {
    vis: VisibilityReport,
    /// Fraction of the compared pixels the reference has in shadow (V < 0.5).
    shadowed_frac: f32,
    views: u32,
    /// Tile edges, texels.
    tiles: Vec<u32>,
    /// Median GPU time of the `shadows` pass with every view re-rendered, ms (NaN untimed).
    shadow_pass_ms: f64,
    /// Per pixel: GPU V, reference V, excluded from the metrics.
    gpu_v: Vec<f32>,
    ref_v: Vec<f32>,
    mask: Vec<bool>,
}

impl Measured {
    /// Mean GPU V over the compared pixels the reference has in umbra (V < 0.1): light
    /// leaking into full shadow (VSM's light bleeding).
    fn leak(&self) -> f32 {
        let umbra: Vec<f32> = (0..self.mask.len())
            .filter(|&i| !self.mask[i] && self.ref_v[i] < 0.1)
            .map(|i| self.gpu_v[i])
            .collect();
        umbra.iter().sum::<f32>() / umbra.len().max(1) as f32
    }
}

/// GPU visibility of `light` vs the reference's, plus the shadow pass GPU time.
fn measure(world: &mut World, schedule: &mut Schedule, light: Entity) -> Measured {
    measure_with(world, schedule, light, true)
}

/// [`measure`], timing the shadow pass only when `timed`.
fn measure_with(
    world: &mut World,
    schedule: &mut Schedule,
    light: Entity,
    timed: bool,
) -> Measured {
    let (shadowed, unshadowed, views, tiles, shadow_pass_ms) = {
        let mut r = renderer();
        set_shadows(world, light, true);
        // Timing: caching off so every frame renders every view.
        r.set_mode(antumbra::render::RenderMode::Forward);
        world.resource_mut::<ShadowConfig>().static_caching = false;
        let ms = if timed {
            median_pass_ms(&mut r, world, schedule, "shadows", SIZE)
        } else {
            f64::NAN
        };
        world.resource_mut::<ShadowConfig>().static_caching = true;
        let shadowed = frame(&mut r, world, schedule);
        let fs = world.resource::<FrameShadows>();
        let views = fs.counts.views_total;
        let tiles: Vec<u32> = fs
            .lights
            .iter()
            .flat_map(|l| l.views.iter().map(|v| v.rect.size))
            .collect();
        assert!(views > 0, "the light has shadow views");
        set_shadows(world, light, false);
        let unshadowed = frame(&mut r, world, schedule);
        set_shadows(world, light, true);
        (shadowed, unshadowed, views, tiles, ms)
    };
    let reference = reference::render_world(
        world,
        &ReferenceOptions {
            width: SIZE.x,
            height: SIZE.y,
            samples_per_light: 16,
            shadows: true,
        },
    )
    .expect("reference");
    let li = reference
        .light_entities
        .iter()
        .position(|e| *e == Some(light))
        .expect("light traced");
    let mut mask = metrics::edge_mask(SIZE.x, SIZE.y, &reference.hit_id);
    let dark = 1e-3 / reference.exposure;
    let gpu_v: Vec<f32> = (0..mask.len())
        .map(|i| {
            let (s, u) = (
                metrics::luminance(shadowed.rgb[i]),
                metrics::luminance(unshadowed.rgb[i]),
            );
            if metrics::luminance(reference.unshadowed[i]) < dark || u < dark {
                mask[i] = true;
            }
            if u > 0.0 { (s / u).min(1.0) } else { 1.0 }
        })
        .collect();
    let vis = metrics::visibility_error(&reference.visibility[li], &gpu_v, Some(&mask));
    let in_shadow = (0..mask.len())
        .filter(|&i| !mask[i] && reference.visibility[li][i] < 0.5)
        .count();
    Measured {
        vis,
        shadowed_frac: in_shadow as f32 / vis.pixels.max(1) as f32,
        views,
        tiles,
        shadow_pass_ms,
        gpu_v,
        ref_v: reference.visibility[li].clone(),
        mask,
    }
}

fn check(kind: &str, limits: (f32, f32)) {
    let (mut world, mut schedule, light, _) = sphere_over_plane(kind, pcf());
    let m = measure(&mut world, &mut schedule, light);
    let r = m.vis;
    println!(
        "{kind}: pcf3 vis_mean_abs {:.4} vis_frac_over_half {:.4} pixels {} in_shadow {:.3} views {} tiles {:?} shadow_pass_gpu_ms {:.2}",
        r.mean_abs, r.frac_over_half, r.pixels, m.shadowed_frac, m.views, m.tiles, m.shadow_pass_ms
    );
    assert!(
        m.shadowed_frac > 0.02,
        "{kind}: the scene has a shadow to get right"
    );
    assert!(r.pixels > 2000, "{kind}: {} pixels compared", r.pixels);
    assert!(
        r.mean_abs <= limits.0,
        "{kind}: mean |ΔV| {} > {}",
        r.mean_abs,
        limits.0
    );
    assert!(
        r.frac_over_half <= limits.1,
        "{kind}: |ΔV| > 0.5 on {} > {}",
        r.frac_over_half,
        limits.1
    );
}

#[test]
fn spot_pcf_matches_reference_visibility() {
    check("spot", SPOT_LIMITS);
}

#[test]
fn directional_cascades_match_reference_visibility() {
    check("directional", DIRECTIONAL_LIMITS);
}

#[test]
fn point_cube_faces_match_reference_visibility() {
    check("point", POINT_LIMITS);
}

#[test]
fn hard_shadows_are_binary_and_close_to_reference() {
    let settings = ShadowSettings {
        technique: ShadowTechnique::Hard,
        ..Default::default()
    };
    let (mut world, mut schedule, light, _) = sphere_over_plane("spot", settings);
    let r = measure(&mut world, &mut schedule, light).vis;
    println!(
        "spot: hard vis_mean_abs {:.4} vis_frac_over_half {:.4}",
        r.mean_abs, r.frac_over_half
    );
    assert!(r.mean_abs <= SPOT_LIMITS.0 && r.frac_over_half <= SPOT_LIMITS.1);
}

/// A coarser map is further from the truth. Measured mean |ΔV|: 64² 0.0140, 256² 0.0037,
/// 1024² 0.0013.
#[test]
fn pcf_error_falls_as_resolution_rises() {
    let mut errors = Vec::new();
    for resolution in [64, 256, 1024] {
        let settings = ShadowSettings {
            resolution,
            ..pcf()
        };
        let (mut world, mut schedule, light, _) = sphere_over_plane("spot", settings);
        let m = measure(&mut world, &mut schedule, light);
        println!(
            "spot pcf3 resolution {resolution} tiles {:?}: vis_mean_abs {:.4} vis_frac_over_half {:.4}",
            m.tiles, m.vis.mean_abs, m.vis.frac_over_half
        );
        errors.push(m.vis.mean_abs);
    }
    assert!(
        errors[0] > errors[1] && errors[1] > errors[2],
        "error falls with resolution: {errors:?}"
    );
}

/// Fitting the cascades to the visible receivers (the sphere-over-plane floor is seen from
/// about 4.5 to 17 m; the shadow distance is 100 m) spends all four cascades on those depths.
/// Measured (128×128, lavapipe, PCF 3×3) mean |ΔV| unfitted → fitted: 128² cascades 0.0118 →
/// 0.0074, 256² 0.0057 → 0.0041, 512² 0.0032 → 0.0021, 1024² 0.0016 → 0.0011, 2048² 0.0009 →
/// 0.0006 (0.63–0.72×); the last cascade ends at 18.1 m instead of 100 m. Limit: 0.8×.
#[test]
fn fitting_cascades_to_receivers_lowers_the_error() {
    for resolution in [256, 1024] {
        let mut errors = Vec::new();
        let mut texels = Vec::new();
        for fit in [false, true] {
            let mut settings = ShadowSettings {
                resolution,
                ..pcf()
            };
            settings.cascades.fit_to_receivers = fit;
            let (mut world, mut schedule, light, _) = sphere_over_plane("directional", settings);
            let m = measure_with(&mut world, &mut schedule, light, false);
            schedule.run(&mut world);
            let fs = world.resource::<FrameShadows>();
            let first = &fs.lights[0].views[0];
            let far = fs.lights[0].views.last().unwrap().cascade.unwrap().far_m;
            println!(
                "directional {resolution}² fit_to_receivers {fit}: vis_mean_abs {:.4} vis_frac_over_half {:.4} cascade0_texel_m {:.4} last_far_m {far:.1}",
                m.vis.mean_abs, m.vis.frac_over_half, first.texel_size_m
            );
            errors.push(m.vis.mean_abs);
            texels.push(first.texel_size_m);
        }
        assert!(texels[1] < texels[0], "{resolution}²: texels {texels:?}");
        assert!(
            errors[1] < 0.8 * errors[0],
            "{resolution}²: errors {errors:?}"
        );
    }
}

/// PCF kernels wider than 3×3 get their slope and normal-offset bias scaled by the footprint
/// (`ShadowBias::for_technique`), so they no longer turn to acne. Measured mean |ΔV| (128×128,
/// lavapipe, 1024² tiles, default bias) unscaled → scaled: spot 5×5 0.0033 → 0.0017, 7×7
/// 0.0073 → 0.0022; directional 5×5 0.0076 → 0.0018, 7×7 0.1011 → 0.0024; point 5×5 0.0063 →
/// 0.0012, 7×7 0.0279 → 0.0016 (3×3 unchanged: 0.0013 / 0.0011 / 0.0009).
#[test]
fn wider_pcf_kernels_scale_their_bias() {
    for kind in ["spot", "directional", "point"] {
        for (kernel, limit) in [(5, 0.0025), (7, 0.0035)] {
            let settings = ShadowSettings {
                technique: ShadowTechnique::Pcf { kernel },
                ..Default::default()
            };
            let (mut world, mut schedule, light, _) = sphere_over_plane(kind, settings);
            let m = measure_with(&mut world, &mut schedule, light, false);
            println!(
                "{kind} pcf{kernel}: vis_mean_abs {:.4} vis_frac_over_half {:.4}",
                m.vis.mean_abs, m.vis.frac_over_half
            );
            assert!(
                m.vis.mean_abs <= limit && m.vis.frac_over_half <= 0.003,
                "{kind} pcf{kernel}: mean |ΔV| {} (limit {limit}), > 0.5 on {}",
                m.vis.mean_abs,
                m.vis.frac_over_half
            );
        }
    }
}

/// Bit v set: view v of the first shadowed light has `caster` in its caster list.
fn views_seeing(world: &World, caster: Entity) -> u32 {
    let items = &world.resource::<FrameDraws>().items;
    let views = &world.resource::<FrameShadows>().lights[0].views;
    (0..views.len())
        .filter(|&v| {
            views[v]
                .casters
                .iter()
                .any(|&c| items[c as usize].entity == caster)
        })
        .fold(0, |bits, v| bits | 1 << v)
}

/// Frame 2 of a static scene renders no shadow view; moving one caster re-renders only the
/// views that see it, and the result equals a full re-render.
#[test]
fn static_scene_renders_no_views_and_moving_a_caster_only_its_views() {
    let (mut world, mut schedule, _, sphere) = sphere_over_plane("point", pcf());
    let mut r = renderer();
    let first = frame(&mut r, &mut world, &mut schedule);
    let stats = world.resource::<FrameStats>().clone();
    assert_eq!(stats.shadow_views_total, 6);
    assert_eq!(stats.shadow_views_rendered, 6, "frame 1 renders every view");

    let second = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(world.resource::<FrameStats>().shadow_views_rendered, 0);
    assert_eq!(first.rgb, second.rgb, "cached tiles give the same image");

    let seeing_before = views_seeing(&world, sphere);
    world.get_mut::<Transform>(sphere).unwrap().translation = Vec3::new(0.3, 1.5, 0.0);
    let moved = frame(&mut r, &mut world, &mut schedule);
    let shadows = world.resource::<FrameShadows>();
    let changed: Vec<_> = shadows.lights[0]
        .views
        .iter()
        .filter(|v| v.changed)
        .map(|v| v.key)
        .collect();
    // The views that saw the sphere before the move or see it now.
    let seeing = (views_seeing(&world, sphere) | seeing_before).count_ones();
    let rendered = world.resource::<FrameStats>().shadow_views_rendered;
    println!("moved sphere: {rendered} of 6 views re-rendered ({seeing} see it)");
    let mut tiles = r.shadow_tiles_rendered().to_vec();
    tiles.sort();
    assert_eq!(tiles, changed, "the GPU renders exactly the changed views");
    assert!((1..6).contains(&rendered), "{rendered}");
    assert_eq!(
        rendered, seeing,
        "only the views that see (or saw) the sphere"
    );
    assert_ne!(moved.rgb, second.rgb, "the shadow moved");

    r.invalidate_shadow_cache();
    let full = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(world.resource::<FrameStats>().shadow_views_rendered, 6);
    assert_eq!(moved.rgb, full.rgb, "partial re-render equals a full one");
}

/// An occluder with `NotShadowCaster` casts no shadow (GPU and reference); a plane with
/// `NotShadowReceiver` shows none.
#[test]
fn not_shadow_caster_and_receiver_are_honoured() {
    for marker in ["caster", "receiver"] {
        let (mut world, mut schedule, light, sphere) = sphere_over_plane("spot", pcf());
        let cube = world
            .query_filtered::<Entity, With<Mesh3d>>()
            .iter(&world)
            .find(|&e| e != sphere && world.get::<Transform>(e).unwrap().translation.y > 0.1)
            .unwrap();
        match marker {
            "caster" => {
                world.entity_mut(sphere).insert(NotShadowCaster);
                world.entity_mut(cube).insert(NotShadowCaster);
            }
            _ => {
                let receivers: Vec<Entity> = world
                    .query_filtered::<Entity, With<Mesh3d>>()
                    .iter(&world)
                    .collect();
                for e in receivers {
                    world.entity_mut(e).insert(NotShadowReceiver);
                }
            }
        }
        let r = measure(&mut world, &mut schedule, light).vis;
        // Nothing occludes anything now: both sides must say V = 1 (almost) everywhere.
        let reference = reference::render_world(
            &mut world,
            &ReferenceOptions {
                width: SIZE.x,
                height: SIZE.y,
                samples_per_light: 1,
                shadows: true,
            },
        )
        .unwrap();
        let ref_shadowed = reference.visibility[0].iter().filter(|&&v| v < 0.5).count();
        println!(
            "not-shadow-{marker}: vis_mean_abs {:.4} frac_over_half {:.4} reference shadowed pixels {ref_shadowed}",
            r.mean_abs, r.frac_over_half
        );
        assert_eq!(
            ref_shadowed, 0,
            "{marker}: the reference honours the marker"
        );
        assert!(r.mean_abs <= 0.005, "{marker}: mean |ΔV| {}", r.mean_abs);
        assert!(r.frac_over_half <= 0.001, "{marker}: {}", r.frac_over_half);
    }
}

/// The showcase with `ShadowSettings` on every light: much closer to the shadowed reference
/// than with none (its own three shadowed lights removed first). Also guards group 3 across
/// the textured/untextured pipeline switch (the pillars are textured). Measured FLIP mean
/// (192×128): 0.111 without shadows, 0.021 with.
#[test]
fn showcase_with_shadows_is_much_closer_to_the_reference() {
    let size = UVec2::new(192, 128);
    let (mut world, mut schedule) = load_scene("showcase.ron", size);
    let shadowed: Vec<Entity> = world
        .query_filtered::<Entity, With<ShadowSettings>>()
        .iter(&world)
        .collect();
    for e in shadowed {
        world.entity_mut(e).remove::<ShadowSettings>();
    }
    let flip = |world: &mut World, schedule: &mut Schedule| {
        let gpu = render_hdr(world, schedule);
        let reference = reference::render_world(
            world,
            &ReferenceOptions {
                width: size.x,
                height: size.y,
                samples_per_light: 4,
                shadows: true,
            },
        )
        .expect("reference");
        let mask = metrics::edge_mask(size.x, size.y, &reference.hit_id);
        let mut options = metrics::CompareOptions::new(reference.exposure);
        options.exclude = Some(&mask);
        metrics::compare(size.x, size.y, &reference.radiance, &gpu.rgb, &options).flip_mean
    };
    let without = flip(&mut world, &mut schedule);
    let lights: Vec<Entity> = world
        .query_filtered::<Entity, Or<(With<DirectionalLight>, With<PointLight>, With<SpotLight>)>>()
        .iter(&world)
        .collect();
    for e in lights {
        world.entity_mut(e).insert(ShadowSettings::default());
    }
    let with = flip(&mut world, &mut schedule);
    let stats = world.resource::<FrameStats>();
    println!(
        "showcase: flip_mean unshadowed {without:.4} shadowed {with:.4}; views {} lowered {} dropped {}",
        stats.shadow_views_total, stats.shadow_views_lowered, stats.shadow_views_dropped
    );
    assert!(stats.shadow_views_total > 0);
    assert!(with < 0.04, "FLIP mean with shadows {with}");
    assert!(with < 0.4 * without, "{with} vs {without}");
}
