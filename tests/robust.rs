//! Robustness (issue #7): camera-relative rendering, randomized property tests of the CPU
//! systems and of every render mode, the regressions they found, the fuzz corpus and a soak.
//!
//! Bounded for CI: the CPU properties run 48 cases each, the GPU property 4 random scenes ×
//! every mode at 64×64, the soak 500 frames at 48×32.

use antumbra::light::FrameLights;
use antumbra::prelude::*;
use antumbra::render::RenderMode;
use antumbra::render::clustered::assign::{ClusterGrid, ClusterView, slice_depth, slice_of};
use antumbra::render::clustered::zbin::{ZBINS, ZBinLists, ZBinner};
use antumbra::render::gpu_types::{GpuLight, LIGHT_POINT, LIGHT_SPOT};
use antumbra::render::prepare::pack_lights;
use antumbra_tests::{flip_mean, lambert, renderer, spawn_mesh, world};
use bevy_ecs::prelude::*;
use glam::DVec3;
use glam::{Quat, UVec2, Vec3, Vec4};
use proptest::prelude::*;

#[path = "../example_game/src/soak.rs"]
mod soak;

// ---------------------------------------------------------------- camera-relative rendering

/// A lit floor, a cube and a sphere around `o`, with a point light, a shadowed spot and a sun.
fn scene_at(o: Vec3, size: UVec2) -> (World, Schedule) {
    use antumbra::mesh::primitives;
    let (mut w, s) = world(size);
    spawn_mesh(
        &mut w,
        primitives::plane(12.0, 12.0),
        lambert(0.7),
        Transform::from_translation(o),
    );
    spawn_mesh(
        &mut w,
        primitives::cuboid(Vec3::ONE),
        lambert(0.5),
        Transform::from_translation(o + Vec3::new(-1.0, 0.5, 0.0)),
    );
    spawn_mesh(
        &mut w,
        primitives::uv_sphere(0.6, 24, 16),
        Material {
            roughness: 0.3,
            ..lambert(0.8)
        },
        Transform::from_translation(o + Vec3::new(1.2, 0.6, 0.5)),
    );
    w.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(60.0),
            range_m: 8.0,
            ..Default::default()
        },
        Transform::from_translation(o + Vec3::new(0.0, 2.0, 1.5)),
    ));
    w.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(300.0),
            range_m: 12.0,
            ..Default::default()
        },
        Transform::looking_at(o + Vec3::new(2.0, 4.0, 2.0), o, Vec3::Y),
        ShadowSettings::default(),
    ));
    w.spawn((
        DirectionalLight {
            illuminance_lux: 300.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::new(-0.3, -1.0, -0.2), Vec3::Y),
    ));
    w.spawn((
        Camera::default(),
        Transform::looking_at(
            o + Vec3::new(0.3, 3.0, 6.0),
            o + Vec3::new(0.0, 0.5, 0.0),
            Vec3::Y,
        ),
    ));
    (w, s)
}

fn render_image(
    w: &mut World,
    s: &mut Schedule,
    mode: RenderMode,
    size: UVec2,
) -> image::RgbaImage {
    s.run(w);
    let mut r = renderer();
    r.set_mode(mode);
    let img = r.render_world_to_image(w, size.x, size.y).expect("render");
    r.set_mode(RenderMode::Forward);
    img
}

/// The same scene at the origin and 10⁶ m away renders the same image. The offset is not a
/// multiple of the origin grid, so the rebased coordinates differ by the offset's fraction.
/// Measured (lavapipe, 2 cores, 128×128), FLIP mean origin vs 10⁶ m: 0.00187 forward, 0.00185
/// deferred, tiled-forward and clustered; with the rebase switched off (a temporary edit) 0.0109
/// forward, 0.0074 deferred, 0.0076 tiled-forward and clustered. The issue asks ≤ 0.01; the
/// threshold 0.004 sits between the two so that losing camera-relative rendering fails here.
#[test]
fn far_from_origin_renders_like_the_origin() {
    let size = UVec2::new(128, 128);
    // Exactly representable at 10⁶ m (multiples of 1/16 m), but not on the 64 m origin grid.
    let far = Vec3::new(1.0e6 + 21.75, 0.0, -1.0e6 + 5.25);
    let mut worst = Vec::new();
    for mode in [
        RenderMode::Forward,
        RenderMode::Deferred,
        RenderMode::TiledForward,
        RenderMode::Clustered,
    ] {
        let (mut w0, mut s0) = scene_at(Vec3::ZERO, size);
        let (mut w1, mut s1) = scene_at(far, size);
        let a = render_image(&mut w0, &mut s0, mode, size);
        let b = render_image(&mut w1, &mut s1, mode, size);
        let flip = flip_mean(&a, &b);
        println!("far_from_origin mode={} flip_mean={flip:.5}", mode.name());
        worst.push((mode, flip));
    }
    for (mode, flip) in worst {
        assert!(
            flip <= 0.004,
            "{}: FLIP mean {flip} between the origin and 10⁶ m",
            mode.name()
        );
    }
}

// ---------------------------------------------------------------- CPU property tests

#[derive(Clone, Debug)]
struct LightCase {
    kind: u8,
    color: [f32; 3],
    /// log10 of the intensity (cd or lux): 12 orders of magnitude.
    log_intensity: f32,
    range_m: f32,
    outer_deg: f32,
    inner_frac: f32,
    position: [f32; 3],
    rotation: [f32; 4],
    scale: f32,
}

fn light_case() -> impl Strategy<Value = LightCase> {
    (
        0u8..3,
        prop::array::uniform3(0.0f32..4.0),
        -3.0f32..9.0,
        prop_oneof![Just(1e-6f32), Just(1e30), 1e-3f32..100.0],
        prop_oneof![Just(0.001f32), Just(89.9), 0.001f32..89.9],
        0.0f32..1.0,
        prop::array::uniform3(prop_oneof![-50.0f32..50.0, Just(1.0e6f32), Just(0.0)]),
        prop::array::uniform4(-1.0f32..1.0),
        prop_oneof![Just(1.0f32), Just(0.0), Just(-1.0), 0.01f32..10.0],
    )
        .prop_map(
            |(
                kind,
                color,
                log_intensity,
                range_m,
                outer_deg,
                inner_frac,
                position,
                rotation,
                scale,
            )| LightCase {
                kind,
                color,
                log_intensity,
                range_m,
                outer_deg,
                inner_frac,
                position,
                rotation,
                scale,
            },
        )
}

#[derive(Clone, Debug)]
struct CameraCase {
    eye: [f32; 3],
    target: [f32; 3],
    fov_deg: f32,
    near_m: f32,
}

fn camera_case() -> impl Strategy<Value = CameraCase> {
    (
        prop::array::uniform3(prop_oneof![-60.0f32..60.0, Just(1.0e6f32)]),
        prop::array::uniform3(-10.0f32..10.0),
        1.0f32..170.0,
        prop_oneof![Just(1e-4f32), 0.01f32..1.0],
    )
        .prop_map(|(eye, target, fov_deg, near_m)| CameraCase {
            eye,
            target,
            fov_deg,
            near_m,
        })
}

fn spawn_light(w: &mut World, c: &LightCase) {
    let q = Vec4::from_array(c.rotation);
    let rotation = if q.length_squared() > 1e-6 {
        Quat::from_vec4(q).normalize()
    } else {
        Quat::from_vec4(q)
    };
    let t = Transform {
        translation: Vec3::from_array(c.position),
        rotation,
        scale: Vec3::splat(c.scale),
    };
    let color = Vec3::from_array(c.color);
    let i = 10f32.powf(c.log_intensity);
    match c.kind {
        0 => {
            w.spawn((
                DirectionalLight {
                    color,
                    illuminance_lux: i,
                    ..Default::default()
                },
                t,
            ));
        }
        1 => {
            w.spawn((
                PointLight {
                    color,
                    intensity: LuminousIntensity::Candela(i),
                    range_m: c.range_m,
                    ..Default::default()
                },
                t,
            ));
        }
        _ => {
            let outer = c.outer_deg.to_radians();
            w.spawn((
                SpotLight {
                    color,
                    intensity: LuminousIntensity::Candela(i),
                    range_m: c.range_m,
                    outer_angle_rad: outer,
                    inner_angle_rad: outer * c.inner_frac,
                    ..Default::default()
                },
                t,
            ));
        }
    }
}

fn spawn_camera(w: &mut World, c: &CameraCase) {
    w.spawn((
        Camera {
            fov_y_rad: c.fov_deg.to_radians(),
            near_m: c.near_m,
            ..Default::default()
        },
        Transform::looking_at(Vec3::from_array(c.eye), Vec3::from_array(c.target), Vec3::Y),
    ));
}

fn light_is_finite(l: &GpuLight) -> bool {
    l.position
        .iter()
        .chain(&l.direction)
        .chain(&l.intensity)
        .all(|x| x.is_finite())
        && l.range.is_finite()
        && l.spot_cos_outer.is_finite()
        && l.spot_cos_inner.is_finite()
        && l.radius.is_finite()
}

/// Every point inside a light's influence (range sphere, and cone for spots).
fn light_touches(l: &GpuLight, p_view: Vec3, view_from_world: glam::Mat4) -> bool {
    let c = view_from_world.transform_point3(Vec3::from_array(l.position));
    let to_p = p_view - c;
    if to_p.length() >= l.range {
        return false;
    }
    if l.kind == LIGHT_SPOT {
        let d = view_from_world
            .transform_vector3(Vec3::from_array(l.direction))
            .normalize();
        return to_p.normalize_or_zero().dot(d) >= l.spot_cos_outer;
    }
    true
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    /// The plugin's systems never panic and never pack a non-finite light, whatever the lights
    /// (12 orders of magnitude of intensity, micrometre to 10³⁰ m ranges, 0.001°–89.9° cones,
    /// zero/negative scale, zero quaternions, 10⁶ m positions) and the camera.
    #[test]
    fn cpu_systems_never_produce_nonfinite_lights(
        lights in prop::collection::vec(light_case(), 1..12),
        cam in camera_case(),
    ) {
        let (mut w, mut s) = world(UVec2::new(64, 48));
        for l in &lights {
            spawn_light(&mut w, l);
        }
        spawn_camera(&mut w, &cam);
        s.run(&mut w);
        s.run(&mut w);
        let frame = w.resource::<FrameLights>();
        for l in &pack_lights(&frame.lights, DVec3::ZERO) {
            prop_assert!(light_is_finite(l), "non-finite light {l:?}");
        }
        prop_assert!(frame.ambient_nits.is_finite());
        prop_assert_eq!(frame.lights.len(), frame.entities.len());
        let view = w.resource::<ExtractedView>();
        prop_assert!(view.clip_from_world.is_finite());
    }

    /// The clustered mode's z-binned lists never miss a light that a brute-force oracle says
    /// lights a point (points sampled inside each cell of a small grid, each walked from its
    /// tile and depth bin, tested against the exact range sphere and cone).
    #[test]
    fn cluster_lists_never_miss_a_touching_light(
        lights in prop::collection::vec(light_case(), 1..10),
        cam in camera_case(),
    ) {
        let (mut w, mut s) = world(UVec2::new(64, 36));
        for l in lights.iter().filter(|l| l.kind != 0) {
            let mut l = l.clone();
            // Near the camera, so that the lights fall in the grid.
            l.position = [l.position[0] % 20.0, l.position[1] % 20.0, l.position[2] % 20.0];
            l.range_m = l.range_m.min(30.0);
            spawn_light(&mut w, &l);
        }
        spawn_camera(&mut w, &CameraCase { eye: [cam.eye[0] % 30.0, cam.eye[1] % 30.0, cam.eye[2] % 30.0], ..cam });
        s.run(&mut w);
        let view = w.resource::<ExtractedView>().clone();
        let lights: Vec<GpuLight> = pack_lights(&w.resource::<FrameLights>().lights, DVec3::ZERO);
        let cv = ClusterView::new(&view);
        // A small grid keeps the oracle cheap.
        let grid = ClusterGrid::uniform([8, 6, 8]);
        let mut lists = ZBinLists::default();
        ZBinner::default().bin(&cv, &lights, &grid, &mut lists);
        let [gx, gy, gz] = grid.dims;
        let scale = lists.bin_scale();
        for z in 0..gz {
            let (zn, zf) = (slice_depth(z, lists.start, lists.far, gz), slice_depth(z + 1, lists.start, lists.far, gz));
            for y in 0..gy {
                for x in 0..gx {
                    for (fx, fy, fz) in [(0.25, 0.25, 0.25), (0.75, 0.75, 0.75), (0.5, 0.5, 0.5), (0.1, 0.9, 0.6)] {
                        let nx = -1.0 + 2.0 * (x as f32 + fx) / gx as f32;
                        let ny = 1.0 - 2.0 * (y as f32 + fy) / gy as f32;
                        let depth = zn + (zf - zn) * fz;
                        let p = Vec3::new(nx * depth / cv.proj_scale.x, ny * depth / cv.proj_scale.y, -depth);
                        // The shader's tile and depth bin of that point.
                        let bin = slice_of(depth, lists.start, scale, ZBINS);
                        let list: Vec<u32> = lists.walk(y * gx + x, bin).collect();
                        for (i, l) in lights.iter().enumerate() {
                            if (l.kind == LIGHT_POINT || l.kind == LIGHT_SPOT)
                                && light_touches(l, p, cv.view_from_world)
                            {
                                prop_assert!(
                                    list.contains(&(i as u32)),
                                    "tile ({x},{y}) bin {bin} misses light {i} {l:?} at view point {p}"
                                );
                            }
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------- GPU property test

/// Random small scenes (lights as above, a floor and a few boxes) at 64×64 in every render
/// mode: no non-finite HDR pixel, no validation error. 4 seeded cases (proptest's runner,
/// fixed seed, so CI is deterministic).
#[test]
fn random_small_scenes_render_finite_in_every_mode() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let mut runner = TestRunner::new_with_rng(
        Config {
            cases: 4,
            failure_persistence: None,
            ..Config::default()
        },
        TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]),
    );
    let strategy = (prop::collection::vec(light_case(), 1..8), camera_case());
    let errors = renderer().validation_errors();
    runner
        .run(&strategy, |(lights, cam)| {
            let size = UVec2::new(64, 64);
            for mode in RenderMode::ALL {
                let (mut w, mut s) = world(size);
                spawn_mesh(
                    &mut w,
                    antumbra::mesh::primitives::plane(40.0, 40.0),
                    lambert(0.7),
                    Transform::default(),
                );
                spawn_mesh(
                    &mut w,
                    antumbra::mesh::primitives::cuboid(Vec3::ONE),
                    Material {
                        roughness: 0.0,
                        metallic: 1.0,
                        ..lambert(0.9)
                    },
                    Transform::from_translation(Vec3::new(0.0, 0.5, 0.0)),
                );
                for l in &lights {
                    spawn_light(&mut w, l);
                }
                spawn_camera(&mut w, &cam);
                let before = errors.lock().unwrap().len();
                s.run(&mut w);
                let hdr = {
                    let mut r = renderer();
                    r.set_mode(mode);
                    r.render_world_to_image(&mut w, size.x, size.y)
                        .expect("render");
                    let hdr = r.read_hdr().expect("hdr");
                    r.set_mode(RenderMode::Forward);
                    hdr
                };
                let bad = hdr
                    .rgb
                    .iter()
                    .filter(|p| !p.iter().all(|c| c.is_finite()))
                    .count();
                let new_errors = errors.lock().unwrap()[before..].to_vec();
                prop_assert_eq!(bad, 0, "{} non-finite pixels in {}", bad, mode.name());
                prop_assert!(new_errors.is_empty(), "{}: {:?}", mode.name(), new_errors);
            }
            Ok(())
        })
        .unwrap();
}

// ---------------------------------------------------------------- regressions

/// `stress` found: a shadowed light with a 1 µm range panicked in `shadow_near` (clamp with
/// min > max; the near plane is now `views::fit_depth_range`'s).
#[test]
fn regression_shadowed_micrometre_range_does_not_panic() {
    use antumbra::shadow::views::{DepthBoxes, spot_view};
    let floor = [(Vec3::new(-1.0, -1.0, -1.0), Vec3::new(1.0, -1.0, 1.0))];
    let boxes = DepthBoxes {
        bounds: &floor,
        casters: &[true],
        receivers: &[true],
    };
    let v = spot_view(Vec3::ZERO, Vec3::NEG_Y, 0.5, 1e-6, 256, 1, boxes);
    assert!(v.near_m > 0.0 && v.near_m < v.far_m && v.far_m.is_finite());
    assert!(v.clip_from_world.is_finite());
}

/// The tonemapper turned +Inf into NaN (Inf·0); the HDR clamp now runs first.
#[test]
fn regression_tonemap_of_infinity_is_white_not_nan() {
    let c = antumbra::shading::tonemap_pbr_neutral(Vec3::new(f32::INFINITY, 1.0, f32::NAN));
    assert!(c.is_finite(), "{c}");
    assert!(c.x > 0.99);
}

/// A spot light of 0.001° vanished (cos rounds to 1.0 in f32); it is widened to 0.1°.
#[test]
fn regression_tiny_spot_cone_is_not_lost() {
    let (mut w, mut s) = world(UVec2::new(16, 16));
    w.spawn((
        SpotLight {
            outer_angle_rad: 0.001f32.to_radians(),
            inner_angle_rad: 0.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 2.0, 0.0), Vec3::ZERO, Vec3::Y),
    ));
    w.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 3.0), Vec3::ZERO, Vec3::Y),
    ));
    s.run(&mut w);
    let l = pack_lights(&w.resource::<FrameLights>().lights, DVec3::ZERO)[0];
    assert!(l.spot_cos_outer < 1.0, "{l:?}");
}

/// Colour × intensity overflowing f32 (10 × 3.4e38 lm) made an Inf light; it is capped.
#[test]
fn regression_overflowing_intensity_is_capped() {
    let (mut w, mut s) = world(UVec2::new(16, 16));
    w.spawn((
        PointLight {
            color: Vec3::splat(10.0),
            intensity: LuminousIntensity::Candela(f32::MAX),
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    ));
    w.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 3.0), Vec3::ZERO, Vec3::Y),
    ));
    s.run(&mut w);
    let l = pack_lights(&w.resource::<FrameLights>().lights, DVec3::ZERO)[0];
    assert_eq!(l.intensity, [antumbra::shading::sanitize::MAX_INTENSITY; 3]);
}

// ---------------------------------------------------------------- fuzz corpus and regressions

fn corpus_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz_corpus")
}

/// Inputs `fuzz gltf` found that made the `gltf` crate panic (contained by `load_gltf`'s
/// catch_unwind, but a panic all the same): each is now a typed error naming the file, found
/// before the crate is asked.
#[test]
fn regression_fuzzed_gltf_inputs_are_typed_errors() {
    let dir = corpus_dir().join("regressions");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("regressions folder") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "glb") {
            continue;
        }
        n += 1;
        let err = antumbra::scene::gltf::load_gltf(&path, None)
            .err()
            .unwrap_or_else(|| panic!("{} loaded", path.display()));
        let msg = err.to_string();
        let name = path.file_name().unwrap().to_string_lossy();
        assert!(msg.contains(name.as_ref()), "{msg}");
        assert!(!msg.contains("panicked"), "{msg}");
    }
    assert!(
        n >= 2,
        "expected the committed regression inputs in {}",
        dir.display()
    );
}

/// The committed corpus seeds load (so the fuzzer mutates valid files).
#[test]
fn fuzz_corpus_seeds_load() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets");
    antumbra::scene::load_scene_file_in(corpus_dir().join("minimal.ron"), &root)
        .expect("minimal.ron");
    image::open(corpus_dir().join("checker_4x4.png")).expect("checker_4x4.png");
}

// ---------------------------------------------------------------- soak

/// 500 frames at 48×32 that add, move and remove lights, toggle shadows and switch modes
/// (the same churn as `stress --soak`): resident memory within 5 % between frame 175 and 500,
/// no atlas tile held for a view not in use, no non-finite frame.
#[test]
fn soak_500_frames_does_not_leak() {
    let (frames, size) = (500u32, UVec2::new(48, 32));
    let mut r = renderer();
    let report = soak::run(&mut r, frames, size);
    r.set_mode(RenderMode::Forward);
    println!("{report:?}");
    assert_eq!(report.frames, frames);
    let growth = report.rss_end_kib as f64 / report.rss_start_kib.max(1) as f64 - 1.0;
    assert!(
        growth <= 0.05,
        "RSS grew {:.1} % ({report:?})",
        growth * 100.0
    );
    assert!(
        report.tiles_allocated as u32 <= report.tiles_in_use,
        "{report:?}"
    );
    assert_eq!(report.nonfinite_frames, 0);
}

// ---------------------------------------------------------------- device and surface events

/// A minimised window (0×0), a size change every frame (1×1 … 97×61) and back, in every mode:
/// no panic, no validation error, finite HDR.
#[test]
fn resize_every_frame_and_zero_size_do_not_panic() {
    let (mut w, mut s) = scene_at(Vec3::ZERO, UVec2::new(32, 32));
    let mut r = renderer();
    let errors = r.validation_errors();
    let before = errors.lock().unwrap().len();
    for (i, mode) in RenderMode::ALL.into_iter().cycle().take(21).enumerate() {
        let size = [
            UVec2::ZERO,
            UVec2::ONE,
            UVec2::new(97, 61),
            UVec2::new(3, 200),
        ][i % 4];
        w.insert_resource(ViewportSize(size));
        s.run(&mut w);
        r.set_mode(mode);
        r.render_world_to_image(&mut w, size.x, size.y)
            .expect("render");
        let hdr = r.read_hdr().expect("hdr");
        assert!(
            hdr.rgb.iter().all(|p| p.iter().all(|c| c.is_finite())),
            "{}",
            mode.name()
        );
    }
    r.set_mode(RenderMode::Forward);
    assert_eq!(errors.lock().unwrap().len(), before);
}

/// A lost device (here: destroyed) gives `RenderError::DeviceLost` with a clear message, not a
/// panic.
#[test]
fn lost_device_is_a_clear_error() {
    let mut r = antumbra::render::Renderer::headless().expect("adapter");
    let (mut w, mut s) = scene_at(Vec3::ZERO, UVec2::new(16, 16));
    s.run(&mut w);
    r.render_world_to_image(&mut w, 16, 16)
        .expect("first frame");
    r.device.destroy();
    let _ = r.device.poll(wgpu::PollType::Wait {
        submission_index: None,
        timeout: None,
    });
    match r.render_world_to_image(&mut w, 16, 16) {
        Err(antumbra::render::RenderError::DeviceLost(reason)) => println!("device lost: {reason}"),
        other => panic!("expected DeviceLost, got {:?}", other.map(|_| ())),
    }
}
