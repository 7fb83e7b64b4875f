//! Analytic checks of the GPU forward path, read back from the linear HDR target:
//! irradiance from each light kind on a Lambertian plane against closed-form values, and an
//! unbounded (infinite-range) light against pure inverse-square and its culling bound in
//! every render mode.
//!
//! Tolerances: 1% (the HDR target is f16: 2⁻¹¹ ≈ 0.05% relative rounding, plus interpolation
//! of positions across the plane's two triangles, measured ≤ 0.1%).

use antumbra::mesh::primitives;
use antumbra::prelude::*;
use antumbra::shading;
use antumbra_tests::*;
use glam::{UVec2, Vec3};
use std::f32::consts::PI;

const SIZE: UVec2 = UVec2::new(64, 64);
const ALBEDO: f32 = 0.5;

/// A 40 m Lambertian floor seen from 10 m straight above with a 90° field of view.
fn floor_scene() -> (bevy_ecs::world::World, bevy_ecs::schedule::Schedule) {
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
        Transform::looking_at(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    (world, schedule)
}

fn point_light(world: &mut bevy_ecs::world::World, pos: Vec3, cd: f32, range: f32) {
    world.spawn((
        PointLight {
            color: Vec3::ONE,
            intensity: LuminousIntensity::Candela(cd),
            range_m: range,
            radius_m: 0.0,
        },
        Transform::from_translation(pos),
    ));
}

#[test]
fn lambertian_plane_under_point_light_matches_e_albedo_over_pi() {
    let (mut world, mut schedule) = floor_scene();
    let light = Vec3::new(1.0, 3.0, -2.0);
    let (cd, range) = (500.0, 1000.0);
    point_light(&mut world, light, cd, range);
    let img = render_hdr(&mut world, &mut schedule);
    let view = world.resource::<ExtractedView>().clone();
    let mut worst = 0.0f32;
    for (x, y) in [(32, 32), (40, 20), (10, 50), (55, 5), (20, 30)] {
        let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
        let to = light - p;
        let e = cd / to.length_squared()
            * (to.normalize().y)
            * shading::range_window(to.length_squared(), range);
        let expected = e * ALBEDO / PI;
        let got = img.at(x, y)[0];
        worst = worst.max(rel(got, expected));
        assert!(
            rel(got, expected) < 0.01,
            "pixel ({x},{y}) at {p}: got {got}, expected {expected}"
        );
    }
    println!("worst relative error {worst:.5}");
}

#[test]
fn doubling_distance_quarters_irradiance() {
    // Light straight above the pixel centre of (32, 32), at h and 2h: E must drop to exactly 1/4.
    let (mut world, mut schedule) = floor_scene();
    schedule.run(&mut world);
    let view = world.resource::<ExtractedView>().clone();
    let p = pixel_on_plane(&view, 32, 32, 0.0).unwrap();
    let mut values = Vec::new();
    for h in [2.0f32, 4.0] {
        let (mut world, mut schedule) = floor_scene();
        point_light(&mut world, p + Vec3::new(0.0, h, 0.0), 100.0, 1e5);
        let img = render_hdr(&mut world, &mut schedule);
        values.push(img.at(32, 32)[0]);
    }
    let ratio = values[0] / values[1];
    assert!(rel(ratio, 4.0) < 0.01, "ratio {ratio}");
}

#[test]
fn range_window_is_exactly_zero_beyond_range() {
    let (mut world, mut schedule) = floor_scene();
    let (light, range) = (Vec3::new(0.0, 1.0, 0.0), 4.0);
    point_light(&mut world, light, 1000.0, range);
    let img = render_hdr(&mut world, &mut schedule);
    let view = world.resource::<ExtractedView>().clone();
    let (mut outside, mut inside_lit) = (0, 0);
    for y in 0..SIZE.y {
        for x in 0..SIZE.x {
            let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
            let r = (light - p).length();
            let v = img.at(x, y)[0];
            if r >= range {
                outside += 1;
                assert_eq!(
                    v, 0.0,
                    "pixel ({x},{y}) at r = {r} m beyond range {range} m has {v}"
                );
            } else if r < range * 0.9 {
                inside_lit += (v > 0.0) as u32;
                assert!(v > 0.0, "pixel ({x},{y}) at r = {r} m inside range is dark");
            }
        }
    }
    assert!(
        outside > 100 && inside_lit > 100,
        "{outside} outside, {inside_lit} inside"
    );
}

#[test]
fn hard_spot_lit_disc_has_radius_tan_theta_h() {
    let (mut world, mut schedule) = floor_scene();
    let (h, theta) = (4.0f32, 25f32.to_radians());
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(1000.0),
            range_m: 100.0,
            inner_angle_rad: 0.0,
            outer_angle_rad: theta,
            mode: SpotMode::Hard,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, h, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    let img = render_hdr(&mut world, &mut schedule);
    let view = world.resource::<ExtractedView>().clone();
    // Pixels per metre on the floor: 64 px span 2·10·tan(45°) = 20 m.
    let px_per_m = SIZE.x as f32 / 20.0;
    let expected_px = theta.tan() * h * px_per_m;
    // Lit extent along the centre row, from the image centre outward (both directions).
    let y = SIZE.y / 2;
    let lit: Vec<u32> = (0..SIZE.x).filter(|&x| img.at(x, y)[0] > 0.0).collect();
    let (first, last) = (*lit.first().unwrap() as f32, *lit.last().unwrap() as f32);
    let measured_px = (last - first + 1.0) * 0.5;
    assert!(
        (measured_px - expected_px).abs() <= 1.0,
        "lit radius {measured_px} px, expected {expected_px} px"
    );
    // And each lit pixel is really inside the cone, each dark one outside (geometry check).
    for x in 0..SIZE.x {
        let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
        let inside = p.length() < theta.tan() * h;
        let lit = img.at(x, y)[0] > 0.0;
        let margin = (p.length() - theta.tan() * h).abs() * px_per_m;
        assert!(
            inside == lit || margin < 0.5,
            "pixel {x}: inside {inside} lit {lit}"
        );
    }
}

#[test]
fn directional_light_matches_e_cos_theta_albedo_over_pi() {
    let (mut world, mut schedule) = floor_scene();
    let lux = 2000.0;
    let incidence = 60f32.to_radians();
    let dir = Vec3::new(incidence.sin(), -incidence.cos(), 0.0);
    world.spawn((
        DirectionalLight {
            illuminance_lux: lux,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, dir, Vec3::Y),
    ));
    let img = render_hdr(&mut world, &mut schedule);
    let expected = lux * incidence.cos() * ALBEDO / PI;
    for (x, y) in [(5, 5), (32, 32), (60, 40)] {
        let got = img.at(x, y)[0];
        assert!(
            rel(got, expected) < 0.01,
            "pixel ({x},{y}): got {got}, expected {expected}"
        );
    }
}

#[test]
fn a_moving_light_shows_in_consecutive_frames() {
    let (mut world, mut schedule) = floor_scene();
    let light = world
        .spawn((
            PointLight {
                intensity: LuminousIntensity::Candela(500.0),
                range_m: 100.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(-5.0, 2.0, 0.0)),
        ))
        .id();
    let a = render_hdr(&mut world, &mut schedule);
    world.get_mut::<Transform>(light).unwrap().translation.x = 5.0;
    let b = render_hdr(&mut world, &mut schedule);
    // Column 16 is x = −5 m, column 48 is x = +5 m on the floor.
    assert!(a.at(16, 32)[0] > 10.0 * a.at(48, 32)[0]);
    assert!(b.at(48, 32)[0] > 10.0 * b.at(16, 32)[0]);
}

#[test]
fn one_renderer_draws_two_worlds_with_their_own_meshes() {
    // Mesh ids restart in every world: the renderer's upload cache must not mix them up.
    let (mut a, mut sa) = floor_scene();
    point_light(&mut a, Vec3::new(0.0, 3.0, 0.0), 500.0, 100.0);
    let first = render_hdr(&mut a, &mut sa);
    let (mut b, mut sb) = world(SIZE);
    spawn_mesh(
        &mut b,
        primitives::cuboid(Vec3::splat(0.5)),
        lambert(ALBEDO),
        Transform::default(),
    );
    b.spawn((
        Camera {
            fov_y_rad: 90f32.to_radians(),
            exposure: Exposure::Multiplier(1.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    point_light(&mut b, Vec3::new(0.0, 3.0, 0.0), 500.0, 100.0);
    let second = render_hdr(&mut b, &mut sb);
    // World b has only a small cube: the image corner is empty there, lit floor in world a.
    assert!(first.at(2, 2)[0] > 0.0);
    assert_eq!(second.at(2, 2)[0], 0.0, "world b shows world a's floor");
    let again = render_hdr(&mut a, &mut sa);
    assert_eq!(again.at(2, 2), first.at(2, 2));
}

#[test]
fn a_static_scene_uploads_its_lights_once() {
    let (mut world, mut schedule) = floor_scene();
    point_light(&mut world, Vec3::new(0.0, 3.0, 0.0), 500.0, 100.0);
    // Its own renderer: the shared one re-uploads when other tests' worlds render in between.
    let mut renderer = antumbra::render::Renderer::headless().unwrap_or_else(|e| panic!("{e}"));
    for _ in 0..4 {
        schedule.run(&mut world);
        renderer
            .render_world_to_image(&mut world, SIZE.x, SIZE.y)
            .expect("render");
    }
    let stats = world.resource::<FrameStats>();
    assert_eq!(
        stats.light_list_rebuilds, 1,
        "light list rebuilt on a static frame"
    );
    assert_eq!(
        stats.light_uploads, 1,
        "light buffer re-uploaded on a static frame"
    );
    assert_eq!(stats.draw_list_rebuilds, 1);
}

/// A glTF point light without `range` is infinite (KHR_lights_punctual): the GPU and the CPU
/// reference both follow pure inverse-square out to 41 m. The light (10 cd, 6 m up, 30 m to
/// the side of the view) is placed where the old derived range (√(10 cd / 0.01 lx) = 31.6 m,
/// with its window) would have dimmed it by 63 % at 25 m and cut it beyond 31.6 m.
#[test]
fn gltf_light_without_range_follows_pure_inverse_square() {
    let dir = std::env::temp_dir().join(format!("antumbra-unbounded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bare.gltf");
    std::fs::write(
        &path,
        r#"{"asset":{"version":"2.0"},"extensionsUsed":["KHR_lights_punctual"],
        "extensions":{"KHR_lights_punctual":{"lights":[{"type":"point","intensity":10}]}},
        "scene":0,"scenes":[{"nodes":[0]}],
        "nodes":[{"name":"bulb","translation":[-30,6,0],
                  "extensions":{"KHR_lights_punctual":{"light":0}}}]}"#,
    )
    .unwrap();
    let model = antumbra::scene::gltf::load_gltf(&path, None);
    let _ = std::fs::remove_dir_all(&dir);
    let model = model.unwrap();
    let antumbra::scene::gltf::GltfLightKind::Point(light) = model.lights[0].light else {
        panic!("{:?}", model.lights)
    };
    assert_eq!(light.range_m, f32::INFINITY);
    let pos = model.lights[0].transform.translation;

    let (mut world, mut schedule) = floor_scene();
    // Exposure ×1000 keeps the dimmest pixels (~3·10⁻⁴ nits) well inside f16's normal range.
    for mut camera in world.query::<&mut Camera>().iter_mut(&mut world) {
        camera.exposure = Exposure::Multiplier(1000.0);
    }
    world.spawn((light, Transform::from_translation(pos)));
    let img = render_hdr(&mut world, &mut schedule);
    let view = world.resource::<ExtractedView>().clone();
    let gpu = antumbra::render::prepare::pack_lights(
        &world.resource::<FrameLights>().lights,
        glam::DVec3::ZERO,
    )[0];
    assert!(gpu.flags & antumbra::render::gpu_types::LIGHT_FLAG_UNBOUNDED != 0);
    assert!(gpu.range.is_finite() && gpu.range > 41.0, "{}", gpu.range);
    let scene = antumbra::reference::ReferenceScene::from_world(&mut world).unwrap();
    let options = antumbra::reference::ReferenceOptions {
        shadows: false,
        ..antumbra::reference::ReferenceOptions::matching(&scene)
    };
    let reference = antumbra::reference::trace(&scene, &options);
    let (mut worst_gpu, mut worst_cpu, mut far) = (0.0f32, 0.0f32, 0.0f32);
    for (x, y) in [(0, 32), (16, 10), (32, 32), (48, 60), (63, 32), (63, 0)] {
        let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
        let to = pos - p;
        let expected = 10.0 / to.length_squared() * to.normalize().y * ALBEDO / PI;
        let got = img.at(x, y)[0];
        let cpu = reference.radiance[(y * SIZE.x + x) as usize][0];
        far = far.max(to.length());
        (worst_gpu, worst_cpu) = (
            worst_gpu.max(rel(got, expected)),
            worst_cpu.max(rel(cpu, expected)),
        );
        assert!(
            rel(got, expected) < 0.01 && rel(cpu, expected) < 0.01,
            "pixel ({x},{y}) at {:.1} m: gpu {got}, cpu {cpu}, inverse-square {expected}",
            to.length()
        );
    }
    assert!(far > 40.0, "farthest sample {far} m");
    println!("worst relative error gpu {worst_gpu:.5} cpu {worst_cpu:.5} (to {far:.1} m)");
}

/// An unbounded light (infinite range) is culled by tiles/clusters/light volumes only where
/// its illuminance is below `shading::UNBOUNDED_CUTOFF_LUX`: against `Forward` (which shades
/// every light at every pixel, no window) each mode's error is at most
/// `UNBOUNDED_CUTOFF_LUX · albedo / π` nits, plus f16 rounding. The light (0.225 cd, culling
/// radius √(0.225 / 0.001) = 15 m) sees the floor from 6 m to 23 m, so part of it is culled.
/// The threshold is the stated cut-off bound itself (not a measured value); the test also
/// requires at least two modes to have culled pixels beyond the radius, so it cannot pass
/// vacuously.
#[test]
fn unbounded_light_culling_error_stays_under_the_cutoff_in_every_mode() {
    use antumbra::render::RenderMode;
    use antumbra::shading::{UNBOUNDED_CUTOFF_LUX, unbounded_cull_radius_m};
    let (size, albedo) = (SIZE, ALBEDO);
    let (mut world, mut schedule) = floor_scene();
    // Keeps the dimmest pixels (~3·10⁻⁶ nits) in f16's normal range.
    for mut camera in world.query::<&mut Camera>().iter_mut(&mut world) {
        camera.exposure = Exposure::Multiplier(1000.0);
    }
    let (light, cd) = (Vec3::new(-10.0, 6.0, 0.0), 0.225);
    world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(cd),
            range_m: f32::INFINITY,
            ..Default::default()
        },
        Transform::from_translation(light),
    ));
    let r_cull = unbounded_cull_radius_m(cd);
    assert!((r_cull - 15.0).abs() < 1e-3, "{r_cull}");
    let bound = UNBOUNDED_CUTOFF_LUX * albedo / PI;
    let forward = render_hdr_mode(&mut world, &mut schedule, RenderMode::Forward);
    let view = world.resource::<ExtractedView>().clone();
    let mut failures = Vec::new();
    let mut culling_modes = 0;
    for mode in RenderMode::ALL
        .into_iter()
        .filter(|m| *m != RenderMode::Forward)
    {
        let test = render_hdr_mode(&mut world, &mut schedule, mode);
        let (mut worst, mut culled) = (0.0f32, 0u32);
        for y in 0..size.y {
            for x in 0..size.x {
                let (f, t) = (forward.at(x, y)[0], test.at(x, y)[0]);
                let err = (t - f).abs() - 2e-3 * f; // f16 rounding on either side
                worst = worst.max((t - f).abs());
                let p = pixel_on_plane(&view, x, y, 0.0).unwrap();
                culled += (f > 0.0 && t == 0.0 && (light - p).length() >= r_cull) as u32;
                if err > bound {
                    failures.push(format!("{mode} ({x},{y}): {t} vs forward {f}"));
                }
            }
        }
        culling_modes += (culled > 0) as u32;
        println!("{mode}: worst |Δ| {worst:.3e} nits (bound {bound:.3e}), {culled} px culled");
    }
    assert!(
        failures.is_empty(),
        "{}",
        failures[..failures.len().min(10)].join("\n")
    );
    assert!(
        culling_modes >= 2,
        "no mode culled the light beyond its radius"
    );
}
