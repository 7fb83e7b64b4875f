//! `stress [--quick] [--soak N]`: hostile scenes in every render mode.
//!
//! Consumes nothing but the plugin; produces one line per scene and mode,
//! `stress scene=<name> mode=<mode> nonfinite_pixels=<n> validation_errors=<n> warnings=<n> ms=<t>`,
//! where `nonfinite_pixels` counts pixels of the linear HDR target (`Renderer::read_hdr`) with an
//! Inf/NaN channel and `validation_errors` the wgpu errors the renderer's uncaptured-error sink
//! caught during that scene and mode. Warnings (refused lights, overflowing light lists, lowered
//! or dropped shadow views) are allowed; each distinct one is said once, in words, at the end.
//! Exits non-zero when any line has a non-zero first two counts. `--soak N` runs the soak
//! instead (see `soak`).

use std::collections::BTreeSet;

use antumbra::prelude::*;
use antumbra::render::{RenderMode, Renderer};
use glam::UVec2;

use crate::args::StressArgs;
use crate::setup::Game;

#[path = "stress/scenes.rs"]
mod scenes;
use scenes::*;

// Shared with tests/robust.rs (included there by path), so it uses only the plugin's API.
#[path = "soak.rs"]
pub mod soak;

/// One hostile scene: a name, its image size and how to fill a fresh world.
pub struct Scene {
    pub name: &'static str,
    pub size: UVec2,
    pub build: fn(&mut Game),
}

/// The scene set. `quick` shrinks the costly ones (light counts stay what the name says).
pub fn scenes(quick: bool) -> Vec<Scene> {
    let small = if quick {
        UVec2::new(96, 64)
    } else {
        UVec2::new(320, 180)
    };
    let big = UVec2::new(4096, 4096);
    vec![
        Scene {
            name: "far-from-origin",
            size: small,
            build: far_from_origin,
        },
        Scene {
            name: "huge-intensity",
            size: small,
            build: huge_intensity,
        },
        Scene {
            name: "tiny-intensity",
            size: small,
            build: tiny_intensity,
        },
        Scene {
            name: "zero-and-huge-ranges",
            size: small,
            build: ranges,
        },
        Scene {
            name: "extreme-spot-angles",
            size: small,
            build: spot_angles,
        },
        Scene {
            name: "light-parallel-up",
            size: small,
            build: light_parallel_up,
        },
        Scene {
            name: "100k-lights",
            size: UVec2::new(64, 64),
            build: hundred_k_lights,
        },
        Scene {
            name: "1000-shadowed-spots",
            size: UVec2::new(64, 64),
            build: thousand_shadowed_spots,
        },
        Scene {
            name: "degenerate-geometry",
            size: small,
            build: degenerate_geometry,
        },
        Scene {
            name: "camera-inside-lights",
            size: small,
            build: camera_inside_lights,
        },
        Scene {
            name: "near-1e-4-far-1e5",
            size: small,
            build: near_and_far,
        },
        Scene {
            name: "nonfinite-transforms",
            size: small,
            build: nonfinite_transforms,
        },
        Scene {
            name: "cascade-boundaries",
            size: small,
            build: cascade_boundaries,
        },
        Scene {
            name: "resize-1x1",
            size: UVec2::new(1, 1),
            build: base_scene,
        },
        Scene {
            name: "resize-4096x4096",
            size: big,
            build: base_scene,
        },
    ]
}

/// One scene × mode result.
pub struct Line {
    pub nonfinite_pixels: usize,
    pub validation_errors: usize,
    pub warnings: Vec<String>,
    pub ms: f64,
}

/// Renders `game` once in `mode` at `size` and counts non-finite HDR pixels and new errors.
pub fn render_and_check(
    renderer: &mut Renderer,
    game: &mut Game,
    mode: RenderMode,
    size: UVec2,
) -> Result<Line, String> {
    let errors = renderer.validation_errors();
    let before = errors.lock().map(|e| e.len()).unwrap_or(0);
    renderer.set_mode(mode);
    game.set_viewport(size);
    let start = std::time::Instant::now();
    game.advance(0.0);
    let view = crate::bench::offscreen_view(renderer, size, "stress target");
    renderer
        .render_world(&mut game.world, &view, size.x, size.y)
        .map_err(|e| e.to_string())?;
    renderer.wait_idle();
    let ms = start.elapsed().as_secs_f64() * 1e3;
    let hdr = renderer.read_hdr().map_err(|e| e.to_string())?;
    let nonfinite_pixels = hdr
        .rgb
        .iter()
        .filter(|p| !p.iter().all(|c| c.is_finite()))
        .count();
    let after: Vec<String> = errors
        .lock()
        .map(|e| e[before..].to_vec())
        .unwrap_or_default();
    for e in &after {
        eprintln!(
            "validation error ({}): {}",
            mode.name(),
            e.lines().next().unwrap_or("")
        );
    }
    Ok(Line {
        nonfinite_pixels,
        validation_errors: after.len(),
        warnings: warnings_of(game),
        ms,
    })
}

/// The frame's warnings, in words (each a stable sentence so it can be said once).
fn warnings_of(game: &mut Game) -> Vec<String> {
    let mut out = Vec::new();
    let stats = game.world.resource::<FrameStats>().clone();
    if stats.lights_invalid > 0 {
        let mut q = game.world.query::<&antumbra::light::InvalidLight>();
        let mut refused = 0;
        for reason in q.iter(&game.world) {
            out.push(format!("a light was refused ({})", reason.0));
            refused += 1;
        }
        if stats.lights_invalid > refused {
            out.push(
                "lights with a non-finite transform (NaN/Inf position or direction) were left out"
                    .into(),
            );
        }
    }
    if stats.light_list_overflow > 0 {
        out.push(
            "tile/cluster light lists overflowed: lights beyond the list capacity were left out of those cells"
                .into(),
        );
    }
    if stats.shadow_views_lowered > 0 {
        out.push("shadow atlas pressure: some shadow views got lower resolution".into());
    }
    if stats.shadow_views_dropped > 0 {
        out.push("shadow atlas overflow: the least important shadow views were dropped (those lights render unshadowed)".into());
    }
    out
}

pub fn run(args: &StressArgs) -> Result<(), String> {
    if let Some(n) = args.soak {
        return soak(n);
    }
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    println!("stress: adapter {}", renderer.adapter_name());
    let modes: Vec<RenderMode> = match args.mode {
        Some(m) => vec![m],
        None => RenderMode::ALL.to_vec(),
    };
    let start = std::time::Instant::now();
    let mut said = BTreeSet::new();
    let mut failures = 0;
    let only = args.scene.as_deref();
    for scene in scenes(args.quick) {
        if only.is_some_and(|o| o != scene.name) {
            continue;
        }
        let mut game = Game::empty(scene.size);
        (scene.build)(&mut game);
        for &mode in &modes {
            let line = render_and_check(&mut renderer, &mut game, mode, scene.size)?;
            println!(
                "stress scene={} mode={} nonfinite_pixels={} validation_errors={} warnings={} ms={:.1}",
                scene.name,
                mode.name(),
                line.nonfinite_pixels,
                line.validation_errors,
                line.warnings.len(),
                line.ms
            );
            failures += (line.nonfinite_pixels > 0 || line.validation_errors > 0) as usize;
            for w in line.warnings {
                if said.insert(w.clone()) {
                    println!("warning (scene {}): {w}", scene.name);
                }
            }
        }
    }
    println!(
        "stress: {failures} failing lines, {:.1} s",
        start.elapsed().as_secs_f64()
    );
    if failures > 0 {
        return Err(format!(
            "{failures} stress lines had non-finite pixels or validation errors"
        ));
    }
    Ok(())
}

/// `stress --soak N`: prints the soak figures; fails when memory grows over 5 % or tiles leak.
pub fn soak(frames: u32) -> Result<(), String> {
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    let size = UVec2::new(160, 90);
    let start = std::time::Instant::now();
    let r = soak::run(&mut renderer, frames, size);
    let growth = r.rss_end_kib as f64 / r.rss_start_kib.max(1) as f64 - 1.0;
    println!(
        "soak frames={} size={}x{} max_lights={} rss_start_kib={} rss_end_kib={} rss_growth_pct={:.2} \
         ms_start={:.2} ms_end={:.2} gpu_buffers={}->{} gpu_textures={}->{} atlas_tiles_allocated={} atlas_tiles_in_use={} nonfinite_frames={} seconds={:.1}",
        r.frames,
        size.x,
        size.y,
        r.max_lights,
        r.rss_start_kib,
        r.rss_end_kib,
        growth * 100.0,
        r.ms_start,
        r.ms_end,
        r.buffers_start,
        r.buffers_end,
        r.textures_start,
        r.textures_end,
        r.tiles_allocated,
        r.tiles_in_use,
        r.nonfinite_frames,
        start.elapsed().as_secs_f64()
    );
    if growth > 0.05 || r.tiles_allocated as u64 > r.tiles_in_use as u64 || r.nonfinite_frames > 0 {
        return Err(
            "soak: memory grew over 5 %, atlas tiles leaked or a frame was non-finite".into(),
        );
    }
    Ok(())
}
