//! Area lights (`RectLight`, `DiskLight`; LTC shading, `antumbra::shading::area`) against the
//! CPU reference, which integrates the emitter's area by sampling it (1,024 jittered points
//! per shading point), and in every render mode against `Forward`.
//!
//! Unshadowed on both sides (area lights have no shadows yet; the reference traces with
//! shadows off). Metrics exclude the edge mask, as tests/accuracy.rs. Issue #18's bound:
//! HDR relative error p99 ≤ 2 % on a floor under a rect light with a glossy sphere of
//! roughness 0.2 and 0.6; every case below holds it (measured numbers next to each, lavapipe).

use antumbra::light::{AreaIntensity, DiskLight, RectLight};
use antumbra::mesh::primitives;
use antumbra::metrics::{self, CompareOptions};
use antumbra::prelude::*;
use antumbra::render::RenderMode;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

/// (HDR rel p99, FLIP mean) with a Lambertian floor (its light is the exact form factor) and
/// the glossy sphere of roughness 0.2: the bound. Measured 0.0045 / 0.0021 (rect),
/// 0.0044 / 0.0021 (disk).
const LAMBERT_FLOOR: (f32, f32) = (0.02, 0.01);
/// The same with the sphere at roughness 0.6, the bound too. Measured 0.0118 / 0.0027
/// (rect), 0.0130 / 0.0027 (disk). With a single LTC per entry (the table before the
/// cosine mixture, docs/area-lights.md) this failed: 0.0248 and 0.0255, from the LTC's
/// missing tail on the view's side.
const LAMBERT_FLOOR_ROUGH_SPHERE: (f32, f32) = (0.02, 0.01);
/// The same with a rough dielectric floor (roughness 0.8, F0 0.04) seen at grazing angles.
/// Measured 0.0113 / 0.0117 (sphere 0.2) and 0.0121 / 0.0123 (sphere 0.6); FLIP's bound is
/// the measured value with a margin (the far floor's tonemapped contrast), the HDR one the
/// issue's. A single LTC gave 0.0352 and 0.0357.
const GLOSSY_FLOOR: (f32, f32) = (0.02, 0.015);

/// A floor (rough, of `floor_reflectance`: 0 is Lambertian), a glossy dielectric sphere of
/// `roughness` and one area light (`disk`: a disk of
/// the rectangle's area) above them, tilted so the sphere's sides see it cut by their horizon.
fn scene(roughness: f32, disk: bool, floor_reflectance: f32) -> (World, Schedule) {
    let (mut world, schedule) = world(UVec2::new(128, 128));
    let floor = Material {
        base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
        roughness: 0.8,
        reflectance: floor_reflectance,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        floor,
        Transform::default(),
    );
    let ball = Material {
        base_color: Vec4::new(0.9, 0.3, 0.2, 1.0),
        roughness,
        metallic: 0.0,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(1.0, 64, 32),
        ball,
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y),
    ));
    let light = Transform::looking_at(Vec3::new(0.5, 3.2, 1.0), Vec3::new(0.0, 0.0, 0.3), Vec3::X);
    if disk {
        world.spawn((
            DiskLight {
                intensity: AreaIntensity::Lumens(8000.0),
                radius_m: (2.0 / std::f32::consts::PI).sqrt(),
                range_m: 12.0,
                ..Default::default()
            },
            light,
        ));
    } else {
        world.spawn((
            RectLight {
                intensity: AreaIntensity::Lumens(8000.0),
                width_m: 2.0,
                height_m: 1.0,
                range_m: 12.0,
                ..Default::default()
            },
            light,
        ));
    }
    (world, schedule)
}

#[test]
fn area_lights_match_the_reference() {
    let mut failures = Vec::new();
    for (name, roughness, disk, floor, limits) in [
        ("rect, sphere roughness 0.2", 0.2, false, 0.0, LAMBERT_FLOOR),
        (
            "rect, sphere roughness 0.6",
            0.6,
            false,
            0.0,
            LAMBERT_FLOOR_ROUGH_SPHERE,
        ),
        ("disk, sphere roughness 0.2", 0.2, true, 0.0, LAMBERT_FLOOR),
        (
            "disk, sphere roughness 0.6",
            0.6,
            true,
            0.0,
            LAMBERT_FLOOR_ROUGH_SPHERE,
        ),
        (
            "rect, glossy floor, sphere 0.2",
            0.2,
            false,
            0.5,
            GLOSSY_FLOOR,
        ),
        (
            "rect, glossy floor, sphere 0.6",
            0.6,
            false,
            0.5,
            GLOSSY_FLOOR,
        ),
    ] {
        let (mut world, mut schedule) = scene(roughness, disk, floor);
        let r = gpu_vs_reference(&mut world, &mut schedule);
        println!(
            "{name}: flip_mean {:.5} flip_p95 {:.5} hdr_rel_p99 {:.5} hdr_rel_max {:.4} pixels {}",
            r.flip_mean, r.flip_p95, r.hdr_rel_p99, r.hdr_rel_max, r.pixels
        );
        assert!(r.pixels > 5000, "{name}: {} pixels", r.pixels);
        let (p99, flip) = limits;
        if !(r.hdr_rel_p99 <= p99 && r.flip_mean <= flip) {
            failures.push(format!(
                "{name}: hdr_rel_p99 {} (≤ {p99}), flip_mean {} (≤ {flip})",
                r.hdr_rel_p99, r.flip_mean
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The modes' image-equality bounds (tests/modes.rs): FLIP mean ≤ 0.005, HDR rel p99 ≤ 1 %;
/// DeferredLighting (thin G-buffer, grey F0) 0.01 / 0.01.
#[test]
fn area_lights_draw_in_every_mode() {
    let mut failures = Vec::new();
    for disk in [false, true] {
        let (mut world, mut schedule) = scene(0.3, disk, 0.5);
        // A point light too: the area lights follow the punctual ones in the light list.
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(3000.0),
                range_m: 8.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(-2.5, 2.0, 1.0)),
        ));
        let size = world.resource::<ViewportSize>().0;
        let forward = render_hdr_mode(&mut world, &mut schedule, RenderMode::Forward);
        let lit = forward
            .rgb
            .iter()
            .filter(|c| c.iter().any(|&x| x > 0.0))
            .count();
        assert!(lit > 10_000, "forward lit {lit} pixels");
        for mode in RenderMode::ALL {
            if mode == RenderMode::Forward {
                continue;
            }
            let test = render_hdr_mode(&mut world, &mut schedule, mode);
            let exposure = world.resource::<ExtractedView>().exposure;
            let r = metrics::compare(
                size.x,
                size.y,
                &forward.rgb,
                &test.rgb,
                &CompareOptions::new(exposure),
            );
            println!(
                "area disk={disk} mode={mode} flip_mean={:.5} hdr_rel_p99={:.5}",
                r.flip_mean, r.hdr_rel_p99
            );
            let (flip, p99) = if mode == RenderMode::DeferredLighting {
                (0.01, 0.01)
            } else {
                (0.005, 0.01)
            };
            if !(r.flip_mean <= flip && r.hdr_rel_p99 <= p99) {
                failures.push(format!(
                    "disk={disk} {mode}: flip {} (≤ {flip}) p99 {} (≤ {p99})",
                    r.flip_mean, r.hdr_rel_p99
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A `ShadowSettings` whose technique cannot shadow an area light (a shadow volume; area
/// lights take `Raytraced` and the shadow maps, tests/shadows/area.rs) is ignored with a
/// warning: the image is the unshadowed one, and the frame has no shadow for it.
#[test]
fn unsupported_shadow_settings_on_an_area_light_are_ignored() {
    let (mut world, mut schedule) = scene(0.6, false, 0.5);
    let plain = render_hdr(&mut world, &mut schedule);
    let light: Entity = world
        .query_filtered::<Entity, With<RectLight>>()
        .iter(&world)
        .next()
        .unwrap();
    world.entity_mut(light).insert(ShadowSettings {
        technique: ShadowTechnique::Volume,
        ..Default::default()
    });
    let with = render_hdr(&mut world, &mut schedule);
    assert_eq!(plain.rgb, with.rgb);
    let shadows = world.resource::<antumbra::shadow::FrameShadows>();
    assert!(shadows.lights.iter().all(|l| l.entity != light));
}

/// The CPU halves of the comparison, point by point on the floor and the sphere of the
/// reference scene: the diffuse part (reflectance 0) is the exact form factor, so the LTC
/// evaluation matches a 4,096-point integral of the emitter within its sampling noise
/// wherever the emitter is well above the horizon (measured worst 1.2e-4); the specular part
/// is printed (LTC is an approximation: measured 0.1–27 % at these points, most of it the
/// lobe-averaged Fresnel, see docs/area-lights.md).
#[test]
fn ltc_diffuse_is_the_exact_form_factor() {
    use antumbra::light::ExtractedLight;
    use antumbra::shading::{SurfaceParams, area};
    let rect = RectLight {
        intensity: AreaIntensity::Nits(1000.0),
        width_m: 2.0,
        height_m: 1.0,
        range_m: 12.0,
        ..Default::default()
    };
    let t = Transform::looking_at(Vec3::new(0.5, 3.2, 1.0), Vec3::new(0.0, 0.0, 0.3), Vec3::X);
    let l: ExtractedLight = rect.extract(&GlobalTransform(t.to_affine())).unwrap();
    let g = l.area_geometry().unwrap();
    let camera = Vec3::new(0.0, 3.0, 6.0);
    let mut worst_diffuse = 0.0f32;
    for p in [
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(1.5, 0.0, 2.0),
        Vec3::new(-2.0, 0.0, -1.0),
        Vec3::new(0.0, 0.0, 3.0),
        Vec3::new(3.0, 0.0, 0.5),
        Vec3::new(-7.8, 0.0, -8.1),
        Vec3::new(0.3, 1.9, 0.2),
    ] {
        let n = if p.y > 0.0 {
            (p - Vec3::Y).normalize()
        } else {
            Vec3::Y
        };
        let v = (camera - p).normalize();
        let diffuse = SurfaceParams {
            base_color: Vec3::splat(0.7),
            metallic: 0.0,
            perceptual_roughness: 0.8,
            reflectance: 0.0,
        };
        let spec = SurfaceParams {
            base_color: Vec3::ZERO,
            reflectance: 0.5,
            ..diffuse
        };
        let both = |s: &SurfaceParams| {
            let ltc = area::area_light_radiance(s, &g, Vec3::ONE, 12.0, p, n, v).x;
            let reference =
                antumbra::reference::area_light_reference(s, &g, Vec3::ONE, 12.0, p, n, v, 64 * 64)
                    .x;
            (ltc, reference, (ltc - reference).abs() / reference)
        };
        let (d, dr, de) = both(&diffuse);
        let (s, sr, se) = both(&spec);
        println!("{p}: diffuse {d:.6} vs {dr:.6} ({de:.5}), specular {s:.6} vs {sr:.6} ({se:.4})");
        assert!(dr > 0.0, "{p} is lit");
        worst_diffuse = worst_diffuse.max(de);
    }
    assert!(worst_diffuse < 2e-3, "{worst_diffuse}");
}
