//! `bench cpu`: the CPU cost per frame of the plugin's ECS systems and the renderer's prepare
//! step on the many-lights scene (shared/bench/many-lights-scene.md) with N visible lights, on
//! one thread by default (a one-thread rayon pool; the ECS schedule is single-threaded).
//!
//! Each timed frame is the worst case: every point light moves (1 mm up or down), so the ECS
//! re-extracts every light (`cull_and_collect_lights`; `light_list_rebuilt=` counts the frames
//! where it did) and the renderer repacks and rebuilds every light list. The steps, each timed on its own (median of `--frames` frames
//! after `--warmup`):
//!
//! - `ecs`: one run of the plugin's schedule (transforms, bounds, light collection, draws,
//!   shadow views); `ecs.SYSTEM` lines give the systems' own `FrameStats::cpu_ms`;
//! - `prepare.pack`: `render::prepare::Prepared::prepare` (light, draw and shaping packing);
//! - `prepare.clustered_assign`: the clustered mode's z-binned lists
//!   (`clustered::zbin::ZBinner`, its scratch and lists kept between frames as the mode keeps
//!   them);
//! - `prepare.tiled_spheres`: the tiled modes' per-light view spheres (`tiled::cull::cull_spheres`);
//! - `prepare.multipass_pairs`: the multi-pass mode's (draw, light) pairs;
//! - with `--compare`, `prepare.clustered_assign_before`: the froxel assignment the z-binning
//!   replaced (`clustered::assign::ClusterAssigner`, its lists capped at 2^23 entries), run
//!   every frame alternately before and after the new one in the same process (a same-run
//!   A/B); `cpu compare` prints the entries it dropped.
//!
//! Prints `cpu step=NAME lights=N ms=…` per step and `cpu total mode=MODE lights=N ms=…` (ECS +
//! pack + that mode's own list step) for clustered, tiled and multipass. No GPU is needed: the
//! uploads (`write_buffer` copies) are not included. For instruction counts run it under
//! `valgrind --tool=callgrind` with few frames and read the inclusive counts of the steps'
//! functions (`callgrind_annotate --inclusive=yes`).

use std::time::Instant;

use antumbra::camera::ExtractedView;
use antumbra::draws::FrameDraws;
use antumbra::light::FrameLights;
use antumbra::mesh::{MeshStore, TextureStore};
use antumbra::prelude::*;
use antumbra::render::FrameInput;
use antumbra::render::clustered::assign::{
    ClusterAssigner, ClusterGrid, ClusterLists, ClusterView,
};
use antumbra::render::clustered::zbin::{ZBinLists, ZBinner};
use antumbra::render::multipass::pairs;
use antumbra::render::prepare::Prepared;
use antumbra::render::tiled::cull;
use bevy_ecs::prelude::With;
use glam::Mat4;

use crate::args::BenchCpuArgs;
use crate::bench::median;
use crate::setup::Game;

/// One N's medians, step by step (ms).
struct Steps(Vec<(&'static str, Vec<f64>)>);

impl Steps {
    fn push(&mut self, name: &'static str, ms: f64) {
        match self.0.iter_mut().find(|(n, _)| *n == name) {
            Some((_, v)) => v.push(ms),
            None => self.0.push((name, vec![ms])),
        }
    }

    fn median(&self, name: &str) -> f64 {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| median(v.clone()))
            .unwrap_or(0.0)
    }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}

pub fn run(args: &BenchCpuArgs) -> Result<(), String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let lights = args.lights.clone().unwrap_or(vec![1024, 4096, 10_000]);
    println!(
        "cpu threads={} size={}x{} frames={} warmup={} (worst case: every light changed each frame)",
        args.threads.max(1),
        args.size.x,
        args.size.y,
        args.frames,
        args.warmup
    );
    for n in lights {
        pool.install(|| run_n(args, n))?;
    }
    Ok(())
}

fn run_n(args: &BenchCpuArgs, n: usize) -> Result<(), String> {
    let size = args.size;
    let mut game = Game::many_lights(n, size)?;
    let mut prepared = Prepared::default();
    let mut lists = ZBinLists::default();
    let mut binner = ZBinner::default();
    let (mut old_lists, mut old_assigner) = (ClusterLists::default(), ClusterAssigner::default());
    let mut steps = Steps(Vec::new());
    let mut visible = 0;
    let mut dropped_before = 0;
    let mut rebuilt = 0;
    let (mut entries, mut pair_count) = (0usize, 0usize);
    for frame in 0..args.warmup + args.frames {
        let timed = frame >= args.warmup;
        // Every light moves (by a millimetre, up and down on alternate frames), so the
        // transforms, bounds and the light list are all rebuilt, as when every light animates.
        let dy = if frame % 2 == 0 { 1e-3 } else { -1e-3 };
        let mut q = game
            .world
            .query_filtered::<&mut Transform, With<PointLight>>();
        for mut t in q.iter_mut(&mut game.world) {
            t.translation.y += dy;
        }
        let rebuilds_before = game
            .world
            .resource::<antumbra::stats::FrameStats>()
            .light_list_rebuilds;
        let start = Instant::now();
        game.advance(1.0 / 60.0);
        let ecs = ms_since(start);
        let world = &game.world;
        let view = world.resource::<ExtractedView>();
        let frame_lights = world.resource::<FrameLights>();
        let draws = world.resource::<FrameDraws>();
        let meshes = world.resource::<MeshStore>();
        let textures = world.resource::<TextureStore>();
        visible = frame_lights.lights.len();
        let input = FrameInput {
            view,
            lights: frame_lights,
            draws,
            meshes,
            textures,
            lights_changed: true,
            draws_changed: true,
            shadows: None,
        };

        let start = Instant::now();
        prepared.prepare(&input);
        let pack = ms_since(start);

        let cview = ClusterView::new(&prepared.view);
        let grid = ClusterGrid::for_viewport(size);
        // With --compare, the assignment it replaced, alternately before and after it.
        let mut before = |first: bool| {
            (args.compare && frame % 2 == usize::from(first)).then(|| {
                let start = Instant::now();
                old_assigner.assign(&cview, &prepared.lights, &grid, &mut old_lists);
                let ms = ms_since(start);
                dropped_before = old_lists.overflow;
                ms
            })
        };
        let old_first = before(true);
        let start = Instant::now();
        binner.bin(&cview, &prepared.lights, &grid, &mut lists);
        let clustered = ms_since(start);
        if let Some(ms) = old_first.or_else(|| before(false))
            && timed
        {
            steps.push("prepare.clustered_assign_before", ms);
        }
        entries = lists.words.len();

        let start = Instant::now();
        let spheres = cull::cull_spheres(&prepared.lights, prepared.view.view_from_world);
        let tiled = ms_since(start);
        std::hint::black_box(spheres);

        let start = Instant::now();
        let bounds: Vec<_> = draws
            .items
            .iter()
            .zip(&prepared.draws)
            .map(|(item, gpu)| {
                let mesh = meshes.get(item.mesh).filter(|m| !m.indices.is_empty())?;
                Some(pairs::world_aabb(
                    &Mat4::from_cols_array_2d(&gpu.world_from_local),
                    mesh.aabb(),
                ))
            })
            .collect();
        let mut p = pairs::object_light_pairs(&bounds, &prepared.lights);
        p.sort_by_key(|&[draw, light]| (light, draw));
        let multipass = ms_since(start);
        pair_count = p.len();

        if timed {
            steps.push("ecs", ecs);
            let stats = world.resource::<antumbra::stats::FrameStats>();
            rebuilt += usize::from(stats.light_list_rebuilds > rebuilds_before);
            for &(system, ms) in &stats.cpu_ms {
                if system != "render" {
                    steps.push(system, ms);
                }
            }
            steps.push("prepare.pack", pack);
            steps.push("prepare.clustered_assign", clustered);
            steps.push("prepare.tiled_spheres", tiled);
            steps.push("prepare.multipass_pairs", multipass);
        }
    }
    for (name, _) in &steps.0 {
        let label = match *name {
            "ecs" | "prepare.pack" => name.to_string(),
            n if n.starts_with("prepare.") => n.to_string(),
            n => format!("ecs.{n}"),
        };
        println!("cpu step={label} lights={n} ms={:.3}", steps.median(name));
    }
    let base = steps.median("ecs") + steps.median("prepare.pack");
    let before = args
        .compare
        .then_some(("clustered_before", "prepare.clustered_assign_before"));
    for (mode, step) in before.into_iter().chain([
        ("clustered", "prepare.clustered_assign"),
        ("tiled", "prepare.tiled_spheres"),
        ("multipass", "prepare.multipass_pairs"),
    ]) {
        println!(
            "cpu total mode={mode} lights={n} ms={:.3}",
            base + steps.median(step)
        );
    }
    println!(
        "cpu lists lights={n} visible={visible} zbin_words={entries} overflow=0 multipass_pairs={pair_count} light_list_rebuilt={rebuilt}/{}",
        args.frames
    );
    if args.compare {
        println!("cpu compare lights={n} froxel_entries_dropped_before={dropped_before}");
    }
    Ok(())
}
