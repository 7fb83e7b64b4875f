//! Light shaping and the environment light on the GPU, read back from the linear HDR target:
//! - IES golden: a downlight's pool of light on a Lambertian floor against the candela table,
//!   E = I(θ)·cos θ / r² at pixels across the pool, within 2 % (issue bound), in several modes;
//! - cookies (projected on a spot, cube on a point) and the environment light's three diffuse
//!   modes against the CPU reference, which evaluates the same Rust functions.
//!
//! Measured (lavapipe, 2 cores) and printed by each test: see the constants' comments.

use antumbra::environment::{self, EnvironmentMap, Window};
use antumbra::light::shaping::{CookieImage, CookieKind};
use antumbra::light::{
    Cookie, EnvironmentDiffuse, EnvironmentLight, LightProfile, ProfileIntensity,
};
use antumbra::mesh::primitives;
use antumbra::photometry::{IesFile, IesNormalization, IesProfile};
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::RenderMode;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, UVec3, Vec3, Vec4};
use std::f32::consts::PI;

const SIZE: UVec2 = UVec2::new(64, 64);
const ALBEDO: f32 = 0.5;
/// Issue bound for the IES pool. Measured worst (lavapipe, 2 cores): rotational 0.129 %,
/// bilateral rotated 30° 0.098 %, identical in every mode but DeferredLighting (0.130 % /
/// 0.138 %: its light buffer is f16).
const IES_MAX_REL: f32 = 0.02;
/// GPU vs reference, relative to the image's peak, 99th percentile of lit pixels. The HDR
/// target is f16 (≈ 0.05 %); the rest is f32 ordering in the same formulas.
/// Measured (lavapipe), p99 (max) of the peak, all seven modes: cookies 0.053 % (0.056 %),
/// ForwardMultiPass 0.085 % (0.112 %: its f16 accumulators), DeferredLighting 0.088 %
/// (0.125 %); environment SH9 / map / ambient 0.050 / 0.054 / 0.053 %, Deferred 0.102 / 0.108
/// / 0.087 % (its split-sum remainder is f16 too); irradiance volume 0.042 % (0.055 %) in
/// every mode; tiled directional cookie 0.060 % (0.062 %), DeferredLighting 0.112 % (0.142 %).
const MAX_REL_P99: f32 = 0.01;

fn floor_world(camera_height: f32) -> (World, Schedule) {
    let (mut world, schedule) = world(SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(40.0, 40.0),
        lambert(ALBEDO),
        Transform::default(),
    );
    world.spawn((
        Camera {
            fov_y_rad: 90f32.to_radians(),
            near_m: 0.1,
            exposure: Exposure::Multiplier(1.0),
            active: true,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, camera_height, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    (world, schedule)
}

fn profile(name: &str) -> IesProfile {
    let file = IesFile::load(&assets_dir().join("profiles").join(name)).expect("ies file");
    IesProfile::new(&file, IesNormalization::None).expect("profile")
}

/// A rotationally symmetric downlight, I = 800 cos²θ + 200 cd (0–90°, 5° steps).
fn rotational_downlight() -> IesProfile {
    let angles: Vec<String> = (0..=18).map(|i| format!("{}", i * 5)).collect();
    let cd: Vec<String> = (0..=18)
        .map(|i| {
            let t = (i as f64 * 5.0).to_radians();
            format!(
                "{:.3}",
                800.0 * t.cos().powi(2) + 200.0 * (1.0 - (i as f64 / 18.0))
            )
        })
        .collect();
    let text = format!(
        "IES:LM-63-2002\n[TEST] antumbra rotational downlight\nTILT=NONE\n1 -1 1.0 19 1 1 2 0.1 0.1 0.0\n1.0 1.0 10.0\n{}\n0\n{}\n",
        angles.join(" "),
        cd.join(" ")
    );
    let file = IesFile::parse(text.as_bytes(), "rotational_downlight.ies").expect("inline ies");
    IesProfile::new(&file, IesNormalization::None).expect("profile")
}

/// Renders the downlight pool in `mode` and returns the worst relative error vs the table.
fn ies_pool_error(profile: IesProfile, mode: RenderMode, rotate_deg: f32) -> f32 {
    let (mut world, mut schedule) = floor_world(10.0);
    let light_pos = Vec3::new(0.5, 3.0, -0.5);
    let mut t = Transform::looking_at(light_pos, light_pos - Vec3::Y, Vec3::NEG_Z);
    t.rotation = glam::Quat::from_rotation_y(rotate_deg.to_radians()) * t.rotation;
    let lp = LightProfile::new(profile.clone(), ProfileIntensity::FromFile);
    world.spawn((
        PointLight {
            color: Vec3::ONE,
            intensity: LuminousIntensity::Candela(1.0),
            range_m: 1000.0,
            radius_m: 0.0,
        },
        t,
        lp,
    ));
    let img = render_hdr_mode(&mut world, &mut schedule, mode);
    let view = world.resource::<ExtractedView>().clone();
    let gt = *world
        .query::<(&PointLight, &GlobalTransform)>()
        .single(&world)
        .unwrap()
        .1;
    let light_from_world = antumbra::light::shaping::light_from_world(&gt);
    let peak = profile.max_candela() as f32;
    let mut worst = 0.0f32;
    let mut checked = 0;
    for y in (2..SIZE.y).step_by(5) {
        for x in (2..SIZE.x).step_by(5) {
            let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
            let to = light_pos - p;
            let local = light_from_world.transform_vector3(-to);
            let i = profile.candela_toward(local);
            // Only where the pool is lit (the cut-off edge at 90° has no relative accuracy).
            if i < 0.1 * peak {
                continue;
            }
            let r2 = to.length_squared();
            let e = i * (to.normalize().y) / r2;
            let expected = e * ALBEDO / PI;
            let got = img.at(x, y)[0];
            worst = worst.max(rel(got, expected));
            checked += 1;
        }
    }
    assert!(checked > 30, "only {checked} pixels in the pool");
    worst
}

#[test]
fn ies_downlight_pool_matches_the_candela_table() {
    for mode in RenderMode::ALL {
        let rot = ies_pool_error(rotational_downlight(), mode, 0.0);
        let bilateral = ies_pool_error(profile("bilateral_2019_lambert.ies"), mode, 30.0);
        println!(
            "{mode:?}: rotational worst {rot:.5}, bilateral (rotated 30°) worst {bilateral:.5}"
        );
        assert!(
            rot < IES_MAX_REL && bilateral < IES_MAX_REL,
            "{mode:?}: {rot} / {bilateral}"
        );
    }
}

/// GPU radiance vs the reference's at every lit pixel: (p99, max) relative to the peak.
fn gpu_vs_reference(
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
) -> (f32, f32, antumbra::render::HdrImage) {
    let gpu = render_hdr_mode(world, schedule, mode);
    let options = ReferenceOptions {
        width: SIZE.x,
        height: SIZE.y,
        samples_per_light: 1,
        shadows: false,
    };
    let cpu = reference::render_world(world, &options).expect("reference");
    let peak = cpu
        .radiance
        .iter()
        .map(|c| c[0].max(c[1]).max(c[2]))
        .fold(0.0f32, f32::max);
    assert!(peak > 0.0, "reference image is black");
    let mut errs: Vec<f32> = (0..(SIZE.x * SIZE.y) as usize)
        .map(|i| {
            let (a, b) = (gpu.rgb[i], cpu.radiance[i]);
            (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f32::max) / peak
        })
        .collect();
    errs.sort_by(f32::total_cmp);
    (errs[errs.len() * 99 / 100], *errs.last().unwrap(), gpu)
}

/// A 16×16 checker with coloured squares (linear), and a cube with one colour per face.
fn checker_cookie() -> Cookie {
    let n = 16u32;
    let texels = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            if (x / 4 + y / 4) % 2 == 0 {
                Vec4::new(1.0, 0.8, 0.3, 1.0)
            } else {
                Vec4::new(0.1, 0.3, 1.0, 1.0)
            }
        })
        .collect();
    Cookie::new(CookieImage::from_layers(CookieKind::Projected, &[(n, n, texels)]).unwrap())
}

fn cube_cookie() -> Cookie {
    let colours = [
        Vec4::new(1.0, 0.2, 0.2, 1.0),
        Vec4::new(0.2, 1.0, 0.2, 1.0),
        Vec4::new(0.2, 0.2, 1.0, 1.0),
        Vec4::new(1.0, 1.0, 0.2, 1.0),
        Vec4::new(0.2, 1.0, 1.0, 1.0),
        Vec4::new(1.0, 0.2, 1.0, 1.0),
    ];
    let layers: Vec<_> = colours
        .iter()
        .map(|c| {
            let texels = (0..64)
                .map(|i| {
                    if (i % 8 + i / 8) % 2 == 0 {
                        *c
                    } else {
                        *c * 0.5
                    }
                })
                .collect();
            (8, 8, texels)
        })
        .collect();
    Cookie::new(CookieImage::from_layers(CookieKind::Cube, &layers).unwrap())
}

#[test]
fn cookies_match_the_reference() {
    let (mut world, mut schedule) = floor_world(6.0);
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(400.0),
            range_m: 100.0,
            inner_angle_rad: 35f32.to_radians(),
            outer_angle_rad: 40f32.to_radians(),
            ..Default::default()
        },
        Transform::looking_at(
            Vec3::new(-1.5, 3.0, 0.0),
            Vec3::new(-1.5, 0.0, 0.3),
            Vec3::NEG_Z,
        ),
        checker_cookie(),
    ));
    world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(100.0),
            range_m: 100.0,
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(2.0, 1.5, 0.0)),
        cube_cookie(),
    ));
    for mode in RenderMode::ALL {
        let (p99, max, gpu) = gpu_vs_reference(&mut world, &mut schedule, mode);
        println!("cookies {mode:?}: p99 {p99:.5} max {max:.5} of peak");
        assert!(p99 < MAX_REL_P99, "{mode:?}: p99 {p99}");
        // The pattern is there: the checker's warm and blue squares, and the cube's faces.
        let warm = gpu
            .rgb
            .iter()
            .filter(|c| c[0] > 3.0 * c[2] && c[0] > 0.05)
            .count();
        let blue = gpu
            .rgb
            .iter()
            .filter(|c| c[2] > 3.0 * c[0] && c[2] > 0.05)
            .count();
        let green = gpu
            .rgb
            .iter()
            .filter(|c| c[1] > 2.0 * c[0].max(c[2]) && c[1] > 0.01)
            .count();
        println!("cookie pattern pixels: warm {warm} blue {blue} green {green}");
        assert!(warm > 20 && blue > 20 && green > 5, "{warm} {blue} {green}");
    }
}

#[test]
fn environment_modes_match_the_reference() {
    let map: EnvironmentMap = environment::maps::sky_gradient_sun(64, 32);
    let data = EnvironmentLight::new(&map, Window::None, EnvironmentDiffuse::Sh9);
    let mut images = Vec::new();
    for diffuse in [
        EnvironmentDiffuse::Sh9,
        EnvironmentDiffuse::IrradianceMap,
        EnvironmentDiffuse::Ambient,
    ] {
        let (mut world, mut schedule) = floor_world(6.0);
        // A sphere shows every normal.
        spawn_mesh(
            &mut world,
            primitives::uv_sphere(1.5, 32, 16),
            lambert(0.8),
            Transform::from_translation(Vec3::new(0.0, 1.5, 0.0)),
        );
        world.spawn(EnvironmentLight {
            data: data.data.clone(),
            intensity_scale: 0.5,
            diffuse,
        });
        for mode in RenderMode::ALL {
            let (p99, max, gpu) = gpu_vs_reference(&mut world, &mut schedule, mode);
            println!("environment {diffuse:?} {mode:?}: p99 {p99:.5} max {max:.5} of peak");
            assert!(p99 < MAX_REL_P99, "{diffuse:?} {mode:?}: p99 {p99}");
            if mode == RenderMode::Forward {
                images.push(gpu);
            }
        }
    }
    // The modes differ (the switch works): SH9 and the map agree closely, ambient does not.
    let diff = |a: &antumbra::render::HdrImage, b: &antumbra::render::HdrImage| {
        a.rgb
            .iter()
            .zip(&b.rgb)
            .map(|(x, y)| (x[1] - y[1]).abs())
            .fold(0.0f32, f32::max)
    };
    let peak = images[1].rgb.iter().map(|c| c[1]).fold(0.0f32, f32::max);
    let (sh_vs_map, ambient_vs_map) = (
        diff(&images[0], &images[1]) / peak,
        diff(&images[2], &images[1]) / peak,
    );
    println!(
        "max difference vs the exact map, of peak: SH9 {sh_vs_map:.4}, ambient {ambient_vs_map:.4}"
    );
    assert!(ambient_vs_map > 0.1 && sh_vs_map < ambient_vs_map && sh_vs_map > 0.0);
}

#[test]
fn a_bad_cookie_file_names_the_file() {
    let dir = std::env::temp_dir().join("antumbra_bad_cookie");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.png");
    std::fs::write(&path, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let err = Cookie::load(&path, CookieKind::Projected)
        .unwrap_err()
        .to_string();
    assert!(err.contains("broken.png"), "{err}");
    let missing = Cookie::load(&dir.join("missing.png"), CookieKind::Projected)
        .unwrap_err()
        .to_string();
    assert!(
        missing.contains("missing.png") && missing.contains("cannot read"),
        "{missing}"
    );
}

/// A spot lights a red wall next to a grey floor; a 3×2×3 volume is baked with the reference
/// (64 directions per probe), saved, reloaded, and rendered on the GPU against the reference
/// evaluating the same volume, with the spot removed so only the volume's light is compared.
/// Measured (lavapipe): p99 0.042 % (max 0.055 %) of the peak; bake 0.01–0.03 ms per probe
/// at 64 rays on this 14-triangle scene.
#[test]
fn irradiance_volume_bakes_reloads_and_matches_the_reference() {
    use antumbra::irradiance::{IrradianceVolume, file};
    use antumbra::reference::bake;
    let (mut world, mut schedule) = floor_world(8.0);
    let red = Material {
        base_color: Vec4::new(0.9, 0.1, 0.1, 1.0),
        metallic: 0.0,
        roughness: 1.0,
        reflectance: 0.0,
        ..Default::default()
    };
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.2, 3.0, 6.0)),
        red,
        Transform::from_translation(Vec3::new(2.0, 1.5, 0.0)),
    );
    let spot = world
        .spawn((
            SpotLight {
                intensity: LuminousIntensity::Candela(3000.0),
                range_m: 100.0,
                inner_angle_rad: 10f32.to_radians(),
                outer_angle_rad: 12f32.to_radians(),
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(-2.0, 2.0, 0.0), Vec3::new(2.0, 1.5, 0.0), Vec3::Y),
        ))
        .id();
    let volume_transform =
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)).with_scale(Vec3::new(6.0, 2.2, 6.0));
    schedule.run(&mut world);
    let scene = antumbra::reference::ReferenceScene::from_world(&mut world).expect("scene");
    let calls = std::sync::atomic::AtomicU32::new(0);
    let (probes, report) = bake::bake_volume(
        &scene,
        volume_transform.to_affine().into(),
        UVec3::new(3, 2, 3),
        bake::BakeOptions {
            directions: 64,
            samples_per_light: 1,
        },
        &|_, _| {
            calls.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        },
    );
    println!(
        "bake: {} probes, {} rays, {:.2} ms/probe (debug build)",
        report.probes,
        report.rays,
        report.ms_per_probe()
    );
    assert_eq!(calls.into_inner(), 18);
    let path = std::env::temp_dir().join("antumbra_shaping_test.irrvol");
    file::save(&path, &probes).unwrap();
    let loaded = file::load(&path).unwrap();
    assert_eq!(loaded, probes);
    // Only the volume's light remains, so the comparison is of the volume lookup alone.
    world.despawn(spot);
    world.spawn((
        IrradianceVolume {
            normal_offset_m: 0.1,
            ..Default::default()
        }
        .with_probes(loaded),
        volume_transform,
    ));
    for mode in RenderMode::ALL {
        let (p99, max, _) = gpu_vs_reference(&mut world, &mut schedule, mode);
        println!("irradiance volume {mode:?}: p99 {p99:.5} max {max:.5} of peak");
        assert!(p99 < MAX_REL_P99, "{mode:?}: p99 {p99}");
    }
    let (_, _, gpu) = gpu_vs_reference(&mut world, &mut schedule, RenderMode::Forward);
    // The floor's indirect light next to the wall is red-tinted bounce.
    let view = world.resource::<ExtractedView>().clone();
    let reddish = (0..SIZE.x)
        .filter_map(|x| pixel_on_plane(&view, x, SIZE.y / 2, 0.0).map(|p| (x, p)))
        .filter(|(_, p)| p.x > 0.5 && p.x < 1.8)
        .filter(|(x, _)| {
            let c = gpu.at(*x, SIZE.y / 2);
            c[0] > 1.5 * c[2] && c[0] > 0.0
        })
        .count();
    assert!(reddish > 3, "{reddish} reddish floor pixels");
}

/// A sun with a tiled light-space cookie (cloud shadows, 4 m tiles drifting 1.5 m/s along the
/// light's x) over the floor: every mode against the reference at two clock times, and the
/// pattern moves between them (by the scroll: the t = 2 s image equals the t = 0 image
/// shifted by 3 m on the floor, checked at the reference).
#[test]
fn tiled_directional_cookie_scrolls_and_matches_the_reference() {
    use antumbra::light::{CookieClock, CookieTiling};
    let (mut world, mut schedule) = floor_world(6.0);
    let n = 16u32;
    let texels = (0..n * n)
        .map(|i| {
            let (x, y) = (i % n, i / n);
            // Soft blobs: smooth enough that mip filtering is not the whole story.
            let (u, w) = (x as f32 / n as f32, y as f32 / n as f32);
            let v = 0.55
                + 0.45 * ((u * std::f32::consts::TAU).sin() * (w * std::f32::consts::TAU).cos());
            Vec4::new(v, v, v, 1.0)
        })
        .collect();
    let cookie =
        Cookie::new(CookieImage::from_layers(CookieKind::Tiled, &[(n, n, texels)]).unwrap())
            .with_tiling(CookieTiling {
                scale_m: 4.0,
                scroll_m_per_s: glam::Vec2::new(1.5, 0.0),
            });
    // Straight down, light-local x = world x (looking along −Y with up −Z).
    world.spawn((
        DirectionalLight {
            illuminance_lux: 10.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::NEG_Y, Vec3::NEG_Z),
        cookie,
    ));
    let mut by_time = Vec::new();
    for t in [0.0, 2.0] {
        world.resource_mut::<CookieClock>().elapsed_s = t;
        for mode in RenderMode::ALL {
            let (p99, max, gpu) = gpu_vs_reference(&mut world, &mut schedule, mode);
            println!("tiled cookie t={t} {mode:?}: p99 {p99:.5} max {max:.5} of peak");
            assert!(p99 < MAX_REL_P99, "t={t} {mode:?}: p99 {p99}");
            if mode == RenderMode::Forward {
                by_time.push(gpu);
            }
        }
    }
    let peak = by_time[0].rgb.iter().map(|c| c[1]).fold(0.0f32, f32::max);
    let moved = by_time[0]
        .rgb
        .iter()
        .zip(&by_time[1].rgb)
        .map(|(a, b)| (a[1] - b[1]).abs() / peak)
        .fold(0.0f32, f32::max);
    println!("tiled cookie: max change between t=0 and t=2 s {moved:.3} of peak");
    assert!(moved > 0.2, "the pattern did not move ({moved})");
    // The scroll is 1.5 m/s · 2 s = 3 m: the shaping factor at p, t = 2 equals the one at
    // p − 3 m·x, t = 0 (exactly the same Rust function the GPU mirrors).
    let factor = |world: &mut World, p: Vec3| {
        let scene = antumbra::reference::ReferenceScene::from_world(world).unwrap();
        antumbra::reference::shape_factor(&scene, &scene.lights[0], p)
    };
    // ±1.5 m about the camera axis: the same distance, so the same mip LOD.
    let probe = Vec3::new(1.5, 0.0, 0.7);
    let at_2 = factor(&mut world, probe);
    world.resource_mut::<CookieClock>().elapsed_s = 0.0;
    let at_0 = factor(&mut world, probe - Vec3::new(3.0, 0.0, 0.0));
    println!("shaping factor at t=2: {at_2}, shifted at t=0: {at_0}");
    assert!((at_2 - at_0).abs().max_element() < 1e-4, "{at_2} vs {at_0}");
}
