//! The environment light's specular term and sky: a metallic sphere under an evening sky,
//! rendered on the GPU (split sum: prefiltered radiance mips × the DFG table) in every render
//! mode, against the CPU reference (GGX importance sampling of the map itself, 256 samples per
//! pixel). The sky behind the sphere is part of the image (the GPU's sky pass vs the
//! reference's miss radiance). Silhouette pixels are masked (`metrics::edge_mask`).
//!
//! Thresholds from measured values (lavapipe, 96×96; printed by the test), Forward vs the
//! reference: roughness 0.2 FLIP mean 0.0424, HDR relative error p99 0.133; roughness 0.6
//! FLIP mean 0.101, p99 0.259 (the split sum's N = V = R lobe read toward the lobe's dominant
//! direction, from a 128×64 map on 128² … 4² faces, vs the exact integral; reading along the
//! mirror direction from 32² … 1² faces measured 0.043 / 0.154 and 0.163 / 0.342); every mode
//! within 0.00012 FLIP of Forward (the same `unlit_radiance`). Bounds ≈ 1.25× the worst
//! measured: FLIP mean ≤ 0.13, p99 ≤ 0.33.
//! The sphere's mean luminance is 1.09× the sky's at roughness 0.2 (a metal without the
//! specular term would be black: the test fails below 0.3).

use antumbra::environment::{Window, maps};
use antumbra::light::{EnvironmentDiffuse, EnvironmentLight};
use antumbra::mesh::primitives;
use antumbra::metrics::{self, CompareOptions};
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::RenderMode;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

const SIZE: UVec2 = UVec2::new(96, 96);
const EXPOSURE: f32 = 0.008;
const MAX_FLIP_MEAN: f32 = 0.13;
const MAX_HDR_P99: f32 = 0.33;
const MAX_MODE_FLIP: f32 = 0.002;

fn sphere_world(roughness: f32) -> (World, Schedule) {
    let (mut world, schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(1.0, 64, 32),
        Material {
            base_color: Vec4::new(0.95, 0.64, 0.54, 1.0),
            metallic: 1.0,
            roughness,
            ..Default::default()
        },
        Transform::default(),
    );
    world.spawn((
        Camera {
            fov_y_rad: 40f32.to_radians(),
            near_m: 0.1,
            exposure: Exposure::Multiplier(EXPOSURE),
            active: true,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 1.0, 4.5), Vec3::ZERO, Vec3::Y),
    ));
    world.spawn(EnvironmentLight::new(
        &maps::dusk_sky(128, 64),
        Window::None,
        EnvironmentDiffuse::Sh9,
    ));
    (world, schedule)
}

#[test]
fn metallic_sphere_reflects_the_environment_like_the_reference() {
    for roughness in [0.2, 0.6] {
        let (mut world, mut schedule) = sphere_world(roughness);
        let forward = render_hdr_mode(&mut world, &mut schedule, RenderMode::Forward);
        let cpu = reference::render_world(
            &mut world,
            &ReferenceOptions {
                width: SIZE.x,
                height: SIZE.y,
                samples_per_light: 1,
                shadows: false,
            },
        )
        .expect("reference");
        let mask = metrics::edge_mask(SIZE.x, SIZE.y, &cpu.hit_id);
        let options = CompareOptions {
            exclude: Some(&mask),
            ..CompareOptions::new(EXPOSURE)
        };
        let report = metrics::compare(SIZE.x, SIZE.y, &cpu.radiance, &forward.rgb, &options);
        println!(
            "roughness {roughness}: Forward vs reference FLIP mean {:.4}, HDR p99 {:.4}",
            report.flip_mean, report.hdr_rel_p99
        );
        assert!(report.flip_mean <= MAX_FLIP_MEAN, "{report:?}");
        assert!(report.hdr_rel_p99 <= MAX_HDR_P99, "{report:?}");

        // A metal has no diffuse colour: without the specular term the sphere would be black.
        let (mut sphere, mut sky) = (0.0, 0.0);
        for (i, c) in forward.rgb.iter().enumerate() {
            if cpu.hit_id[i] == metrics::MISS_ID {
                sky += metrics::luminance(*c);
            } else {
                sphere += metrics::luminance(*c);
            }
        }
        assert!(sky > 0.0, "no sky drawn");
        let hits = cpu
            .hit_id
            .iter()
            .filter(|&&h| h != metrics::MISS_ID)
            .count() as f32;
        let misses = cpu.hit_id.len() as f32 - hits;
        let ratio = (sphere / hits) / (sky / misses);
        println!("roughness {roughness}: sphere / sky mean luminance {ratio:.3}");
        assert!(ratio > 0.3, "the sphere reflects too little: {ratio}");

        for mode in RenderMode::ALL {
            let gpu = render_hdr_mode(&mut world, &mut schedule, mode);
            let vs_forward =
                metrics::compare(SIZE.x, SIZE.y, &forward.rgb, &gpu.rgb, &options).flip_mean;
            println!("roughness {roughness}: {mode:?} vs Forward FLIP mean {vs_forward:.5}");
            assert!(vs_forward <= MAX_MODE_FLIP, "{mode:?}: {vs_forward}");
        }
    }
}
