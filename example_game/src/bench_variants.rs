//! `bench variants`: what compiling a shader def out saves, per def, on this adapter.
//!
//! A 40 m floor filling a `--size` view (default 512×512) lit by 8 plain point lights, in
//! Forward. For each def, the frame is timed with the permutation the frame needs (`out`: the
//! def compiled out) and with the def's light kind forced on in `FrameLights::kinds` (`in`: the
//! code compiled in; no light uses it, so its branch — uniform across a pixel block, since every
//! pixel loops over the same light — is never taken). `in − out` is what the compiled variant
//! saves over a uniform branch. Order out, in, out: the two `out` medians' spread is the run's
//! noise. 5 warm-up frames, median of 30 timed from submit to idle. One line per def:
//! `variant def=NAME out_ms=… in_ms=… saved_pct=… noise_pct=…`.

use antumbra::light::{FrameLights, LightKinds};
use antumbra::prelude::*;
use antumbra::render::Renderer;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

use crate::args::BenchVariantsArgs;
use crate::bench::{median, offscreen_view};

const WARMUP: usize = 5;
const FRAMES: usize = 30;

/// Turns one def on in a frame's kinds without a light using it.
type Force = fn(&mut LightKinds);

/// (def name, how to force it on).
const DEFS: [(&str, Force); 3] = [
    ("LIGHT_SPOT", |k| k.spot = true),
    ("IES", |k| k.ies = true),
    ("COOKIE_CUBE", |k| k.cookie_cube = true),
];

fn world(size: UVec2) -> (World, Schedule) {
    let (mut world, schedule) = crate::bench_lights::floor_world(
        size,
        Material {
            base_color: Vec4::new(0.5, 0.5, 0.5, 1.0),
            roughness: 0.5,
            ..Default::default()
        },
    );
    for i in 0..8 {
        let a = i as f32 * std::f32::consts::TAU / 8.0;
        world.spawn((
            PointLight {
                intensity: LuminousIntensity::Candela(200.0),
                range_m: 100.0,
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(6.0 * a.cos(), 3.0, 6.0 * a.sin())),
        ));
    }
    (world, schedule)
}

/// Median frame ms with `force` applied to the frame's kinds (none: as extracted); checks the
/// permutation drawn has (or lacks) `def`.
fn time(
    renderer: &mut Renderer,
    size: UVec2,
    def: &str,
    force: Option<Force>,
) -> Result<f64, String> {
    let (mut world, mut schedule) = world(size);
    schedule.run(&mut world);
    if let Some(force) = force {
        force(&mut world.resource_mut::<FrameLights>().kinds);
    }
    let view = offscreen_view(renderer, size, "bench variants target");
    let mut wall = Vec::new();
    for i in 0..WARMUP + FRAMES {
        schedule.run(&mut world);
        let start = std::time::Instant::now();
        renderer
            .render_world(&mut world, &view, size.x, size.y)
            .map_err(|e| e.to_string())?;
        renderer.wait_idle();
        if i >= WARMUP {
            wall.push(start.elapsed().as_secs_f64() * 1e3);
        }
    }
    let key = world.resource::<FrameStats>().pipeline_key.clone();
    if key.contains(def) != force.is_some() {
        return Err(format!("{def}: the frame drew {key}"));
    }
    Ok(median(wall))
}

pub fn run(args: &BenchVariantsArgs) -> Result<(), String> {
    let size = args.size;
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!(
        "bench variants: adapter {} size {}x{} Forward, 8 point lights, warmup {WARMUP} frames {FRAMES} (medians)",
        renderer.adapter_name(),
        size.x,
        size.y
    );
    for (def, force) in DEFS {
        let out = time(&mut renderer, size, def, None)?;
        let within = time(&mut renderer, size, def, Some(force))?;
        let again = time(&mut renderer, size, def, None)?;
        let base = 0.5 * (out + again);
        println!(
            "variant def={def} out_ms={base:.2} in_ms={within:.2} saved_pct={:.1} noise_pct={:.1}",
            100.0 * (within - base) / within,
            100.0 * (out - again).abs() / base
        );
    }
    Ok(())
}
