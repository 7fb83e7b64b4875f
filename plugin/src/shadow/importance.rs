//! How much a light's shadow matters on screen, and the tile edge that buys.
//!
//! Consumes a light's bounding sphere (or "directional"), the camera's position and vertical
//! fov, and the light's `ShadowSettings` (resolution hint, priority); produces an importance
//! (for the allocator's lower/drop order) and a desired tile edge.
//!
//! ## Formula
//! - Screen coverage of a sphere of radius `r` at distance `d` from the camera: the fraction of
//!   the screen's half-height it spans, `s = min(1, r / (max(d, r) · tan(fov_y / 2)))`. The
//!   distance enters here: coverage falls as `1/d`. A camera inside the sphere gives `s = 1`;
//!   a directional light lights the whole view, so `s = 1`.
//! - `importance = priority · s`.
//! - `desired edge = pow2_round(hint · min(1, importance))`, rounding to the nearest power of
//!   two in log₂ space, then the allocator clamps it to `[min_tile, max_tile]`. So a light
//!   filling half the screen's height asks for about half its hint per view; `priority > 1`
//!   lets a small light keep more of its hint but never asks for more than the hint.

use glam::Vec3;

/// The light's extent as importance sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightExtent {
    Directional,
    Sphere { center: Vec3, radius: f32 },
}

/// Fraction of the screen half-height the light covers, in [0, 1] (see the module docs).
pub fn screen_coverage(extent: LightExtent, camera: Vec3, fov_y_rad: f32) -> f32 {
    match extent {
        LightExtent::Directional => 1.0,
        LightExtent::Sphere { center, radius } => {
            // f64: a light of `range_m: f32::MAX` has a sphere whose distance overflows f32
            // (and would read as covering nothing).
            let r = f64::from(radius.max(0.0));
            let d = (center.as_dvec3() - camera.as_dvec3()).length().max(r);
            let t = f64::from((0.5 * fov_y_rad).tan().max(1e-6));
            if d <= 0.0 {
                return 1.0;
            }
            let s = r / (d * t);
            if s.is_finite() {
                s.clamp(0.0, 1.0) as f32
            } else {
                0.0
            }
        }
    }
}

/// `priority · coverage`, never negative or NaN.
pub fn light_importance(extent: LightExtent, camera: Vec3, fov_y_rad: f32, priority: f32) -> f32 {
    let i = priority * screen_coverage(extent, camera, fov_y_rad);
    if i.is_finite() { i.max(0.0) } else { 0.0 }
}

/// `pow2_round(hint · min(1, importance))` (at least 1; the allocator clamps further).
pub fn desired_tile_size(hint: u32, importance: f32) -> u32 {
    let importance = if importance.is_nan() {
        0.0
    } else {
        importance.clamp(0.0, 1.0)
    };
    let want = hint.max(1) as f32 * importance;
    if want <= 1.0 {
        return 1;
    }
    let exp = want.log2().round().clamp(0.0, 30.0) as u32;
    1 << exp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coverage_falls_with_distance_and_saturates_inside() {
        let fov = 90f32.to_radians(); // tan(45°) = 1
        let at = |d: f32| {
            screen_coverage(
                LightExtent::Sphere {
                    center: Vec3::new(0.0, 0.0, -d),
                    radius: 1.0,
                },
                Vec3::ZERO,
                fov,
            )
        };
        assert!((at(4.0) - 0.25).abs() < 1e-6);
        assert!((at(8.0) - 0.125).abs() < 1e-6);
        assert_eq!(at(0.5), 1.0);
        assert_eq!(
            screen_coverage(LightExtent::Directional, Vec3::ZERO, fov),
            1.0
        );
    }

    #[test]
    fn desired_size_is_a_power_of_two_scaled_by_importance() {
        assert_eq!(desired_tile_size(1024, 1.0), 1024);
        assert_eq!(desired_tile_size(1024, 5.0), 1024);
        assert_eq!(desired_tile_size(1024, 0.5), 512);
        assert_eq!(desired_tile_size(1024, 0.3), 256); // 307 → log2 8.26 → 256
        assert_eq!(desired_tile_size(1000, 1.0), 1024);
        assert_eq!(desired_tile_size(1024, 0.0), 1);
        assert_eq!(desired_tile_size(1024, f32::NAN), 1);
        for i in 0..100 {
            assert!(desired_tile_size(4096, i as f32 / 100.0).is_power_of_two());
        }
    }

    #[test]
    fn importance_is_never_nan() {
        let e = LightExtent::Sphere {
            center: Vec3::ZERO,
            radius: f32::INFINITY,
        };
        assert!(!light_importance(e, Vec3::ZERO, 1.0, 1.0).is_nan());
        // A spot of range f32::MAX: its sphere's centre is ~0.6·f32::MAX away, whose length
        // overflows f32; it still covers the screen like one of range 1000.
        let (center, radius) = crate::light::spot_bounding_sphere(
            Vec3::ZERO,
            Vec3::NEG_Y,
            f32::MAX,
            50f32.to_radians(),
        );
        let huge = LightExtent::Sphere { center, radius };
        assert_eq!(screen_coverage(huge, Vec3::new(0.0, 4.0, 7.0), 1.0), 1.0);
        assert_eq!(
            light_importance(LightExtent::Directional, Vec3::ZERO, 1.0, 2.0),
            2.0
        );
    }
}
