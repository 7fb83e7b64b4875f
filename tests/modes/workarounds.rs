//! The driver workarounds (`antumbra::render::workarounds`) both ways on the test adapter.
//! On lavapipe, whose f16 blends truncate, the probe turns them on, so the shared renderer of
//! `every_mode_matches_forward_*` tests the workaround paths with today's bounds; here they
//! are forced off: Deferred without its remainder target and multi-pass without accumulators
//! must still match Forward, within what the measured truncation explains.

use super::*;
use antumbra::render::workarounds::{BlendProbe, Workarounds};
use antumbra::render::{HdrImage, Renderer};

/// FLIP mean / HDR rel p99 against Forward with the workarounds off. Measured on lavapipe
/// (truncating blends): showcase deferred 0.0035 / 0.0012, multi-pass 0.0033 / 0.0012;
/// many_lights_256 deferred 0.0059 / 0.0041, multi-pass 0.0056 / 0.0039 (with them on
/// 0.0020 / 0.0008 and 0.0035 / 0.0016, under `MAX_FLIP_MEAN`). The FLIP bound is the worst
/// plus ~25 %.
const NO_WORKAROUND_MAX_FLIP_MEAN: f32 = 0.0075;
const NO_WORKAROUND_MAX_HDR_REL_P99: f32 = 0.01;

fn hdr(r: &mut Renderer, world: &mut World, schedule: &mut Schedule, mode: RenderMode) -> HdrImage {
    schedule.run(world);
    let size = world.resource::<ViewportSize>().0;
    r.set_mode(mode);
    r.render_world_to_image(world, size.x, size.y)
        .expect("render");
    r.read_hdr().expect("hdr readback")
}

#[test]
fn without_workarounds_deferred_and_multi_pass_match_forward() {
    let mut r = Renderer::headless().expect("adapter");
    r.set_workarounds(Workarounds::NONE);
    let mut failures = Vec::new();
    let scenes = [
        ("showcase", load_scene("showcase.ron", UVec2::new(256, 192))),
        (
            "many_lights_256",
            many_lights_world(256, UVec2::new(256, 144)),
        ),
    ];
    for (scene, (mut world, mut schedule)) in scenes {
        let forward = hdr(&mut r, &mut world, &mut schedule, RenderMode::Forward);
        for mode in [RenderMode::Deferred, RenderMode::ForwardMultiPass] {
            let test = hdr(&mut r, &mut world, &mut schedule, mode);
            let size = world.resource::<ViewportSize>().0;
            let exposure = world.resource::<ExtractedView>().exposure;
            let c = metrics::compare(
                size.x,
                size.y,
                &forward.rgb,
                &test.rgb,
                &CompareOptions::new(exposure),
            );
            println!(
                "{scene} mode={mode} workarounds=off flip_mean={:.5} hdr_rel_p99={:.5} bytes_per_px={}",
                c.flip_mean,
                c.hdr_rel_p99,
                r.screen_bytes_per_px()
            );
            if c.flip_mean > NO_WORKAROUND_MAX_FLIP_MEAN
                || c.hdr_rel_p99 > NO_WORKAROUND_MAX_HDR_REL_P99
                || !c.flip_mean.is_finite()
            {
                failures.push(format!("{scene} {mode}: {c:?}"));
            }
        }
    }
    // Multi-pass with MSAA straight into the multisampled HDR target.
    let (mut world, mut schedule) = load_scene("showcase.ron", UVec2::new(256, 192));
    r.set_msaa(4).expect("forward takes MSAA");
    let forward = hdr(&mut r, &mut world, &mut schedule, RenderMode::Forward);
    let multipass = hdr(
        &mut r,
        &mut world,
        &mut schedule,
        RenderMode::ForwardMultiPass,
    );
    let exposure = world.resource::<ExtractedView>().exposure;
    let opts = CompareOptions::new(exposure);
    let c = metrics::compare(256, 192, &forward.rgb, &multipass.rgb, &opts);
    println!(
        "showcase msaa=4 mode=forward-multi-pass workarounds=off flip_mean={:.5} hdr_rel_p99={:.5}",
        c.flip_mean, c.hdr_rel_p99
    );
    // HDR + depth and their 4× twins, no accumulators: the frame was drawn multisampled.
    assert_eq!(r.screen_bytes_per_px(), 60.0);
    if c.flip_mean > NO_WORKAROUND_MAX_FLIP_MEAN || c.hdr_rel_p99 > NO_WORKAROUND_MAX_HDR_REL_P99 {
        failures.push(format!("showcase msaa forward-multi-pass: {c:?}"));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The probe keeps the workarounds exactly where blends truncate; lavapipe's do.
#[test]
fn the_probe_keeps_the_workarounds_where_blends_truncate() {
    let r = Renderer::headless().expect("adapter");
    let info = r.context.as_ref().expect("own device").adapter.get_info();
    let probe: BlendProbe = r.blend_probe().expect("the probe ran");
    println!("{info:?}: {probe:?}");
    if std::env::var(antumbra::render::workarounds::ENV).is_err() {
        assert_eq!(r.workarounds(), Workarounds::from_probe(&probe));
    }
    if info.driver.contains("llvmpipe") || info.name.contains("llvmpipe") {
        assert!(
            probe.truncates(),
            "lavapipe's f16 blends truncate: {probe:?}"
        );
    }
}
