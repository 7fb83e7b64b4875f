//! GPU ray-traced shadows (`ShadowTechnique::Raytraced`, `render::shadow::raytrace`) against
//! the reference's ray-traced V, in every render mode, through the screen-space mask.
//!
//! Stage: a floor, a raised platform, a sphere over a cube (their shadows overlap), a box
//! half under the floor, a slab marked `NotShadowCaster` (no shadow in either renderer) and a
//! box marked `NotShadowReceiver`. Every coordinate is a multiple of 1/16 m, so the stage
//! moved 10⁶ m away is the same stage exactly (f32 resolves 1/16 m there).
//! Hard shadows (lights of zero size, one ray): `metrics::visibility_mismatch_against` —
//! the fraction of receiver pixels (silhouettes ±1 px and unlit pixels left out) with
//! |V_gpu − V_ref| > 0.5; issue 18 asks ≤ 0.1 %. Soft shadows (a sized sun and point light,
//! 16 rays): the mean |ΔV| against the reference's 64-ray V, denoised and not.

use antumbra::metrics::{SceneMismatch, visibility_mismatch_against};
use antumbra::reference::ReferenceScene;
use antumbra::render::RenderMode;

use super::*;

const RT_SIZE: UVec2 = UVec2::new(160, 120);
/// Issue 18's bound on the mismatched fraction of hard shadows.
const MAX_MISMATCH: f32 = 0.001;

fn raytraced(rays: u32, denoise: bool) -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Raytraced { rays, denoise },
        ..Default::default()
    }
}

/// The stage lit by one light `kind` ("point", "spot", "directional"), everything moved by
/// `shift`; `size` is the light's `radius_m` (point, spot) or `angular_diameter_rad`.
fn stage(kind: &str, shift: Vec3, size: f32, settings: ShadowSettings) -> (World, Schedule) {
    let (mut world, schedule) = world(RT_SIZE);
    let at = |x: f32, y: f32, z: f32| Transform::from_translation(Vec3::new(x, y, z) + shift);
    spawn_mesh(
        &mut world,
        primitives::plane(12.0, 12.0),
        lambert(0.7),
        at(0.0, 0.0, 0.0),
    );
    spawn_mesh(
        &mut world,
        primitives::plane(1.375, 1.375),
        lambert(0.6),
        at(1.875, 0.375, 1.1875),
    );
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(0.5, 32, 16),
        lambert(0.5),
        at(0.125, 1.625, 0.1875),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(0.6875)),
        lambert(0.5),
        at(0.3125, 0.375, 0.1875),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.375, 1.0, 0.375)),
        lambert(0.5),
        at(-1.8125, 0.0, 1.0),
    );
    let slab = spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.8125, 0.125, 0.8125)),
        lambert(0.5),
        at(-1.625, 1.1875, -1.1875),
    );
    world.entity_mut(slab).insert(NotShadowCaster);
    let unshadowed = spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.5, 0.25, 0.5)),
        lambert(0.5),
        at(1.25, 0.125, -1.5),
    );
    world.entity_mut(unshadowed).insert(NotShadowReceiver);
    let eye = Vec3::new(0.0, 5.5, 6.5) + shift;
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(eye, Vec3::new(0.0, 0.3125, 0.0) + shift, Vec3::Y),
    ));
    let look = |from: Vec3| Transform::looking_at(from + shift, shift, Vec3::Y);
    match kind {
        "point" => world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(12000.0),
                range_m: 30.0,
                radius_m: size,
                ..Default::default()
            },
            at(0.8125, 4.0, -1.1875),
            settings,
        )),
        "spot" => world.spawn((
            SpotLight {
                intensity: LuminousIntensity::Candela(2000.0),
                range_m: 30.0,
                radius_m: size,
                inner_angle_rad: 40f32.to_radians(),
                outer_angle_rad: 55f32.to_radians(),
                ..Default::default()
            },
            look(Vec3::new(1.5, 5.0, -1.5)),
            settings,
        )),
        "directional" => world.spawn((
            DirectionalLight {
                illuminance_lux: 300.0,
                angular_diameter_rad: size,
                ..Default::default()
            },
            look(Vec3::new(2.0, 3.0, -1.5)),
            settings,
        )),
        _ => unreachable!(),
    };
    (world, schedule)
}

/// The reference of `world` (after a schedule run) with `samples` rays per sized light.
fn reference_of(
    world: &mut World,
    schedule: &mut Schedule,
    samples: u32,
) -> (ReferenceScene, antumbra::reference::ReferenceImage) {
    schedule.run(world);
    let scene = ReferenceScene::from_world(world).expect("reference scene");
    let image = reference::trace(
        &scene,
        &ReferenceOptions {
            width: RT_SIZE.x,
            height: RT_SIZE.y,
            samples_per_light: samples,
            shadows: true,
        },
    );
    (scene, image)
}

fn measure(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
    reference: &(ReferenceScene, antumbra::reference::ReferenceImage),
) -> SceneMismatch {
    r.set_mode(mode);
    let mut run = |w: &mut World| schedule.run(w);
    let m = visibility_mismatch_against(r, world, &mut run, &reference.0, &reference.1)
        .expect("measured");
    r.set_mode(RenderMode::Forward);
    m
}

/// Fraction of the compared pixels the reference has in shadow.
fn shadowed(m: &SceneMismatch) -> f32 {
    let l = &m.lights[0];
    let n = (0..l.compared.len())
        .filter(|&i| l.compared[i] && l.reference_v[i] < 0.5)
        .count();
    n as f32 / l.pixels.max(1) as f32
}

fn assert_hard(name: &str, m: &SceneMismatch) {
    let l = &m.lights[0];
    println!(
        "raytraced {name}: visibility_mismatch {:.5} ({} of {} px) mean|dV| {:.4} shadowed {:.3}",
        m.fraction,
        m.mismatched,
        m.pixels,
        l.mean_abs,
        shadowed(m)
    );
    assert_eq!(l.technique, "raytraced");
    assert!(m.pixels > 3000, "{name}: {} pixels compared", m.pixels);
    assert!(shadowed(m) > 0.02, "{name}: a shadow to get right");
    assert!(
        m.fraction <= MAX_MISMATCH,
        "{name}: mismatch {} > {MAX_MISMATCH}",
        m.fraction
    );
}

fn check_every_mode(kind: &str) {
    let (mut world, mut schedule) = stage(kind, Vec3::ZERO, 0.0, raytraced(1, false));
    let reference = reference_of(&mut world, &mut schedule, 1);
    let mut r = renderer();
    for &mode in RenderMode::ALL.iter().filter(|m| **m != RenderMode::Auto) {
        let m = measure(&mut r, &mut world, &mut schedule, mode, &reference);
        assert_hard(&format!("{kind} {mode}"), &m);
    }
}

#[test]
fn raytraced_point_light_matches_reference_in_every_mode() {
    check_every_mode("point");
}

#[test]
fn raytraced_spot_light_matches_reference_in_every_mode() {
    check_every_mode("spot");
}

#[test]
fn raytraced_directional_light_matches_reference_in_every_mode() {
    check_every_mode("directional");
}

/// The stage 10⁶ m from the world origin (the camera too) against the reference of the
/// stage at the origin: the renderer is camera-relative, the BVH rebased in f64, so the
/// shadows are the same. (The reference itself is f32 world space: at 10⁶ m its rays would
/// leave 10 m above the surface.)
#[test]
fn raytraced_shadows_far_from_the_origin_match_the_reference_at_the_origin() {
    let shift = Vec3::new(1.0e6, 0.0, -1.0e6);
    for kind in ["point", "directional"] {
        let (mut near, mut near_schedule) = stage(kind, Vec3::ZERO, 0.0, raytraced(1, false));
        let reference = reference_of(&mut near, &mut near_schedule, 1);
        let (mut far, mut schedule) = stage(kind, shift, 0.0, raytraced(1, false));
        let mut r = renderer();
        for mode in [RenderMode::Forward, RenderMode::Deferred] {
            let m = measure(&mut r, &mut far, &mut schedule, mode, &reference);
            assert_hard(&format!("{kind} {mode} at 1e6 m"), &m);
        }
    }
}

/// A static scene builds its BVH once; moving a caster refits it; a changed caster set
/// rebuilds it.
#[test]
fn raytraced_bvh_is_built_once_refit_on_motion_rebuilt_on_a_new_caster_set() {
    let (mut world, mut schedule) = stage("point", Vec3::ZERO, 0.0, raytraced(1, false));
    let mut r = renderer();
    let mut frame = |world: &mut World, schedule: &mut Schedule| {
        schedule.run(world);
        r.render_world_to_image(world, RT_SIZE.x, RT_SIZE.y)
            .expect("render");
        r.raytrace_stats()
    };
    let first = frame(&mut world, &mut schedule);
    assert!(first.triangles > 900 && first.nodes > 100, "{first:?}");
    let again = frame(&mut world, &mut schedule);
    assert!(!again.built && !again.refit, "{again:?}");
    let sphere = world
        .query::<(Entity, &Transform)>()
        .iter(&world)
        .find(|(_, t)| t.translation.y == 1.625)
        .map(|(e, _)| e)
        .expect("the sphere");
    world.get_mut::<Transform>(sphere).unwrap().translation.x += 0.5;
    let moved = frame(&mut world, &mut schedule);
    assert!(moved.refit && !moved.built, "{moved:?}");
    assert_eq!(moved.triangles, first.triangles);
    world.entity_mut(sphere).insert(NotShadowCaster);
    let fewer = frame(&mut world, &mut schedule);
    assert!(
        fewer.built && fewer.triangles < first.triangles,
        "{fewer:?}"
    );
}

/// Soft shadows (a point light of radius 0.5 m, a sun of 0.3 rad) against the reference's
/// 64 rays: the mean |ΔV| over the penumbra's pixels falls with the ray count, the denoiser
/// lowers it at 4 rays, and no pixel is on the wrong side of 0.5 much more often than with
/// hard shadows.
#[test]
fn raytraced_soft_shadows_approach_the_reference() {
    for (kind, size) in [("point", 0.5f32), ("directional", 0.3)] {
        let (mut world, mut schedule) = stage(kind, Vec3::ZERO, size, raytraced(4, false));
        let reference = reference_of(&mut world, &mut schedule, 64);
        let light = world
            .query_filtered::<Entity, With<ShadowSettings>>()
            .iter(&world)
            .next()
            .expect("the light");
        let mut r = renderer();
        let mut error = |world: &mut World, rays: u32, denoise: bool| {
            world.get_mut::<ShadowSettings>(light).unwrap().technique =
                ShadowTechnique::Raytraced { rays, denoise };
            let m = measure(
                &mut r,
                world,
                &mut schedule,
                RenderMode::Forward,
                &reference,
            );
            let l = &m.lights[0];
            let idx: Vec<usize> = (0..l.compared.len())
                .filter(|&i| l.compared[i] && (0.05..0.95).contains(&l.reference_v[i]))
                .collect();
            let penumbra = idx.len();
            let in_penumbra = idx
                .iter()
                .map(|&i| (l.gpu_v[i] - l.reference_v[i]).abs())
                .sum::<f32>()
                / penumbra.max(1) as f32;
            println!(
                "raytraced soft {kind} size {size}: rays {rays} denoise {denoise}: mean|dV| {:.4} (penumbra {in_penumbra:.4}) mismatch {:.5} penumbra px {penumbra}",
                l.mean_abs, m.fraction
            );
            assert!(
                penumbra > 300,
                "{kind}: a penumbra to get right ({penumbra} px)"
            );
            assert!(
                m.fraction <= 0.002,
                "{kind} rays {rays}: mismatch {}",
                m.fraction
            );
            in_penumbra
        };
        let four = error(&mut world, 4, false);
        let four_denoised = error(&mut world, 4, true);
        let sixteen = error(&mut world, 16, false);
        assert!(sixteen < four, "{kind}: 16 rays {sixteen} vs 4 rays {four}");
        assert!(
            four_denoised < four,
            "{kind}: the denoiser lowers the error ({four_denoised} vs {four})"
        );
    }
}
