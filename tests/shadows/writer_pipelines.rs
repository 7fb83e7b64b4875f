//! The planar and shadow-volume mask writers' pipelines go through the renderer's pipeline
//! compiler (`Variants::exact("planar shadows")` / `("shadow volumes")`,
//! docs/pipeline-compilation.md): in `Compilation::Background` the first frame with such a
//! light waits on nothing and the pipelines are compiled by the compiler (counted by
//! `pipelines_compiled`); once they are ready the frame is the synchronous renderer's.

use antumbra::render::pipeline_cache::Compilation;

use super::*;

/// The frame's HDR luminance (Forward) at the world's viewport size.
fn luminance(r: &mut Renderer, world: &mut World, schedule: &mut Schedule) -> Vec<f32> {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    let hdr = r.read_hdr().expect("hdr readback");
    hdr.rgb.iter().map(|c| metrics::luminance(*c)).collect()
}

fn check(
    name: &str,
    world: &mut World,
    schedule: &mut Schedule,
    light: Entity,
    t: ShadowTechnique,
) {
    let mut r = Renderer::headless().unwrap_or_else(|e| panic!("GPU test cannot run: {e}"));
    r.set_pipeline_compilation(Compilation::Background);
    // The same light as a plain mask light first (the same shader permutation, no writer):
    // every pipeline but the writer's is compiled and ready.
    world.get_mut::<ShadowSettings>(light).unwrap().technique = ShadowTechnique::ScreenMask;
    luminance(&mut r, world, schedule);
    r.finish_pipelines();
    luminance(&mut r, world, schedule);
    r.finish_pipelines();
    let (compiled, waits) = (r.pipelines_compiled(), r.pipeline_waits());

    world.get_mut::<ShadowSettings>(light).unwrap().technique = t;
    luminance(&mut r, world, schedule);
    assert_eq!(
        r.pipeline_waits(),
        waits,
        "{name}: the first frame waited on a compile"
    );
    r.finish_pipelines();
    assert!(
        r.pipelines_compiled() > compiled,
        "{name}: the writer's pipelines were not compiled by the renderer's compiler"
    );
    let ready = luminance(&mut r, world, schedule);

    let mut sync = Renderer::headless().unwrap_or_else(|e| panic!("GPU test cannot run: {e}"));
    sync.set_pipeline_compilation(Compilation::Synchronous);
    let exact = luminance(&mut sync, world, schedule);
    let unshadowed = {
        set_shadows(world, light, false);
        let u = luminance(&mut sync, world, schedule);
        set_shadows(world, light, true);
        u
    };
    let differ = |a: &[f32], b: &[f32]| {
        a.iter()
            .zip(b)
            .filter(|(x, y)| (*x - *y).abs() > 1e-3 * (1.0 + x.abs()))
            .count()
    };
    println!(
        "{name}: compiled {} -> {}, pixels differing from the synchronous frame {}, shadowed pixels {}",
        compiled,
        r.pipelines_compiled(),
        differ(&ready, &exact),
        differ(&exact, &unshadowed)
    );
    assert!(
        differ(&exact, &unshadowed) > 100,
        "{name}: the scene has shadow to draw"
    );
    assert_eq!(
        differ(&ready, &exact),
        0,
        "{name}: once compiled, the background renderer draws the shadowed frame"
    );
}

#[test]
fn mask_writer_pipelines_compile_in_the_background() {
    let (mut world, mut schedule, light, _) = sphere_over_plane("spot", pcf());
    check(
        "volume",
        &mut world,
        &mut schedule,
        light,
        ShadowTechnique::Volume,
    );
    let (mut world, mut schedule, light) = planar::stage(
        "spot",
        ShadowSettings {
            technique: ShadowTechnique::ScreenMask,
            ..Default::default()
        },
    );
    check(
        "planar",
        &mut world,
        &mut schedule,
        light,
        ShadowTechnique::Planar {
            mode: PlanarMode::Correct,
        },
    );
}
