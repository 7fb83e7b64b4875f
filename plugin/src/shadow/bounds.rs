//! Step 1 of `prepare_shadow_views`: the world bounds of the frame's draws.
//!
//! Consumes `FrameDraws`, `MeshStore` (mesh boxes, cached per mesh in `ShadowCache`) and the
//! shadow markers; produces each draw's world AABB, whether it casts and receives, and the
//! casters' union box. Views do not enter: every view of the frame shares these.

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::views::world_aabb;
use super::{NotShadowCaster, NotShadowReceiver, ShadowCache};
use crate::draws::FrameDraws;
use crate::mesh::MeshStore;

/// Every draw's world bounds, whether it casts (finite bounds, no `NotShadowCaster`) and
/// receives, and the casters' union box.
pub(super) struct DrawBounds {
    pub bounds: Vec<(Vec3, Vec3)>,
    pub is_caster: Vec<bool>,
    pub scene: Option<(Vec3, Vec3)>,
    pub receives_shadow: Vec<bool>,
}

/// Step 1: [`DrawBounds`] of `draws`, with mesh boxes cached per mesh in `cache`.
pub(super) fn collect_draw_bounds(
    cache: &mut ShadowCache,
    meshes: &MeshStore,
    draws: &FrameDraws,
    not_caster: &Query<(), With<NotShadowCaster>>,
    not_receiver: &Query<(), With<NotShadowReceiver>>,
) -> DrawBounds {
    if cache.mesh_store != meshes.store_id() {
        cache.mesh_aabbs.clear();
        cache.mesh_store = meshes.store_id();
    }
    let mut bounds = Vec::with_capacity(draws.items.len());
    let mut is_caster = Vec::with_capacity(draws.items.len());
    let mut scene: Option<(Vec3, Vec3)> = None;
    for item in &draws.items {
        let local = match cache.mesh_aabbs.get(&item.mesh) {
            Some(b) => *b,
            // Stores are append-only, so a mesh's bounds never change once it exists.
            None => match meshes.get(item.mesh) {
                Some(m) => *cache.mesh_aabbs.entry(item.mesh).or_insert(m.aabb()),
                None => (Vec3::ZERO, Vec3::ZERO),
            },
        };
        let world = world_aabb(local.0, local.1, &item.world_from_local);
        let caster =
            !not_caster.contains(item.entity) && world.0.is_finite() && world.1.is_finite();
        if caster {
            scene = Some(scene.map_or(world, |(lo, hi)| (lo.min(world.0), hi.max(world.1))));
        }
        bounds.push(world);
        is_caster.push(caster);
    }
    let receives_shadow = draws
        .items
        .iter()
        .map(|d| !not_receiver.contains(d.entity))
        .collect();
    DrawBounds {
        bounds,
        is_caster,
        scene,
        receives_shadow,
    }
}
