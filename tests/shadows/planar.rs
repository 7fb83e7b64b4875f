//! Planar projected shadows (`ShadowTechnique::Planar`, `render::shadow::planar`) against the
//! reference's ray-traced hard shadows, in every render mode, through the shadow mask.
//!
//! Stage: a floor and a raised platform, both `PlanarShadowReceiver`s (planes fitted to their
//! meshes), a sphere over a cube (their shadows overlap), a box half under the floor (only its
//! upper half may cast), and a slab marked `NotShadowCaster` (no shadow in either renderer).
//! Lights are points of zero size (hard shadows: the reference traces one ray per pixel).
//! Measure: `metrics::visibility_mismatch` — fraction of the receivers' pixels (silhouettes
//! ±1 px and unlit pixels left out) where |V_gpu − V_ref| > 0.5; issue 17 asks ≤ 0.2 %.

use antumbra::metrics::{SceneMismatch, visibility_mismatch};
use antumbra::render::RenderMode;

use super::*;

const PLANAR_SIZE: UVec2 = UVec2::new(160, 120);
/// Issue 17's bound on the mismatched fraction.
const MAX_MISMATCH: f32 = 0.002;

fn planar(mode: PlanarMode) -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Planar { mode },
        ..Default::default()
    }
}

/// The stage lit by one light `kind` ("point", "spot", "directional", "low": a point light
/// 0.25 m over the floor, below the cube's top and the sphere).
pub(super) fn stage(kind: &str, settings: ShadowSettings) -> (World, Schedule, Entity) {
    let (mut world, schedule) = world(PLANAR_SIZE);
    let floor = spawn_mesh(
        &mut world,
        primitives::plane(12.0, 12.0),
        lambert(0.7),
        Transform::default(),
    );
    world
        .entity_mut(floor)
        .insert(PlanarShadowReceiver::default());
    let platform = spawn_mesh(
        &mut world,
        primitives::plane(1.4, 1.4),
        lambert(0.6),
        Transform::from_translation(Vec3::new(1.9, 0.35, 1.2)),
    );
    world
        .entity_mut(platform)
        .insert(PlanarShadowReceiver::default());
    spawn_mesh(
        &mut world,
        primitives::uv_sphere(0.5, 32, 16),
        lambert(0.5),
        // Over the cube: under the point light their shadows overlap.
        Transform::from_translation(Vec3::new(0.1, 1.6, 0.2)),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(0.7)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(0.3, 0.35, 0.2)),
    );
    // Half under the floor: y ∈ [−0.5, 0.5].
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.4, 1.0, 0.4)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(-1.8, 0.0, 1.0)),
    );
    let slab = spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(0.8, 0.1, 0.8)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(-1.6, 1.2, -1.2)),
    );
    world.entity_mut(slab).insert(NotShadowCaster);
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(6.0),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 5.5, 6.5), Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
    ));
    let point = |at: Vec3, lumens: f32| {
        (
            PointLight {
                intensity: LuminousIntensity::Lumens(lumens),
                range_m: 30.0,
                radius_m: 0.0,
                ..Default::default()
            },
            Transform::from_translation(at),
        )
    };
    let light = match kind {
        "point" => world.spawn((point(Vec3::new(0.8, 4.0, -1.2), 12000.0), settings)),
        "low" => world.spawn((point(Vec3::new(-0.9, 0.25, -0.4), 3000.0), settings)),
        "spot" => world.spawn((
            SpotLight {
                intensity: LuminousIntensity::Candela(2000.0),
                range_m: 30.0,
                radius_m: 0.0,
                inner_angle_rad: 40f32.to_radians(),
                outer_angle_rad: 55f32.to_radians(),
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(1.5, 5.0, -1.5), Vec3::ZERO, Vec3::Y),
            settings,
        )),
        "directional" => world.spawn((
            DirectionalLight {
                illuminance_lux: 300.0,
                angular_diameter_rad: 0.0,
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(2.0, 3.0, -1.5), Vec3::ZERO, Vec3::Y),
            settings,
        )),
        _ => unreachable!(),
    }
    .id();
    (world, schedule, light)
}

fn measure(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
) -> SceneMismatch {
    r.set_mode(mode);
    let mut run = |w: &mut World| schedule.run(w);
    visibility_mismatch(r, world, &mut run, PLANAR_SIZE, 1).expect("measured")
}

/// Fraction of the compared pixels the reference has in shadow.
fn shadowed(m: &SceneMismatch) -> f32 {
    let l = &m.lights[0];
    let n = (0..l.compared.len())
        .filter(|&i| l.compared[i] && l.reference_v[i] < 0.5)
        .count();
    n as f32 / l.pixels.max(1) as f32
}

fn check_every_mode(kind: &str) {
    let (mut world, mut schedule, _) = stage(kind, planar(PlanarMode::Correct));
    let mut r = renderer();
    for &mode in RenderMode::ALL.iter().filter(|m| **m != RenderMode::Auto) {
        let m = measure(&mut r, &mut world, &mut schedule, mode);
        let l = &m.lights[0];
        println!(
            "planar {kind} {mode}: visibility_mismatch {:.5} ({} of {} px) mean|dV| {:.4} shadowed {:.3}",
            m.fraction,
            m.mismatched,
            m.pixels,
            l.mean_abs,
            shadowed(&m)
        );
        assert!(
            m.pixels > 3000,
            "{kind} {mode}: {} pixels compared",
            m.pixels
        );
        assert!(shadowed(&m) > 0.02, "{kind} {mode}: a shadow to get right");
        assert!(
            m.fraction <= MAX_MISMATCH,
            "{kind} {mode}: mismatch {} > {MAX_MISMATCH}",
            m.fraction
        );
    }
}

#[test]
fn planar_point_light_matches_reference_in_every_mode() {
    check_every_mode("point");
}

#[test]
fn planar_spot_light_matches_reference_in_every_mode() {
    check_every_mode("spot");
}

#[test]
fn planar_directional_light_matches_reference_in_every_mode() {
    check_every_mode("directional");
}

/// A light 0.25 m over the floor, under the cube's top and the sphere: the parts of the
/// casters above the light would project through it (w ≤ 0) as anti-shadows if not clipped.
#[test]
fn planar_light_close_to_the_plane_matches_reference() {
    check_every_mode("low");
}

/// The seed's cheap recipe against the correct one (Forward): its error is printed (on the
/// receivers' pixels against the reference and against the correct variant, and over the
/// whole image against the correct variant: the projection spills off the receivers and over
/// the casters). Its stencil still darkens each pixel once: every umbra pixel of the correct
/// variant reads exactly 1 − opacity, where the sphere's and the cube's shadows overlap too.
#[test]
fn cheap_planar_variant_error_is_measured_and_never_double_darkens() {
    let (mut world, mut schedule, light) = stage("point", planar(PlanarMode::Correct));
    let mut r = renderer();
    let correct = measure(&mut r, &mut world, &mut schedule, RenderMode::Forward);
    for opacity in [1.0f32, 0.5] {
        world.get_mut::<ShadowSettings>(light).unwrap().technique = ShadowTechnique::Planar {
            mode: PlanarMode::Cheap { opacity },
        };
        let cheap = measure(&mut r, &mut world, &mut schedule, RenderMode::Forward);
        let (c, k) = (&correct.lights[0], &cheap.lights[0]);
        // Against the correct variant, on every pixel the correct one compared.
        let idx: Vec<usize> = (0..c.compared.len()).filter(|&i| c.compared[i]).collect();
        let vs_correct = idx
            .iter()
            .filter(|&&i| (c.gpu_v[i] - k.gpu_v[i]).abs() > 0.5)
            .count() as f32
            / idx.len().max(1) as f32;
        let mean_vs_correct = idx
            .iter()
            .map(|&i| (c.gpu_v[i] - k.gpu_v[i]).abs())
            .sum::<f32>()
            / idx.len().max(1) as f32;
        let whole = (0..c.gpu_v.len())
            .filter(|&i| (c.gpu_v[i] - k.gpu_v[i]).abs() > 0.5)
            .count() as f32
            / c.gpu_v.len() as f32;
        println!(
            "planar-cheap opacity {opacity}: receivers vs reference mismatch {:.5} mean|dV| {:.4}; receivers vs correct mismatch {vs_correct:.5} mean|dV| {mean_vs_correct:.4}; whole image vs correct mismatch {whole:.5}",
            cheap.fraction, k.mean_abs
        );
        // No double darkening: every umbra pixel the correct variant has (V = 0) is
        // 1 − opacity in the cheap one, once, where the sphere's and the cube's shadows overlap too.
        let umbra: Vec<f32> = idx
            .iter()
            .filter(|&&i| c.gpu_v[i] < 0.01)
            .map(|&i| k.gpu_v[i])
            .collect();
        assert!(umbra.len() > 200, "{} umbra pixels", umbra.len());
        let want = 1.0 - opacity;
        let worst = umbra.iter().map(|v| (v - want).abs()).fold(0.0, f32::max);
        assert!(
            worst < 0.02,
            "opacity {opacity}: umbra V off by {worst} from {want}"
        );
    }
}
