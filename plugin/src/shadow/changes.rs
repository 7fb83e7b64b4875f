//! What changed in each shadow view since last frame: the CPU side's extraction for the
//! renderer's atlas cache (it decides nothing about re-rendering).
//!
//! Consumes each built view's key and caster entities, the light and drawable changes ECS
//! change detection saw, and last frame's caster lists (`ShadowCache::casters`); produces each
//! view's `ShadowView::changed` flag and this frame's caster lists for the next. Invariant:
//! `changed` is set when the view's light changed, when its caster set differs from last
//! frame's, or when a caster in it (now or last frame) changed or was removed — everything
//! about the content the ECS knows. Which views are rendered (static caching, the update
//! budget, what the atlas holds) is decided once, by the renderer's prepare step
//! (`render::shadow::schedule`).

use std::collections::{HashMap, HashSet};

use bevy_ecs::prelude::Entity;

use super::TileKey;

/// What changed since last frame, for every view of one light.
pub(super) struct Changes<'a> {
    /// The light's own components or transform changed.
    pub light_changed: bool,
    /// Drawables that changed (or were removed) since last frame.
    pub drawables: &'a HashSet<Entity>,
}

/// Whether a view with caster entities `casters` changed since last frame, when its casters
/// were `last` (`None`: the view did not exist last frame).
pub(super) fn view_changed(last: Option<&[Entity]>, casters: &[Entity], changes: &Changes) -> bool {
    let Some(last) = last else { return true };
    changes.light_changed
        || last != casters
        || casters
            .iter()
            .chain(last)
            .any(|e| changes.drawables.contains(e))
}

/// Replaces last frame's caster lists with this frame's (`built`: each view's key and caster
/// entities); views not built this frame leave.
pub(super) fn remember_casters(
    last: &mut HashMap<TileKey, Vec<Entity>>,
    built: Vec<(TileKey, Vec<Entity>)>,
) {
    last.clear();
    last.extend(built);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn e(i: u32) -> Entity {
        Entity::from_raw_u32(i).unwrap()
    }

    #[test]
    fn a_view_changes_with_its_light_its_caster_set_or_a_caster_now_or_last_frame() {
        let none = HashSet::new();
        let quiet = Changes {
            light_changed: false,
            drawables: &none,
        };
        let (a, b) = (e(1), e(2));
        assert!(view_changed(None, &[a], &quiet), "a new view");
        assert!(!view_changed(Some(&[a]), &[a], &quiet));
        assert!(view_changed(Some(&[a]), &[a, b], &quiet), "caster set");
        let lit = Changes {
            light_changed: true,
            drawables: &none,
        };
        assert!(view_changed(Some(&[a]), &[a], &lit), "the light");
        let moved: HashSet<Entity> = [b].into();
        let drawables = Changes {
            light_changed: false,
            drawables: &moved,
        };
        assert!(
            view_changed(Some(&[b]), &[], &drawables),
            "a caster last frame"
        );
        assert!(
            view_changed(Some(&[a, b]), &[a, b], &drawables),
            "a caster now"
        );
        assert!(
            !view_changed(Some(&[a]), &[a], &drawables),
            "another drawable"
        );
    }
}
