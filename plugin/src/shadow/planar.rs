//! Planar projected shadows, CPU side (seed §3 "planar shadows"; Blinn 1988, "Me and my
//! (fake) shadow"): the receiver component, the projection matrix and the frame's receivers.
//!
//! Consumes [`PlanarShadowReceiver`] on drawables (with `Mesh3d`, `GlobalTransform` through
//! `FrameDraws`), `NotShadowCaster` / `NotShadowReceiver` and `MeshStore`; produces
//! [`FramePlanar`] in `FrameShadows::planar`: every receiver's world plane (unit normal, f64)
//! and draw index, the draws that cast, and the receivers refused (mesh not flat, bad plane),
//! each refused once with a `log::warn!` naming the entity and the mesh.
//!
//! Invariants: a receiver's plane is `n·x + d = 0` with `|n| = 1` in world metres; a draw is
//! in `casters` when it is opaque and has no `NotShadowCaster`; a receiver never casts onto its
//! own plane (the renderer skips it). Lights with `ShadowTechnique::Planar` take their
//! visibility from the screen-space mask, which `render::shadow::planar` writes from this.
//!
//! Why the projection lives here as a pure function: the renderer, the tests and the docs use
//! the same `S = (P·L)·I − L·Pᵀ`, and its edge cases (light on the plane, grazing
//! directional light, far from the origin) are unit-tested without a GPU.

use std::collections::HashSet;

use bevy_ecs::prelude::*;
use glam::{DMat4, DVec3, DVec4, Vec3};
use serde::{Deserialize, Serialize};

use super::{FrameShadows, NotShadowCaster, NotShadowReceiver};
use crate::draws::FrameDraws;
use crate::mesh::{MeshData, MeshStore};

/// A plane in the entity's local space: the points `x` with `normal · x = offset_m`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReceiverPlane {
    /// Non-zero, finite; need not be unit length (it is normalised).
    pub normal: Vec3,
    /// Metres along `normal` (divided by its length), finite.
    #[serde(default)]
    pub offset_m: f32,
}

/// This drawable receives planar projected shadows from lights whose technique is
/// `ShadowTechnique::Planar`: the casters are projected onto its plane.
///
/// `plane: None` (the default) fits the plane to the mesh, which must be flat: every vertex
/// within [`FLATNESS_TOLERANCE`] × the mesh's bounding-box diagonal of one plane; a mesh that
/// is not is refused with a warning naming it (it then receives no planar shadows). A given
/// plane is used as is, in the entity's local space (it moves with the entity).
#[derive(Component, Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlanarShadowReceiver {
    pub plane: Option<ReceiverPlane>,
}

/// How far (relative to the bounding-box diagonal) a vertex may be from the fitted plane.
pub const FLATNESS_TOLERANCE: f64 = 1e-4;

/// Casters closer to the receiver's plane than this (metres, on the light's side) are not
/// projected: geometry lying in the plane (a coplanar tile, a cube's bottom face) cannot block
/// a ray that leaves the plane, and projecting it would shadow the receiver with itself.
pub const MIN_CASTER_HEIGHT_M: f64 = 1e-4;

/// `|P·L|` below this (metres for a point light, cosine for a directional one): the light is
/// in the receiver's plane, every projection goes to infinity and the light grazes the
/// receiver (N·L = 0): nothing is projected.
pub const MIN_LIGHT_HEIGHT: f64 = 1e-7;

impl ReceiverPlane {
    /// Refuses a zero or non-finite normal and a non-finite offset.
    pub fn validate(&self) -> Result<(), String> {
        let l = self.normal.length();
        if !(l.is_finite() && l > 1e-12) {
            return Err(format!(
                "must be finite and non-zero, got {:?}",
                self.normal.to_array()
            ));
        }
        if !self.offset_m.is_finite() {
            return Err(format!("offset_m must be finite, got {}", self.offset_m));
        }
        Ok(())
    }

    /// `(n, d)` with `n·x + d = 0`, `|n| = 1`.
    pub fn to_vec4(&self) -> DVec4 {
        let n = self.normal.as_dvec3();
        let l = n.length();
        DVec4::from((n / l, -(self.offset_m as f64) / l))
    }
}

/// The light as the projection sees it: `(position, 1)` for point and spot lights,
/// `(direction towards the light, 0)` for directional ones.
pub fn light_vector(position: DVec3, towards_light: DVec3, directional: bool) -> DVec4 {
    if directional {
        DVec4::from((towards_light.normalize_or_zero(), 0.0))
    } else {
        DVec4::from((position, 1.0))
    }
}

/// The planar projection matrix `S = (P·L)·I − L·Pᵀ` (Blinn 1988): `S·x` is the point where the
/// line from the light `L` through `x` meets the plane `P` (homogeneous). Its `w` is
/// `P·L − L.w·(P·x)`: positive for points between the light and the plane, ≤ 0 for points
/// at or beyond the light's height (they would project "through" the light: anti-shadows),
/// which the renderer discards per fragment.
pub fn planar_projection(plane: DVec4, light: DVec4) -> DMat4 {
    let dot = plane.dot(light);
    // Columns of L·Pᵀ: column j = L · P[j].
    let outer = DMat4::from_cols(
        light * plane.x,
        light * plane.y,
        light * plane.z,
        light * plane.w,
    );
    DMat4::from_diagonal(DVec4::splat(dot)) - outer
}

/// `plane` (unit normal) turned so the light is on its positive side (`P·L > 0`), or `None`
/// when the light is in the plane (`|P·L| <` [`MIN_LIGHT_HEIGHT`]). Then `S` (of the returned
/// plane) gives `w > 0` for casters between the light and the plane, and `P·x > 0` is the
/// light's side: the renderer keeps fragments with both.
pub fn orient_toward_light(plane: DVec4, light: DVec4) -> Option<DVec4> {
    let d = plane.dot(light);
    if !d.is_finite() || d.abs() < MIN_LIGHT_HEIGHT {
        return None;
    }
    Some(if d > 0.0 { plane } else { -plane })
}

/// `S` scaled so its largest entry is 1 (homogeneous, so the same projection): keeps f32
/// entries in range for lights far from the origin.
pub fn normalized_projection(plane: DVec4, light: DVec4) -> DMat4 {
    let s = planar_projection(plane, light);
    let max = s.to_cols_array().iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if max > 0.0 && max.is_finite() {
        s * (1.0 / max)
    } else {
        s
    }
}

/// Why a mesh has no plane.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlaneError {
    #[error("mesh \"{mesh}\" has no triangle with an area")]
    Degenerate { mesh: String },
    #[error(
        "mesh \"{mesh}\" is not flat: a vertex is {off_m:.4} m off its plane (tolerance {tolerance_m:.2e} m)"
    )]
    NotFlat {
        mesh: String,
        off_m: f64,
        tolerance_m: f64,
    },
}

/// The local-space plane (unit normal, along the largest triangle's normal) of a flat mesh.
pub fn mesh_plane(mesh: &MeshData) -> Result<DVec4, PlaneError> {
    let p = |i: u32| {
        mesh.vertices
            .get(i as usize)
            .map(|v| Vec3::from_array(v.position).as_dvec3())
    };
    let mut best: Option<(f64, DVec3, DVec3)> = None;
    for tri in mesh.indices.chunks_exact(3) {
        let (Some(a), Some(b), Some(c)) = (p(tri[0]), p(tri[1]), p(tri[2])) else {
            continue;
        };
        let n = (b - a).cross(c - a);
        let area = n.length();
        if area.is_finite() && area > best.map_or(0.0, |b| b.0) {
            best = Some((area, n / area, a));
        }
    }
    let degenerate = || PlaneError::Degenerate {
        mesh: mesh.name.clone(),
    };
    let (_, n, a) = best.ok_or_else(degenerate)?;
    let plane = DVec4::from((n, -n.dot(a)));
    let (lo, hi) = mesh.aabb();
    let tolerance_m = FLATNESS_TOLERANCE * (hi - lo).as_dvec3().length().max(1e-6);
    let off_m = mesh
        .vertices
        .iter()
        .map(|v| {
            plane
                .dot(DVec4::from((Vec3::from_array(v.position).as_dvec3(), 1.0)))
                .abs()
        })
        .fold(0.0f64, f64::max);
    if off_m > tolerance_m {
        return Err(PlaneError::NotFlat {
            mesh: mesh.name.clone(),
            off_m,
            tolerance_m,
        });
    }
    Ok(plane)
}

/// `plane` (local, `n·x + d = 0`) in world space through `world_from_local`, unit normal.
/// `None` for a singular transform.
pub fn plane_to_world(plane: DVec4, world_from_local: DMat4) -> Option<DVec4> {
    let det = world_from_local.determinant();
    if !(det.is_finite() && det.abs() > 1e-30) {
        return None;
    }
    // x_local = M⁻¹ x_world, so P_local · (M⁻¹ x) = (M⁻ᵀ P_local) · x.
    let p = world_from_local.inverse().transpose() * plane;
    let l = p.truncate().length();
    (l.is_finite() && l > 0.0).then(|| p / l)
}

/// `plane` (world, unit normal) measured from `origin`: `n·(x' + o) + d = n·x' + (d + n·o)`.
pub fn rebase_plane(plane: DVec4, origin: DVec3) -> DVec4 {
    DVec4::from((plane.truncate(), plane.w + plane.truncate().dot(origin)))
}

/// One planar receiver of the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarReceiver {
    pub entity: Entity,
    /// Index into `FrameDraws::items`.
    pub draw: u32,
    /// World plane, `n·x + d = 0`, `|n| = 1`, metres (f64).
    pub plane: DVec4,
}

/// The frame's planar receivers and casters (`FrameShadows::planar`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FramePlanar {
    /// In `FrameDraws` order.
    pub receivers: Vec<PlanarReceiver>,
    /// Indices into `FrameDraws::items` of the opaque draws without `NotShadowCaster`.
    pub casters: Vec<u32>,
    /// Entities with `PlanarShadowReceiver` that receive nothing, and why.
    pub refused: Vec<(Entity, String)>,
}

/// Builds `FrameShadows::planar` from the receivers and the draw list. Runs in
/// `AntumbraSystems::FramePrepared` after `prepare_shadow_views` (which keeps the field).
#[allow(clippy::too_many_arguments)]
pub fn prepare_planar_receivers(
    draws: Res<FrameDraws>,
    meshes: Res<MeshStore>,
    receivers: Query<&PlanarShadowReceiver>,
    not_casters: Query<(), With<NotShadowCaster>>,
    not_receivers: Query<(), With<NotShadowReceiver>>,
    mut warned: Local<HashSet<(Entity, String)>>,
    mut frame: ResMut<FrameShadows>,
) {
    let mut out = FramePlanar::default();
    let any_planar_light = frame
        .lights
        .iter()
        .any(|l| matches!(l.technique, super::ShadowTechnique::Planar { .. }));
    if any_planar_light {
        for (i, item) in draws.items.iter().enumerate() {
            if !item.blend && not_casters.get(item.entity).is_err() {
                out.casters.push(i as u32);
            }
            let Ok(receiver) = receivers.get(item.entity) else {
                continue;
            };
            if not_receivers.get(item.entity).is_ok() || item.blend {
                continue;
            }
            let local = match (&receiver.plane, meshes.get(item.mesh)) {
                (Some(p), _) => p
                    .validate()
                    .map(|_| p.to_vec4())
                    .map_err(|e| format!("plane.normal {e}")),
                (None, Some(mesh)) => mesh_plane(mesh).map_err(|e| e.to_string()),
                (None, None) => continue, // not loaded yet
            };
            let world = local.and_then(|p| {
                plane_to_world(p, item.world_from_local.as_dmat4())
                    .ok_or_else(|| "its transform is singular".to_owned())
            });
            match world {
                Ok(plane) => out.receivers.push(PlanarReceiver {
                    entity: item.entity,
                    draw: i as u32,
                    plane,
                }),
                Err(why) => {
                    if warned.insert((item.entity, why.clone())) {
                        log::warn!(
                            "PlanarShadowReceiver on {:?}: {why}; it receives no planar shadows",
                            item.entity
                        );
                    }
                    out.refused.push((item.entity, why));
                }
            }
        }
    }
    if frame.planar != out {
        frame.planar = out;
    }
}

#[cfg(test)]
#[path = "planar_tests.rs"]
mod tests;
