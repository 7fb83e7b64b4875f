//! The reference's unshadowed area lights: the emitter's area integral by sampling.
//!
//! Consumes an emitter (`shading::area::AreaGeometry`), its luminance, the surface and the
//! shading point; produces reflected radiance from `AREA_SAMPLES` stratified points of the
//! emitter, uniform in area (the rectangle's bilinear map, the disk's concentric map), seeded
//! from the point so the image does not depend on scheduling. It is what the GPU's LTC shading
//! (`shading::area`) is measured against; `area_shadow` draws its points with [`area_point`].

use glam::Vec3;

use super::sampling::{Pcg32, concentric_disc};
use crate::shading::area::AreaGeometry;
use crate::shading::{self, SurfaceParams};

/// Samples per area light per shading point (a 32 × 32 jittered grid over the emitter).
pub const AREA_SAMPLES: u32 = 1024;

/// Point `(u, v) ∈ [0, 1)²` on an emitter, uniform in area: the rectangle's bilinear map or
/// the disk's concentric map.
pub fn area_point(g: &AreaGeometry, u: f32, v: f32) -> Vec3 {
    let (a, b) = if g.disk {
        let (x, y) = concentric_disc(u, v);
        (x * g.half_size.x, y * g.half_size.x)
    } else {
        (
            (2.0 * u - 1.0) * g.half_size.x,
            (2.0 * v - 1.0) * g.half_size.y,
        )
    };
    g.center + g.tangent * a + g.bitangent() * b
}

/// Seed of a shading point's area samples: its position's bits (deterministic, and
/// decorrelated between neighbouring pixels).
fn point_seed(p: Vec3) -> u64 {
    let [x, y, z] = p.to_array().map(f32::to_bits);
    ((x as u64) << 32 | y as u64) ^ (z as u64).rotate_left(17) ^ 0x5EED_A4EA
}

/// Unshadowed radiance (nits) from an area light of `luminance` (colour × nits) at `p`: the
/// emitter's area integral `∫ L · f · (n·l) · (−l·n_e) / r² dA`, estimated with `samples`
/// stratified points (a jittered √n × √n grid, seeded from `p`), times the range window on the
/// distance to the emitter; one-sided like the GPU's LTC evaluation (`shading::area`).
#[allow(clippy::too_many_arguments)]
pub fn area_light_reference(
    surface: &SurfaceParams,
    g: &AreaGeometry,
    luminance: Vec3,
    range: f32,
    p: Vec3,
    n: Vec3,
    v: Vec3,
    samples: u32,
) -> Vec3 {
    let window = g.window_at(p, range);
    if window <= 0.0 {
        return Vec3::ZERO;
    }
    let side = (samples as f32).sqrt().max(1.0) as u32;
    let mut rng = Pcg32::new(point_seed(p));
    let area = if g.disk {
        std::f32::consts::PI * g.half_size.x * g.half_size.x
    } else {
        4.0 * g.half_size.x * g.half_size.y
    };
    let mut sum = Vec3::ZERO;
    for k in 0..side * side {
        let u = ((k % side) as f32 + rng.next_f32()) / side as f32;
        let w = ((k / side) as f32 + rng.next_f32()) / side as f32;
        let q = area_point(g, u.min(1.0 - f32::EPSILON), w.min(1.0 - f32::EPSILON));
        let to = q - p;
        let r2 = to.length_squared();
        if r2 <= 0.0 {
            continue;
        }
        let l = to / r2.sqrt();
        let cos_e = -l.dot(g.normal);
        if cos_e <= 0.0 {
            continue;
        }
        sum += shading::brdf_times_n_dot_l(surface, n, v, l) * (cos_e / r2);
    }
    luminance * (window * area / (side * side) as f32) * sum
}
