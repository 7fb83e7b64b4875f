//! The planar writer without a GPU: its WGSL validates, its structs match the Rust ones, and
//! the packed projection lands casters on the receiver's plane.

use glam::{DVec3, DVec4, Mat4, Vec3, Vec4};

use super::*;
use crate::light::ExtractedLight;
use crate::render::tests::check_layout;

#[test]
fn planar_wgsl_validates_and_its_structs_match_rust() {
    let module = crate::render::tests::validate("planar shadows", &super::source());
    check_layout!(
        module,
        GpuPlanarProjection,
        [shadow_from_world, plane, params]
    );
}

fn apply(p: &GpuPlanarProjection, x: Vec3) -> (Vec3, f32, f32) {
    let s = Mat4::from_cols_array_2d(&p.shadow_from_world);
    let h = s * x.extend(1.0);
    let height = Vec4::from_array(p.plane).dot(x.extend(1.0));
    (h.truncate() / h.w, h.w, height)
}

#[test]
fn packed_projections_land_on_the_rebased_plane() {
    let origin = DVec3::new(5000.0, 0.0, -3000.0);
    let floor = DVec4::new(0.0, 1.0, 0.0, -0.5); // y = 0.5
    let mut point = ExtractedLight::directional(Vec3::NEG_Y, Vec3::ONE);
    point.kind = ExtractedLightKind::Point;
    point.position = origin + DVec3::new(0.0, 4.5, 0.0);
    let p = pack_projection(floor, &point, origin, 1.0).unwrap();
    let (q, w, height) = apply(&p, Vec3::new(1.0, 2.5, 0.0));
    assert!(w > 0.0 && height > 0.0);
    // From (0, 4.5) through (1, 2.5) down to y = 0.5: x = 2.
    assert!((q - Vec3::new(2.0, 0.5, 0.0)).length() < 1e-5, "{q}");
    // Above the light: w ≤ 0, discarded.
    assert!(apply(&p, Vec3::new(1.0, 5.0, 0.0)).1 <= 0.0);
    // Under the floor: height < 0, discarded.
    assert!(apply(&p, Vec3::new(1.0, 0.0, 0.0)).2 < 0.0);

    // A sun travelling along (1, -1, 0) / √2: shadows move +x by the height.
    let sun = ExtractedLight::directional(Vec3::new(1.0, -1.0, 0.0).normalize(), Vec3::ONE);
    let s = pack_projection(floor, &sun, origin, 0.5).unwrap();
    let (q, w, _) = apply(&s, Vec3::new(0.0, 1.5, 0.0));
    assert!(
        w > 0.0 && (q - Vec3::new(1.0, 0.5, 0.0)).length() < 1e-5,
        "{q}"
    );
    assert_eq!(s.params[1], 0.5);
    // A sun in the plane of the floor: nothing to project.
    let grazing = ExtractedLight::directional(Vec3::X, Vec3::ONE);
    assert!(pack_projection(floor, &grazing, origin, 1.0).is_none());
}
