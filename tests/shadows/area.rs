//! Shadowed area lights (`RectLight`, `DiskLight`) against the reference, through both paths:
//! `Raytraced` (rays to stratified points of the emitter, the screen-space mask) and the PCSS
//! fallback a frame gets with `ShadowConfig::raytracing = false` (a shadow map from the
//! emitter's centre, PCSS sized by its extent).
//!
//! Stage: a floor, a cube on it and a slab floating over it, under a 1 × 0.5 m rectangle
//! (or a disk of the same area) 2.4 m up, tilted: wide penumbrae that widen away from the
//! contact. The reference casts 64 rays per pixel to stratified points of the emitter
//! (`reference::area_shadow`: V and the radiance-weighted V_w from the same points). Metrics:
//! `metrics::visibility_mismatch_against` — the fraction of receiver pixels (silhouettes ±1 px
//! and unlit pixels left out) with |V_gpu − V_ref| > 0.5 and the mean |ΔV| — and the mean
//! |ΔV| over the penumbra (0.05 < V_ref < 0.95). Bounds sit above the values measured on
//! lavapipe, written next to each.

use antumbra::light::{AreaIntensity, DiskLight, RectLight};
use antumbra::metrics::{SceneMismatch, visibility_mismatch_against};
use antumbra::reference::{ReferenceImage, ReferenceScene};
use antumbra::render::RenderMode;

use super::*;

const AREA_SIZE: UVec2 = UVec2::new(160, 120);
/// Reference rays per pixel (points of the emitter).
const REFERENCE_RAYS: u32 = 64;

/// `Raytraced`, 16 rays, every mode: (mismatch fraction, mean |ΔV| over the penumbra).
/// Measured (lavapipe, every mode the same): rect 0 / 0.0264, disk 0 / 0.0326.
const RAYTRACED_LIMITS: (f32, f32) = (0.002, 0.045);
/// The PCSS fallback (1024² map, 16 + 16 taps), every mode: measured rect 0.0038 / 0.0651,
/// disk 0.0038 / 0.0388. (The control measures 0.018 / 0.22 raytraced, 0.023 / 0.25 PCSS.)
const PCSS_LIMITS: (f32, f32) = (0.008, 0.09);

fn raytraced(rays: u32, denoise: bool) -> ShadowSettings {
    ShadowSettings {
        technique: ShadowTechnique::Raytraced { rays, denoise },
        ..Default::default()
    }
}

/// The stage under a rectangle (`disk`: a disk of the same area), shadowed with `settings`.
/// Returns the world, its schedule and the slab (the control moves it).
fn stage(disk: bool, settings: ShadowSettings) -> (World, Schedule, Entity) {
    let (mut world, schedule) = world(AREA_SIZE);
    spawn_mesh(
        &mut world,
        primitives::plane(12.0, 12.0),
        lambert(0.7),
        Transform::default(),
    );
    spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::splat(0.5)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(0.75, 0.25, 0.25)),
    );
    let slab = spawn_mesh(
        &mut world,
        primitives::cuboid(Vec3::new(1.4, 0.1, 1.0)),
        lambert(0.5),
        Transform::from_translation(Vec3::new(-0.7, 0.7, -0.3)),
    );
    world.spawn((
        Camera {
            exposure: Exposure::Ev100(5.0),
            ..Default::default()
        },
        Transform::looking_at(
            Vec3::new(0.0, 3.4, 3.6),
            Vec3::new(-0.1, 0.2, -0.2),
            Vec3::Y,
        ),
    ));
    let at = Transform::looking_at(Vec3::new(0.2, 2.4, 0.3), Vec3::new(0.0, 0.0, -0.2), Vec3::X);
    let intensity = AreaIntensity::Lumens(6000.0);
    if disk {
        world.spawn((
            DiskLight {
                intensity,
                radius_m: (0.5 / std::f32::consts::PI).sqrt(),
                range_m: 12.0,
                ..Default::default()
            },
            at,
            settings,
        ));
    } else {
        world.spawn((
            RectLight {
                intensity,
                width_m: 1.0,
                height_m: 0.5,
                range_m: 12.0,
                ..Default::default()
            },
            at,
            settings,
        ));
    }
    (world, schedule, slab)
}

fn reference_of(world: &mut World, schedule: &mut Schedule) -> (ReferenceScene, ReferenceImage) {
    schedule.run(world);
    let scene = ReferenceScene::from_world(world).expect("reference scene");
    let image = reference::trace(
        &scene,
        &ReferenceOptions {
            width: AREA_SIZE.x,
            height: AREA_SIZE.y,
            samples_per_light: REFERENCE_RAYS,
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
    reference: &(ReferenceScene, ReferenceImage),
) -> SceneMismatch {
    r.set_mode(mode);
    let mut run = |w: &mut World| schedule.run(w);
    let m = visibility_mismatch_against(r, world, &mut run, &reference.0, &reference.1)
        .expect("measured");
    r.set_mode(RenderMode::Forward);
    m
}

/// (mean |ΔV| over the penumbra, its pixel count, the umbra's pixel count).
fn penumbra(m: &SceneMismatch) -> (f32, usize, usize) {
    let l = &m.lights[0];
    let compared = || (0..l.compared.len()).filter(|&i| l.compared[i]);
    let idx: Vec<usize> = compared()
        .filter(|&i| (0.05..0.95).contains(&l.reference_v[i]))
        .collect();
    let umbra = compared().filter(|&i| l.reference_v[i] <= 0.05).count();
    let mean = idx
        .iter()
        .map(|&i| (l.gpu_v[i] - l.reference_v[i]).abs())
        .sum::<f32>()
        / idx.len().max(1) as f32;
    (mean, idx.len(), umbra)
}

/// Prints the measurement and checks it against `limits` (mismatch, penumbra mean |ΔV|);
/// `Err` says which bound failed.
fn check(name: &str, m: &SceneMismatch, limits: (f32, f32)) -> Result<(), String> {
    let (pen, pen_px, umbra) = penumbra(m);
    let l = &m.lights[0];
    println!(
        "area shadow {name}: technique={} visibility_mismatch={:.5} mean|dV| {:.4} penumbra {pen:.4} ({pen_px} px, umbra {umbra} px, {} compared)",
        l.technique, m.fraction, l.mean_abs, m.pixels
    );
    assert!(m.pixels > 3000, "{name}: {} pixels compared", m.pixels);
    assert!(
        pen_px > 300 && umbra > 50,
        "{name}: a penumbra and an umbra to get right ({pen_px}, {umbra} px)"
    );
    if m.fraction > limits.0 {
        return Err(format!("{name}: mismatch {} > {}", m.fraction, limits.0));
    }
    if pen > limits.1 {
        return Err(format!("{name}: penumbra |dV| {pen} > {}", limits.1));
    }
    Ok(())
}

fn modes() -> impl Iterator<Item = RenderMode> {
    RenderMode::ALL
        .iter()
        .copied()
        .filter(|m| *m != RenderMode::Auto)
}

/// Rectangle and disk, `Raytraced` with 16 rays, in every render mode (the mask path), then
/// the same frames with ray tracing off: the PCSS fallback, in every mode.
#[test]
fn area_light_shadows_match_the_reference_raytraced_and_pcss_in_every_mode() {
    for disk in [false, true] {
        let shape = if disk { "disk" } else { "rect" };
        let (mut world, mut schedule, _) = stage(disk, raytraced(16, false));
        let reference = reference_of(&mut world, &mut schedule);
        let mut r = renderer();
        for mode in modes() {
            let m = measure(&mut r, &mut world, &mut schedule, mode, &reference);
            check(&format!("{shape} raytraced16 {mode}"), &m, RAYTRACED_LIMITS).unwrap();
        }
        world.resource_mut::<ShadowConfig>().raytracing = false;
        for mode in modes() {
            let m = measure(&mut r, &mut world, &mut schedule, mode, &reference);
            let frame = world.resource::<FrameShadows>();
            assert!(
                matches!(
                    frame.lights[0].technique,
                    ShadowTechnique::Pcss { light_size, .. } if light_size > 0.3
                ),
                "{shape}: the fallback is PCSS sized by the emitter: {:?}",
                frame.lights[0].technique
            );
            check(&format!("{shape} pcss-fallback {mode}"), &m, PCSS_LIMITS).unwrap();
        }
        world.resource_mut::<ShadowConfig>().raytracing = true;
    }
}

/// Rays 1, 4, 16 with and without the denoiser (Forward, the rectangle): the penumbra's
/// error falls with the ray count and the denoiser lowers it at 4 rays; one ray is the hard
/// shadow of the centre. Measured (lavapipe), penumbra mean |ΔV| (mismatch): 1 ray 0.270
/// (0.0043), 4 rays 0.103 (0), 4 denoised 0.039 (0), 16 rays 0.026 (0), 16 denoised 0.038 (0;
/// the filter blurs what 16 rays already resolve); docs/area-lights.md "Shadows".
#[test]
fn raytraced_area_shadows_approach_the_reference_with_more_rays() {
    let (mut world, mut schedule, _) = stage(false, raytraced(4, false));
    let reference = reference_of(&mut world, &mut schedule);
    let light = world
        .query_filtered::<Entity, With<RectLight>>()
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
        let _ = check(
            &format!("rect rays {rays} denoise {denoise}"),
            &m,
            (1.0, 1.0),
        );
        penumbra(&m).0
    };
    let mut e = std::collections::HashMap::new();
    for rays in [1, 4, 16] {
        for denoise in [false, true] {
            e.insert((rays, denoise), error(&mut world, rays, denoise));
        }
    }
    assert!(e[&(16, false)] < e[&(4, false)], "{e:?}");
    assert!(e[&(4, false)] < e[&(1, false)], "{e:?}");
    assert!(
        e[&(4, true)] < e[&(4, false)],
        "the denoiser helps at 4 rays: {e:?}"
    );
}

/// The control: the slab moved 0.4 m after the reference was traced. The same measurement
/// must fail the raytraced and the PCSS bounds (the checks above can fail).
#[test]
fn area_shadow_check_fails_when_the_shadow_is_wrong() {
    let (mut world, mut schedule, slab) = stage(false, raytraced(16, false));
    let reference = reference_of(&mut world, &mut schedule);
    world.get_mut::<Transform>(slab).unwrap().translation.x += 0.4;
    let mut r = renderer();
    let m = measure(
        &mut r,
        &mut world,
        &mut schedule,
        RenderMode::Forward,
        &reference,
    );
    let result = check("control raytraced (slab moved)", &m, RAYTRACED_LIMITS);
    assert!(result.is_err(), "a wrong shadow passed");
    world.resource_mut::<ShadowConfig>().raytracing = false;
    let m = measure(
        &mut r,
        &mut world,
        &mut schedule,
        RenderMode::Forward,
        &reference,
    );
    let result = check("control pcss (slab moved)", &m, PCSS_LIMITS);
    assert!(result.is_err(), "a wrong shadow passed");
}

/// The split-sum approximation the GPU makes (`V · L`, the mask's unweighted V times the
/// unshadowed radiance) against the reference's `∫ V·L dA` (its radiance-weighted V_w): the
/// mean and p99 of |V − V_w| over the penumbra, on the reference alone.
#[test]
fn area_shadow_split_sum_error_is_small() {
    let (mut world, mut schedule, _) = stage(false, raytraced(16, false));
    let (_, image) = reference_of(&mut world, &mut schedule);
    let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mut errors: Vec<f32> = (0..image.radiance.len())
        .filter_map(|i| {
            let v = image.visibility[0][i];
            let unshadowed = lum(image.unshadowed[i]);
            if !(0.05..0.95).contains(&v) || unshadowed <= 1e-6 {
                return None;
            }
            Some((v - lum(image.radiance[i]) / unshadowed).abs())
        })
        .collect();
    errors.sort_by(f32::total_cmp);
    let mean = errors.iter().sum::<f32>() / errors.len().max(1) as f32;
    let p99 = errors[(errors.len() * 99 / 100).min(errors.len() - 1)];
    println!(
        "area split-sum |V - V_w| over {} penumbra px: mean {mean:.4} p99 {p99:.4}",
        errors.len()
    );
    assert!(errors.len() > 300);
    // Measured (lavapipe): mean 0.0198, p99 0.0516 over 444 px.
    assert!(mean < 0.03 && p99 < 0.08, "mean {mean} p99 {p99}");
}
