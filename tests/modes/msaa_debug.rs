//! MSAA in the forward family (edges antialiased, images equal to Forward 4×, refused where a
//! mode cannot) and the debug views (their data shown, refused elsewhere).

use super::*;

/// Renders with the caller's (locked) renderer in `mode` at `msaa` samples; restores 1×/Forward.
fn render_locked(
    r: &mut antumbra::render::Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
    msaa: u32,
) -> antumbra::render::HdrImage {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    r.set_mode(mode);
    r.set_msaa(msaa).expect("msaa");
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    let img = r.read_hdr().expect("hdr readback");
    r.set_msaa(1).unwrap();
    r.set_mode(RenderMode::Forward);
    img
}

/// An emissive square seen at an angle over a black sky: without MSAA every pixel is either
/// sky or square; with 4× its edges get intermediate values (every forward-family mode).
/// Measured (lavapipe, 96×64): 0 intermediate pixels at 1×, 86 at 4× in every such mode.
#[test]
fn msaa_antialiases_edges_in_forward_modes() {
    let size = UVec2::new(96, 64);
    let (mut world, mut schedule) = world(size);
    spawn_mesh(
        &mut world,
        primitives::plane(2.0, 2.0),
        Material {
            base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            emissive_nits: Vec3::splat(100.0),
            ..Default::default()
        },
        Transform {
            rotation: glam::Quat::from_rotation_y(0.5),
            ..Transform::IDENTITY
        },
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 3.0, 2.0), Vec3::ZERO, Vec3::Y),
    ));
    let mut r = renderer();
    for mode in [
        RenderMode::Forward,
        RenderMode::ForwardMultiPass,
        RenderMode::TiledForward,
        RenderMode::Clustered,
    ] {
        let intermediate = |img: &antumbra::render::HdrImage| {
            img.rgb.iter().filter(|p| p[0] > 5.0 && p[0] < 95.0).count()
        };
        let lit = |img: &antumbra::render::HdrImage| img.rgb.iter().filter(|p| p[0] > 95.0).count();
        let plain = render_locked(&mut r, &mut world, &mut schedule, mode, 1);
        let msaa = render_locked(&mut r, &mut world, &mut schedule, mode, 4);
        assert_eq!(world.resource::<FrameStats>().msaa_samples, 4);
        println!(
            "{mode}: intermediate pixels 1x {} 4x {}; lit 1x {} 4x {}",
            intermediate(&plain),
            intermediate(&msaa),
            lit(&plain),
            lit(&msaa)
        );
        assert!(lit(&plain) > 500, "{mode}: the square is drawn");
        assert_eq!(intermediate(&plain), 0, "{mode}: 1x has no partial pixels");
        assert!(intermediate(&msaa) > 40, "{mode}: 4x antialiases the edges");
    }
}

/// At 4×, every forward-family mode equals Forward 4× on the many-lights scene (N = 64; the
/// tile cull reads every depth sample): FLIP mean ≤ 0.005, HDR relative error p99 ≤ 1 %, and
/// each differs from its own 1× image along the cube edges. Measured (lavapipe, 128×72):
/// see the printed lines (`msaa mode=…`).
#[test]
fn msaa_images_equal_forward_in_forward_modes() {
    let size = UVec2::new(128, 72);
    let (mut world, mut schedule) = many_lights_world(64, size);
    let mut r = renderer();
    let forward = render_locked(&mut r, &mut world, &mut schedule, RenderMode::Forward, 4);
    let exposure = world.resource::<ExtractedView>().exposure;
    let opts = CompareOptions::new(exposure);
    for mode in [
        RenderMode::ForwardMultiPass,
        RenderMode::TiledForward,
        RenderMode::Clustered,
    ] {
        let msaa = render_locked(&mut r, &mut world, &mut schedule, mode, 4);
        assert_eq!(world.resource::<FrameStats>().msaa_samples, 4, "{mode}");
        let plain = render_locked(&mut r, &mut world, &mut schedule, mode, 1);
        let vs_forward = metrics::compare(size.x, size.y, &forward.rgb, &msaa.rgb, &opts);
        let vs_plain = metrics::compare(size.x, size.y, &plain.rgb, &msaa.rgb, &opts);
        println!(
            "msaa mode={mode} vs_forward_4x flip_mean={:.5} hdr_rel_p99={:.5}; vs own 1x flip_mean={:.5}",
            vs_forward.flip_mean, vs_forward.hdr_rel_p99, vs_plain.flip_mean
        );
        assert!(
            vs_forward.flip_mean <= 0.005 && vs_forward.hdr_rel_p99 <= 0.01,
            "{mode} 4x differs from forward 4x"
        );
        assert!(vs_plain.flip_mean > 1e-4, "{mode}: 4x changes the edges");
    }
}

/// MSAA is refused with a message naming the mode in the deferred modes and for other sample
/// counts; a later switch to such a mode draws 1× and `FrameStats` says so.
#[test]
fn msaa_is_refused_where_a_mode_cannot() {
    let mut r = renderer();
    for mode in [
        RenderMode::Deferred,
        RenderMode::DeferredLighting,
        RenderMode::TiledDeferred,
    ] {
        r.set_mode(mode);
        let err = r.set_msaa(4).unwrap_err();
        println!("{err}");
        assert!(err.to_string().contains(mode.name()), "{err}");
        assert_eq!(r.msaa(), 1);
    }
    r.set_mode(RenderMode::Forward);
    assert!(matches!(
        r.set_msaa(2),
        Err(antumbra::render::MsaaError::SampleCount(2))
    ));
    r.set_msaa(4).unwrap();
    r.set_mode(RenderMode::Deferred);
    let (mut world, mut schedule) = many_lights_world(4, UVec2::new(64, 36));
    schedule.run(&mut world);
    r.render_world_to_image(&mut world, 64, 36).unwrap();
    let samples = world.resource::<FrameStats>().msaa_samples;
    r.set_mode(RenderMode::Forward);
    r.set_msaa(1).unwrap();
    assert_eq!(samples, 1, "deferred draws 1x");
}

/// A grey floor, a red metal sphere and 24 short-range point lights over the left half only.
fn debug_view_scene(size: UVec2) -> (World, Schedule) {
    let (mut world, schedule) = world(size);
    spawn_mesh(
        &mut world,
        primitives::plane(20.0, 20.0),
        lambert(0.7),
        Transform::default(),
    );
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(1.0, 32, 16),
        Material {
            base_color: Vec4::new(0.9, 0.1, 0.1, 1.0),
            metallic: 1.0,
            roughness: 0.3,
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    for i in 0..24 {
        let (x, z) = (-5.0 + (i % 4) as f32, -3.0 + (i / 4) as f32);
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(400.0),
                range_m: 2.5,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(x, 0.5, z)),
        ));
    }
    (world, schedule)
}

/// Debug views: each renders data-dependent output in the modes that have the data, and is
/// refused (naming the modes that show it) in the others. Values are read back as written
/// (HDR × exposure). Measured (lavapipe, 128×96): heatmaps left/right lower-half luminance
/// tiled 0.179 / 0.041, clustered 0.134 / 0.036; G-buffer channels within 0.001 of the inputs.
#[test]
fn debug_views_show_their_data_and_are_refused_elsewhere() {
    use antumbra::render::DebugView as V;
    let size = UVec2::new(128, 96);
    let mut r = renderer();
    let render = |r: &mut antumbra::render::Renderer, mode: RenderMode, view: V| {
        let (mut world, mut schedule) = debug_view_scene(size);
        schedule.run(&mut world);
        r.set_mode(mode);
        r.set_debug_view(view).unwrap_or_else(|e| panic!("{e}"));
        r.render_world_to_image(&mut world, size.x, size.y)
            .expect("render");
        let img = r.read_hdr().expect("hdr");
        r.set_debug_view(V::None).unwrap();
        r.set_mode(RenderMode::Forward);
        let view = world.resource::<ExtractedView>().clone();
        let at = move |p: Vec3| {
            let ndc = view.clip_from_world.project_point3(p);
            let x = ((ndc.x * 0.5 + 0.5) * size.x as f32) as u32;
            let y = ((0.5 - ndc.y * 0.5) * size.y as f32) as u32;
            img.at(x, y).map(|c| c * view.exposure)
        };
        let img2 = r.read_hdr().expect("hdr");
        (at, img2, world.resource::<ExtractedView>().exposure)
    };
    let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    // Heatmaps: the left half holds every light.
    for (mode, view) in [
        (RenderMode::TiledForward, V::TileLightCount),
        (RenderMode::TiledDeferred, V::TileLightCount),
        (RenderMode::Clustered, V::ClusterLightCount),
    ] {
        let (_, img, exposure) = render(&mut r, mode, view);
        let half = |left: bool| {
            let (mut s, mut n) = (0.0, 0);
            for y in size.y / 2..size.y {
                for x in 0..size.x / 2 {
                    let x = if left { x } else { x + size.x / 2 };
                    s += lum(img.at(x, y).map(|c| c * exposure));
                    n += 1;
                }
            }
            s / n as f32
        };
        let (l, rr) = (half(true), half(false));
        println!("{mode} {view}: heat left {l:.4} right {rr:.4}");
        assert!(l > rr + 0.05, "{mode}: heatmap left {l} right {rr}");
    }
    // G-buffer channels.
    let sphere = Vec3::new(0.0, 1.3, 0.6);
    let (near_floor, far_floor) = (Vec3::new(3.0, 0.0, 3.0), Vec3::new(3.0, 0.0, -5.0));
    for mode in [
        RenderMode::Deferred,
        RenderMode::TiledDeferred,
        RenderMode::DeferredLighting,
    ] {
        let thin = mode == RenderMode::DeferredLighting;
        let (at, _, _) = render(&mut r, mode, V::Normal);
        let up = at(near_floor);
        println!("{mode} normal: floor {up:?} sphere {:?}", at(sphere));
        assert!(
            (up[0] - 0.5).abs() < 0.02 && (up[1] - 1.0).abs() < 0.02,
            "{mode}: {up:?}"
        );
        assert!(at(sphere)[2] > 0.6, "{mode}: the sphere faces the camera");
        let (at, _, _) = render(&mut r, mode, V::Depth);
        println!(
            "{mode} depth: near {:?} far {:?}",
            at(near_floor),
            at(far_floor)
        );
        assert!(
            at(near_floor)[0] > at(far_floor)[0] + 0.02,
            "{mode}: nearer is brighter"
        );
        let (at, _, _) = render(&mut r, mode, V::MetallicRoughness);
        let (s, f) = (at(sphere), at(near_floor));
        println!("{mode} metallic-roughness: sphere {s:?} floor {f:?}");
        if thin {
            assert!(
                (s[1] - 0.3).abs() < 0.01 && (f[1] - 1.0).abs() < 0.01,
                "{mode}"
            );
        } else {
            assert!(s[0] > 0.99 && f[0] < 0.01, "{mode}: metallic");
            assert!(
                (s[1] - 0.3).abs() < 0.01 && (f[1] - 1.0).abs() < 0.01,
                "{mode}"
            );
        }
        if thin {
            r.set_mode(mode);
            let err = r.set_debug_view(V::BaseColor).unwrap_err();
            assert!(err.to_string().contains("deferred-lighting"), "{err}");
            r.set_mode(RenderMode::Forward);
        } else {
            let (at, _, _) = render(&mut r, mode, V::BaseColor);
            let (s, f) = (at(sphere), at(near_floor));
            println!("{mode} base colour: sphere {s:?} floor {f:?}");
            assert!(s[0] > 0.85 && s[1] < 0.15, "{mode}: {s:?}");
            assert!(
                (f[0] - 0.7).abs() < 0.01 && (f[2] - 0.7).abs() < 0.01,
                "{mode}: {f:?}"
            );
        }
    }
    // Refusals name the modes that show the view.
    r.set_mode(RenderMode::Forward);
    for view in [
        V::TileLightCount,
        V::ClusterLightCount,
        V::Depth,
        V::BaseColor,
    ] {
        let err = r.set_debug_view(view).unwrap_err();
        println!("{err}");
        assert!(err.to_string().contains("forward mode"), "{err}");
    }
    assert_eq!(r.debug_view(), V::None);
}
