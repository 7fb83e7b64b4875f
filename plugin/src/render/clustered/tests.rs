//! naga validation of every clustered permutation, the params layout, the cluster capacity on
//! the bench scene, and on the GPU: light and view changes show in the next frame.
// The scene-and-metrics tests below need both features (`cargo test --workspace` has them).
#![cfg_attr(
    not(all(feature = "scene", feature = "metrics")),
    allow(unused_imports)
)]

use bevy_ecs::prelude::*;
use glam::UVec2;

use super::*;
use crate::camera::{ExtractedView, ViewportSize};
use crate::light::FrameLights;
use crate::render::{RenderMode, Renderer};

pub(crate) fn validate(label: &str, source: &crate::render::shaders::ShaderSpec) -> naga::Module {
    crate::render::tests::validate(label, source)
}

#[test]
fn every_clustered_permutation_validates() {
    for (key, shadows) in ForwardKey::all()
        .into_iter()
        .flat_map(|k| [(k, false), (k, true)])
    {
        let src = source(key, shadows);
        validate(&label(key, shadows), &src);
        let punctual = key.kinds.point || key.kinds.spot;
        assert_eq!(
            src.contains("cluster_tile(in.clip)"),
            punctual,
            "{}",
            label(key, shadows)
        );
        assert_eq!(
            src.contains("shadow_atlas"),
            shadows,
            "{}",
            label(key, shadows)
        );
        let mut f = stages::with_counting(features(key, shadows), true);
        f.insert(ShaderDefs::FORCE_EARLY_DEPTH);
        let counting = compose_features(f);
        validate(&format!("{} counting", label(key, shadows)), &counting);
        assert!(!src.contains("eval_count"));
        assert_eq!(counting.contains("atomicAdd((&eval_count"), punctual);
    }
}

#[test]
fn cluster_params_match_wgsl_layout() {
    let module = validate("clustered", &source(ForwardKey::default(), false));
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some("ClusterParams"))
        .unwrap();
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("not a struct")
    };
    assert_eq!(*span as usize, std::mem::size_of::<GpuClusterParams>());
    let offsets: Vec<u32> = members.iter().map(|m| m.offset).collect();
    assert_eq!(
        offsets,
        [
            std::mem::offset_of!(GpuClusterParams, grid),
            std::mem::offset_of!(GpuClusterParams, slice_scale),
            std::mem::offset_of!(GpuClusterParams, slice_bias),
            std::mem::offset_of!(GpuClusterParams, inv_tile_px),
        ]
        .map(|o| o as u32)
    );
}

#[cfg(feature = "scene")]
/// The scenes of the mode tests: the showcase or `many_lights_scene(n)`.
pub(crate) fn scene_world(many_lights: Option<usize>, size: UVec2) -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.insert_resource(ViewportSize(size));
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets");
    let desc = match many_lights {
        Some(n) => crate::scene::many_lights_scene(n),
        None => {
            crate::scene::load_scene_file(assets.join("scenes/showcase.ron")).expect("showcase")
        }
    };
    crate::scene::spawn_scene(&mut world, &desc, &assets.join("scenes")).expect("spawn");
    schedule.run(&mut world);
    (world, schedule)
}

#[cfg(all(feature = "scene", feature = "metrics"))]
/// Renders `scene` in `mode`, applies `change`, renders again with the mode's state kept (so
/// its change detection is what gets tested) and compares that frame with Forward's.
fn changed_frame_matches_forward(
    mode: RenderMode,
    scene: Option<usize>,
    what: &str,
    change: impl FnOnce(&mut World),
) -> (crate::render::HdrImage, crate::render::HdrImage) {
    let mut r = Renderer::headless().expect("adapter");
    let (mut world, mut schedule) = scene_world(scene, UVec2::new(128, 72));
    r.set_mode(mode);
    let mut hdr = |r: &mut Renderer, world: &mut World| {
        schedule.run(world);
        r.render_world_to_image(world, 128, 72).expect("render");
        r.read_hdr().expect("read")
    };
    let before = hdr(&mut r, &mut world);
    let still = hdr(&mut r, &mut world);
    assert_eq!(
        before.rgb, still.rgb,
        "{mode}: an unchanged frame renders the same"
    );
    let lights = world.resource::<FrameLights>().lights.clone();
    change(&mut world);
    let after = hdr(&mut r, &mut world);
    println!(
        "{what}: FrameLights changed: {}",
        lights != world.resource::<FrameLights>().lights
    );
    r.set_mode(RenderMode::Forward);
    let forward = hdr(&mut r, &mut world);
    let exposure = world.resource::<ExtractedView>().exposure;
    let options = crate::metrics::CompareOptions::new(exposure);
    let c = crate::metrics::compare(128, 72, &forward.rgb, &after.rgb, &options);
    println!(
        "{what} {mode}: flip_mean {:.5} hdr_rel_p99 {:.5} max {:.5}",
        c.flip_mean, c.hdr_rel_p99, c.hdr_rel_max
    );
    // Clustered shades exactly Forward's sum (absent lights add exact zeros); the multi-pass
    // mode's f16 accumulation stays within 1 %. A stale list would miss a light somewhere.
    let max_rel = if mode == RenderMode::Clustered {
        1e-3
    } else {
        1e-2
    };
    assert!(
        c.flip_mean <= 0.005 && c.hdr_rel_p99 <= 0.01 && c.hdr_rel_max <= max_rel,
        "{mode}: differs from forward, {what}: max rel {}",
        c.hdr_rel_max
    );
    (before, after)
}

#[cfg(all(feature = "scene", feature = "metrics"))]
/// The mode tests' light change (remove one, move one, add one), then a camera turn that
/// keeps the visible lights (only the view changes).
pub(crate) fn light_and_view_changes_match_forward(mode: RenderMode) {
    use crate::prelude::*;
    let (before, after) =
        changed_frame_matches_forward(mode, Some(16), "lights changed", |world| {
            let mut q = world.query_filtered::<Entity, With<PointLight>>();
            let mut lights: Vec<Entity> = q.iter(world).collect();
            lights.sort();
            world.despawn(lights[0]);
            world.get_mut::<Transform>(lights[1]).unwrap().translation +=
                glam::Vec3::new(0.5, 0.0, 0.5);
            world.spawn((
                PointLight {
                    intensity: LuminousIntensity::Lumens(50_000.0),
                    range_m: 6.0,
                    ..Default::default()
                },
                Transform::from_translation(glam::Vec3::new(0.0, 1.0, 0.0)),
            ));
        });
    assert!(
        after.at(64, 40)[0] > 2.0 * before.at(64, 40)[0] + 1e-3,
        "{mode}: the added light does not show"
    );
    let (before, after) = changed_frame_matches_forward(mode, None, "camera turned", |world| {
        let mut cams = world.query_filtered::<Entity, With<Camera>>();
        let cam = cams.iter(world).next().expect("camera");
        world.get_mut::<Transform>(cam).unwrap().rotation *= glam::Quat::from_rotation_y(0.15);
    });
    assert!(before.rgb != after.rgb, "the turn changes the image");
}

#[cfg(all(feature = "scene", feature = "metrics"))]
#[test]
fn clustered_shows_light_changes_in_the_next_frame() {
    light_and_view_changes_match_forward(RenderMode::Clustered);
}

#[cfg(feature = "scene")]
/// The many-lights scene's packed lights and cluster view at `size`.
fn scene_lights(n: usize, size: UVec2) -> (ClusterView, Vec<crate::render::gpu_types::GpuLight>) {
    let (world, _) = scene_world(Some(n), size);
    let view = ClusterView::new(world.resource::<ExtractedView>());
    let lights = crate::render::prepare::pack_lights(
        &world.resource::<FrameLights>().lights,
        glam::DVec3::ZERO,
    );
    (view, lights)
}

#[cfg(feature = "scene")]
/// At 10,000 lights (the bench scene) the froxel lists this mode used to upload drop entries
/// (capped at 512 per cluster and 2^23 in all: 9.2 M of 17.6 M at 960×540), while the
/// z-binned lists walk every light of every (tile, z-bin) cell of an uncapped froxel oracle.
#[test]
fn no_light_is_dropped_at_10000_lights() {
    let size = UVec2::new(320, 180);
    let (view, lights) = scene_lights(10_000, size);
    let old = assign::assign_lights(&view, &lights, &ClusterGrid::for_viewport(size));
    println!(
        "froxel lists: {} entries, {} dropped",
        old.indices.len(),
        old.overflow
    );
    assert!(old.overflow > 0, "the old lists drop entries here");
    let grid = zbin::tests::cell_grid(size);
    let oracle = assign::assign_lights(&view, &lights, &grid);
    let lists = {
        let mut out = zbin::ZBinLists::default();
        zbin::ZBinner::default().bin(&view, &lights, &grid, &mut out);
        out
    };
    println!("{} lights, {} sorted in", lights.len(), lists.order.len());
    let (walked, entries) = zbin::tests::check_covers(&lists, &oracle, lights.len(), "N = 10000");
    println!("walked {walked}, oracle entries {entries}");
}

#[cfg(all(feature = "scene", feature = "metrics"))]
/// The clustered image at 10,000 lights equals Forward's (the thresholds of the light-change
/// test); the froxel lists it used to shade from drop entries at this size (asserted), which
/// left whole tiles darker.
#[test]
fn clustered_matches_forward_at_10000_lights() {
    let size = UVec2::new(128, 72);
    let (view, lights) = scene_lights(10_000, size);
    let old = assign::assign_lights(&view, &lights, &ClusterGrid::for_viewport(size));
    assert!(old.overflow > 0, "the old lists drop entries here");
    let mut r = Renderer::headless().expect("adapter");
    let (mut world, mut schedule) = scene_world(Some(10_000), size);
    let mut hdr = |r: &mut Renderer, mode| {
        r.set_mode(mode);
        schedule.run(&mut world);
        r.render_world_to_image(&mut world, size.x, size.y)
            .expect("render");
        let overflow = world
            .resource::<crate::stats::FrameStats>()
            .light_list_overflow;
        (r.read_hdr().expect("read"), overflow)
    };
    let (clustered, overflow) = hdr(&mut r, RenderMode::Clustered);
    assert_eq!(overflow, 0, "nothing dropped");
    let (forward, _) = hdr(&mut r, RenderMode::Forward);
    let exposure = world.resource::<ExtractedView>().exposure;
    let options = crate::metrics::CompareOptions::new(exposure);
    let c = crate::metrics::compare(size.x, size.y, &forward.rgb, &clustered.rgb, &options);
    println!(
        "N = 10000: flip_mean {:.5} hdr_rel_p99 {:.5} max {:.5}",
        c.flip_mean, c.hdr_rel_p99, c.hdr_rel_max
    );
    assert!(
        c.flip_mean <= 0.005 && c.hdr_rel_p99 <= 0.01 && c.hdr_rel_max <= 1e-3,
        "clustered differs from forward at 10,000 lights: max rel {}",
        c.hdr_rel_max
    );
}
