//! The lean `SHADOW_PCF_ONLY` build of shadow.inc.wgsl (gathered PCF, branch-free view choice,
//! dithered cascade blend) against the general build (kernel² bilinear compare taps, cascade
//! loop, linear blend), on the same maps: `Renderer::set_shadow_lean`.

use super::*;
use antumbra::render::RenderMode;

/// Mean and largest |ΔL| / mean L between two HDR images.
fn relative_difference(a: &HdrImage, b: &HdrImage) -> (f32, f32) {
    let lum = |c: &[f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
    let mean: f32 = a.rgb.iter().map(lum).sum::<f32>() / a.rgb.len() as f32;
    let diffs: Vec<f32> = a
        .rgb
        .iter()
        .zip(&b.rgb)
        .map(|(x, y)| (lum(x) - lum(y)).abs() / mean.max(1e-12))
        .collect();
    let avg = diffs.iter().sum::<f32>() / diffs.len() as f32;
    (avg, diffs.iter().copied().fold(0.0, f32::max))
}

/// Gathered PCF = the tap-by-tap kernel (a 5×5 kernel: 9 gathers for 25 taps). Measured on
/// lavapipe (2026-12), mean / largest |ΔL| relative to the mean luminance, 128×128: spot
/// k=3 0.00000 / 0.0000, k=5 0.00000 / 0.0000 (identical images); point k=3 0.00000 /
/// 0.0002, k=5 0.00000 / 0.0024 (cube-face edges); directional (dithered instead of linear
/// cascade blend, in the blend bands only) k=3 0.00001 / 0.0096, k=5 0.00039 / 0.0551.
/// Limits: spot and point mean 0.0005 and largest 0.02; directional mean 0.002.
#[test]
fn cheap_pcf_matches_the_tap_by_tap_kernel() {
    for kind in ["spot", "point", "directional"] {
        for kernel in [3, 5] {
            let settings = ShadowSettings {
                technique: ShadowTechnique::Pcf { kernel },
                ..Default::default()
            };
            let (mut world, mut schedule, _, _) = sphere_over_plane(kind, settings);
            let mut r = renderer();
            r.set_shadow_lean(true);
            let lean = frame(&mut r, &mut world, &mut schedule);
            r.set_shadow_lean(false);
            let general = frame(&mut r, &mut world, &mut schedule);
            r.set_shadow_lean(true);
            let (mean, max) = relative_difference(&lean, &general);
            println!("lean vs general PCF: {kind} k={kernel} mean {mean:.5} max {max:.4}");
            if kind == "directional" {
                assert!(mean <= 0.002, "{kind} k={kernel}: mean {mean}");
            } else {
                assert!(
                    mean <= 0.0005 && max <= 0.02,
                    "{kind} k={kernel}: {mean} {max}"
                );
            }
        }
    }
}

/// One frame of `world` in `mode` (as `frame`, which renders Forward), read back as HDR.
fn frame_in(
    r: &mut Renderer,
    world: &mut World,
    schedule: &mut Schedule,
    mode: RenderMode,
) -> HdrImage {
    schedule.run(world);
    r.set_mode(mode);
    r.render_world_to_image(world, SIZE.x, SIZE.y)
        .expect("render");
    r.read_hdr().expect("hdr readback")
}

/// Forward's and Clustered's deferred light loops (`SHADOW_DEFER`: shadowed lights looked up
/// only where they light the pixel) against the loops that look every shadowed light up at
/// every pixel, on the sphere over a plane under a shadowed spot, point and sun together (so
/// the deferred loop is chosen). The same lights and lookups, only summed in another order.
/// Measured on lavapipe (2026-12), mean / largest |ΔL| relative to the mean luminance,
/// 128×128: Forward lean 0.00000 / 0.0000, general 0.00000 / 0.0000; Clustered the same
/// (2026-12-25). Limits 1e-5 / 1e-3.
#[test]
fn deferred_light_loop_matches_the_plain_one() {
    for (mode, lean) in [
        (RenderMode::Forward, true),
        (RenderMode::Forward, false),
        (RenderMode::Clustered, true),
        (RenderMode::Clustered, false),
    ] {
        let (mut world, mut schedule, _, _) = sphere_over_plane("spot", pcf());
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Lumens(6000.0),
                range_m: 10.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(-1.5, 3.0, 1.5)),
            pcf(),
        ));
        world.spawn((
            DirectionalLight {
                illuminance_lux: 100.0,
                ..Default::default()
            },
            Transform::looking_at(Vec3::new(2.0, 3.0, 1.0), Vec3::ZERO, Vec3::Y),
            pcf(),
        ));
        let mut r = renderer();
        r.set_shadow_lean(lean);
        r.set_shadow_defer(true);
        let deferred = frame_in(&mut r, &mut world, &mut schedule, mode);
        let key = world.resource::<FrameStats>().pipeline_key.clone();
        let forward = mode == RenderMode::Forward;
        let want = if forward { "+shadows+defer" } else { "+defer" };
        assert!(key.ends_with(want), "{mode:?} lean {lean}: {key}");
        r.set_shadow_defer(false);
        let plain = frame_in(&mut r, &mut world, &mut schedule, mode);
        let key = world.resource::<FrameStats>().pipeline_key.clone();
        let plain_key = !key.contains("defer") && (!forward || key.ends_with("+shadows"));
        assert!(plain_key, "{mode:?} lean {lean}: {key}");
        r.set_shadow_defer(true);
        r.set_shadow_lean(true);
        let (mean, max) = relative_difference(&deferred, &plain);
        println!("deferred vs plain light loop: {mode:?} lean {lean} mean {mean:.5} max {max:.4}");
        assert!(
            mean <= 1e-5 && max <= 1e-3,
            "{mode:?} lean {lean}: {mean} {max}"
        );
    }
}
