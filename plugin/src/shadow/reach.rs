//! Which draws matter to a shadow view, from boxes alone: whether a caster's shadow can reach
//! any receiver, and the view-depth range of the receivers the camera sees.
//!
//! Consumes world-space draw bounds (min, max corners), the receiver flags and the light's
//! position, direction and range; produces booleans and depth ranges. Conservative: a test that
//! cannot decide (non-finite bounds, a light inside the box, too many draws) keeps the draw, so
//! leaving a caster out never removes a shadow that the reference would see.

use glam::Vec3;

use super::ShadowLightKind;
use super::cascades::CascadeCamera;
use super::views::Frustum;
use crate::camera::ExtractedView;
use crate::light::ExtractedLight;

/// Can the caster with world box `caster` (draw `index`) shadow any receiver of this light?
/// Its shadow volume — the box swept away from the light, to the light's range for spot and
/// point lights, across the casters' bounds for directional ones — is bounded by a box, which
/// must overlap the box of some shadow receiver by more than a hair (1e-4 of its size) on every
/// axis: touching, like a cube resting on a floor, is not shadowing. The caster counts as a
/// receiver of itself unless its box is flat (an axis-aligned plane cannot shadow itself).
/// Conservative: `true` when unsure (light inside the box, non-finite bounds, or more than
/// 4096 draws, where the pairwise test would cost more than it saves).
pub(super) fn shadow_reaches_a_receiver(
    kind: ShadowLightKind,
    light: &ExtractedLight,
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
            let sweep = light.direction.normalize_or_zero() * (shi - slo).length();
            (lo + sweep.min(Vec3::ZERO), hi + sweep.max(Vec3::ZERO))
        }
        ShadowLightKind::Spot | ShadowLightKind::Point => {
            let p = light.position_f32();
            if p.cmpge(lo).all() && p.cmple(hi).all() {
                return true;
            }
            let (mut vlo, mut vhi) = (lo, hi);
            for k in 0..8 {
                let c = Vec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), hi, lo);
                let d = c - p;
                let far = p + d.normalize_or_zero() * d.length().max(light.range_m);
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
pub(super) fn visible_receiver_depths(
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
