//! Shadows, CPU side: settings, the shadow atlas, cascades, spot/point views, caster culling and
//! static caching. The GPU passes consume [`FrameShadows`] and never query the ECS.
//!
//! Consumes `ShadowSettings` on lights, `NotShadowCaster` / `NotShadowReceiver` on drawables,
//! `FrameLights`, `FrameDraws`, `ExtractedView`, `MeshStore` and the [`ShadowConfig`] resource;
//! produces the [`FrameShadows`] resource: per shadowed light its technique and bias and its
//! views (matrices, atlas rect in texels and UV, caster list, `changed` flag), per draw whether
//! it receives shadows, the caching settings and the counts a HUD or `FrameStats` reports.
//!
//! ```text
//! FrameLights + ShadowSettings ─▶ importance ─▶ atlas::allocate (keeps last frame's rects)
//!   ─▶ cascades / spot / cube views ─▶ caster culling per view ─▶ changed (change detection)
//!   ─▶ FrameShadows ─▶ (renderer) render::shadow::schedule: which tiles are re-rendered
//! ```
//!
//! Registration: [`init_shadow_resources`] and [`add_shadow_systems`] after `crate::add_plugin`.
//! `prepare_shadow_views` runs in [`crate::AntumbraSystems::FramePrepared`], after
//! `cull_and_collect_lights` and `prepare_frame_draws`, so "after `FramePrepared` the renderer
//! can run" still holds.
//!
//! ## Static caching and the update budget
//! This module only extracts what the ECS knows: `ShadowView::changed` (the light — its
//! settings, light component or transform — changed, its caster set changed, or a caster inside
//! it, now or last frame, changed its `GlobalTransform`, `Mesh3d` or `Material`, or was removed;
//! see `changes`), each light's importance and `ShadowConfig`'s `update_budget` and
//! `static_caching` (copied into [`FrameShadows`]). The one owner of the atlas cache is the
//! renderer's prepare step (`render::shadow::schedule`): a view is re-rendered when its tile
//! has no valid content — new view, moved or resized rect, changed technique, caching off, or
//! GPU facts such as a new atlas, another world or a moved render origin — and always then;
//! stale views (`changed`, a changed matrix, or deferred before) are rendered while the budget
//! (counting the former) allows, longest-waiting first, then most important. A deferred view is
//! sampled with the matrices it was last rendered with — an outdated shadow, not a misplaced
//! one — and stays pending until rendered.
//!
//! Sampling a view: `uv = uv_rect.xy + (ndc.xy · (0.5, −0.5) + 0.5) · uv_rect.zw` (texture v
//! grows downward), depth compared `GreaterEqual`, reverse-Z (see `views` for the depth
//! conventions and how each view's depth range is chosen).

pub mod area;
pub mod atlas;
mod bounds;
pub mod cascades;
mod changes;
mod components;
pub mod footprint;
mod frustum;
pub mod importance;
pub mod planar;
mod reach;
mod systems;
pub mod technique_names;
mod view_geometry;
pub mod views;

#[cfg(test)]
pub(crate) mod test_rng;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3};

pub use atlas::{AtlasConfig, AtlasLayout, AtlasRect, Lowered, TileKey};
pub use components::*;
pub use footprint::Footprint;
pub use planar::{FramePlanar, PlanarReceiver, PlanarShadowReceiver, ReceiverPlane};
pub use systems::prepare_shadow_views;
pub use technique_names::{TECHNIQUES_BY_NAME, technique_by_name};

use crate::mesh::MeshId;

/// Plugin-wide shadow configuration.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct ShadowConfig {
    pub atlas: AtlasConfig,
    /// Most views re-rendered per frame (views without valid content are rendered regardless and
    /// count toward it). `u32::MAX` = no limit.
    pub update_budget: u32,
    /// Off: every view is re-rendered every frame (for benchmarks' "cache=off").
    pub static_caching: bool,
    /// Off: `Raytraced` lights use PCSS with their own size this frame (`area::frame_technique`;
    /// a quality setting, or set from `Renderer::supports_raytraced_shadows`). Default on.
    pub raytracing: bool,
}

impl Default for ShadowConfig {
    fn default() -> Self {
        Self {
            atlas: AtlasConfig::default(),
            update_budget: 32,
            static_caching: true,
            raytracing: true,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ShadowLightKind {
    Directional,
    Spot,
    Point,
}

/// The view-depth range of one cascade (metres along the camera's forward).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeRange {
    pub near_m: f32,
    pub far_m: f32,
    /// Blend into the next cascade from here to `far_m` (`== far_m` for the last).
    pub blend_start_m: f32,
}

/// One shadow map: a tile of the atlas rendered from the light.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowView {
    pub key: TileKey,
    pub clip_from_world: Mat4,
    pub light_from_world: Mat4,
    /// Near and far plane distances from the light (ortho: along the light direction from the
    /// near plane), metres; depth 1 at near, 0 at far (reverse-Z). Spot and point views fit
    /// them to their casters and receivers (`views::fit_depth_range`), not to the range.
    pub near_m: f32,
    pub far_m: f32,
    pub orthographic: bool,
    /// World size of one texel, metres: absolute for cascades; at 1 m from the light for
    /// perspective views (multiply by distance). Normal-offset bias scales by it.
    pub texel_size_m: f32,
    /// Tile in the atlas, texels.
    pub rect: AtlasRect,
    /// Tile in atlas UV: (u0, v0, width, height).
    pub uv_rect: [f32; 4],
    pub cascade: Option<CascadeRange>,
    /// The camera a cascade was fitted to (each view of the frame has its own cascades);
    /// None for spot and point views, which every view shares (rendered once per frame).
    pub camera: Option<Entity>,
    /// Indices into `FrameDraws::items` of the casters whose world AABB meets this view.
    pub casters: Vec<u32>,
    /// The tile's cells those casters can write ([`footprint`]): the renderer clears only
    /// these and the last render's (`Footprint::FULL` when unknown).
    pub footprint: Footprint,
    /// Its light, its caster set or a caster in it (now or last frame) changed since last
    /// frame (a new view counts as changed). The renderer's atlas cache reads it; whether the
    /// view is rendered is the renderer's decision (`render::shadow::schedule`).
    pub changed: bool,
}

/// A light that casts shadows this frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowedLight {
    pub entity: Entity,
    /// Index of the light in `FrameLights::lights` / `entities`.
    pub frame_light: u32,
    pub kind: ShadowLightKind,
    /// As the renderer must apply it (EVSM exponents clamped to the moment format).
    pub technique: ShadowTechnique,
    pub bias: ShadowBias,
    /// `importance::light_importance` (the renderer's update budget renders the more
    /// important of equally-waiting stale views first).
    pub importance: f32,
    /// Spot: 1; point: 6 cube faces (`views::CUBE_FACES` order); directional: the cascades.
    /// Empty for screen-mask lights.
    pub views: Vec<ShadowView>,
    /// The light's layer of the frame's screen-space shadow mask when its technique
    /// [`uses_screen_mask`](ShadowTechnique::uses_screen_mask) ([`assign_mask_layers`]).
    pub mask_layer: Option<u32>,
    /// The light's own size: `radius_m` of a point or spot light, `angular_diameter_rad` of
    /// a directional one (≥ 0; what soft ray-traced shadows sample).
    pub source_size: f32,
}

/// Gives each screen-mask light (in `lights` order) the next mask layer, 0, 1, …, and every
/// other light none; returns the number of layers. Stable while the set of masked lights
/// and their `FrameLights` order are.
pub fn assign_mask_layers(lights: &mut [ShadowedLight]) -> u32 {
    let mut next = 0;
    for light in lights {
        light.mask_layer = light.technique.uses_screen_mask().then(|| {
            next += 1;
            next - 1
        });
    }
    next
}

/// What the shadow preparation did this frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowCounts {
    pub lights: u32,
    pub views_total: u32,
    /// Views given less than their desired size by atlas overflow.
    pub views_lowered: u32,
    /// Views (and lights) dropped by atlas overflow.
    pub views_dropped: u32,
    pub lights_dropped: u32,
    /// Lights whose `ShadowSettings` failed validation (drawn unshadowed).
    pub invalid_settings: u32,
    /// Tiles that kept their size but moved in the atlas (fragmentation), so re-render.
    pub tiles_moved: u32,
}

/// The frame's shadows, plain data for the renderer.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct FrameShadows {
    /// Edge of the allocator's square (`AtlasConfig::size` normalized), texels.
    pub atlas_size: u32,
    /// The atlas texture's width and height, texels: the part of the square the tiles use
    /// ([`atlas::texture_extent`]). Rects and `uv_rect`s are within it.
    pub atlas_extent: [u32; 2],
    /// Shadowed lights in `FrameLights` order.
    pub lights: Vec<ShadowedLight>,
    /// For each `FrameLights::lights` entry, its index in `lights` (None: unshadowed).
    pub light_shadow: Vec<Option<u32>>,
    /// For each `FrameDraws::items` entry: does it receive shadows?
    pub receives_shadow: Vec<bool>,
    /// For each `FrameDraws::items` entry: does it cast shadows (no `NotShadowCaster`, finite
    /// bounds)? Read by the passes that find casters themselves (shadow volumes).
    pub casts_shadow: Vec<bool>,
    pub lowered: Vec<Lowered>,
    pub dropped: Vec<TileKey>,
    pub counts: ShadowCounts,
    /// The caching settings of `ShadowConfig`, for the renderer's atlas cache.
    pub caching: ShadowCaching,
    /// Planar receivers and casters, for `ShadowTechnique::Planar` lights (`planar`; empty
    /// without such lights).
    pub planar: FramePlanar,
}

/// `ShadowConfig`'s caching settings as the renderer's atlas cache applies them
/// (`render::shadow::schedule`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowCaching {
    /// `ShadowConfig::update_budget`.
    pub update_budget: u32,
    /// `ShadowConfig::static_caching`.
    pub static_caching: bool,
}

impl Default for ShadowCaching {
    fn default() -> Self {
        ShadowConfig::default().caching()
    }
}

impl ShadowConfig {
    /// The settings the renderer's atlas cache reads.
    pub fn caching(&self) -> ShadowCaching {
        ShadowCaching {
            update_budget: self.update_budget,
            static_caching: self.static_caching,
        }
    }
}

impl FrameShadows {
    /// Layers of the frame's screen-space shadow mask (one per screen-mask light).
    pub fn mask_layer_count(&self) -> u32 {
        self.lights
            .iter()
            .filter_map(|l| l.mask_layer)
            .max()
            .map_or(0, |l| l + 1)
    }

    /// The shadows one view samples and renders: directional lights keep only the cascades
    /// fitted to `camera`; spot and point views are shared by every view (the renderer's atlas
    /// cache renders them once per frame, for the first view that has them).
    pub fn for_camera(&self, camera: Entity) -> FrameShadows {
        let mut out = self.clone();
        for light in &mut out.lights {
            light.views.retain(|v| v.camera.is_none_or(|c| c == camera));
        }
        out
    }

    /// Whether any light needs a shadow lookup this frame (atlas views or a mask layer).
    pub fn any_shadowed(&self) -> bool {
        self.lights
            .iter()
            .any(|l| !l.views.is_empty() || l.mask_layer.is_some())
    }
}

/// Last frame's state that makes tiles stable and caching possible (internal).
#[derive(Resource, Debug, Default)]
pub struct ShadowCache {
    pub(crate) layout: AtlasLayout,
    /// Last frame's `FrameShadows::atlas_extent` (it shrinks with hysteresis).
    pub(crate) extent: [u32; 2],
    /// Each view's caster entities last frame (`changes`).
    pub(crate) casters: HashMap<TileKey, Vec<Entity>>,
    pub(crate) mesh_aabbs: HashMap<MeshId, (Vec3, Vec3)>,
    pub(crate) mesh_store: u64,
}

impl ShadowCache {
    /// Atlas tiles the allocator holds (soak tests compare it with the views in use).
    pub fn tiles_allocated(&self) -> usize {
        self.layout.rects.len()
    }
}

/// Inserts `ShadowConfig` (unless the game already did), `FrameShadows` and `ShadowCache`.
pub fn init_shadow_resources(world: &mut World) {
    world.init_resource::<ShadowConfig>();
    world.init_resource::<FrameShadows>();
    world.init_resource::<ShadowCache>();
}

/// Adds `prepare_shadow_views` to `schedule` in `AntumbraSystems::FramePrepared`, after the
/// light list and the draw list are built. Call after `crate::add_plugin`.
pub fn add_shadow_systems(schedule: &mut Schedule) {
    schedule.add_systems(
        prepare_shadow_views
            .in_set(crate::AntumbraSystems::FramePrepared)
            .after(crate::light::cull_and_collect_lights)
            .after(crate::draws::prepare_frame_draws),
    );
    schedule.add_systems(
        planar::prepare_planar_receivers
            .in_set(crate::AntumbraSystems::FramePrepared)
            .after(prepare_shadow_views),
    );
}
