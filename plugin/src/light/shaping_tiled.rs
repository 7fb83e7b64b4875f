//! Tiled light-space cookies on directional lights (cloud shadows): the tiling parameters,
//! the clock that scrolls them, and their uv mapping and wrapped sampling — mirrored in
//! `render/shaping/shaping.inc.wgsl` (`cookie_sample_wrapped`), used by the CPU reference
//! through `LightShape::factor`. See the "Tiled cookies" paragraph of `light::shaping`.

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec2, Vec3, Vec4};

use super::shaping::{COOKIE_LEVELS, COOKIE_SIZE};

/// How a `CookieKind::Tiled` cookie covers light space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CookieTiling {
    /// Edge of one tile of the image in light space, metres (> 0).
    pub scale_m: f32,
    /// Drift of the pattern in the light's local x, y, metres per second.
    pub scroll_m_per_s: Vec2,
}

impl Default for CookieTiling {
    fn default() -> Self {
        CookieTiling {
            scale_m: 20.0,
            scroll_m_per_s: Vec2::ZERO,
        }
    }
}

/// Time driving scrolling cookies (seconds; the app advances it, e.g. by its frame time).
/// A frame whose lights have no tiled cookie ignores it.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct CookieClock {
    pub elapsed_s: f64,
}

/// A tiled cookie's light-space → uv matrix at time `elapsed_s` (see the module docs).
pub fn tiled_uv_from_world(light_from_world: Mat4, tiling: CookieTiling, elapsed_s: f64) -> Mat4 {
    let scale = tiling.scale_m.max(1e-6) as f64;
    let shift = |v: f32| ((v as f64 * elapsed_s) % scale) as f32;
    let offset = Vec2::new(
        shift(tiling.scroll_m_per_s.x),
        shift(tiling.scroll_m_per_s.y),
    );
    Mat4::from_scale(Vec3::new(1.0 / scale as f32, 1.0 / scale as f32, 1.0))
        * Mat4::from_translation(-offset.extend(0.0))
        * light_from_world
}

/// Tiled-cookie uv (not wrapped) of world point p.
pub fn cookie_uv_tiled(uv_from_world: Mat4, p: Vec3) -> Vec2 {
    uv_from_world.transform_point3(p).truncate()
}

/// `cookie_sample` with repeat addressing (tiled cookies).
pub fn cookie_sample_wrapped(levels: &[Vec<Vec4>], uv: Vec2, lod: f32) -> Vec3 {
    let l0 = lod.floor().max(0.0) as u32;
    let l1 = (l0 + 1).min(COOKIE_LEVELS - 1);
    let t = lod - l0 as f32;
    let uv = uv - uv.floor();
    let a = cookie_bilinear_wrapped(&levels[l0 as usize], COOKIE_SIZE >> l0, uv);
    let b = cookie_bilinear_wrapped(&levels[l1 as usize], COOKIE_SIZE >> l1, uv);
    a + (b - a) * t
}

fn cookie_bilinear_wrapped(texels: &[Vec4], size: u32, uv: Vec2) -> Vec3 {
    let fx = uv.x * size as f32 - 0.5;
    let fy = uv.y * size as f32 - 0.5;
    let (bx, by) = (fx.floor(), fy.floor());
    let (tx, ty) = (fx - bx, fy - by);
    let n = size as i32;
    let (x0, y0) = ((bx as i32).rem_euclid(n), (by as i32).rem_euclid(n));
    let (x1, y1) = ((x0 + 1) % n, (y0 + 1) % n);
    let at = |x: i32, y: i32| texels[(y * n + x) as usize].truncate();
    let top = at(x0, y0) + (at(x1, y0) - at(x0, y0)) * tx;
    let bottom = at(x0, y1) + (at(x1, y1) - at(x0, y1)) * tx;
    top + (bottom - top) * ty
}
