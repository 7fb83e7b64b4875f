//! `compare`: the GPU image against the CPU ray-traced reference of the same scene.
//!
//! Writes into the current folder `gpu.png`, `reference.png` (tonemapped), `gpu.exr`,
//! `reference.exr` (linear radiance in nits, before exposure and tonemapping), `error.png`
//! (relative HDR error heatmap, magma, 0–10 %) and `flip.png` (the FLIP map), then prints one
//! line per metric (`flip_mean 0.0042`, …). Metrics exclude silhouette/crease pixels (the
//! reference's edge mask) unless `--no-mask`. With shadows, `visibility_mismatch=F` is the
//! fraction of the shadowed lights' receiver pixels whose GPU V differs from the reference's
//! by more than 0.5, silhouettes ±1 px excluded (`metrics::visibility_mismatch_against`; one
//! `light … visibility_mismatch=` line per light follows). `--technique NAME` sets every
//! shadowed light's technique first. Exits non-zero only when rendering fails.

use antumbra::metrics::{self, CompareOptions, output};
use antumbra::reference::{self, ReferenceOptions, ReferenceScene};
use antumbra::render::Renderer;
use antumbra::shadow::ShadowSettings;

use crate::args::CompareArgs;
use crate::setup::Game;

pub fn run(args: &CompareArgs) -> Result<(), String> {
    let size = args.size;
    let mut game = Game::load(&args.scene, size, false)?;
    if args.unshadowed {
        // Both renderers without shadows: the GPU one draws what the lights' settings ask for.
        let shadowed: Vec<_> = game
            .world
            .query_filtered::<bevy_ecs::entity::Entity, bevy_ecs::query::With<ShadowSettings>>()
            .iter(&game.world)
            .collect();
        for e in shadowed {
            game.world.entity_mut(e).remove::<ShadowSettings>();
        }
    }
    if let Some(technique) = args.technique {
        let mut q = game.world.query::<&mut ShadowSettings>();
        for mut s in q.iter_mut(&mut game.world) {
            s.technique = technique;
        }
    }
    game.advance(0.0);
    let mut renderer = Renderer::headless().map_err(|e| e.to_string())?;
    renderer.set_mode(args.render_mode(game.scene_mode));
    let start = std::time::Instant::now();
    let gpu_png = renderer
        .render_world_to_image(&mut game.world, size.x, size.y)
        .map_err(|e| e.to_string())?;
    let gpu = renderer.read_hdr().map_err(|e| e.to_string())?;
    let gpu_s = start.elapsed().as_secs_f64();
    let options = ReferenceOptions {
        width: size.x,
        height: size.y,
        samples_per_light: args.samples.max(1),
        shadows: !args.unshadowed,
    };
    let scene = ReferenceScene::from_world(&mut game.world).map_err(|e| e.to_string())?;
    let reference = reference::trace(&scene, &options);
    let mask = metrics::edge_mask(size.x, size.y, &reference.hit_id);
    let mut compare = CompareOptions::new(reference.exposure);
    if !args.no_mask {
        compare.exclude = Some(&mask);
    }
    let result = metrics::compare_full(size.x, size.y, &reference.radiance, &gpu.rgb, &compare);

    let io = |r: Result<(), image::ImageError>, name: &str| r.map_err(|e| format!("{name}: {e}"));
    io(gpu_png.save("gpu.png"), "gpu.png")?;
    io(
        output::write_tonemapped_png(
            "reference.png",
            size.x,
            size.y,
            &reference.radiance,
            reference.exposure,
        ),
        "reference.png",
    )?;
    io(
        output::write_exr("gpu.exr", size.x, size.y, &gpu.rgb),
        "gpu.exr",
    )?;
    io(
        output::write_exr("reference.exr", size.x, size.y, &reference.radiance),
        "reference.exr",
    )?;
    io(
        output::write_heatmap_png(
            "error.png",
            size.x,
            size.y,
            &result.hdr_rel_map,
            0.1,
            compare.exclude,
        ),
        "error.png",
    )?;
    io(
        output::write_flip_png("flip.png", size.x, size.y, &result.flip_map),
        "flip.png",
    )?;

    println!(
        "compare scene={} mode={} size={}x{} samples={} shadows={} mask={} pixels={}",
        args.scene.display(),
        renderer.mode(),
        size.x,
        size.y,
        options.samples_per_light,
        options.shadows,
        if args.no_mask { "none" } else { "edges" },
        result.report.pixels
    );
    for line in result.report.lines() {
        println!("{line}");
    }
    if !args.unshadowed {
        let schedule = &mut game.schedule;
        let mut run = |w: &mut bevy_ecs::world::World| schedule.run(w);
        let m = metrics::visibility_mismatch_against(
            &mut renderer,
            &mut game.world,
            &mut run,
            &scene,
            &reference,
        )?;
        println!("{}", m.line());
        for l in &m.lights {
            println!(
                "light {:?} technique={} visibility_mismatch={:.5} pixels={} vis_mean_abs={:.4}",
                l.light, l.technique, l.fraction, l.pixels, l.mean_abs
            );
        }
    }
    println!(
        "timing gpu_s={gpu_s:.3} reference_s={:.3} reference_mrays_per_s={:.2}",
        reference.stats.total_seconds,
        reference.stats.rays_per_second() * 1e-6
    );
    println!("wrote gpu.png reference.png gpu.exr reference.exr error.png flip.png");
    Ok(())
}
