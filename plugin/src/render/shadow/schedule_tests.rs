//! The atlas cache's rules on hand-made `FrameShadows` (no GPU): what a new, changed, moved,
//! overdrawn or shared view gets, and the budget's order.

use bevy_ecs::entity::Entity;
use glam::{DVec3, Mat4, Vec3};

use super::*;
use crate::shadow::{
    AtlasRect, FrameShadows, ShadowBias, ShadowCaching, ShadowLightKind, ShadowTechnique,
    ShadowView, ShadowedLight, TileKey,
};

fn key(light: u32) -> TileKey {
    TileKey {
        light: Entity::from_raw_u32(light).unwrap(),
        view: 0,
    }
}

fn view(light: u32, camera: Option<Entity>) -> ShadowView {
    ShadowView {
        key: key(light),
        clip_from_world: Mat4::from_translation(Vec3::splat(light as f32)),
        light_from_world: Mat4::IDENTITY,
        near_m: 0.1,
        far_m: 10.0,
        orthographic: false,
        texel_size_m: 0.01,
        rect: AtlasRect {
            x: light * 64,
            y: 0,
            size: 64,
        },
        uv_rect: [0.0; 4],
        cascade: None,
        camera,
        casters: vec![0],
        footprint: crate::shadow::Footprint::FULL,
        changed: true,
    }
}

/// `n` spot lights of importance 1, 2, …, one view each, with `budget`.
fn frame(n: u32, budget: u32) -> FrameShadows {
    FrameShadows {
        atlas_size: 1024,
        atlas_extent: [1024, 64],
        lights: (1..=n)
            .map(|i| ShadowedLight {
                entity: Entity::from_raw_u32(i).unwrap(),
                frame_light: i - 1,
                kind: ShadowLightKind::Spot,
                technique: ShadowTechnique::Pcf { kernel: 3 },
                bias: ShadowBias::default(),
                importance: i as f32,
                views: vec![view(i, None)],
                mask_layer: None,
                source_size: 0.0,
            })
            .collect(),
        caching: ShadowCaching {
            update_budget: budget,
            static_caching: true,
        },
        ..Default::default()
    }
}

/// The frame after: nothing changed.
fn settled(mut s: FrameShadows) -> FrameShadows {
    for v in s.lights.iter_mut().flat_map(|l| &mut l.views) {
        v.changed = false;
    }
    s
}

fn keys(lights: &[u32]) -> std::collections::BTreeSet<TileKey> {
    lights.iter().map(|&l| key(l)).collect()
}

#[test]
fn new_views_render_once_then_stay_cached() {
    let mut atlas = CpuAtlas::default();
    let (rendered, plan) = atlas.frame(&frame(3, 32));
    assert_eq!(
        (rendered, plan.rendered, plan.deferred),
        (keys(&[1, 2, 3]), 3, 0)
    );
    for _ in 0..3 {
        let (rendered, plan) = atlas.frame(&settled(frame(3, 32)));
        assert!(rendered.is_empty());
        assert_eq!(plan.decisions, vec![Decision::Keep; 3]);
    }
}

#[test]
fn tiles_without_content_ignore_the_budget_and_stale_ones_wait_longest_first() {
    let mut atlas = CpuAtlas::default();
    assert_eq!(
        atlas.frame(&frame(5, 2)).1.rendered,
        5,
        "must ignores the budget"
    );
    // Every view stale (changed, and a new matrix): two per frame, most important first,
    // then the longest waiting.
    let mut moved = frame(5, 2);
    for v in moved.lights.iter_mut().flat_map(|l| &mut l.views) {
        v.clip_from_world *= Mat4::from_scale(Vec3::splat(2.0));
    }
    let (rendered, plan) = atlas.frame(&moved);
    assert_eq!((rendered, plan.deferred), (keys(&[5, 4]), 3));
    // A deferred view is sampled with the matrix its tile was rendered with.
    let old = frame(5, 2);
    for (l, before) in moved.lights.iter().zip(&old.lights) {
        let sampled = atlas.schedule.sampled(&l.views[0]);
        let expected = if l.importance >= 4.0 {
            &l.views[0]
        } else {
            &before.views[0]
        };
        assert_eq!(sampled.clip_from_world, expected.clip_from_world);
    }
    let settled_moved = settled(moved);
    let (rendered, plan) = atlas.frame(&settled_moved);
    assert_eq!((rendered, plan.deferred), (keys(&[3, 2]), 1));
    let (rendered, plan) = atlas.frame(&settled_moved);
    assert_eq!((rendered, plan.deferred), (keys(&[1]), 0));
    assert!(atlas.frame(&settled_moved).0.is_empty());
    let v = &settled_moved.lights[0].views[0];
    assert_eq!(
        atlas.schedule.sampled(v),
        v,
        "rendered views sample themselves"
    );
}

#[test]
fn gpu_facts_force_a_render_whatever_the_budget() {
    let mut atlas = CpuAtlas::default();
    atlas.frame(&frame(2, 0));
    let still = settled(frame(2, 0));
    // A moved render origin: the tiles' rebased matrices are not what they hold.
    atlas.schedule.begin_frame();
    let (rendered, _) = atlas.view(&still, DVec3::new(64.0, 0.0, 0.0));
    assert_eq!(rendered, keys(&[1, 2]));
    // A new atlas.
    atlas.lose_contents();
    assert_eq!(atlas.frame(&still).0, keys(&[1, 2]));
    // A tile drawn over another's rect: light 1 moves onto light 2's tile.
    let mut over = still.clone();
    over.lights[0].views[0].rect = still.lights[1].views[0].rect;
    over.lights.truncate(1);
    assert_eq!(atlas.frame(&over).0, keys(&[1]));
    assert_eq!(
        atlas.frame(&still).0,
        keys(&[1, 2]),
        "both tiles lost their content"
    );
    // Another technique, or caching off.
    let mut other = still.clone();
    other.lights[1].technique = ShadowTechnique::Hard;
    assert_eq!(atlas.frame(&other).0, keys(&[2]));
    let mut off = other.clone();
    off.caching.static_caching = false;
    assert_eq!(atlas.frame(&off).0, keys(&[1, 2]));
    assert!(atlas.frame(&other).0.is_empty());
}

#[test]
fn a_view_shared_by_two_cameras_renders_once_per_frame_and_the_budget_is_the_frames() {
    let mut atlas = CpuAtlas::default();
    let shared = frame(3, 32);
    assert_eq!(atlas.frame(&shared).0, keys(&[1, 2, 3]));
    assert!(
        atlas.view(&shared, DVec3::ZERO).0.is_empty(),
        "second camera"
    );
    // Changed again next frame: rendered for the first camera only, even with caching off.
    let mut off = shared.clone();
    off.caching.static_caching = false;
    assert_eq!(atlas.frame(&off).0, keys(&[1, 2, 3]));
    assert!(atlas.view(&off, DVec3::ZERO).0.is_empty());
    // A budget of 1 is spent by the first camera's view.
    let mut one = shared.clone();
    one.caching.update_budget = 1;
    for v in one.lights.iter_mut().flat_map(|l| &mut l.views) {
        v.clip_from_world = Mat4::from_scale(Vec3::splat(3.0));
    }
    assert_eq!(atlas.frame(&one).0, keys(&[3]));
    let (rendered, plan) = atlas.view(&one, DVec3::ZERO);
    assert!(rendered.is_empty());
    assert_eq!(plan.deferred, 0, "deferred once, by the first camera");
}

#[test]
fn a_view_absent_for_a_frame_leaves_the_record() {
    let mut atlas = CpuAtlas::default();
    atlas.frame(&frame(2, 32));
    let mut one = settled(frame(2, 32));
    one.lights.truncate(1);
    assert!(atlas.frame(&one).0.is_empty());
    assert_eq!(atlas.frame(&settled(frame(2, 32))).0, keys(&[2]));
}

#[test]
fn with_a_limit_new_views_spread_over_frames_and_their_light_waits_for_all() {
    // Five new spot lights, two new views a frame: 2, 2, 1 rendered; each light complete
    // from the frame its view was rendered on; nothing waits without a limit.
    let mut atlas = CpuAtlas::default();
    atlas.schedule.set_new_view_limit(Some(2));
    let s = frame(5, 1);
    let (rendered, plan) = atlas.frame(&s);
    assert_eq!((rendered.len(), plan.deferred), (2, 3));
    let complete = |a: &CpuAtlas| s.lights.iter().filter(|l| a.schedule.complete(l)).count();
    assert_eq!(complete(&atlas), 2);
    let (rendered, _) = atlas.frame(&settled(frame(5, 1)));
    assert_eq!(
        rendered.len(),
        2,
        "two more new views, the first two cached"
    );
    assert_eq!(complete(&atlas), 4);
    let (rendered, plan) = atlas.frame(&settled(frame(5, 1)));
    assert_eq!((rendered.len(), plan.deferred), (1, 0));
    assert_eq!(complete(&atlas), 5);

    let mut unlimited = CpuAtlas::default();
    let (rendered, plan) = unlimited.frame(&s);
    assert_eq!((rendered.len(), plan.deferred), (5, 0));
    assert_eq!(complete(&unlimited), 5);
}
