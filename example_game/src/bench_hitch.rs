//! `bench hitch`: the frame on which a running scene first uses a feature, against its
//! steady frames.
//!
//! Per feature — `cookie` (a projected cookie on the spot), `ies` (an IES profile on a point
//! light), `shadowed-point` (shadows on a point light), `environment` (an evening-sky
//! environment light), `msaa` (4× MSAA switched on; skipped in a mode without MSAA) — a fresh renderer renders the base scene
//! (the many-lights floor with 16 point lights plus one plain spot: no shaping, no shadows, 1×)
//! for 5 warm-up frames; then the feature is added and each frame is timed wall-clock from
//! `render_world` to queue idle (whatever pipeline compilation the frame waits for included).
//! The renderer compiles in the background, as a game's (`Renderer::new`) does: a frame whose
//! exact pipelines are not ready draws with stand-ins (`render::pipeline_cache`); the CSV has
//! how many the first frame used (`first_fallbacks`) and the run's `fallback_frames`. `first_ms` is the frame on
//! which the feature first appears, `steady_ms` the median of the 10 frames after 3 more.
//! Prints one line per feature, `hitch feature=NAME first_ms=… steady_ms=…`, and writes
//! `bench_hitch.csv`. The target (#16) is first_ms ≤ 2 × steady_ms.

use std::io::Write;
use std::path::Path;

use antumbra::environment::Window;
use antumbra::environment::maps;
use antumbra::light::{
    Cookie, CookieKind, EnvironmentDiffuse, EnvironmentLight, LightProfile, ProfileIntensity,
};
use antumbra::prelude::*;
use antumbra::render::pipeline_cache::Compilation;
use antumbra::render::{RenderMode, Renderer};
use antumbra::stats::FrameStats;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

use crate::args::BenchHitchArgs;
use crate::bench::median;
use crate::setup::Game;

const WARMUP: usize = 5;
const SETTLE: usize = 3;
const STEADY: usize = 10;

/// The features `bench hitch` adds, in order.
pub const FEATURES: [&str; 5] = ["cookie", "ies", "shadowed-point", "environment", "msaa"];

fn assets() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../assets"))
}

/// The base scene: many_lights (16 point lights) plus one plain spot light.
fn base(size: UVec2) -> Result<Game, String> {
    let mut game = Game::many_lights(16, size)?;
    game.world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(400.0),
            range_m: 20.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 6.0, 2.0), Vec3::ZERO, Vec3::Y),
    ));
    Ok(game)
}

/// Adds `feature` to the running scene (or renderer).
fn add(feature: &str, game: &mut Game, renderer: &mut Renderer) -> Result<(), String> {
    let world = &mut game.world;
    match feature {
        "cookie" => {
            let cookie = Cookie::load(
                &assets().join("textures/cookie_window.png"),
                CookieKind::Projected,
            )
            .map_err(|e| e.to_string())?;
            let spot = world
                .query_filtered::<Entity, With<SpotLight>>()
                .iter(world)
                .next()
                .ok_or("no spot light")?;
            world.entity_mut(spot).insert(cookie);
        }
        "ies" | "shadowed-point" => {
            let point = world
                .query_filtered::<Entity, With<PointLight>>()
                .iter(world)
                .min()
                .ok_or("no point light")?;
            if feature == "ies" {
                let profile = LightProfile::load(
                    &assets().join("profiles/absolute_photometry_full360.ies"),
                    ProfileIntensity::PeakIsLightIntensity,
                )
                .map_err(|e| e.to_string())?;
                world.entity_mut(point).insert(profile);
            } else {
                world.entity_mut(point).insert(ShadowSettings::default());
            }
        }
        "environment" => {
            world.spawn(EnvironmentLight::new(
                &maps::dusk_sky(256, 128),
                Window::None,
                EnvironmentDiffuse::Sh9,
            ));
        }
        "msaa" => renderer.set_msaa(4).map_err(|e| e.to_string())?,
        other => return Err(format!("unknown feature {other}")),
    }
    Ok(())
}

/// Wall ms of one frame: `render_world` to queue idle. With `trace`, prints where it went:
/// the recording thread's ms (`render_world` returning), the GPU passes, and the pipelines
/// compiled and waited for during the frame.
fn frame_ms(
    renderer: &mut Renderer,
    game: &mut Game,
    view: &wgpu::TextureView,
    size: UVec2,
    trace: Option<&str>,
) -> Result<f64, String> {
    game.advance(1.0 / 60.0);
    let (compiled, waits) = (renderer.pipelines_compiled(), renderer.pipeline_waits());
    let start = std::time::Instant::now();
    renderer
        .render_world(&mut game.world, view, size.x, size.y)
        .map_err(|e| e.to_string())?;
    let cpu_ms = start.elapsed().as_secs_f64() * 1e3;
    let passes = renderer.wait_idle();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    if let Some(what) = trace {
        let passes: Vec<String> = passes
            .iter()
            .map(|(name, ms)| format!("{name}={ms:.1}"))
            .collect();
        println!(
            "trace {what}: wall_ms={ms:.1} record_ms={cpu_ms:.1} compiled={} waits={} fallbacks={} passes: {}",
            renderer.pipelines_compiled() - compiled,
            renderer.pipeline_waits() - waits,
            game.world.resource::<FrameStats>().fallback_pipelines,
            passes.join(" ")
        );
    }
    Ok(ms)
}

pub struct Hitch {
    pub feature: &'static str,
    pub first_ms: f64,
    pub steady_ms: f64,
    /// Stand-in pipelines the first frame drew with (`FrameStats::fallback_pipelines`).
    pub first_fallbacks: u32,
    /// Frames of the whole run drawn with a stand-in (`FrameStats::fallback_frames`).
    pub fallback_frames: u64,
}

/// The `hitch …` line of one feature (the format scripts read).
pub fn line(h: &Hitch) -> String {
    format!(
        "hitch feature={} first_ms={:.2} steady_ms={:.2}",
        h.feature, h.first_ms, h.steady_ms
    )
}

pub fn measure(
    feature: &'static str,
    size: UVec2,
    mode: RenderMode,
    trace: bool,
) -> Result<Hitch, String> {
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    // As a game's renderer: new variants compile off the frame (`render::pipeline_cache`).
    renderer.set_pipeline_compilation(Compilation::Background);
    renderer.set_mode(mode);
    let view = crate::bench::offscreen_view(&renderer, size, "bench hitch target");
    let mut game = base(size)?;
    let tr = |what: &'static str| trace.then_some(what);
    for i in 0..WARMUP {
        let what = if i + 1 == WARMUP {
            "last warm-up"
        } else {
            "warm-up"
        };
        frame_ms(&mut renderer, &mut game, &view, size, tr(what))?;
    }
    add(feature, &mut game, &mut renderer)?;
    let first_ms = frame_ms(&mut renderer, &mut game, &view, size, tr("first"))?;
    let first_fallbacks = game.world.resource::<FrameStats>().fallback_pipelines;
    for _ in 0..SETTLE {
        frame_ms(&mut renderer, &mut game, &view, size, tr("settle"))?;
    }
    let steady = (0..STEADY)
        .map(|i| {
            frame_ms(
                &mut renderer,
                &mut game,
                &view,
                size,
                if i == 0 { tr("steady") } else { None },
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Hitch {
        feature,
        first_ms,
        steady_ms: median(steady),
        first_fallbacks,
        fallback_frames: game.world.resource::<FrameStats>().fallback_frames,
    })
}

pub fn run(args: &BenchHitchArgs) -> Result<(), String> {
    let mode = args.mode.unwrap_or(RenderMode::Forward);
    let probe = Renderer::headless().map_err(|e| e.to_string())?;
    println!(
        "bench hitch: adapter {} mode {} size {}x{} warmup {WARMUP} steady {STEADY} (wall ms, render_world to idle)",
        probe.adapter_name(),
        mode.name(),
        args.size.x,
        args.size.y
    );
    drop(probe);
    let mut csv =
        String::from("feature,mode,first_ms,steady_ms,ratio,first_fallbacks,fallback_frames\n");
    for feature in FEATURES {
        if feature == "msaa" && !mode.supports_msaa() {
            println!("hitch feature=msaa skipped: {} has no MSAA", mode.name());
            continue;
        }
        if args.trace {
            println!("trace feature={feature}");
        }
        let h = measure(feature, args.size, mode, args.trace)?;
        println!("{}", line(&h));
        csv.push_str(&format!(
            "{},{},{:.3},{:.3},{:.3},{},{}\n",
            h.feature,
            mode.name(),
            h.first_ms,
            h.steady_ms,
            h.first_ms / h.steady_ms,
            h.first_fallbacks,
            h.fallback_frames
        ));
    }
    std::fs::File::create(&args.csv)
        .and_then(|mut f| f.write_all(csv.as_bytes()))
        .map_err(|e| format!("{}: {e}", args.csv.display()))?;
    println!("wrote {}", args.csv.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hitch_line_has_the_issue_format() {
        let h = Hitch {
            feature: "cookie",
            first_ms: 12.345,
            steady_ms: 6.0,
            first_fallbacks: 1,
            fallback_frames: 1,
        };
        assert_eq!(
            line(&h),
            "hitch feature=cookie first_ms=12.35 steady_ms=6.00"
        );
    }
}
