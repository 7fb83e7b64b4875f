//! No frame compiles a pipeline when a scene first uses a feature (issue #16 item 2), in every
//! mode whose pipelines go through `render::pipeline_variants`: on a renderer compiling in the
//! background with superset stand-ins on (`set_pipeline_supersets`: lavapipe's probe turns them
//! off, so the GPU policy is what these tests check), after the mode's first frame and its warm
//! set (`finish_pipelines`), the first frame with a cookie spot light (a new light kind and
//! cookie) and then the first with a shadowed point light return without a lookup that waited
//! (`pipeline_waits`) and draw with stand-ins; after `finish_pipelines` the exact pipelines
//! draw (no stand-in). In the MSAA modes, switching 4× on draws the first frame 1× and the
//! next, once compiled, 4×. With superset stand-ins off (a CPU adapter's policy), the first
//! frame with an IES profile, a shadowed light and an environment waits for nothing either: it
//! draws a *subset* stand-in (the frame without the new feature), with no validation error in
//! any mode (the stand-in's layouts must accept the frame's bind groups). Headless renderers
//! compile synchronously and stay bit-identical (every other test).

use antumbra::environment::{Window, maps};
use antumbra::light::{
    Cookie, CookieKind, EnvironmentDiffuse, EnvironmentLight, LightProfile, ProfileIntensity,
};
use antumbra::prelude::*;
use antumbra::render::pipeline_cache::Compilation;
use antumbra::render::{RenderMode, Renderer};
use antumbra::stats::FrameStats;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

const SIZE: UVec2 = UVec2::new(64, 48);

/// One frame; returns (stand-ins drawn, lookups that waited during it, MSAA samples drawn).
fn frame(r: &mut Renderer, world: &mut World, schedule: &mut Schedule) -> (u32, u64, u32) {
    schedule.run(world);
    let waits = r.pipeline_waits();
    r.render_world_to_image(world, SIZE.x, SIZE.y)
        .expect("render");
    let stats = world.resource::<FrameStats>();
    (
        stats.fallback_pipelines,
        r.pipeline_waits() - waits,
        stats.msaa_samples,
    )
}

fn scene() -> (World, Schedule, Entity) {
    let (mut world, schedule) = world(SIZE);
    spawn_sphere_and_cube_over_plane(&mut world, (16, 8));
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y),
    ));
    let point = world
        .spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(12000.0),
                range_m: 14.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(1.5, 5.0, 1.0)),
        ))
        .id();
    (world, schedule, point)
}

fn renderer(mode: RenderMode) -> Renderer {
    let mut r = Renderer::headless().unwrap_or_else(|e| panic!("GPU test cannot run: {e}"));
    r.set_pipeline_compilation(Compilation::Background);
    r.set_pipeline_supersets(true);
    r.set_mode(mode);
    r
}

/// The first frame with a feature waits for nothing and draws stand-ins; once compiled, the
/// exact pipelines draw.
fn first_use_draws_stand_ins(mode: RenderMode) {
    let mut r = renderer(mode);
    let (mut world, mut schedule, point) = scene();
    frame(&mut r, &mut world, &mut schedule);
    r.finish_pipelines();
    let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
    assert_eq!((stand_ins, waits), (0, 0), "{mode:?}: a steady frame");

    let cookie = Cookie::load(
        &assets_dir().join("textures/cookie_window.png"),
        CookieKind::Projected,
    )
    .expect("cookie");
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(400.0),
            range_m: 20.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 6.0, 2.0), Vec3::ZERO, Vec3::Y),
        cookie,
    ));
    let compiled = r.pipelines_compiled();
    let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(
        waits, 0,
        "{mode:?}: the first cookie spot frame waited for a compile"
    );
    assert!(
        stand_ins > 0,
        "{mode:?}: the first cookie spot frame drew no stand-in"
    );
    r.finish_pipelines();
    assert!(
        r.pipelines_compiled() > compiled,
        "{mode:?}: nothing compiled"
    );
    let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(
        (stand_ins, waits),
        (0, 0),
        "{mode:?}: the exact cookie pipelines"
    );

    world.entity_mut(point).insert(ShadowSettings::default());
    let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(
        waits, 0,
        "{mode:?}: the first shadowed frame waited for a compile"
    );
    r.finish_pipelines();
    let (stand_ins_after, waits, _) = frame(&mut r, &mut world, &mut schedule);
    assert_eq!(
        (stand_ins_after, waits),
        (0, 0),
        "{mode:?}: the exact shadowed pipelines (first frame: {stand_ins} stand-ins)"
    );
    let errors = r.validation_errors();
    let errors = errors.lock().unwrap();
    assert!(errors.is_empty(), "{mode:?}: {errors:?}");
}

#[test]
fn forward_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::Forward);
}

#[test]
fn multipass_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::ForwardMultiPass);
}

#[test]
fn tiled_forward_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::TiledForward);
}

#[test]
fn clustered_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::Clustered);
}

#[test]
fn tiled_deferred_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::TiledDeferred);
}

#[test]
fn deferred_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::Deferred);
}

#[test]
fn deferred_lighting_first_use_draws_stand_ins() {
    first_use_draws_stand_ins(RenderMode::DeferredLighting);
}

/// MSAA switched on: the first frame draws 1× (one stand-in) without waiting, the next after
/// the compile 4×.
#[test]
fn msaa_switched_on_draws_one_frame_single_sampled() {
    for mode in [
        RenderMode::Forward,
        RenderMode::ForwardMultiPass,
        RenderMode::TiledForward,
        RenderMode::Clustered,
    ] {
        let mut r = renderer(mode);
        let (mut world, mut schedule, _) = scene();
        frame(&mut r, &mut world, &mut schedule);
        r.finish_pipelines();
        r.set_msaa(4).expect("msaa");
        let (stand_ins, waits, samples) = frame(&mut r, &mut world, &mut schedule);
        assert_eq!(
            (stand_ins, waits, samples),
            (1, 0, 1),
            "{mode:?}: the first MSAA frame"
        );
        r.finish_pipelines();
        let (stand_ins, waits, samples) = frame(&mut r, &mut world, &mut schedule);
        assert_eq!((stand_ins, waits, samples), (0, 0, 4), "{mode:?}: the next");
    }
}

/// Adds a feature to the running scene.
type AddFeature = Box<dyn Fn(&mut World)>;

/// Superset stand-ins off (the CPU adapter's policy): each new feature's first frame draws a
/// subset stand-in without waiting, and the exact pipelines once compiled, in every mode.
#[test]
fn without_supersets_first_use_draws_the_frame_without_the_feature() {
    for mode in RenderMode::ALL {
        let mut r = renderer(mode);
        r.set_pipeline_supersets(false);
        let (mut world, mut schedule, point) = scene();
        frame(&mut r, &mut world, &mut schedule);
        r.finish_pipelines();
        let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
        assert_eq!((stand_ins, waits), (0, 0), "{mode:?}: a steady frame");
        let profile = LightProfile::load(
            &assets_dir().join("profiles/absolute_photometry_full360.ies"),
            ProfileIntensity::PeakIsLightIntensity,
        )
        .expect("profile");
        let features: [(&str, AddFeature); 3] = [
            (
                "ies",
                Box::new(move |w: &mut World| {
                    w.entity_mut(point).insert(profile.clone());
                }),
            ),
            (
                "shadows",
                Box::new(move |w: &mut World| {
                    w.entity_mut(point).insert(ShadowSettings::default());
                }),
            ),
            (
                "environment",
                Box::new(|w: &mut World| {
                    w.spawn(EnvironmentLight::new(
                        &maps::dusk_sky(64, 32),
                        Window::None,
                        EnvironmentDiffuse::Sh9,
                    ));
                }),
            ),
        ];
        for (name, add) in features {
            add(&mut world);
            let (stand_ins, waits, _) = frame(&mut r, &mut world, &mut schedule);
            assert_eq!(waits, 0, "{mode:?}: the first {name} frame waited");
            r.finish_pipelines();
            let (after, waits, _) = frame(&mut r, &mut world, &mut schedule);
            assert_eq!(
                (after, waits),
                (0, 0),
                "{mode:?}: the exact {name} pipelines (first frame: {stand_ins} stand-ins)"
            );
        }
        let errors = r.validation_errors();
        let errors = errors.lock().unwrap();
        assert!(errors.is_empty(), "{mode:?}: {errors:?}");
    }
}

/// The pass names of one frame.
fn passes(r: &mut Renderer, world: &mut World, schedule: &mut Schedule) -> Vec<&'static str> {
    frame(r, world, schedule);
    world.resource::<FrameStats>().pass_names.clone()
}

/// A new shadowed light in a game's renderer: the frame that creates the atlas only clears it
/// (one `shadows` pass, no view drawn, the light unshadowed), and the six faces follow two per
/// frame; the image then equals a headless renderer's, which draws every view at once.
#[test]
fn the_frame_that_creates_the_atlas_only_clears_it() {
    let mut r = renderer(RenderMode::Forward);
    let (mut world, mut schedule, point) = scene();
    frame(&mut r, &mut world, &mut schedule);
    r.finish_pipelines();
    world.entity_mut(point).insert(ShadowSettings::default());
    let mut rendered = Vec::new();
    for _ in 0..5 {
        let names = passes(&mut r, &mut world, &mut schedule);
        let stats = world.resource::<FrameStats>();
        rendered.push((
            stats.shadow_views_rendered,
            names.iter().filter(|n| **n == "shadows").count(),
        ));
        r.finish_pipelines();
    }
    assert_eq!(rendered, [(0, 1), (2, 1), (2, 1), (2, 1), (0, 0)]);
    let spread = r
        .render_world_to_image(&mut world, SIZE.x, SIZE.y)
        .expect("render");
    let mut headless = Renderer::headless().expect("adapter");
    headless.set_mode(RenderMode::Forward);
    let at_once = headless
        .render_world_to_image(&mut world, SIZE.x, SIZE.y)
        .expect("render");
    assert_eq!(
        spread.as_raw(),
        at_once.as_raw(),
        "spread views give the same image"
    );
}

/// Where a pipeline's first draw compiles (a CPU adapter: lavapipe), the sky pipeline warmed
/// at load is drawn once into a scratch target (`sky warm draw`) when it is ready, before any
/// environment needs it; frames with an environment draw the real sky and no warm draw.
#[test]
fn the_sky_is_drawn_once_before_an_environment_needs_it() {
    let mut r = renderer(RenderMode::Forward);
    r.set_pipeline_first_draw_compiles(true);
    let (mut world, mut schedule, _) = scene();
    let mut warm_draws = 0;
    for _ in 0..4 {
        let names = passes(&mut r, &mut world, &mut schedule);
        warm_draws += names.iter().filter(|n| **n == "sky warm draw").count();
        r.finish_pipelines();
    }
    assert_eq!(
        warm_draws, 1,
        "one warm draw once the sky pipeline is ready"
    );
    world.spawn(EnvironmentLight::new(
        &maps::dusk_sky(64, 32),
        Window::None,
        EnvironmentDiffuse::Sh9,
    ));
    let names = passes(&mut r, &mut world, &mut schedule);
    assert!(names.contains(&"sky"), "{names:?}");
    assert!(!names.contains(&"sky warm draw"), "{names:?}");
    let errors = r.validation_errors();
    assert!(errors.lock().unwrap().is_empty());
}

/// Where a pipeline's first draw compiles (a CPU adapter), the shadow caster and tile-clear
/// pipelines warmed at load are drawn once into a scratch target (`shadow warm draw`) as soon
/// as both are ready, before any light is shadowed; frames that render shadow views then draw
/// no warm draw, and the images equal those of a renderer that never warm-draws (the GPU
/// policy), with no validation error.
#[test]
fn the_shadow_casters_are_drawn_once_before_a_shadowed_light_needs_them() {
    let run = |warm: bool| {
        let mut r = renderer(RenderMode::Forward);
        r.set_pipeline_first_draw_compiles(warm);
        let (mut world, mut schedule, point) = scene();
        let mut warm_draws = Vec::new();
        let count = |names: &[&str]| names.iter().filter(|n| **n == "shadow warm draw").count();
        for _ in 0..4 {
            warm_draws.push(count(&passes(&mut r, &mut world, &mut schedule)));
            r.finish_pipelines();
        }
        world.entity_mut(point).insert(ShadowSettings::default());
        let mut shadow_passes = 0;
        for _ in 0..5 {
            let names = passes(&mut r, &mut world, &mut schedule);
            warm_draws.push(count(&names));
            shadow_passes += names.iter().filter(|n| **n == "shadows").count();
            r.finish_pipelines();
        }
        let image = r
            .render_world_to_image(&mut world, SIZE.x, SIZE.y)
            .expect("render");
        assert!(shadow_passes >= 4, "the point light's views were rendered");
        let errors = r.validation_errors();
        assert!(errors.lock().unwrap().is_empty());
        (warm_draws, image)
    };
    let (warm_draws, warmed) = run(true);
    assert_eq!(
        warm_draws.iter().sum::<usize>(),
        1,
        "one warm draw, before the light is shadowed: {warm_draws:?}"
    );
    assert_eq!(warm_draws[4..].iter().sum::<usize>(), 0, "{warm_draws:?}");
    let (none, unwarmed) = run(false);
    assert_eq!(
        none.iter().sum::<usize>(),
        0,
        "no warm draw on the GPU policy"
    );
    assert_eq!(
        warmed.as_raw(),
        unwarmed.as_raw(),
        "the warm draw changes no pixel"
    );
}
