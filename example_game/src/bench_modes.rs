//! `bench modes`: every render mode on the many-lights scene (shared/bench/many-lights-scene.md)
//! at 960×540 for N = 16, 64, 256, 1024, 4096 (`--quick`: N = 16 and 256, fewer frames).
//!
//! Per mode and N: median GPU ms (timestamps summed over passes) and wall ms (submit → queue
//! idle), the ratio to `Forward` from the same run, the CPU time of `render_world` with the light
//! list re-uploaded every frame (it includes CPU light-list builds such as clustered's), and
//! the exact number of (covered pixel, light within range) pairs from a CPU pass over the depth
//! buffer — the floor on the work with fixed-range lights. Prints one line per mode and N
//! (`mode=… n=… gpu_ms=… wall_ms=… vs_forward=…`), writes `bench_modes.csv` and a log-log chart
//! `bench_modes.png`. For the culled modes (tiled-forward, tiled-deferred, clustered) one
//! extra, untimed frame with the counting permutation (`Renderer::set_count_light_evaluations`)
//! gives the GPU's (fragment, punctual light) evaluations: `evals_per_pair=` on their lines.
//!
//! Frame counts: 5 warm-up + 30 timed frames (`--quick`: 2 + 10); a case whose first frame
//! takes over 1 s (forward modes at thousands of lights on lavapipe) uses 1 warm-up + 5 timed
//! frames instead, over 5 s (forward, forward-multi-pass, deferred at N = 4096) 1 + 3, and says
//! so in `frames=`. That keeps the full run (N up to 4096) near 10 minutes on a quiet 2-core
//! lavapipe machine and `--quick` under 5.

use std::io::Write;

use antumbra::light::FrameLights;
use antumbra::render::{RenderMode, Renderer};
use bevy_ecs::change_detection::DetectChangesMut;
use glam::{UVec2, Vec3, Vec4};

use crate::args::BenchModesArgs;
use crate::bench::median;
use crate::setup::Game;

pub struct Case {
    pub mode: RenderMode,
    pub n: usize,
    pub gpu_ms: Option<f64>,
    pub wall_ms: f64,
    pub frames: usize,
    pub cpu_render_ms: f64,
    pub pairs: u64,
    /// (fragment, punctual light) evaluations counted on the GPU (culled modes only), in one
    /// extra frame with the counting permutation after the timed ones.
    pub evals: Option<u64>,
    /// Median GPU ms of each named pass (passes of one name in a frame summed).
    pub passes: Vec<(String, f64)>,
}

/// Exact (covered pixel, light within range) pairs: each pixel's world position from the depth
/// buffer, tested against every light sphere through a 2 m grid over the floor.
pub fn in_range_pairs(
    depth: &[f32],
    size: UVec2,
    view: &antumbra::camera::ExtractedView,
    lights: &FrameLights,
) -> u64 {
    const CELL: f32 = 2.0;
    let mut grid: std::collections::HashMap<(i32, i32), Vec<(Vec3, f32)>> = Default::default();
    for l in &lights.lights {
        if l.is_directional() {
            continue;
        }
        let (p, r) = (l.position_f32(), l.range_m);
        let (lo, hi) = (
            ((p.x - r) / CELL).floor() as i32,
            ((p.x + r) / CELL).floor() as i32,
        );
        let (lz, hz) = (
            ((p.z - r) / CELL).floor() as i32,
            ((p.z + r) / CELL).floor() as i32,
        );
        for x in lo..=hi {
            for z in lz..=hz {
                grid.entry((x, z)).or_default().push((p, r));
            }
        }
    }
    let world_from_clip = view.clip_from_world.inverse();
    let mut pairs = 0u64;
    for y in 0..size.y {
        for x in 0..size.x {
            let d = depth[(y * size.x + x) as usize];
            if d <= 0.0 {
                continue;
            }
            let ndc = Vec4::new(
                (x as f32 + 0.5) / size.x as f32 * 2.0 - 1.0,
                1.0 - (y as f32 + 0.5) / size.y as f32 * 2.0,
                d,
                1.0,
            );
            let w = world_from_clip * ndc;
            let p = w.truncate() / w.w;
            let key = ((p.x / CELL).floor() as i32, (p.z / CELL).floor() as i32);
            if let Some(cands) = grid.get(&key) {
                pairs += cands
                    .iter()
                    .filter(|(c, r)| (p - *c).length_squared() < r * r)
                    .count() as u64;
            }
        }
    }
    pairs
}

fn time_case(
    renderer: &mut Renderer,
    mode: RenderMode,
    n: usize,
    size: UVec2,
    quick: bool,
) -> Result<Case, String> {
    let mut game = Game::many_lights(n, size)?;
    renderer.set_mode(mode);
    let view = crate::bench::offscreen_view(renderer, size, "bench modes target");
    let (mut warmup, mut frames) = if quick { (2, 10) } else { (5, 30) };
    let (mut gpu, mut wall, mut cpu_list) = (Vec::new(), Vec::new(), Vec::new());
    let mut per_pass = crate::bench::PassTimes::default();
    let mut i = 0;
    while i < warmup + frames {
        // Mark the light list changed each frame so the renderer re-uploads it and rebuilds
        // any CPU light lists (clustered), and their CPU cost is measured every frame.
        game.world.resource_mut::<FrameLights>().set_changed();
        let start = std::time::Instant::now();
        game.advance(1.0 / 60.0);
        renderer
            .render_world(&mut game.world, &view, size.x, size.y)
            .map_err(|e| e.to_string())?;
        let passes = renderer.wait_idle();
        let elapsed = start.elapsed().as_secs_f64() * 1e3;
        let stats = game.world.resource::<antumbra::stats::FrameStats>();
        let list_ms: f64 = stats
            .cpu_ms
            .iter()
            .filter(|(s, _)| *s == "render")
            .map(|(_, ms)| ms)
            .sum();
        if i == 0 && elapsed > 5000.0 {
            (warmup, frames) = (1, 3);
        } else if i == 0 && elapsed > 1000.0 {
            (warmup, frames) = (1, 5);
        }
        if i >= warmup {
            wall.push(elapsed);
            cpu_list.push(list_ms);
            if !passes.is_empty() {
                gpu.push(passes.iter().map(|(_, ms)| ms).sum());
            }
            per_pass.add_frame(&passes);
        }
        i += 1;
    }
    let depth = renderer.read_depth().map_err(|e| e.to_string())?;
    let pairs = in_range_pairs(&depth, size, game.world.resource(), game.world.resource());
    // One more frame with the counting permutation (not timed: its atomics cost time).
    let counted = matches!(
        mode,
        RenderMode::TiledForward | RenderMode::TiledDeferred | RenderMode::Clustered
    );
    let evals = if counted {
        renderer.set_count_light_evaluations(true);
        let rendered = renderer.render_world(&mut game.world, &view, size.x, size.y);
        renderer.wait_idle();
        let evals = renderer.light_evaluations();
        renderer.set_count_light_evaluations(false);
        rendered.map_err(|e| e.to_string())?;
        evals
    } else {
        None
    };
    Ok(Case {
        mode,
        n,
        gpu_ms: (!gpu.is_empty()).then(|| median(gpu)),
        wall_ms: median(wall),
        frames,
        cpu_render_ms: median(cpu_list),
        pairs,
        evals,
        passes: per_pass.medians().collect(),
    })
}

/// `ANTUMBRA_BENCH_REPLOT=FILE.csv`: redraws `bench_modes.png` from a CSV this program wrote
/// (or assembled from its printed lines) instead of measuring.
fn replot(path: &str, size: UVec2) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
    let mut cases = Vec::new();
    for line in text.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        cases.push(Case {
            mode: f[0].parse()?,
            n: num(1).ok_or(format!("{path}: bad n in {line}"))? as usize,
            gpu_ms: num(2),
            wall_ms: num(3).unwrap_or(0.0),
            frames: num(5).unwrap_or(0.0) as usize,
            cpu_render_ms: num(6).unwrap_or(0.0),
            pairs: num(7).unwrap_or(0.0) as u64,
            evals: num(8).map(|e| e as u64),
            passes: Vec::new(),
        });
    }
    crate::chart::time_vs_n("bench_modes.png", &cases, size)?;
    println!("wrote bench_modes.png from {path} ({} cases)", cases.len());
    Ok(())
}

pub fn run(args: &BenchModesArgs) -> Result<(), String> {
    let size = args.size;
    let quick = args.quick;
    if let Ok(path) = std::env::var("ANTUMBRA_BENCH_REPLOT") {
        return replot(&path, size);
    }
    let default_ns: &[usize] = if quick {
        &[16, 256]
    } else {
        &[16, 64, 256, 1024, 4096]
    };
    let ns: &[usize] = args.lights.as_deref().unwrap_or(default_ns);
    let modes: Vec<RenderMode> = match args.mode {
        Some(m) => vec![RenderMode::Forward, m],
        // Forward first: every other mode's `vs_forward` divides by its time at the same N.
        None => std::iter::once(RenderMode::Forward)
            .chain(
                RenderMode::ALL
                    .into_iter()
                    .filter(|m| *m != RenderMode::Forward),
            )
            .collect(),
    };
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!(
        "bench modes: adapter {} size {}x{} quick={quick}",
        renderer.adapter_name(),
        size.x,
        size.y
    );
    let mut cases = Vec::new();
    for &n in ns {
        for &mode in &modes {
            let case = time_case(&mut renderer, mode, n, size, quick)?;
            let forward = cases
                .iter()
                .find(|c: &&Case| c.n == n && c.mode == RenderMode::Forward)
                .map(|c| c.gpu_ms.unwrap_or(c.wall_ms));
            let this = case.gpu_ms.unwrap_or(case.wall_ms);
            let evals_per_pair = case
                .evals
                .map(|e| {
                    format!(
                        " evals={e} evals_per_pair={:.3}",
                        e as f64 / case.pairs.max(1) as f64
                    )
                })
                .unwrap_or_default();
            println!(
                "mode={} n={} gpu_ms={} wall_ms={:.3} vs_forward={:.3} frames={} cpu_render_ms={:.3} in_range_pairs={}{evals_per_pair}",
                mode,
                n,
                case.gpu_ms
                    .map(|g| format!("{g:.3}"))
                    .unwrap_or_else(|| "n/a".into()),
                case.wall_ms,
                forward.map(|f| f / this).unwrap_or(1.0),
                case.frames,
                case.cpu_render_ms,
                case.pairs
            );
            let passes: Vec<String> = case
                .passes
                .iter()
                .map(|(name, ms)| format!("{}={ms:.3}", name.replace(' ', "_")))
                .collect();
            println!("  passes mode={mode} n={n} {}", passes.join(" "));
            cases.push(case);
        }
    }
    let mut csv =
        std::fs::File::create("bench_modes.csv").map_err(|e| format!("bench_modes.csv: {e}"))?;
    writeln!(
        csv,
        "mode,n,gpu_ms,wall_ms,speedup_vs_forward,frames,cpu_render_ms,in_range_pairs,light_evals,evals_per_pair"
    )
    .map_err(|e| e.to_string())?;
    for c in &cases {
        let f = cases
            .iter()
            .find(|f| f.n == c.n && f.mode == RenderMode::Forward)
            .map(|f| f.gpu_ms.unwrap_or(f.wall_ms));
        let this = c.gpu_ms.unwrap_or(c.wall_ms);
        writeln!(
            csv,
            "{},{},{},{:.4},{:.4},{},{:.4},{},{},{}",
            c.mode,
            c.n,
            c.gpu_ms.map(|g| format!("{g:.4}")).unwrap_or_default(),
            c.wall_ms,
            f.map(|f| f / this).unwrap_or(1.0),
            c.frames,
            c.cpu_render_ms,
            c.pairs,
            c.evals.map(|e| e.to_string()).unwrap_or_default(),
            c.evals
                .map(|e| format!("{:.4}", e as f64 / c.pairs.max(1) as f64))
                .unwrap_or_default()
        )
        .map_err(|e| e.to_string())?;
    }
    println!("wrote bench_modes.csv");
    match crate::chart::time_vs_n("bench_modes.png", &cases, size) {
        Ok(()) => println!("wrote bench_modes.png"),
        Err(e) => println!("chart not written: {e}"),
    }
    Ok(())
}
