//! Pure bounding-volume helpers for punctual lights.

use glam::Vec3;

/// Tightest sphere around a spot light's lit region: the spherical sector of half-angle
/// `angle` and radius `range` with apex at `apex` along unit `dir`.
///
/// For narrow cones the sphere through the apex and the cap rim is smallest; for cones wider
/// than 45° the sphere around the cap rim's circle already contains the apex.
pub fn spot_bounding_sphere(apex: Vec3, dir: Vec3, range: f32, angle: f32) -> (Vec3, f32) {
    let (sin, cos) = angle.sin_cos();
    if angle > std::f32::consts::FRAC_PI_4 {
        (apex + dir * (range * cos), range * sin)
    } else {
        let r = range / (2.0 * cos);
        (apex + dir * r, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contains(c: Vec3, r: f32, p: Vec3) -> bool {
        (p - c).length() <= r * (1.0 + 1e-5) + 1e-6
    }

    #[test]
    fn sphere_contains_apex_tip_and_rim() {
        for deg in [1.0f32, 10.0, 30.0, 45.0, 60.0, 89.9] {
            let a = deg.to_radians();
            let (c, r) = spot_bounding_sphere(Vec3::ZERO, Vec3::NEG_Z, 5.0, a);
            assert!(contains(c, r, Vec3::ZERO), "{deg}");
            assert!(contains(c, r, Vec3::new(0.0, 0.0, -5.0)), "{deg}");
            let rim = Vec3::new(a.sin(), 0.0, -a.cos()) * 5.0;
            assert!(contains(c, r, rim), "{deg}");
            assert!(r <= 5.0 + 1e-5, "never larger than the point-light sphere");
        }
    }
}
