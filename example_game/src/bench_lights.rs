//! `bench lights`: cost per shaded pixel of each light-shaping option and of the environment
//! light's diffuse modes, and each approximation's error, printed as a table.
//!
//! Every case is a 40 m Lambertian floor filling a `--size` view (default 512×512) lit by one
//! light (or the environment), rendered in Forward: 5 warm-up frames, then the median of 30
//! frames timed from submit to the queue being idle. "ns/px" is frame time / pixels; "extra"
//! is the difference to the plain light of the same kind (the option's own cost). The plain
//! spot is timed first and last (A … A): the spread of the two is the run's noise, and a
//! scene without shaping runs the very same shader as before this feature existed (the
//! permutation has no trace of it; see `render::shaping`). Errors: the GPU image against the
//! CPU reference at 64×64 (same functions: the mirror error), and for the environment modes
//! the irradiance against the exact cosine convolution over 4096 normals (the approximation).

use antumbra::environment::{self, Window};
use antumbra::light::shaping::{CookieImage, CookieKind};
use antumbra::light::{
    Cookie, EnvironmentDiffuse, EnvironmentLight, LightProfile, ProfileIntensity,
};
use antumbra::mesh::primitives;
use antumbra::photometry::{IesFile, IesNormalization, IesProfile};
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::Renderer;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

use crate::args::BenchLightsArgs;
use crate::bench::{median, offscreen_view};

const WARMUP: usize = 5;
const FRAMES: usize = 30;

#[derive(Clone, Copy, PartialEq)]
enum Case {
    Spot,
    SpotCookie,
    SpotIes,
    Point,
    PointCubeCookie,
    Env(EnvironmentDiffuse),
    /// A baked 4×3×4 volume over the floor (per-pixel trilinear of 8 SH9 probes).
    Volume,
}

impl Case {
    fn name(self) -> &'static str {
        match self {
            Case::Spot => "plain spot",
            Case::SpotCookie => "spot + cookie",
            Case::SpotIes => "spot + IES",
            Case::Point => "plain point",
            Case::PointCubeCookie => "point + cube cookie",
            Case::Env(EnvironmentDiffuse::Sh9) => "SH9 environment",
            Case::Env(EnvironmentDiffuse::IrradianceMap) => "exact irradiance map",
            Case::Env(EnvironmentDiffuse::Ambient) => "ambient constant",
            Case::Volume => "irradiance volume",
        }
    }
}

fn checker(kind: CookieKind) -> Cookie {
    let layers = if kind == CookieKind::Cube { 6 } else { 1 };
    let layer = |l: u32| {
        let texels = (0..64 * 64)
            .map(|i: u32| {
                let on = ((i % 64) / 8 + (i / 64) / 8 + l).is_multiple_of(2);
                if on {
                    Vec4::new(1.0, 0.9, 0.6, 1.0)
                } else {
                    Vec4::new(0.1, 0.2, 0.5, 1.0)
                }
            })
            .collect();
        (64, 64, texels)
    };
    let all: Vec<_> = (0..layers).map(layer).collect();
    Cookie::new(CookieImage::from_layers(kind, &all).expect("checker cookie"))
}

/// The benches' floor scene: the plugin, a 40 m plane of `floor`, and a camera 10 m above
/// it looking straight down (90° field of view, exposure 0.01: the sky's bounce light reaches
/// ~10⁵ nits, which keeps the f16 HDR target below 65504).
pub fn floor_world(size: UVec2, floor: Material) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    add_plugin(&mut world, &mut schedule);
    world.insert_resource(ViewportSize(size));
    let mesh = world
        .resource_mut::<MeshStore>()
        .add(primitives::plane(40.0, 40.0));
    world.spawn((antumbra::mesh::Mesh3d(mesh), floor, Transform::default()));
    world.spawn((
        Camera {
            fov_y_rad: 90f32.to_radians(),
            near_m: 0.1,
            exposure: Exposure::Multiplier(0.01),
            active: true,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 10.0, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
    (world, schedule)
}

type Volume = (antumbra::irradiance::IrradianceVolume, Transform);

fn world(
    case: Case,
    size: UVec2,
    profile: &IesProfile,
    env: &EnvironmentLight,
    volume: &Volume,
) -> (World, Schedule) {
    let (mut world, schedule) = floor_world(
        size,
        Material {
            base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
            metallic: 0.0,
            roughness: 1.0,
            reflectance: 0.0,
            ..Default::default()
        },
    );
    let down = Transform::looking_at(Vec3::new(0.0, 4.0, 0.0), Vec3::ZERO, Vec3::NEG_Z);
    let spot = SpotLight {
        intensity: LuminousIntensity::Candela(500.0),
        range_m: 100.0,
        inner_angle_rad: 80f32.to_radians(),
        outer_angle_rad: 85f32.to_radians(),
        ..Default::default()
    };
    let point = PointLight {
        intensity: LuminousIntensity::Candela(500.0),
        range_m: 100.0,
        ..Default::default()
    };
    match case {
        Case::Spot => {
            world.spawn((spot, down));
        }
        Case::SpotCookie => {
            world.spawn((spot, down, checker(CookieKind::Projected)));
        }
        Case::SpotIes => {
            world.spawn((
                spot,
                down,
                LightProfile::new(profile.clone(), ProfileIntensity::FromFile),
            ));
        }
        Case::Point => {
            world.spawn((point, down));
        }
        Case::PointCubeCookie => {
            world.spawn((point, down, checker(CookieKind::Cube)));
        }
        Case::Env(mode) => {
            world.spawn(EnvironmentLight {
                diffuse: mode,
                ..env.clone()
            });
        }
        Case::Volume => {
            world.spawn(volume.clone());
        }
    }
    (world, schedule)
}

fn time(renderer: &mut Renderer, world: &mut World, schedule: &mut Schedule, size: UVec2) -> f64 {
    let view = offscreen_view(renderer, size, "bench lights target");
    let mut wall = Vec::new();
    for i in 0..WARMUP + FRAMES {
        schedule.run(world);
        let start = std::time::Instant::now();
        if let Err(e) = renderer.render_world(world, &view, size.x, size.y) {
            eprintln!("render failed: {e}");
            break;
        }
        renderer.wait_idle();
        if i >= WARMUP {
            wall.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    median(wall)
}

/// GPU vs reference at 64×64: (p99, max) of |difference| / peak over the image.
fn mirror_error(
    renderer: &mut Renderer,
    case: Case,
    profile: &IesProfile,
    env: &EnvironmentLight,
    volume: &Volume,
) -> (f32, f32) {
    let nan = (f32::NAN, f32::NAN);
    let size = UVec2::new(64, 64);
    let (mut world, mut schedule) = world(case, size, profile, env, volume);
    schedule.run(&mut world);
    if renderer
        .render_world_to_image(&mut world, size.x, size.y)
        .is_err()
    {
        return nan;
    }
    let Ok(gpu) = renderer.read_hdr() else {
        return nan;
    };
    let options = ReferenceOptions {
        width: 64,
        height: 64,
        samples_per_light: 1,
        shadows: false,
    };
    let Ok(cpu) = reference::render_world(&mut world, &options) else {
        return nan;
    };
    let peak = cpu
        .radiance
        .iter()
        .map(|c| c[0].max(c[1]).max(c[2]))
        .fold(0.0f32, f32::max);
    let mut errs: Vec<f32> = gpu
        .rgb
        .iter()
        .zip(&cpu.radiance)
        .map(|(a, b)| (0..3).map(|c| (a[c] - b[c]).abs()).fold(0.0, f32::max) / peak.max(1e-12))
        .collect();
    errs.sort_by(f32::total_cmp);
    (errs[errs.len() * 99 / 100], errs[errs.len() - 1])
}

pub fn run(args: &BenchLightsArgs) -> Result<(), String> {
    let size = args.size;
    let pixels = (size.x * size.y) as f64;
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    let ies_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/profiles/bilateral_2019_lambert.ies");
    let file = IesFile::load(&ies_path).map_err(|e| e.to_string())?;
    let profile = IesProfile::new(&file, IesNormalization::None).map_err(|e| e.to_string())?;
    let map = environment::maps::sky_gradient_sun(128, 64);
    let env = EnvironmentLight::new(&map, Window::None, EnvironmentDiffuse::Sh9);
    // The approximation errors vs the exact convolution of the full map.
    let normals = environment::fibonacci_sphere(4096);
    let exact = environment::exact_irradiance(&map, &normals);
    let approx_error = |mode: EnvironmentDiffuse| {
        let peak = exact.iter().map(|e| e.max_element()).fold(0.0f32, f32::max);
        let errs: Vec<f32> = normals
            .iter()
            .zip(&exact)
            .map(|(n, e)| (env.data.irradiance(mode, *n) - *e).abs().max_element() / peak)
            .collect();
        (
            errs.iter().sum::<f32>() / errs.len() as f32,
            errs.iter().fold(0.0f32, |a, b| a.max(*b)),
        )
    };
    let volume = bake_bench_volume(&env)?;
    println!(
        "bench lights: adapter {} size {}x{} Forward, warmup {WARMUP} frames {FRAMES} (medians)",
        renderer.adapter_name(),
        size.x,
        size.y
    );
    println!(
        "{:<22} {:>9} {:>8} {:>9} {:>17} {:>22}",
        "case", "frame ms", "ns/px", "extra ns", "GPU-ref p99/max", "approx. vs exact E"
    );
    let cases = [
        Case::Spot,
        Case::SpotCookie,
        Case::SpotIes,
        Case::Point,
        Case::PointCubeCookie,
        Case::Env(EnvironmentDiffuse::Ambient),
        Case::Env(EnvironmentDiffuse::Sh9),
        Case::Env(EnvironmentDiffuse::IrradianceMap),
        Case::Volume,
        Case::Spot,
    ];
    let (mut spot_ms, mut point_ms, mut ambient_ms) = (f64::NAN, f64::NAN, f64::NAN);
    let mut first_spot = None;
    for case in cases {
        let (mut world, mut schedule) = world(case, size, &profile, &env, &volume);
        let ms = time(&mut renderer, &mut world, &mut schedule, size);
        let base = match case {
            Case::Spot => {
                spot_ms = ms;
                ms
            }
            Case::Point => {
                point_ms = ms;
                ms
            }
            Case::SpotCookie | Case::SpotIes => spot_ms,
            Case::PointCubeCookie => point_ms,
            Case::Env(EnvironmentDiffuse::Ambient) => {
                ambient_ms = ms;
                ms
            }
            Case::Env(_) | Case::Volume => ambient_ms,
        };
        let mirror = mirror_error(&mut renderer, case, &profile, &env, &volume);
        let approx = match case {
            Case::Env(mode) => {
                let (mean, max) = approx_error(mode);
                format!("mean {mean:.4} max {max:.4}")
            }
            _ => "-".into(),
        };
        let extra = if base.is_nan() {
            f64::NAN
        } else {
            (ms - base) * 1e6 / pixels
        };
        println!(
            "{:<22} {:>9.3} {:>8.2} {:>9.2} {:>8.5}/{:<8.5} {:>22}",
            case.name(),
            ms,
            ms * 1e6 / pixels,
            extra,
            mirror.0,
            mirror.1,
            approx
        );
        if case == Case::Spot {
            match first_spot {
                None => first_spot = Some(ms),
                Some(a) => println!(
                    "plain spot first vs last run: {a:.3} / {ms:.3} ms ({:+.1} %)",
                    (ms / a - 1.0) * 100.0
                ),
            }
        }
    }
    println!(
        "(environment modes and the volume: 'extra' is relative to the ambient constant; errors are of the peak)"
    );
    layout_cost_row(&mut renderer, size, &profile, &env, &volume)?;
    spacing_table(&env)
}

/// A scene without shaping (the plain spot) on this renderer, whose frame layout holds the
/// shaping bindings 3–9 (placeholders), against a renderer whose layout lacks them — the
/// frame layout before light shaping existed; the shaders are the same either way (the
/// permutation declares nothing). Interleaved A B A B A B in one run; prints the ratio of the
/// medians (the bound: within ±5 %).
fn layout_cost_row(
    renderer: &mut Renderer,
    size: UVec2,
    profile: &IesProfile,
    env: &EnvironmentLight,
    volume: &Volume,
) -> Result<(), String> {
    let mut bare = Renderer::headless_without_shaping_bindings().map_err(|e| e.to_string())?;
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for _ in 0..3 {
        for (r, out) in [(&mut *renderer, &mut with), (&mut bare, &mut without)] {
            let (mut world, mut schedule) = world(Case::Spot, size, profile, env, volume);
            out.push(time(r, &mut world, &mut schedule, size));
        }
    }
    let errors = bare
        .validation_errors()
        .lock()
        .map(|v| v.len())
        .unwrap_or(0);
    let (a, b) = (median(with), median(without));
    println!(
        "plain scene, frame layout with vs without shaping bindings 3-9: {a:.3} / {b:.3} ms, ratio {:.3} ({} validation errors without)",
        a / b,
        errors
    );
    Ok(())
}

/// The volume scene for accuracy and bake cost: the floor, a white wall and a spot lighting
/// it, under the sky (an 8 × 3 × 8 m box of probes around them).
fn gi_scene(env: &EnvironmentLight) -> Result<antumbra::reference::ReferenceScene, String> {
    let (mut world, mut schedule) = world(
        Case::Env(EnvironmentDiffuse::Sh9),
        UVec2::new(64, 64),
        &flat_profile(),
        env,
        &Default::default(),
    );
    let mesh = world
        .resource_mut::<MeshStore>()
        .add(primitives::cuboid(Vec3::new(0.2, 3.0, 6.0)));
    world.spawn((
        antumbra::mesh::Mesh3d(mesh),
        Material {
            base_color: Vec4::new(0.9, 0.9, 0.9, 1.0),
            roughness: 1.0,
            reflectance: 0.0,
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(2.0, 1.5, 0.0)),
    ));
    world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(3000.0),
            range_m: 100.0,
            inner_angle_rad: 20f32.to_radians(),
            outer_angle_rad: 25f32.to_radians(),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(-2.0, 2.0, 0.0), Vec3::new(2.0, 1.5, 0.0), Vec3::Y),
    ));
    schedule.run(&mut world);
    antumbra::reference::ReferenceScene::from_world(&mut world).map_err(|e| e.to_string())
}

fn flat_profile() -> IesProfile {
    let text =
        "IES:LM-63-2002\nTILT=NONE\n1 -1 1.0 2 1 1 2 0.1 0.1 0.0\n1.0 1.0 10.0\n0 90\n0\n1 1\n";
    let file = IesFile::parse(text.as_bytes(), "flat.ies").expect("inline ies");
    IesProfile::new(&file, IesNormalization::None).expect("profile")
}

fn volume_transform() -> Transform {
    Transform::from_translation(Vec3::new(0.0, 1.5, 0.0)).with_scale(Vec3::new(8.0, 3.0, 8.0))
}

/// Bakes the benchmark's volume with a progress bar and reports its cost per probe.
fn bake_bench_volume(env: &EnvironmentLight) -> Result<Volume, String> {
    use antumbra::irradiance::IrradianceVolume;
    use antumbra::reference::bake;
    let scene = gi_scene(env)?;
    let res = glam::UVec3::new(4, 3, 4);
    let bar = indicatif::ProgressBar::new((res.x * res.y * res.z) as u64);
    bar.set_message("baking irradiance volume");
    let (probes, report) = bake::bake_volume(
        &scene,
        volume_transform().to_affine().into(),
        res,
        bake::BakeOptions::default(),
        &|done, _| bar.set_position(done as u64),
    );
    bar.finish_and_clear();
    println!(
        "bake: {} probes x {} rays in {:.2} s = {:.2} ms per probe (reference, {} threads)",
        report.probes,
        report.rays / report.probes.max(1) as u64,
        report.seconds,
        report.ms_per_probe(),
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    );
    Ok((
        IrradianceVolume::default().with_probes(probes),
        volume_transform(),
    ))
}

/// Irradiance from volumes of several probe spacings vs probes baked directly at the same
/// points (both from the reference), mean and max relative to the mean exact value.
fn spacing_table(env: &EnvironmentLight) -> Result<(), String> {
    use antumbra::irradiance::{FrameVolumes, IrradianceVolume};
    use antumbra::reference::bake;
    let scene = gi_scene(env)?;
    let bvh = antumbra::reference::SceneBvh::build(&scene.triangles);
    let options = ReferenceOptions {
        samples_per_light: 4,
        ..Default::default()
    };
    let dirs = environment::fibonacci_sphere(256);
    let mut rng = antumbra::reference::Pcg32::new(7);
    // Points on the floor and in the air inside the box; normals up and sideways.
    let points: Vec<(Vec3, Vec3)> = (0..48)
        .map(|i| {
            let y = if i % 2 == 0 {
                0.02
            } else {
                0.3 + 2.0 * rng.next_f32()
            };
            let p = Vec3::new(rng.next_f32() * 7.0 - 3.5, y, rng.next_f32() * 7.0 - 3.5);
            let n = if i % 3 == 0 { Vec3::X } else { Vec3::Y };
            (p, n)
        })
        .collect();
    let exact: Vec<Vec3> = points
        .iter()
        .enumerate()
        .map(|(i, (p, n))| {
            bake::bake_probe(
                &scene,
                &bvh,
                *p + *n * 0.01,
                &dirs,
                &options,
                10_000 + i as u32,
            )
            .irradiance(*n)
        })
        .collect();
    let mean_exact = exact.iter().map(|e| e.y).sum::<f32>() / exact.len() as f32;
    println!(
        "irradiance volume accuracy vs probe spacing (8 x 3 x 8 m box, {} points, 256 rays/probe, error / mean E):",
        points.len()
    );
    println!(
        "{:>10} {:>8} {:>10} {:>10} {:>10}",
        "spacing m", "probes", "bake ms", "mean err", "max err"
    );
    for n in [2u32, 3, 5, 9] {
        let res = glam::UVec3::new(n, n.div_ceil(2).max(2), n);
        let (probes, report) = bake::bake_volume(
            &scene,
            volume_transform().to_affine().into(),
            res,
            bake::BakeOptions::default(),
            &|_, _| {},
        );
        let v = IrradianceVolume {
            normal_offset_m: 0.0,
            ..Default::default()
        }
        .with_probes(probes);
        let e = bevy_ecs::entity::Entity::from_raw_u32(1).expect("entity");
        let gt = GlobalTransform(volume_transform().to_affine());
        let f = FrameVolumes::collect(vec![(e, v, gt)]);
        let errs: Vec<f32> = points
            .iter()
            .zip(&exact)
            .map(|((p, n), x)| {
                (f.irradiance(*p, *n).unwrap_or(Vec3::ZERO).y - x.y).abs() / mean_exact
            })
            .collect();
        println!(
            "{:>10.2} {:>8} {:>10.1} {:>10.4} {:>10.4}",
            8.0 / (n - 1) as f32,
            report.probes,
            report.seconds * 1e3,
            errs.iter().sum::<f32>() / errs.len() as f32,
            errs.iter().fold(0.0f32, |a, b| a.max(*b))
        );
    }
    Ok(())
}
