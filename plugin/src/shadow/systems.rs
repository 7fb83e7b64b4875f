//! `prepare_shadow_views`: the one ECS system of the shadow module, as its steps.
//!
//! Consumes `FrameLights` (which lights, in which order, and their CPU-typed position,
//! direction, range and cone angle), `ShadowSettings` on those lights, `FrameDraws` + `MeshStore`
//! (caster bounds), the shadow markers, `ExtractedViews`, `ShadowConfig`, and ECS change
//! detection on lights and drawables; produces `FrameShadows` and updates `ShadowCache` (last
//! frame's atlas layout and each view's casters). See the module docs of `shadow` for what
//! `changed` means (the renderer decides what is re-rendered); the steps are in the function
//! body.
//!
//! Several views: a spot or point light's views do not depend on the camera and are made once
//! (shared by every view; importance is the largest any view gives); a directional light gets
//! `cascades.count` views per camera, fitted to that camera (`ShadowView::camera`; tile keys
//! `slot · count + cascade`, slot = the camera's index in `ExtractedViews`).

use std::collections::HashSet;
use std::time::Instant;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::atlas::{self, TileRequest};
use super::bounds::{DrawBounds, collect_draw_bounds};
use super::cascades::CascadeCamera;
use super::changes::{Changes, remember_casters, view_changed};
use super::importance::{LightExtent, desired_tile_size, light_importance};
use super::reach::{shadow_reaches_a_receiver, visible_receiver_depths};
use super::view_geometry::{resolve_light_size, view_geometry};
use super::views::{DepthBoxes, Frustum};
use super::*;
use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::light::{
    DirectionalLight, ExtractedLight, ExtractedLightKind, FrameLights, PointLight, SpotLight,
    spot_bounding_sphere,
};
use crate::mesh::{Material, Mesh3d, MeshStore};
use crate::stats::FrameStats;
use crate::transform::GlobalTransform;
use crate::views::ExtractedViews;

type LightChanged = (
    With<ShadowSettings>,
    Or<(
        Changed<ShadowSettings>,
        Changed<GlobalTransform>,
        Changed<DirectionalLight>,
        Changed<PointLight>,
        Changed<SpotLight>,
    )>,
);

type CasterChanged = (
    With<Mesh3d>,
    Or<(
        Changed<Mesh3d>,
        Changed<Material>,
        Changed<GlobalTransform>,
        Added<NotShadowCaster>,
    )>,
);

/// A shadowed light before allocation.
pub(super) struct Candidate {
    pub(super) entity: Entity,
    pub(super) frame_light: usize,
    pub(super) kind: ShadowLightKind,
    pub(super) settings: ShadowSettings,
    pub(super) importance: f32,
    pub(super) views: u32,
}

/// Collects shadowed lights, allocates atlas tiles, computes every view, culls casters per
/// view and decides which views to re-render. Runs in `AntumbraSystems::FramePrepared` after
/// `cull_and_collect_lights` and `prepare_frame_draws`.
#[allow(clippy::too_many_arguments)]
pub fn prepare_shadow_views(
    config: Res<ShadowConfig>,
    views: Res<ExtractedViews>,
    frame_lights: Res<FrameLights>,
    draws: Res<FrameDraws>,
    meshes: Res<MeshStore>,
    settings: Query<&ShadowSettings>,
    changed_lights: Query<Entity, LightChanged>,
    changed_casters: Query<Entity, CasterChanged>,
    mut removed: (
        RemovedComponents<Mesh3d>,
        RemovedComponents<NotShadowCaster>,
    ),
    markers: (
        Query<(), With<NotShadowCaster>>,
        Query<(), With<NotShadowReceiver>>,
        Query<&DirectionalLight>,
    ),
    mut cache: ResMut<ShadowCache>,
    mut frame: ResMut<FrameShadows>,
    mut stats: ResMut<FrameStats>,
) {
    let start = Instant::now();
    let cache = &mut *cache;
    let changed_lights: HashSet<Entity> = changed_lights.iter().collect();
    // Drawables that changed since last frame; a removed one is "changed" where it last was.
    let mut changed: HashSet<Entity> = changed_casters.iter().collect();
    changed.extend(removed.0.read());
    changed.extend(removed.1.read());

    // 1. World bounds of every draw; the casters' union bounds the cascades' depth range.
    let DrawBounds {
        bounds,
        is_caster,
        scene,
        receives_shadow,
    } = collect_draw_bounds(cache, &meshes, &draws, &markers.0, &markers.1);
    let atlas_config = config.atlas.normalized();
    if views.views.is_empty() {
        cache.casters.clear();
        frame.set_if_neq(FrameShadows {
            atlas_size: atlas_config.size,
            atlas_extent: cache.extent,
            light_shadow: vec![None; frame_lights.lights.len()],
            receives_shadow,
            caching: config.caching(),
            planar: frame.planar.clone(),
            ..Default::default()
        });
        return;
    }

    // 2. Shadowed lights in FrameLights order, with importance and desired tile size.
    let (candidates, invalid) = collect_candidates(
        &frame_lights,
        &settings,
        &changed_lights,
        &views.views,
        config.raytracing,
    );

    // 3. Atlas tiles, keeping last frame's rects where sizes are unchanged.
    let requests: Vec<TileRequest> = candidates
        .iter()
        .flat_map(|c| {
            let size = desired_tile_size(c.settings.resolution, c.importance);
            (0..c.views).map(move |v| TileRequest {
                key: TileKey {
                    light: c.entity,
                    view: v,
                },
                size,
                importance: c.importance,
            })
        })
        .collect();
    let alloc = atlas::allocate(&atlas_config, &requests, &cache.layout);
    cache.layout = alloc.layout.clone();
    let extent = atlas::texture_extent(&alloc.layout, &atlas_config, cache.extent);
    cache.extent = extent;
    let (atlas_w, atlas_h) = (extent[0] as f32, extent[1] as f32);

    // 4. Views, casters and their state; cascades once per camera.
    let cams: Vec<(Entity, CascadeCamera, Option<(f64, f64)>)> = views
        .views
        .iter()
        .map(|v| {
            let cam = CascadeCamera::from_view(v);
            let receivers = visible_receiver_depths(v, &cam, &bounds, &receives_shadow);
            (v.entity, cam, receivers)
        })
        .collect();
    let mut lights_out: Vec<ShadowedLight> = Vec::new();
    let mut light_shadow = vec![None; frame_lights.lights.len()];
    let mut built: Vec<(TileKey, Vec<Entity>)> = Vec::new();
    let inputs = ViewInputs {
        draws: &draws,
        bounds: &bounds,
        is_caster: &is_caster,
        receives_shadow: &receives_shadow,
        scene,
        cam: &cams[0].1,
        receivers: cams[0].2,
        camera: None,
        atlas_px: (atlas_w, atlas_h),
    };
    for c in &candidates {
        let changes = Changes {
            light_changed: changed_lights.contains(&c.entity),
            drawables: &changed,
        };
        let keys: Vec<TileKey> = (0..c.views)
            .map(|v| TileKey {
                light: c.entity,
                view: v,
            })
            .collect();
        let light = &frame_lights.lights[c.frame_light];
        let own_size = match c.kind {
            ShadowLightKind::Directional => markers
                .2
                .get(c.entity)
                .map_or(0.0, |l| l.angular_diameter_rad),
            // An area light's size is its emitter's extent (half diagonal, a disk's radius).
            _ if light.is_area() => light.area_extent_m(),
            _ => light.radius_m,
        };
        if c.settings.technique.uses_screen_mask() {
            // No atlas tiles: the layer comes from `assign_mask_layers` below.
            light_shadow[c.frame_light] = Some(lights_out.len() as u32);
            lights_out.push(ShadowedLight {
                entity: c.entity,
                frame_light: c.frame_light as u32,
                kind: c.kind,
                technique: c.settings.technique,
                bias: c.settings.bias,
                importance: c.importance,
                views: Vec::new(),
                mask_layer: None,
                source_size: own_size.max(0.0),
            });
            continue;
        }
        let Some(rects) = keys
            .iter()
            .map(|k| alloc.layout.rects.get(k).copied())
            .collect::<Option<Vec<_>>>()
        else {
            continue; // dropped by the allocator (whole lights are dropped)
        };
        let technique = resolve_light_size(c.settings.technique.clamped(), own_size);
        let mut on_built = |key, casters: Vec<Entity>| {
            let last = cache.casters.get(&key).map(Vec::as_slice);
            let changed = view_changed(last, &casters, &changes);
            built.push((key, casters));
            changed
        };
        let views = if c.kind == ShadowLightKind::Directional {
            // `c.views` = cascades × cameras, in camera order.
            let per = keys.len() / cams.len().max(1);
            let mut out = Vec::with_capacity(keys.len());
            for (slot, (entity, cam, receivers)) in cams.iter().enumerate() {
                let range = slot * per..(slot + 1) * per;
                let inputs = ViewInputs {
                    cam,
                    receivers: *receivers,
                    camera: Some(*entity),
                    ..inputs
                };
                let tiles = (keys[range.clone()].to_vec(), rects[range].to_vec());
                out.extend(light_views(
                    c,
                    light,
                    technique,
                    tiles,
                    &inputs,
                    &mut on_built,
                ));
            }
            out
        } else {
            light_views(c, light, technique, (keys, rects), &inputs, &mut on_built)
        };
        light_shadow[c.frame_light] = Some(lights_out.len() as u32);
        lights_out.push(ShadowedLight {
            entity: c.entity,
            frame_light: c.frame_light as u32,
            kind: c.kind,
            technique,
            bias: c.settings.bias.for_technique(&technique),
            importance: c.importance,
            views,
            mask_layer: None,
            source_size: own_size.max(0.0),
        });
    }
    assign_mask_layers(&mut lights_out);

    // 5. This frame's casters, for next frame's `changed` (`changes`).
    let views_total = built.len() as u32;
    remember_casters(&mut cache.casters, built);

    let dropped_lights: HashSet<Entity> = alloc.dropped.iter().map(|k| k.light).collect();
    let counts = ShadowCounts {
        lights: lights_out.len() as u32,
        views_total,
        views_lowered: alloc.lowered.len() as u32,
        views_dropped: alloc.dropped.len() as u32,
        lights_dropped: dropped_lights.len() as u32,
        invalid_settings: invalid,
        tiles_moved: alloc.moved.len() as u32,
    };
    frame.set_if_neq(FrameShadows {
        atlas_size: alloc.layout.size,
        atlas_extent: extent,
        lights: lights_out,
        light_shadow,
        receives_shadow,
        casts_shadow: is_caster,
        lowered: alloc.lowered,
        dropped: alloc.dropped,
        counts,
        caching: config.caching(),
        planar: frame.planar.clone(),
    });
    stats.record_cpu("prepare_shadow_views", start.elapsed());
}

/// Step 2: the shadowed lights of `frame_lights`, in its order, with their importance and
/// view counts, and how many were refused for invalid settings.
fn collect_candidates(
    frame_lights: &FrameLights,
    settings: &Query<&ShadowSettings>,
    changed_lights: &HashSet<Entity>,
    cameras: &[ExtractedView],
    raytracing: bool,
) -> (Vec<Candidate>, u32) {
    let mut candidates = Vec::new();
    let mut seen = HashSet::new();
    let mut invalid = 0;
    for (i, (&e, light)) in frame_lights
        .entities
        .iter()
        .zip(&frame_lights.lights)
        .enumerate()
    {
        let Ok(s) = settings.get(e) else { continue };
        // An entity listed twice (point + spot on one entity) keeps its first entry.
        if !s.enabled || !seen.insert(e) {
            continue;
        }
        if let Err(error) = s.validate() {
            invalid += 1;
            if changed_lights.contains(&e) {
                log::error!("light {e}: shadow settings refused, {error}");
            }
            continue;
        }
        // `Raytraced` becomes PCSS where the frame turns ray tracing off (`area`).
        let settings = ShadowSettings {
            technique: area::frame_technique(s.technique, raytracing),
            ..*s
        };
        let s = &settings;
        // Area lights take `Raytraced` and the shadow-map techniques (light::collect warns
        // once about the others).
        if light.is_area() && !area::area_technique_supported(s.technique) {
            continue;
        }
        let pos = light.position_f32();
        let (kind, extent, views) = match light.kind {
            ExtractedLightKind::Directional => (
                ShadowLightKind::Directional,
                LightExtent::Directional,
                s.cascades.count * cameras.len() as u32,
            ),
            ExtractedLightKind::Point => (
                ShadowLightKind::Point,
                LightExtent::Sphere {
                    center: pos,
                    radius: light.range_m,
                },
                6,
            ),
            ExtractedLightKind::Spot {
                outer_angle_rad, ..
            } => {
                let (center, radius) =
                    spot_bounding_sphere(pos, light.direction, light.range_m, outer_angle_rad);
                (
                    ShadowLightKind::Spot,
                    LightExtent::Sphere { center, radius },
                    1,
                )
            }
            // One wide perspective view from the emitter's centre along its emission
            // direction (`view_geometry`), bounded like the light's culling sphere.
            ExtractedLightKind::Rect { .. } | ExtractedLightKind::Disk { .. } => (
                ShadowLightKind::Spot,
                LightExtent::Sphere {
                    center: pos,
                    radius: light.range_m + light.area_extent_m(),
                },
                1,
            ),
        };
        candidates.push(Candidate {
            entity: e,
            frame_light: i,
            kind,
            settings: *s,
            // Shared by every view: as important as the view it matters most to.
            importance: cameras
                .iter()
                .map(|v| light_importance(extent, v.position_f32(), v.fov_y_rad, s.priority))
                .fold(0.0, f32::max),
            // Screen-mask lights ask the atlas for nothing.
            views: if s.technique.uses_screen_mask() {
                0
            } else {
                views
            },
        });
    }
    (candidates, invalid)
}

#[derive(Clone, Copy)]
/// What step 4 reads for every light: the frame's draws with their bounds and flags, the
/// casters' union box, the camera and its visible receivers' depth range, the atlas size.
struct ViewInputs<'a> {
    draws: &'a FrameDraws,
    bounds: &'a [(Vec3, Vec3)],
    is_caster: &'a [bool],
    receives_shadow: &'a [bool],
    scene: Option<(Vec3, Vec3)>,
    cam: &'a CascadeCamera,
    receivers: Option<(f64, f64)>,
    /// The camera `cam` is (set for directional lights' cascades).
    camera: Option<Entity>,
    atlas_px: (f32, f32),
}

/// Step 4 for one light: its views on the granted `tiles` (keys and rects), each with the
/// casters that can shadow a receiver inside it; `built` gets each view's key and caster
/// entities as it is made and answers its `changed` flag.
fn light_views(
    c: &Candidate,
    light: &ExtractedLight,
    technique: ShadowTechnique,
    tiles: (Vec<TileKey>, Vec<AtlasRect>),
    inputs: &ViewInputs,
    mut built: impl FnMut(TileKey, Vec<Entity>) -> bool,
) -> Vec<ShadowView> {
    let (keys, rects) = tiles;
    let (bounds, draws) = (inputs.bounds, inputs.draws);
    let (atlas_w, atlas_h) = inputs.atlas_px;
    let mut views_out = Vec::with_capacity(keys.len());
    // Casters whose shadow can reach no receiver are left out of every view of the light
    // (`shadow_reaches_a_receiver`): e.g. a floor under everything, which would fill every
    // tile for nothing.
    // Only for depth-compare techniques: the moment techniques filter the receiver's own
    // depth together with the occluders' (without it their penumbrae bleed).
    let compares = matches!(
        technique,
        ShadowTechnique::Hard | ShadowTechnique::Pcf { .. } | ShadowTechnique::Pcss { .. }
    );
    let useful: Vec<bool> = (0..draws.items.len())
        .map(|i| {
            inputs.is_caster[i]
                && (!compares
                    || shadow_reaches_a_receiver(
                        c.kind,
                        light,
                        bounds[i],
                        i,
                        bounds,
                        inputs.receives_shadow,
                        inputs.scene,
                    ))
        })
        .collect();
    // Spot and point views fit their depth range to these casters and the receivers.
    let boxes = DepthBoxes {
        bounds,
        casters: &useful,
        receivers: inputs.receives_shadow,
    };
    let scene64 = inputs.scene.map(|(lo, hi)| (lo.as_dvec3(), hi.as_dvec3()));
    let geometry = view_geometry(
        c,
        light,
        (&rects, technique.filter_radius_texels()),
        inputs.cam,
        (scene64, inputs.receivers),
        boxes,
    );
    for ((key, rect), g) in keys.into_iter().zip(rects).zip(geometry) {
        let frustum = Frustum::from_clip(&g.clip_from_world);
        let casters: Vec<u32> = (0..draws.items.len())
            .filter(|&i| useful[i] && frustum.intersects_aabb(bounds[i].0, bounds[i].1))
            .map(|i| i as u32)
            .collect();
        let footprint = super::footprint::caster_footprint(
            &g.clip_from_world,
            rect.size,
            casters.iter().map(|&i| bounds[i as usize]),
        );
        let entities: Vec<Entity> = casters
            .iter()
            .map(|&i| draws.items[i as usize].entity)
            .collect();
        let changed = built(key, entities);
        views_out.push(ShadowView {
            key,
            clip_from_world: g.clip_from_world.as_mat4(),
            light_from_world: g.light_from_world.as_mat4(),
            near_m: g.near_m as f32,
            far_m: g.far_m as f32,
            orthographic: g.orthographic,
            texel_size_m: g.texel_size_m as f32,
            rect,
            uv_rect: [
                rect.x as f32 / atlas_w,
                rect.y as f32 / atlas_h,
                rect.size as f32 / atlas_w,
                rect.size as f32 / atlas_h,
            ],
            cascade: g.cascade,
            camera: inputs.camera,
            casters,
            footprint,
            changed,
        });
    }
    views_out
}
