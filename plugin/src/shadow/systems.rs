//! `prepare_shadow_views`: the one ECS system of the shadow module.
//!
//! Consumes `FrameLights` (which lights, in which order, and their GPU-ready position,
//! direction, range and cone), `ShadowSettings` on those lights, `FrameDraws` + `MeshStore`
//! (caster bounds), the shadow markers, `ExtractedView`, `ShadowConfig`, and ECS change
//! detection on lights and drawables; produces `FrameShadows` and updates `ShadowCache` (last
//! frame's atlas layout and each view as last rendered). See the module docs of `shadow` for
//! the dirty / budget rules; the steps are in the function body.

use std::collections::HashSet;
use std::time::Instant;

use bevy_ecs::prelude::*;
use glam::{DMat4, Mat4, Vec3};

use super::atlas::{self, TileRequest};
use super::cascades::{CascadeCamera, compute_cascades, fit_split_range};
use super::importance::{LightExtent, desired_tile_size, light_importance};
use super::views::{DepthBoxes, Frustum, point_views, spot_view, world_aabb};
use super::*;
use crate::camera::ExtractedView;
use crate::draws::FrameDraws;
use crate::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};
use crate::light::{DirectionalLight, FrameLights, PointLight, SpotLight, spot_bounding_sphere};
use crate::mesh::{Material, Mesh3d, MeshStore};
use crate::stats::FrameStats;
use crate::transform::GlobalTransform;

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
struct Candidate {
    entity: Entity,
    frame_light: usize,
    kind: ShadowLightKind,
    settings: ShadowSettings,
    importance: f32,
    views: u32,
}

/// A view's geometry, whatever its kind.
struct Geometry {
    light_from_world: DMat4,
    clip_from_world: DMat4,
    near_m: f64,
    far_m: f64,
    orthographic: bool,
    texel_size_m: f64,
    cascade: Option<CascadeRange>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    /// No valid content in the tile: always rendered.
    Must,
    /// Valid but outdated content: rendered within the budget.
    Stale,
    Clean,
}

/// Collects shadowed lights, allocates atlas tiles, computes every view, culls casters per
/// view and decides which views to re-render. Runs in `AntumbraSystems::FramePrepared` after
/// `cull_and_collect_lights` and `prepare_frame_draws`.
#[allow(clippy::too_many_arguments)]
pub fn prepare_shadow_views(
    config: Res<ShadowConfig>,
    view: Res<ExtractedView>,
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
        let world = world_aabb(
            local.0,
            local.1,
            &Mat4::from_cols_array_2d(&item.gpu.world_from_local),
        );
        let caster = !markers.0.contains(item.entity) && world.0.is_finite() && world.1.is_finite();
        if caster {
            scene = Some(scene.map_or(world, |(lo, hi)| (lo.min(world.0), hi.max(world.1))));
        }
        bounds.push(world);
        is_caster.push(caster);
    }
    let receives_shadow: Vec<bool> = draws
        .items
        .iter()
        .map(|d| !markers.1.contains(d.entity))
        .collect();
    let atlas_config = config.atlas.normalized();
    if !view.valid {
        cache.views.clear();
        frame.set_if_neq(FrameShadows {
            atlas_size: atlas_config.size,
            atlas_extent: cache.extent,
            light_shadow: vec![None; frame_lights.lights.len()],
            receives_shadow,
            ..Default::default()
        });
        return;
    }

    // 2. Shadowed lights in FrameLights order, with importance and desired tile size.
    let mut candidates = Vec::new();
    let mut seen = HashSet::new();
    let mut invalid = 0;
    for (i, (&e, gpu)) in frame_lights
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
        let pos = Vec3::from_array(gpu.position);
        let (kind, extent, views) = match gpu.kind {
            LIGHT_DIRECTIONAL => (
                ShadowLightKind::Directional,
                LightExtent::Directional,
                s.cascades.count,
            ),
            LIGHT_POINT => (
                ShadowLightKind::Point,
                LightExtent::Sphere {
                    center: pos,
                    radius: gpu.range,
                },
                6,
            ),
            LIGHT_SPOT => {
                let (center, radius) = spot_bounding_sphere(
                    pos,
                    Vec3::from_array(gpu.direction),
                    gpu.range,
                    spot_outer(gpu),
                );
                (
                    ShadowLightKind::Spot,
                    LightExtent::Sphere { center, radius },
                    1,
                )
            }
            _ => continue,
        };
        candidates.push(Candidate {
            entity: e,
            frame_light: i,
            kind,
            settings: *s,
            importance: light_importance(extent, view.position, view.fov_y_rad, s.priority),
            // Screen-mask lights ask the atlas for nothing.
            views: if s.technique.uses_screen_mask() {
                0
            } else {
                views
            },
        });
    }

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

    // 4. Views, casters and their state.
    let cam = CascadeCamera::from_view(&view);
    let receivers = visible_receiver_depths(&view, &cam, &bounds, &receives_shadow);
    let scene64 = scene.map(|(lo, hi)| (lo.as_dvec3(), hi.as_dvec3()));
    let mut lights_out: Vec<ShadowedLight> = Vec::new();
    let mut light_shadow = vec![None; frame_lights.lights.len()];
    // (key, caster entities, state, importance) per view, in output order.
    let mut built: Vec<(TileKey, Vec<Entity>, State, f32)> = Vec::new();
    for c in &candidates {
        let keys: Vec<TileKey> = (0..c.views)
            .map(|v| TileKey {
                light: c.entity,
                view: v,
            })
            .collect();
        if c.settings.technique.uses_screen_mask() {
            // No atlas tiles: the layer comes from `assign_mask_layers` below.
            light_shadow[c.frame_light] = Some(lights_out.len() as u32);
            lights_out.push(ShadowedLight {
                entity: c.entity,
                frame_light: c.frame_light as u32,
                kind: c.kind,
                technique: c.settings.technique,
                bias: c.settings.bias,
                views: Vec::new(),
                mask_layer: None,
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
        let gpu = &frame_lights.lights[c.frame_light];
        let own_size = match c.kind {
            ShadowLightKind::Directional => markers
                .2
                .get(c.entity)
                .map_or(0.0, |l| l.angular_diameter_rad),
            _ => gpu.radius,
        };
        let technique = resolve_light_size(c.settings.technique.clamped(), own_size);
        let li = lights_out.len();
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
                is_caster[i]
                    && (!compares
                        || shadow_reaches_a_receiver(
                            c.kind,
                            gpu,
                            bounds[i],
                            i,
                            &bounds,
                            &receives_shadow,
                            scene,
                        ))
            })
            .collect();
        // Spot and point views fit their depth range to these casters and the receivers.
        let boxes = DepthBoxes {
            bounds: &bounds,
            casters: &useful,
            receivers: &receives_shadow,
        };
        let geometry = view_geometry(
            c,
            gpu,
            (&rects, technique.filter_radius_texels()),
            &cam,
            (scene64, receivers),
            boxes,
        );
        for ((key, rect), g) in keys.into_iter().zip(rects).zip(geometry) {
            let frustum = Frustum::from_clip(&g.clip_from_world);
            let casters: Vec<u32> = (0..draws.items.len())
                .filter(|&i| useful[i] && frustum.intersects_aabb(bounds[i].0, bounds[i].1))
                .map(|i| i as u32)
                .collect();
            let entities: Vec<Entity> = casters
                .iter()
                .map(|&i| draws.items[i as usize].entity)
                .collect();
            let fresh = ShadowView {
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
                casters,
                dirty: true,
            };
            let state = match cache.views.get(&key) {
                None => State::Must,
                Some(old)
                    if !config.static_caching
                        || old.rendered.rect != rect
                        || old.technique != technique =>
                {
                    State::Must
                }
                Some(old) => {
                    let stale = old.pending > 0
                        || changed_lights.contains(&c.entity)
                        || old.rendered.clip_from_world != fresh.clip_from_world
                        || old.casters != entities
                        || entities
                            .iter()
                            .chain(&old.casters)
                            .any(|e| changed.contains(e));
                    if stale { State::Stale } else { State::Clean }
                }
            };
            built.push((key, entities, state, c.importance));
            views_out.push(fresh);
        }
        light_shadow[c.frame_light] = Some(li as u32);
        lights_out.push(ShadowedLight {
            entity: c.entity,
            frame_light: c.frame_light as u32,
            kind: c.kind,
            technique,
            bias: c.settings.bias.for_technique(&technique),
            views: views_out,
            mask_layer: None,
        });
    }
    assign_mask_layers(&mut lights_out);

    // 5. The update budget: views without content first (always), then the longest-waiting,
    // most important stale views.
    let must = built.iter().filter(|b| b.2 == State::Must).count();
    let mut stale: Vec<usize> = (0..built.len())
        .filter(|&i| built[i].2 == State::Stale)
        .collect();
    stale.sort_by(|&a, &b| {
        let (ka, kb) = (built[a].0, built[b].0);
        let pa = cache.views.get(&ka).map_or(0, |v| v.pending);
        let pb = cache.views.get(&kb).map_or(0, |v| v.pending);
        pb.cmp(&pa)
            .then(built[b].3.total_cmp(&built[a].3))
            .then(ka.cmp(&kb))
    });
    let room = (config.update_budget as usize).saturating_sub(must);
    let chosen: HashSet<usize> = stale.iter().take(room).copied().collect();

    // 6. Mark dirty views, keep deferred ones on their old content, refresh the cache.
    let (mut rendered, mut deferred) = (0, 0);
    let mut present = HashSet::new();
    let mut flat = 0;
    for light in &mut lights_out {
        for v in &mut light.views {
            let (_, entities, state, _) = &built[flat];
            let render = *state == State::Must || chosen.contains(&flat);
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
                        casters: entities.clone(),
                        technique: light.technique,
                        pending: 0,
                    },
                );
            } else if *state == State::Stale {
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

    let dropped_lights: HashSet<Entity> = alloc.dropped.iter().map(|k| k.light).collect();
    let counts = ShadowCounts {
        lights: lights_out.len() as u32,
        views_total: present.len() as u32,
        views_rendered: rendered,
        views_deferred: deferred,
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
        lowered: alloc.lowered,
        dropped: alloc.dropped,
        counts,
    });
    stats.record_cpu("prepare_shadow_views", start.elapsed());
}

/// Can the caster with world box `caster` (draw `index`) shadow any receiver of this light?
/// Its shadow volume — the box swept away from the light, to the light's range for spot and
/// point lights, across the casters' bounds for directional ones — is bounded by a box, which
/// must overlap the box of some shadow receiver by more than a hair (1e-4 of its size) on every
/// axis: touching, like a cube resting on a floor, is not shadowing. The caster counts as a
/// receiver of itself unless its box is flat (an axis-aligned plane cannot shadow itself).
/// Conservative: `true` when unsure (light inside the box, non-finite bounds, or more than
/// 4096 draws, where the pairwise test would cost more than it saves).
fn shadow_reaches_a_receiver(
    kind: ShadowLightKind,
    gpu: &GpuLight,
    caster: (Vec3, Vec3),
    index: usize,
    bounds: &[(Vec3, Vec3)],
    receives: &[bool],
    scene: Option<(Vec3, Vec3)>,
) -> bool {
    let (lo, hi) = caster;
    if bounds.len() > 4096 || !lo.is_finite() || !hi.is_finite() {
        return true;
    }
    let (vlo, vhi) = match kind {
        ShadowLightKind::Directional => {
            let Some((slo, shi)) = scene else {
                return true;
            };
            let sweep = Vec3::from_array(gpu.direction).normalize_or_zero() * (shi - slo).length();
            (lo + sweep.min(Vec3::ZERO), hi + sweep.max(Vec3::ZERO))
        }
        ShadowLightKind::Spot | ShadowLightKind::Point => {
            let p = Vec3::from_array(gpu.position);
            if p.cmpge(lo).all() && p.cmple(hi).all() {
                return true;
            }
            let (mut vlo, mut vhi) = (lo, hi);
            for k in 0..8 {
                let c = Vec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), hi, lo);
                let d = c - p;
                let far = p + d.normalize_or_zero() * d.length().max(gpu.range);
                (vlo, vhi) = (vlo.min(far), vhi.max(far));
            }
            (vlo, vhi)
        }
    };
    let flat = (hi - lo).min_element() <= 0.0;
    bounds
        .iter()
        .zip(receives)
        .enumerate()
        .any(|(j, (&(rlo, rhi), &receives))| {
            if !receives || (j == index && flat) || !rlo.is_finite() || !rhi.is_finite() {
                return false;
            }
            let eps = 1e-4 * (1.0 + (rhi - rlo).max_element());
            (vhi.min(rhi) - vlo.max(rlo)).cmpgt(Vec3::splat(eps)).all()
        })
}

/// The view-depth range (metres along the camera's forward axis, from the camera) of the
/// shadow receivers whose world bounds meet the view frustum, or `None` when none do.
fn visible_receiver_depths(
    view: &ExtractedView,
    cam: &CascadeCamera,
    bounds: &[(Vec3, Vec3)],
    receives: &[bool],
) -> Option<(f64, f64)> {
    // Camera-relative, so the clip keeps its precision far from the origin.
    let frustum = Frustum::from_clip(
        &(view.clip_from_world.as_dmat4() * glam::DMat4::from_translation(cam.position)),
    );
    let mut range: Option<(f64, f64)> = None;
    for (&(lo, hi), &receives) in bounds.iter().zip(receives) {
        if !receives || !lo.is_finite() || !hi.is_finite() {
            continue;
        }
        let (lo, hi) = (lo.as_dvec3() - cam.position, hi.as_dvec3() - cam.position);
        // The box test first: cheaper than clipping six faces, and rejects most boxes.
        if !frustum.intersects_aabb(lo.as_vec3(), hi.as_vec3()) {
            continue;
        }
        if let Some((a, b)) = frustum.clipped_extent(lo, hi, cam.forward) {
            let (a, b) = (a.max(cam.near_m), b.max(cam.near_m));
            range = Some(range.map_or((a, b), |(x, y)| (x.min(a), y.max(b))));
        }
    }
    range
}

fn spot_outer(gpu: &GpuLight) -> f32 {
    gpu.spot_cos_outer.clamp(-1.0, 1.0).acos()
}

/// One geometry per view of the light, for the tile edges the allocator granted.
/// `tiles`: the granted rects and the filter's padding in texels; `fit`: the casters' union
/// bounds and the visible receivers' view-depth range (cascades); `boxes`: every draw's bounds
/// (spot and point depth ranges).
fn view_geometry(
    c: &Candidate,
    gpu: &GpuLight,
    tiles: (&[AtlasRect], u32),
    cam: &CascadeCamera,
    fit: (Option<(glam::DVec3, glam::DVec3)>, Option<(f64, f64)>),
    boxes: DepthBoxes<'_>,
) -> Vec<Geometry> {
    let (rects, pad) = tiles;
    let (scene, receivers) = fit;
    let pos = Vec3::from_array(gpu.position);
    let dir = Vec3::from_array(gpu.direction);
    let perspective = |v: views::PerspectiveView, res: u32| Geometry {
        light_from_world: v.light_from_world,
        clip_from_world: v.clip_from_world,
        near_m: v.near_m,
        far_m: v.far_m,
        orthographic: false,
        texel_size_m: 2.0 * (0.5 * v.fov_rad).tan() / f64::from(res),
        cascade: None,
    };
    match c.kind {
        ShadowLightKind::Spot => {
            let res = rects[0].size;
            vec![perspective(
                spot_view(pos, dir, spot_outer(gpu), gpu.range, res, pad, boxes),
                res,
            )]
        }
        ShadowLightKind::Point => {
            // The allocator lowers a light's tiles together, so all faces share one edge.
            let res = rects[0].size;
            point_views(pos, gpu.range, res, pad, boxes)
                .into_iter()
                .map(|v| perspective(v, res))
                .collect()
        }
        ShadowLightKind::Directional => {
            let sizes: Vec<u32> = rects.iter().map(|r| r.size).collect();
            // Fitting moves where the splits start and end: the cascades see a camera whose
            // near plane and shadow distance are the fitted range.
            let mut settings = c.settings.cascades;
            let fit = settings.fit_to_receivers.then_some(receivers).flatten();
            let (near, far) = fit_split_range(cam.near_m, f64::from(settings.max_distance_m), fit);
            settings.max_distance_m = far as f32;
            let cam = CascadeCamera {
                near_m: near,
                ..*cam
            };
            compute_cascades(&cam, dir.as_dvec3(), &settings, &sizes, scene)
                .into_iter()
                .map(|k| Geometry {
                    light_from_world: k.light_from_world,
                    clip_from_world: k.clip_from_world,
                    near_m: 0.0,
                    far_m: k.reach_toward_light_m + k.reach_away_m,
                    orthographic: true,
                    texel_size_m: k.texel_size_m,
                    cascade: Some(CascadeRange {
                        near_m: k.near_m as f32,
                        far_m: k.far_m as f32,
                        blend_start_m: k.blend_start_m as f32,
                    }),
                })
                .collect()
        }
    }
}

/// PCSS with `light_size == 0` takes the light's own size (`radius_m` of a spot or point
/// light, `angular_diameter_rad` of a directional one); other techniques are unchanged.
pub fn resolve_light_size(t: ShadowTechnique, own_size: f32) -> ShadowTechnique {
    match t {
        ShadowTechnique::Pcss {
            light_size: 0.0,
            blocker_samples,
            filter_samples,
            max_penumbra_texels,
        } => ShadowTechnique::Pcss {
            light_size: own_size.max(0.0),
            blocker_samples,
            filter_samples,
            max_penumbra_texels,
        },
        other => other,
    }
}
