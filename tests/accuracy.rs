//! "The GPU path is right": the forward renderer against the CPU ray-traced reference on
//! unshadowed scenes (GPU shadows arrive with the shadow-map issue; the reference traces with
//! shadows off here, so both evaluate the same direct lighting).
//!
//! Metrics exclude the edge mask (`antumbra::metrics::edge_mask`: a pixel is excluded when it or
//! any 8-neighbour is a miss or sees another surface id, i.e. silhouettes and creases, where one
//! primary ray and raster coverage legitimately differ).
//! Thresholds (issue): FLIP mean ≤ 0.01 and HDR relative error p99 ≤ 2 %. Measured values are
//! printed and recorded next to each test.

use antumbra::mesh::primitives;
use antumbra::metrics::CompareReport;
use antumbra::prelude::*;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

/// Showcase (192×128, textured pillars): measured FLIP mean 0.0070, HDR rel p99 0.0012.
const SHOWCASE_LIMITS: Limits = Limits {
    flip_mean: 0.01,
    hdr_rel_p99: 0.005,
};
/// Sphere and plane (128×128), worst light kind: measured FLIP mean 0.0022 (directional), HDR
/// rel p99 0.00086 (point). The residue is f16 rounding of the HDR target and 8-bit rounding.
const SPHERE_PLANE_LIMITS: Limits = Limits {
    flip_mean: 0.005,
    hdr_rel_p99: 0.002,
};

struct Limits {
    flip_mean: f32,
    hdr_rel_p99: f32,
}

fn assert_within(name: &str, r: &CompareReport, limits: &Limits) {
    println!(
        "{name}: flip_mean {:.5} flip_p95 {:.5} hdr_rel_p99 {:.5} hdr_rel_max {:.4} pixels {}",
        r.flip_mean, r.flip_p95, r.hdr_rel_p99, r.hdr_rel_max, r.pixels
    );
    assert!(
        r.pixels > 1000,
        "{name}: only {} pixels outside the edge mask",
        r.pixels
    );
    assert!(
        r.flip_mean <= limits.flip_mean,
        "{name}: FLIP mean {} > {}",
        r.flip_mean,
        limits.flip_mean
    );
    assert!(
        r.hdr_rel_p99 <= limits.hdr_rel_p99,
        "{name}: HDR rel p99 {} > {}",
        r.hdr_rel_p99,
        limits.hdr_rel_p99
    );
}

#[test]
fn showcase_unshadowed_matches_reference() {
    let (mut world, mut schedule) = load_scene("showcase.ron", UVec2::new(192, 128));
    // Unshadowed on both sides (the showcase's shadowed lights lose their settings), and its
    // lights only: the environment's split sum is measured by tests/environment_specular.rs.
    let shadowed: Vec<Entity> = world
        .query_filtered::<Entity, With<ShadowSettings>>()
        .iter(&world)
        .collect();
    for e in shadowed {
        world.entity_mut(e).remove::<ShadowSettings>();
    }
    let environments: Vec<Entity> = world
        .query_filtered::<Entity, With<antumbra::light::EnvironmentLight>>()
        .iter(&world)
        .collect();
    for e in environments {
        world.despawn(e);
    }
    let r = gpu_vs_reference(&mut world, &mut schedule);
    assert_within("showcase", &r, &SHOWCASE_LIMITS);
}

/// A glossy sphere on a rough plane, lit by one light of `kind`.
fn sphere_and_plane(kind: &str) -> (World, Schedule) {
    let (mut world, schedule) = world(UVec2::new(128, 128));
    let floor = Material {
        base_color: Vec4::new(0.7, 0.7, 0.7, 1.0),
        roughness: 0.8,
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
        roughness: 0.35,
        metallic: 0.0,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(1.0, 64, 32),
        ball,
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    let metal = Material {
        base_color: Vec4::new(0.95, 0.8, 0.4, 1.0),
        roughness: 0.5,
        metallic: 1.0,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(0.8)),
        metal,
        Transform::from_translation(Vec3::new(-2.0, 0.4, 0.5)),
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 3.0, 6.0), Vec3::new(0.0, 0.7, 0.0), Vec3::Y),
    ));
    let above = Transform::looking_at(Vec3::new(1.5, 4.0, 1.5), Vec3::ZERO, Vec3::Y);
    match kind {
        "directional" => {
            world.spawn((
                DirectionalLight {
                    illuminance_lux: 300.0,
                    ..Default::default()
                },
                above,
            ));
        }
        "point" => {
            world.spawn((
                PointLight {
                    intensity: LuminousIntensity::Lumens(12000.0),
                    range_m: 12.0,
                    ..Default::default()
                },
                above,
            ));
        }
        "spot-smooth" | "spot-hard" => {
            let mode = if kind == "spot-hard" {
                SpotMode::Hard
            } else {
                SpotMode::Smooth
            };
            world.spawn((
                SpotLight {
                    intensity: LuminousIntensity::Candela(2000.0),
                    range_m: 15.0,
                    inner_angle_rad: 20f32.to_radians(),
                    outer_angle_rad: 35f32.to_radians(),
                    mode,
                    ..Default::default()
                },
                above,
            ));
        }
        "ambient" => {
            world.spawn(AmbientLight {
                color: Vec3::new(0.8, 0.9, 1.0),
                intensity_nits: 60.0,
            });
        }
        _ => unreachable!(),
    }
    (world, schedule)
}

#[test]
fn sphere_and_plane_matches_reference_for_each_light_kind() {
    for kind in [
        "directional",
        "point",
        "spot-smooth",
        "spot-hard",
        "ambient",
    ] {
        let (mut world, mut schedule) = sphere_and_plane(kind);
        let r = gpu_vs_reference(&mut world, &mut schedule);
        assert_within(kind, &r, &SPHERE_PLANE_LIMITS);
    }
}
