//! Per-object light lists for the multi-pass mode: pure functions over plain data.

use glam::{Mat4, Vec3};

use crate::render::clustered::area_bounds::AreaBox;
use crate::render::clustered::assign::{light_sphere, sphere_touches_aabb};
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL};

/// World-space AABB of a local AABB under `world_from_local`.
pub fn world_aabb(world_from_local: &Mat4, (lo, hi): (Vec3, Vec3)) -> (Vec3, Vec3) {
    let center = world_from_local.transform_point3((lo + hi) * 0.5);
    let half = (hi - lo) * 0.5;
    let m = glam::Mat3::from_mat4(*world_from_local);
    let extent = Vec3::new(
        m.row(0).abs().dot(half),
        m.row(1).abs().dot(half),
        m.row(2).abs().dot(half),
    );
    (center - extent, center + extent)
}

/// (draw, light) pairs, draw-major and ascending: every light touching each draw's world
/// bounds (`None` bounds: the draw is skipped). Directional lights touch everything.
pub fn object_light_pairs(bounds: &[Option<(Vec3, Vec3)>], lights: &[GpuLight]) -> Vec<[u32; 2]> {
    let spheres: Vec<_> = lights.iter().map(light_sphere).collect();
    let boxes: Vec<_> = lights.iter().map(AreaBox::of).collect();
    let mut pairs = Vec::new();
    for (di, b) in bounds.iter().enumerate() {
        let Some((lo, hi)) = b else { continue };
        for (li, (light, sphere)) in lights.iter().zip(&spheres).enumerate() {
            let touches = match sphere {
                Some((c, r)) => {
                    sphere_touches_aabb(*c, *r, *lo, *hi)
                        && boxes[li].is_none_or(|b| b.touches_aabb(*lo, *hi))
                }
                None => light.kind == LIGHT_DIRECTIONAL,
            };
            if touches {
                pairs.push([di as u32, li as u32]);
            }
        }
    }
    pairs
}
