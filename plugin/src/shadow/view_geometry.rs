//! The geometry of one shadowed light's views: `view_geometry` turns a candidate light, its
//! granted atlas tiles and the frame's fit (caster bounds, receiver depths, the camera's
//! cascade splits) into each view's `light_from_world`, `clip_from_world`, depth range and
//! texel size; `resolve_light_size` gives PCSS the light's own size.
//!
//! Pure functions of `prepare_shadow_views`' inputs (no ECS access), split out of
//! `systems.rs` so that file stays the system's steps. Positions are f64 until the matrices
//! are built; the cone is the extracted angle (never decoded from a cosine).

use glam::DMat4;

use super::cascades::{CascadeCamera, compute_cascades, fit_split_range};
use super::systems::Candidate;
use super::views::{DepthBoxes, point_views, spot_view};
use super::*;
use crate::light::ExtractedLight;

/// A view's geometry, whatever its kind.
pub(super) struct Geometry {
    pub(super) light_from_world: DMat4,
    pub(super) clip_from_world: DMat4,
    pub(super) near_m: f64,
    pub(super) far_m: f64,
    pub(super) orthographic: bool,
    pub(super) texel_size_m: f64,
    pub(super) cascade: Option<CascadeRange>,
}

/// One geometry per view of the light, for the tile edges the allocator granted.
/// `tiles`: the granted rects and the filter's padding in texels; `fit`: the casters' union
/// bounds and the visible receivers' view-depth range (cascades); `boxes`: every draw's bounds
/// (spot and point depth ranges).
pub(super) fn view_geometry(
    c: &Candidate,
    light: &ExtractedLight,
    tiles: (&[AtlasRect], u32),
    cam: &CascadeCamera,
    fit: (Option<(glam::DVec3, glam::DVec3)>, Option<(f64, f64)>),
    boxes: DepthBoxes<'_>,
) -> Vec<Geometry> {
    let (rects, pad) = tiles;
    let (scene, receivers) = fit;
    let pos = light.position_f32();
    let dir = light.direction;
    // The cone as extracted (radians; never decoded from a cosine); an area light's view is
    // the wide frustum of `area` and reaches its range beyond the emitter's edge.
    let (outer_angle_rad, range_m) = if light.is_area() {
        (
            area::AREA_SHADOW_HALF_ANGLE_RAD,
            light.range_m + light.area_extent_m(),
        )
    } else {
        (
            light.spot_angles_rad().map_or(0.0, |(_, outer)| outer),
            light.range_m,
        )
    };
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
                spot_view(pos, dir, outer_angle_rad, range_m, res, pad, boxes),
                res,
            )]
        }
        ShadowLightKind::Point => {
            // The allocator lowers a light's tiles together, so all faces share one edge.
            let res = rects[0].size;
            point_views(pos, light.range_m, res, pad, boxes)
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
