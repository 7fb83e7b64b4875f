//! `bench shadows --scene planar`: planar shadows (correct and cheap) against shadow maps
//! (hard, PCF 3×3) on assets/scenes/planar.ron (a floor and a platform as planar receivers,
//! four casters, a sun, a spot and a point light, all shadowed by the technique under test).
//!
//! Per technique, one line: the error (`metrics::visibility_mismatch` at `ERROR_SIZE`,
//! reference with one ray per light: the lights have no size, so hard shadows are exact),
//! then at `TIME_SIZE` with static caching off the median GPU ms of the frame, of the shadow passes (`shadows`,
//! `moments`, `planar depth`, `planar shadow`, `planar shadow cheap`) and of the mode's
//! lighting pass, with the same frame's shadows-off numbers (same run, same renderer).
//! `--quick`: 2 warm-up + 5 frames, else 3 + 15; `--mode`: the render mode (default forward).

use std::path::Path;

use antumbra::metrics;
use antumbra::render::{RenderMode, Renderer};
use antumbra::shadow::{ShadowConfig, ShadowSettings, technique_by_name};
use glam::UVec2;

use crate::args::BenchShadowsArgs;
use crate::bench_shadowed::{lighting_pass, time_frames};
use crate::bench_shadows::{TIME_SIZE, set_all};
use crate::setup::Game;

const ERROR_SIZE: UVec2 = UVec2::new(192, 144);
const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../assets/scenes/planar.ron");
const SHADOW_PASSES: [&str; 5] = [
    "shadows",
    "moments",
    "planar depth",
    "planar shadow",
    "planar shadow cheap",
];

fn load(size: UVec2, technique: antumbra::shadow::ShadowTechnique) -> Result<Game, String> {
    let mut game = Game::load(Path::new(SCENE), size, false)?;
    let mut q = game.world.query::<&mut ShadowSettings>();
    for mut s in q.iter_mut(&mut game.world) {
        s.technique = technique;
    }
    Ok(game)
}

pub fn run(args: &BenchShadowsArgs) -> Result<(), String> {
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    let mode = args.mode.unwrap_or(RenderMode::Forward);
    r.set_mode(mode);
    let (warmup, frames) = if args.quick { (2, 5) } else { (3, 15) };
    println!(
        "bench shadows --scene planar: adapter {} mode {mode} error {}x{} timing {}x{}, {warmup} warm-up + {frames} frames, medians",
        r.adapter_name(),
        ERROR_SIZE.x,
        ERROR_SIZE.y,
        TIME_SIZE.x,
        TIME_SIZE.y
    );
    let lighting = lighting_pass(mode);
    for name in ["planar", "planar-cheap", "hard", "pcf"] {
        let technique = technique_by_name(name)?;
        let mut game = load(ERROR_SIZE, technique)?;
        let schedule = &mut game.schedule;
        let mut run = |w: &mut bevy_ecs::world::World| schedule.run(w);
        let m = metrics::visibility_mismatch(&mut r, &mut game.world, &mut run, ERROR_SIZE, 1)?;
        let mean_abs = m
            .lights
            .iter()
            .map(|l| l.mean_abs * l.pixels as f32)
            .sum::<f32>()
            / m.pixels.max(1) as f32;

        let mut game = load(TIME_SIZE, technique)?;
        // Caching off: every shadow view is rendered every frame, as `bench shadows` times it.
        game.world.resource_mut::<ShadowConfig>().static_caching = false;
        let on = time_frames(&mut r, &mut game, warmup, frames);
        set_all(&mut game.world, |s| s.enabled = false);
        let off = time_frames(&mut r, &mut game, warmup, frames);
        let pass = |t: &crate::bench_shadowed::Timing, n: &str| t.passes.get(n).copied();
        let shadow_ms: f64 = SHADOW_PASSES.iter().filter_map(|n| pass(&on, n)).sum();
        let parts: Vec<String> = SHADOW_PASSES
            .iter()
            .filter_map(|n| pass(&on, n).map(|v| format!("{}_ms={v:.2}", n.replace(' ', "_"))))
            .collect();
        let light_on = pass(&on, lighting).unwrap_or(f64::NAN);
        let light_off = pass(&off, lighting).unwrap_or(f64::NAN);
        println!(
            "planar_bench technique={name} visibility_mismatch={:.5} vis_mean_abs={mean_abs:.4} pixels={} gpu_ms={:.2} gpu_off_ms={:.2} shadow_ms={shadow_ms:.2} {} lighting_ms={light_on:.2} lighting_off_ms={light_off:.2}",
            m.fraction,
            m.pixels,
            on.gpu,
            off.gpu,
            parts.join(" ")
        );
    }
    Ok(())
}
