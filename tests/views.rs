//! Several views per frame: two cameras into the two halves of one target, each half against a
//! single-camera render of that camera, in every render mode, with a shadowed spot (its map
//! shared by the views, rendered once per frame) and a shadowed sun (cascades per view); and
//! an offscreen camera target against the same camera drawn into the main target.

use antumbra::prelude::*;
use antumbra::render::RenderMode;
use antumbra::shadow::{FrameShadows, ShadowLightKind};
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

const HALF: u32 = 64;

/// Largest FLIP mean of a half against its single-camera render. Measured (lavapipe): 0 in
/// every mode (the same pixels, shadow tiles of the same size at other atlas places).
const MAX_FLIP: f32 = 0.001;

/// The two cameras: (eye, exposure).
fn cameras() -> [(Vec3, Exposure); 2] {
    [
        (Vec3::new(-2.0, 4.0, 7.0), Exposure::Ev100(6.0)),
        (Vec3::new(4.0, 3.0, 5.5), Exposure::Ev100(6.5)),
    ]
}

fn camera(
    exposure: Exposure,
    viewport: Option<ViewportRect>,
    target: CameraTarget,
    order: i32,
) -> Camera {
    Camera {
        exposure,
        viewport,
        target,
        order,
        ..Default::default()
    }
}

/// A sphere and a cube over a plane, a shadowed spot and a shadowed sun; no camera.
fn scene(size: UVec2) -> (World, Schedule) {
    let (mut world, schedule) = world(size);
    spawn_sphere_and_cube_over_plane(&mut world, (32, 16));
    // A high priority: the spot's tile has its full resolution whichever camera looks, so
    // the shared map is the one each single-camera render makes.
    let shadows = ShadowSettings {
        technique: ShadowTechnique::Pcf { kernel: 3 },
        resolution: 256,
        priority: 100.0,
        ..Default::default()
    };
    world.spawn((stage_spot(), shadows));
    world.spawn((
        DirectionalLight {
            illuminance_lux: 300.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(3.0, 2.5, 0.5), Vec3::ZERO, Vec3::Y),
        shadows,
    ));
    (world, schedule)
}

fn look(eye: Vec3) -> Transform {
    Transform::looking_at(eye, Vec3::new(0.0, 0.5, 0.0), Vec3::Y)
}

/// The two-camera world: camera 0 into the left half, camera 1 into the right half.
fn split_world() -> (World, Schedule, [Entity; 2]) {
    let (mut world, schedule) = scene(UVec2::new(2 * HALF, HALF));
    let [(eye0, exp0), (eye1, exp1)] = cameras();
    // The right camera is spawned first, ordered second: draw order is `order`, not spawn.
    let right = world
        .spawn((
            camera(
                exp1,
                Some(ViewportRect::new(HALF, 0, HALF, HALF)),
                CameraTarget::Main,
                1,
            ),
            look(eye1),
        ))
        .id();
    let left = world
        .spawn((
            camera(
                exp0,
                Some(ViewportRect::new(0, 0, HALF, HALF)),
                CameraTarget::Main,
                0,
            ),
            look(eye0),
        ))
        .id();
    (world, schedule, [left, right])
}

fn single_render(i: usize, mode: RenderMode) -> image::RgbaImage {
    let (mut world, mut schedule) = scene(UVec2::splat(HALF));
    let (eye, exposure) = cameras()[i];
    world.spawn((camera(exposure, None, CameraTarget::Main, 0), look(eye)));
    schedule.run(&mut world);
    let mut r = renderer();
    r.set_mode(mode);
    let img = r
        .render_world_to_image(&mut world, HALF, HALF)
        .expect("render");
    r.set_mode(RenderMode::Forward);
    img
}

fn half(img: &image::RgbaImage, i: u32) -> image::RgbaImage {
    image::imageops::crop_imm(img, i * HALF, 0, HALF, HALF).to_image()
}

/// (spot views, cascade views per camera) of the frame's shadows.
fn shadow_views(shadows: &FrameShadows, cams: [Entity; 2]) -> (usize, [usize; 2]) {
    let mut spot = 0;
    let mut cascades = [0; 2];
    for light in &shadows.lights {
        for v in &light.views {
            match light.kind {
                ShadowLightKind::Spot => {
                    assert_eq!(v.camera, None);
                    spot += 1;
                }
                ShadowLightKind::Directional => {
                    let slot = cams.iter().position(|c| Some(*c) == v.camera);
                    cascades[slot.expect("a cascade belongs to one of the cameras")] += 1;
                }
                ShadowLightKind::Point => unreachable!(),
            }
        }
    }
    (spot, cascades)
}

#[test]
fn two_cameras_split_one_target_in_every_mode() {
    let mut failures = Vec::new();
    for mode in RenderMode::ALL {
        let (mut world, mut schedule, cams) = split_world();
        schedule.run(&mut world);
        let split = {
            let mut r = renderer();
            r.set_mode(mode);
            let img = r
                .render_world_to_image(&mut world, 2 * HALF, HALF)
                .expect("render");
            r.set_mode(RenderMode::Forward);
            img
        };
        let stats = world.resource::<FrameStats>().clone();
        assert_eq!(stats.views, 2, "{mode}");
        // The shadow views: one spot view shared by both cameras, each camera its own
        // cascades; on this first frame every one is rendered, the spot's once.
        let (spot, cascades) = shadow_views(world.resource::<FrameShadows>(), cams);
        assert_eq!(spot, 1, "{mode}");
        assert!(
            cascades[0] > 0 && cascades[0] == cascades[1],
            "{mode}: {cascades:?}"
        );
        assert_eq!(
            stats.shadow_views_rendered as usize,
            spot + cascades[0] + cascades[1],
            "{mode}: the spot's shadow view must be rendered once per frame, not per view"
        );
        // The halves are two different, lit images (else the comparison proves nothing).
        let (left, right) = (half(&split, 0), half(&split, 1));
        let lit = |img: &image::RgbaImage| {
            img.pixels()
                .map(|p| u64::from(p[0]) + u64::from(p[1]))
                .sum::<u64>()
                / u64::from(HALF * HALF)
        };
        assert!(
            lit(&left) > 40 && lit(&right) > 40,
            "{mode}: a half is dark"
        );
        let between = flip_mean(&left, &right);
        assert!(between > 0.05, "{mode}: the halves look alike ({between})");
        for i in 0..2 {
            let single = single_render(i, mode);
            let flip = flip_mean(&single, &half(&split, i as u32));
            println!("{mode}: half {i} FLIP mean {flip:.5}");
            if flip > MAX_FLIP {
                failures.push(format!("{mode}: half {i} FLIP mean {flip} > {MAX_FLIP}"));
                let dir = std::env::temp_dir();
                let _ = split.save(dir.join(format!("views-{mode}-split.png")));
                let _ = single.save(dir.join(format!("views-{mode}-single{i}.png")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The second frame of a static split scene renders no spot view again (it is cached, and a
/// second view never re-renders a shared one).
#[test]
fn shared_shadow_views_stay_cached_across_views() {
    let (mut world, mut schedule, _) = split_world();
    let mut r = renderer();
    r.set_mode(RenderMode::Forward);
    for _ in 0..2 {
        schedule.run(&mut world);
        r.render_world_to_image(&mut world, 2 * HALF, HALF)
            .expect("render");
    }
    let stats = world.resource::<FrameStats>();
    assert_eq!(stats.views, 2);
    assert_eq!(
        stats.shadow_views_rendered, 0,
        "a static scene renders nothing twice"
    );
    assert_eq!(r.extra_view_states(), 1);
    // A camera that goes away gives its state back.
    let extra: Vec<Entity> = world
        .query_filtered::<Entity, With<Camera>>()
        .iter(&world)
        .collect();
    world.get_mut::<Camera>(extra[0]).unwrap().active = false;
    schedule.run(&mut world);
    r.render_world_to_image(&mut world, 2 * HALF, HALF)
        .expect("render");
    assert_eq!(world.resource::<FrameStats>().views, 1);
    assert_eq!(r.extra_view_states(), 0);
}

/// A camera with an offscreen target renders into the renderer's texture for it, the same
/// image as that camera drawn into the main target.
#[test]
fn offscreen_camera_target_matches_the_main_target() {
    let (mut world, mut schedule) = scene(UVec2::splat(HALF));
    let [(eye0, exp0), (eye1, exp1)] = cameras();
    world.spawn((camera(exp0, None, CameraTarget::Main, 0), look(eye0)));
    let pip = world
        .spawn((
            camera(
                exp1,
                None,
                CameraTarget::Offscreen {
                    width: HALF,
                    height: HALF,
                },
                -1,
            ),
            look(eye1),
        ))
        .id();
    schedule.run(&mut world);
    let main = {
        let mut r = renderer();
        r.set_mode(RenderMode::Forward);
        let main = r
            .render_world_to_image(&mut world, HALF, HALF)
            .expect("render");
        let texture = r
            .camera_texture(pip)
            .expect("the offscreen camera's texture")
            .clone();
        let bytes = antumbra::render::readback::read_texture(&r.device, &r.queue, &texture, 4)
            .expect("readback");
        let pip_img = image::RgbaImage::from_raw(HALF, HALF, bytes).expect("size");
        assert_eq!(world.resource::<FrameStats>().views, 2);
        (main, pip_img)
    };
    let single0 = single_render(0, RenderMode::Forward);
    let single1 = single_render(1, RenderMode::Forward);
    let (f0, f1) = (flip_mean(&single0, &main.0), flip_mean(&single1, &main.1));
    println!("offscreen: main FLIP {f0:.5}, offscreen FLIP {f1:.5}");
    assert!(f0 <= MAX_FLIP && f1 <= MAX_FLIP, "{f0} {f1}");
}
