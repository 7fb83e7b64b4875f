//! The last guard between the ECS and the GPU light list.
//!
//! Consumes the packed `GpuLight`s of a frame (with their entities); produces the same list
//! with every light the shaders could turn into Inf/NaN removed or made safe: non-finite
//! positions, directions, ranges or cone cosines (a NaN transform, a zero quaternion) drop the
//! light; intensities are capped at [`MAX_INTENSITY`]; directions are renormalised; spot cones
//! narrower than f32 resolves are widened ([`super::spot_cone_cosines`]); an infinite range
//! (an unbounded light) becomes `LIGHT_FLAG_UNBOUNDED` plus its finite culling radius
//! ([`super::unbounded_cull_radius_m`]), so GPU data never holds an infinity. Validation refuses bad
//! component values earlier; this catches what validation cannot see (transforms, products
//! such as colour × intensity that overflow).

use bevy_ecs::entity::Entity;
use glam::Vec3;

use crate::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_FLAG_UNBOUNDED, LIGHT_SPOT};

/// Largest per-channel light intensity (cd, or lux for directional lights) sent to the GPU.
/// With the 1 cm distance clamp (×10⁴) and the GGX peak at minimum roughness (≈ 10⁵) the
/// shaders' products stay below f32::MAX (3.4·10³⁸) with a wide margin: 10²⁰·10⁴·10⁵ = 10²⁹.
pub const MAX_INTENSITY: f32 = 1e20;

/// Cosine of [`super::MIN_SPOT_ANGLE_RAD`]: outer-cone cosines above it are lowered to it.
pub fn max_spot_cos_outer() -> f32 {
    super::MIN_SPOT_ANGLE_RAD.cos()
}

/// Makes one light safe for the shaders, or `None` when it cannot be (see the module docs).
pub fn sanitize_light(mut l: GpuLight) -> Option<GpuLight> {
    let intensity = Vec3::from_array(l.intensity);
    if intensity.is_nan() {
        return None;
    }
    l.intensity = intensity
        .clamp(Vec3::ZERO, Vec3::splat(MAX_INTENSITY))
        .to_array();
    let dir = Vec3::from_array(l.direction);
    let needs_dir = l.kind == LIGHT_DIRECTIONAL || l.kind == LIGHT_SPOT;
    if needs_dir {
        let d = super::normalize_or(dir, Vec3::ZERO);
        if d == Vec3::ZERO {
            return None;
        }
        l.direction = d.to_array();
    }
    if l.kind != LIGHT_DIRECTIONAL {
        let p = Vec3::from_array(l.position);
        if !p.is_finite() || l.range.is_nan() || l.range <= 0.0 || !l.radius.is_finite() {
            return None;
        }
        // An unbounded light (range +∞): no window on the GPU (the flag) and, for culling,
        // the finite radius where its brightest channel falls to the cut-off illuminance.
        if l.range == f32::INFINITY {
            let peak = Vec3::from_array(l.intensity).max_element();
            l.range = super::unbounded_cull_radius_m(peak);
            l.flags |= LIGHT_FLAG_UNBOUNDED;
        }
    }
    if l.kind == LIGHT_SPOT {
        if !(l.spot_cos_outer.is_finite() && l.spot_cos_inner.is_finite()) {
            return None;
        }
        let max_outer = max_spot_cos_outer();
        if l.spot_cos_outer > max_outer {
            l.spot_cos_outer = max_outer;
        }
        l.spot_cos_inner = l.spot_cos_inner.clamp(l.spot_cos_outer, 1.0);
    }
    Some(l)
}

/// Applies [`sanitize_light`] to a frame's list, keeping `entities` aligned; returns how many
/// lights were dropped.
pub fn sanitize_frame_lights(lights: &mut Vec<GpuLight>, entities: &mut Vec<Entity>) -> u32 {
    debug_assert_eq!(lights.len(), entities.len());
    let mut dropped = 0;
    let mut keep = 0;
    for i in 0..lights.len() {
        match sanitize_light(lights[i]) {
            Some(l) => {
                lights[keep] = l;
                if i < entities.len() {
                    entities[keep] = entities[i];
                }
                keep += 1;
            }
            None => dropped += 1,
        }
    }
    lights.truncate(keep);
    entities.truncate(keep.min(entities.len()));
    dropped
}

/// Ambient radiance with NaN → 0 and the same cap as lights.
pub fn sanitize_ambient(nits: Vec3) -> Vec3 {
    if nits.is_nan() {
        return Vec3::ZERO;
    }
    nits.clamp(Vec3::ZERO, Vec3::splat(MAX_INTENSITY))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu_types::LIGHT_POINT;

    fn point() -> GpuLight {
        GpuLight {
            position: [0.0, 1.0, 0.0],
            range: 5.0,
            kind: LIGHT_POINT,
            intensity: [1.0; 3],
            ..Default::default()
        }
    }

    #[test]
    fn nonfinite_lights_are_dropped_and_entities_stay_aligned() {
        let mut nan = point();
        nan.position[0] = f32::NAN;
        let mut sun = GpuLight {
            kind: LIGHT_DIRECTIONAL,
            intensity: [f32::INFINITY, 1.0, 1.0],
            direction: [0.0, 0.0, 0.0],
            ..Default::default()
        };
        let mut lights = vec![point(), nan, sun, point()];
        let mut entities: Vec<Entity> = (1..=4)
            .map(Entity::from_raw_u32)
            .map(Option::unwrap)
            .collect();
        let dropped = sanitize_frame_lights(&mut lights, &mut entities);
        assert_eq!(dropped, 2);
        assert_eq!(lights.len(), 2);
        assert_eq!(
            entities,
            vec![
                Entity::from_raw_u32(1).unwrap(),
                Entity::from_raw_u32(4).unwrap()
            ]
        );
        sun.direction = [0.0, -2.0, 0.0];
        let s = sanitize_light(sun).unwrap();
        assert_eq!(s.intensity[0], MAX_INTENSITY);
        assert_eq!(s.direction, [0.0, -1.0, 0.0]);
    }

    /// An infinite range never reaches the GPU: it becomes the flag plus the finite culling
    /// radius of the brightest channel (after the intensity cap).
    #[test]
    fn infinite_range_becomes_the_unbounded_flag_and_a_finite_radius() {
        let mut l = point();
        l.range = f32::INFINITY;
        l.intensity = [40.0, 90.0, 10.0];
        let s = sanitize_light(l).unwrap();
        assert_ne!(s.flags & LIGHT_FLAG_UNBOUNDED, 0);
        assert_eq!(s.range, super::super::unbounded_cull_radius_m(90.0));
        assert!((s.range - 300.0).abs() < 1e-3, "{}", s.range);
        l.intensity = [f32::INFINITY; 3];
        let s = sanitize_light(l).unwrap();
        assert!(
            s.range.is_finite() && (s.range * s.range).is_finite(),
            "{}",
            s.range
        );
        // A finite range is left alone and unflagged.
        let s = sanitize_light(point()).unwrap();
        assert_eq!((s.range, s.flags & LIGHT_FLAG_UNBOUNDED), (5.0, 0));
        // −∞ is not unbounded: dropped like any other non-positive range.
        l.range = f32::NEG_INFINITY;
        assert!(sanitize_light(l).is_none());
    }

    #[test]
    fn narrow_spot_cones_are_widened_to_what_f32_resolves() {
        let spot = GpuLight {
            kind: LIGHT_SPOT,
            direction: [0.0, -1.0, 0.0],
            spot_cos_outer: 0.001f32.to_radians().cos(),
            spot_cos_inner: 1.0,
            ..point()
        };
        assert_eq!(spot.spot_cos_outer, 1.0, "f32 rounds cos 0.001° to 1");
        let s = sanitize_light(spot).unwrap();
        assert!(s.spot_cos_outer < 1.0 && s.spot_cos_inner >= s.spot_cos_outer);
        // A ray 0.05° off the axis is lit.
        let cd = 0.05f32.to_radians().cos();
        assert!(super::super::spot_factor(cd, s.spot_cos_outer, s.spot_cos_inner, false) > 0.0);
    }
}
