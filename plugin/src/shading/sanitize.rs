//! The limits of the last guard between the ECS and the GPU light list.
//!
//! Consumes plain numbers; produces the caps the light extraction applies
//! (`light::sanitize_light`, on CPU-typed `ExtractedLight`s): the intensity cap
//! [`MAX_INTENSITY`], the narrowest spot cone's cosine and the sanitized ambient term.
//! Validation refuses bad component values earlier; these catch what validation cannot see
//! (transforms, products such as colour × intensity that overflow).

use glam::Vec3;

/// Largest per-channel light intensity (cd, or lux for directional lights) sent to the GPU.
/// With the 1 cm distance clamp (×10⁴) and the GGX peak at minimum roughness (≈ 10⁵) the
/// shaders' products stay below f32::MAX (3.4·10³⁸) with a wide margin: 10²⁰·10⁴·10⁵ = 10²⁹.
pub const MAX_INTENSITY: f32 = 1e20;

/// Cosine of [`super::MIN_SPOT_ANGLE_RAD`]: outer cones whose cosine is above it are widened
/// to that angle.
pub fn max_spot_cos_outer() -> f32 {
    super::MIN_SPOT_ANGLE_RAD.cos()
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

    #[test]
    fn ambient_nan_is_zero_and_infinity_is_capped() {
        assert_eq!(sanitize_ambient(Vec3::NAN), Vec3::ZERO);
        assert_eq!(
            sanitize_ambient(Vec3::new(f32::INFINITY, -1.0, 2.0)),
            Vec3::new(MAX_INTENSITY, 0.0, 2.0)
        );
    }
}
