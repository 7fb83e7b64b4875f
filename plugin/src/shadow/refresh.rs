//! Which shadow views are re-rendered this frame: the CPU side's one decision about the
//! atlas cache.
//!
//! Consumes each built view (its key, caster entities, and what changed since the cached copy),
//! the `ShadowCache` and the update budget; produces each view's `dirty` flag (deferred views
//! get their cached matrices back, so the shader samples what the tile holds) and the refreshed
//! cache. Invariants: a view without valid content in its tile is always rendered; stale views
//! are rendered longest-waiting and most important first, at most `update_budget` of them
//! together with the ones that must be; a view not present this frame leaves the cache.

use std::collections::HashSet;

use bevy_ecs::prelude::Entity;

use super::{CachedView, ShadowCache, ShadowTechnique, ShadowView, ShadowedLight, TileKey};

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(super) enum State {
    /// No valid content in the tile: always rendered.
    Must,
    /// Valid but outdated content: rendered within the budget.
    Stale,
    Clean,
}

/// A view built this frame, in output order.
pub(super) struct Built {
    pub key: TileKey,
    pub casters: Vec<Entity>,
    pub state: State,
    pub importance: f32,
}

/// What changed since the cached copy of a view.
pub(super) struct Changes<'a> {
    pub static_caching: bool,
    /// The light's own components or transform changed.
    pub light_changed: bool,
    /// Drawables that changed (or were removed) since last frame.
    pub drawables: &'a HashSet<Entity>,
}

/// The state of `fresh` (with caster entities `casters` and resolved `technique`) against
/// the cached copy of its tile.
pub(super) fn view_state(
    cached: Option<&CachedView>,
    fresh: &ShadowView,
    casters: &[Entity],
    technique: ShadowTechnique,
    changes: &Changes,
) -> State {
    match cached {
        None => State::Must,
        Some(old)
            if !changes.static_caching
                || old.rendered.rect != fresh.rect
                || old.technique != technique =>
        {
            State::Must
        }
        Some(old) => {
            let stale = old.pending > 0
                || changes.light_changed
                || old.rendered.clip_from_world != fresh.clip_from_world
                || old.casters != casters
                || casters
                    .iter()
                    .chain(&old.casters)
                    .any(|e| changes.drawables.contains(e));
            if stale { State::Stale } else { State::Clean }
        }
    }
}

/// Views rendered and deferred this frame, and the keys present.
pub(super) struct Refreshed {
    pub rendered: u32,
    pub deferred: u32,
    pub present: usize,
}

/// Chooses the views to render within `budget`, marks them dirty, gives deferred ones their
/// cached content and refreshes `cache`. `built` lists `lights`' views in order.
pub(super) fn refresh_views(
    built: &[Built],
    lights: &mut [ShadowedLight],
    cache: &mut ShadowCache,
    budget: u32,
) -> Refreshed {
    // The budget: views without content first (always), then the longest-waiting, most
    // important stale views.
    let must = built.iter().filter(|b| b.state == State::Must).count();
    let mut stale: Vec<usize> = (0..built.len())
        .filter(|&i| built[i].state == State::Stale)
        .collect();
    let pending = |k: &TileKey| cache.views.get(k).map_or(0, |v| v.pending);
    stale.sort_by(|&a, &b| {
        let (ka, kb) = (&built[a].key, &built[b].key);
        pending(kb)
            .cmp(&pending(ka))
            .then(built[b].importance.total_cmp(&built[a].importance))
            .then(ka.cmp(kb))
    });
    let room = (budget as usize).saturating_sub(must);
    let chosen: HashSet<usize> = stale.iter().take(room).copied().collect();

    // Mark dirty views, keep deferred ones on their old content, refresh the cache.
    let (mut rendered, mut deferred) = (0, 0);
    let mut present = HashSet::new();
    let mut flat = 0;
    for light in lights {
        for v in &mut light.views {
            let b = &built[flat];
            let render = b.state == State::Must || chosen.contains(&flat);
            flat += 1;
            present.insert(v.key);
            if render {
                rendered += 1;
                let mut stored = v.clone();
                stored.casters.clear();
                cache.views.insert(
                    v.key,
                    CachedView {
                        rendered: stored,
                        casters: b.casters.clone(),
                        technique: light.technique,
                        pending: 0,
                    },
                );
            } else if b.state == State::Stale {
                deferred += 1;
                let old = cache.views.get_mut(&v.key).expect("stale views are cached");
                old.pending += 1;
                let casters = std::mem::take(&mut v.casters);
                *v = ShadowView {
                    casters,
                    dirty: false,
                    ..old.rendered.clone()
                };
            } else {
                v.dirty = false;
            }
        }
    }
    cache.views.retain(|k, _| present.contains(k));
    Refreshed {
        rendered,
        deferred,
        present: present.len(),
    }
}
