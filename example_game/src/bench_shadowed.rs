//! `bench shadows --scene shadowed`: the shadow cost on shared/bench/shadowed-scene.md
//! (`--scene sphere`: the same lines on the accuracy table's sphere-over-plane scene, one spot).
//!
//! (S, P) = (0,0), (4,0), (16,0), (4,4) (`--lights S,P` runs one), PCF 3×3 (`--technique
//! mask`: screen-space masks, half shadowed, from one `ImageMaskWriter` each; `volume`;
//! `planar`: `Correct`, the floor the receiver; `raytraced`). `--stencil native|mask` says how
//! forward multi-pass and deferred shadow volume and planar lights (the lines' `stencil=`;
//! `native_lights=` counts the lights the last frame shadowed natively). Caching off then
//! on, each with shadows off in the same run: 5 warm-up + 30 frames (`--quick`: 2 + 7), medians,
//! one line each in the format. After each shadows-on line a `breakdown` line gives the
//! median GPU ms of every pass of the same frames (`shadows`, `moments`, `forward`, …, and the
//! shading overhead = the lighting pass, with its `lights stencil` passes, minus the same with shadows off), then a
//! `views` line from extra frames rendered with one timed pass per shadow view
//! (`Renderer::set_shadow_profile`): the tile clears and the casters of the sun's cascades,
//! the spots and the point lights' cube faces, and the texels rendered.

use std::collections::BTreeMap;

use antumbra::prelude::*;
use antumbra::render::shadow::mask::ImageMaskWriter;
use antumbra::render::{RenderMode, Renderer};
use antumbra::shadow::{AtlasConfig, ShadowConfig};

use crate::args::BenchShadowsArgs;
use crate::bench::median;
use crate::bench_shadows::{TIME_SIZE, set_all, spawn};
use crate::bench_shadows_scenes as scenes;
use crate::setup::Game;

/// Medians of a run of frames: wall ms, GPU ms (summed over passes), GPU ms per pass name
/// (passes of one name in a frame summed).
pub(crate) struct Timing {
    pub(crate) wall: f64,
    pub(crate) gpu: f64,
    pub(crate) passes: BTreeMap<String, f64>,
}

pub(crate) fn time_frames(
    r: &mut Renderer,
    game: &mut Game,
    warmup: usize,
    frames: usize,
) -> Timing {
    let view = crate::bench::offscreen_view(r, TIME_SIZE, "bench shadowed target");
    let (mut wall, mut gpu) = (Vec::new(), Vec::new());
    let mut passes = crate::bench::PassTimes::default();
    for i in 0..warmup + frames {
        game.advance(1.0 / 60.0);
        let start = std::time::Instant::now();
        if r.render_world(&mut game.world, &view, TIME_SIZE.x, TIME_SIZE.y)
            .is_err()
        {
            break;
        }
        let timed = r.wait_idle();
        if i >= warmup {
            wall.push(start.elapsed().as_secs_f64() * 1e3);
            gpu.push(timed.iter().map(|p| p.1).sum());
            passes.add_frame(&timed);
        }
    }
    Timing {
        wall: median(wall),
        gpu: median(gpu),
        passes: passes.medians().collect(),
    }
}

/// The pass that shades lights in `mode` (its shading overhead is on − off of this pass).
pub(crate) fn lighting_pass(mode: RenderMode) -> &'static str {
    match mode {
        RenderMode::ForwardMultiPass => "lights",
        RenderMode::Deferred => "lights",
        RenderMode::DeferredLighting => "light accumulation",
        RenderMode::TiledForward => "tiled forward",
        RenderMode::TiledDeferred => "tile cull + shade",
        RenderMode::Clustered => "clustered",
        _ => "forward",
    }
}

/// `shadow view` pass names (`ShadowStage` profile: "shadow clear sun 0", "shadow casters
/// spot 3", …) summed by (part, kind).
fn views_line(t: &Timing) -> String {
    let mut sums: BTreeMap<(String, String), (f64, u32)> = BTreeMap::new();
    for (name, ms) in &t.passes {
        let mut words = name.split(' ');
        if words.next() != Some("shadow") {
            continue;
        }
        let (Some(part), Some(kind)) = (words.next(), words.next()) else {
            continue;
        };
        let e = sums.entry((part.into(), kind.into())).or_default();
        e.0 += ms;
        e.1 += 1;
    }
    sums.iter()
        .map(|((part, kind), (ms, n))| format!("{part}_{kind}_ms={ms:.1}/{n}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// The casters' BVH of the ray-traced shadows built and refit from the frame's draws on the
/// CPU, medians of 5 (what the writer does when the caster set changes / when casters move).
fn bvh_costs(world: &bevy_ecs::world::World, s: usize, p: usize) -> String {
    use antumbra::render::shadow::raytrace::bvh_gpu::{Caster, SceneBvhGpu};
    let draws = world.resource::<FrameDraws>();
    let meshes = world.resource::<MeshStore>();
    let shadows = world.resource::<antumbra::shadow::FrameShadows>();
    let casters: Vec<Caster> = draws
        .items
        .iter()
        .enumerate()
        .filter(|(i, _)| shadows.casts_shadow.get(*i).copied().unwrap_or(true))
        .filter_map(|(_, item)| {
            Some(Caster {
                mesh: meshes.get(item.mesh)?,
                world_from_local: item.world_from_local,
            })
        })
        .collect();
    let origin = glam::DVec3::ZERO;
    let mut bvh = SceneBvhGpu::build(&casters, origin);
    let (mut build, mut refit) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        build.push(SceneBvhGpu::build(&casters, origin).last.as_secs_f64() * 1e3);
        bvh.refit(&casters, origin);
        refit.push(bvh.last.as_secs_f64() * 1e3);
    }
    format!(
        "raytrace_bvh spots={s} points={p} casters={} triangles={} nodes={} depth={} build_ms={:.2} refit_ms={:.2} (CPU, this build's profile)",
        casters.len(),
        bvh.triangles.len(),
        bvh.nodes.len(),
        bvh.depth,
        median(build),
        median(refit)
    )
}

/// The ray tracer's line: its BVH (size, build and refit ms) and its passes, with the rays
/// per second of the trace pass (the dispatch's ray budget over its median GPU ms).
fn raytrace_line(r: &Renderer, on: &Timing, s: usize, p: usize, cache: &str) -> String {
    let st = r.raytrace_stats();
    let ms = |name: &str| on.passes.get(name).copied().unwrap_or(f64::NAN);
    let trace = ms("raytrace shadows");
    format!(
        "raytrace spots={s} points={p} cache={cache} lights={} triangles={} nodes={} depth={} build_ms={:.2} refit_ms={:.2} surfaces_ms={:.1} trace_ms={trace:.1} resolve_ms={:.1} denoise_ms={:.1} ray_budget={} rays_per_s={:.3e}",
        st.lights,
        st.triangles,
        st.nodes,
        st.depth,
        st.build_ms,
        st.refit_ms,
        ms("raytrace surfaces"),
        ms("raytrace resolve"),
        ms("raytrace denoise"),
        st.ray_budget,
        st.ray_budget as f64 / (trace * 1e-3)
    )
}

pub fn run(args: &BenchShadowsArgs) -> Result<(), String> {
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    let mode = args.mode.unwrap_or(RenderMode::Forward);
    r.set_mode(mode);
    let technique = match args.technique.as_str() {
        "mask" => ShadowTechnique::ScreenMask,
        "volume" => ShadowTechnique::Volume,
        "planar" => ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        },
        "raytraced" => ShadowTechnique::Raytraced {
            rays: 1,
            denoise: false,
        },
        _ => ShadowTechnique::Pcf { kernel: 3 },
    };
    let (warmup, frames) = if args.quick { (2, 7) } else { (5, 30) };
    r.set_native_stencil(args.stencil == "native");
    let stencil = &args.stencil;
    let sphere = args.scene.as_deref() == Some("sphere");
    let scene = if sphere { "sphere" } else { "shadowed" };
    println!(
        "bench shadows --scene {scene}: adapter {} {}x{} mode {mode:?} technique {} stencil {stencil}, {warmup} warm-up + {frames} frames, medians",
        r.adapter_name(),
        TIME_SIZE.x,
        TIME_SIZE.y,
        technique.name()
    );
    let configs: Vec<(usize, usize)> = match &args.lights {
        _ if sphere => vec![(1, 0)],
        Some(l) if l.len() == 2 => vec![(l[0], l[1])],
        Some(l) => {
            return Err(format!(
                "--lights wants S,P for --scene shadowed, got {l:?}"
            ));
        }
        None => vec![(0, 0), (4, 0), (16, 0), (4, 4)],
    };
    let lighting = lighting_pass(mode);
    for (s, p) in configs {
        let mut game = if sphere {
            let settings = ShadowSettings {
                technique,
                ..Default::default()
            };
            spawn(&scenes::sphere_over_plane(settings), TIME_SIZE)?
        } else {
            shadowed_game(s, p, technique)?
        };
        let side = game.world.resource::<ShadowConfig>().atlas.size;
        if technique == ShadowTechnique::ScreenMask {
            add_half_masks(&mut r, &mut game.world);
        }
        for cache in [false, true] {
            game.world.resource_mut::<ShadowConfig>().static_caching = cache;
            let cache_word = if cache { "on" } else { "off" };
            let mut results = Vec::new();
            for shadows in [true, false] {
                set_all(&mut game.world, |x| x.enabled = shadows);
                let t = time_frames(&mut r, &mut game, warmup, frames);
                let stats = game.world.resource::<FrameStats>();
                println!(
                    "{scene} spots={s} points={p} technique={} stencil={stencil} cache={cache_word} shadows={} wall_ms={:.1} gpu_ms={:.1} views={} lowered={} dropped={}",
                    technique.name(),
                    if shadows { "on" } else { "off" },
                    t.wall,
                    t.gpu,
                    stats.shadow_views_total,
                    stats.shadow_views_lowered,
                    stats.shadow_views_dropped
                );
                results.push(t);
            }
            let (on, off) = (&results[0], &results[1]);
            let passes: Vec<String> = on
                .passes
                .iter()
                .map(|(k, v)| format!("{}={v:.1}", k.replace(' ', "_")))
                .collect();
            // Native stencil lights are shaded in `lights stencil` passes (0 when none).
            let lit = |t: &Timing| {
                t.passes.get(lighting).copied().unwrap_or(f64::NAN)
                    + t.passes.get("lights stencil").copied().unwrap_or(0.0)
            };
            let overhead = lit(on) - lit(off);
            println!(
                "  breakdown spots={s} points={p} stencil={stencil} cache={cache_word} gpu_ms: {} shading_overhead={overhead:.1}",
                passes.join(" ")
            );
            println!(
                "{scene} spots={s} points={p} stencil={stencil} cache={cache_word} native_lights={} shadow_cost_wall_ms={:.1} shadow_cost_gpu_ms={:.1} ratio_on_off_wall={:.2}",
                r.native_planar_lights() + r.shadow_volume_counts().native,
                on.wall - off.wall,
                on.gpu - off.gpu,
                on.wall / off.wall
            );
            if let ShadowTechnique::Raytraced { .. } = technique {
                println!("  {}", raytrace_line(&r, on, s, p, cache_word));
            }
        }
        if let ShadowTechnique::Raytraced { .. } = technique {
            println!("  {}", bvh_costs(&game.world, s, p));
        }
        if technique == ShadowTechnique::Volume {
            let c = r.shadow_volume_counts();
            let fill = r.shadow_volume_fill().unwrap_or(f64::NAN);
            let hd = crate::bench_shadows::stencil_fills(&mut r, &mut game, TIME_SIZE)
                .map_or(f64::NAN, |f| f.1);
            println!(
                "  volumes spots={s} points={p} lights={} pairs_zpass={} pairs_zfail={} pairs_open={} vertex_capacity={} stencil_fill={fill:.2} stencil_fill_1920x1080={hd:.2}",
                c.lights, c.zpass, c.zfail, c.open, c.vertex_capacity
            );
        }
        // Per view: a few cache-off frames with one timed pass per view part.
        game.world.resource_mut::<ShadowConfig>().static_caching = false;
        set_all(&mut game.world, |x| x.enabled = true);
        r.set_shadow_profile(true);
        let t = time_frames(&mut r, &mut game, 1, 3);
        r.set_shadow_profile(false);
        let texels_rendered: u64 = {
            let f = game.world.resource::<antumbra::shadow::FrameShadows>();
            f.lights
                .iter()
                .flat_map(|l| &l.views)
                .map(|v| u64::from(v.rect.size).pow(2))
                .sum()
        };
        println!(
            "  views spots={s} points={p} cache=off (one pass per view part, median of 3) {} texels={:.1}M atlas={side}",
            views_line(&t),
            texels_rendered as f64 / 1e6
        );
    }
    r.clear_shadow_mask_writers();
    Ok(())
}

/// The shadowed scene with `spots` spots and `points` point lights, every light's technique
/// `technique`, in an atlas that holds every view at full size (no view lowered or dropped).
pub(crate) fn shadowed_game(
    spots: usize,
    points: usize,
    technique: ShadowTechnique,
) -> Result<Game, String> {
    let mut game = spawn(&scenes::shadowed(spots, points, technique), TIME_SIZE)?;
    // The smallest power-of-two atlas that holds every view at full size (power-of-two
    // tiles pack a quadtree exactly): on lavapipe every pass over the atlas costs in
    // proportion to its area, not to the tiles drawn (see README "Benchmarks → Shadows").
    let texels = (4 + spots as u64) * 2048 * 2048 + points as u64 * 6 * 1024 * 1024;
    let side = ((texels as f64).sqrt().ceil() as u32).next_power_of_two();
    let mut config = game.world.resource_mut::<ShadowConfig>();
    config.atlas = AtlasConfig {
        size: side,
        min_tile: 64,
        max_tile: 2048,
    };
    config.update_budget = u32::MAX;
    Ok(game)
}

/// One `ImageMaskWriter` per shadowed light: its left half shadowed.
fn add_half_masks(r: &mut Renderer, world: &mut bevy_ecs::world::World) {
    r.clear_shadow_mask_writers();
    let mut q =
        world.query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<ShadowSettings>>();
    for light in q.iter(world) {
        r.add_shadow_mask_writer(Box::new(ImageMaskWriter::new(light, |x, _, w, _| {
            if 2 * x < w { 0 } else { 255 }
        })));
    }
}
