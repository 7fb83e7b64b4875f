use super::*;

#[test]
fn window_is_one_near_and_zero_at_range() {
    assert!((range_window(0.0, 5.0) - 1.0).abs() < 1e-6);
    assert_eq!(range_window(25.0, 5.0), 0.0);
    assert_eq!(range_window(100.0, 5.0), 0.0);
    assert_eq!(range_window(1.0, 0.0), 0.0);
    let mid = range_window(6.25, 5.0);
    assert!(mid > 0.0 && mid < 1.0);
}

#[test]
fn inverse_square_quarters_with_double_distance() {
    let a = inverse_square(4.0, 0.0);
    let b = inverse_square(16.0, 0.0);
    assert!((a / b - 4.0).abs() < 1e-5);
    assert!(inverse_square(0.0, 0.0).is_finite());
}

#[test]
fn hard_spot_is_a_step_at_the_outer_cone() {
    let c = 30f32.to_radians().cos();
    assert_eq!(spot_factor(c + 1e-6, c, 1.0, true), 1.0);
    assert_eq!(spot_factor(c - 1e-6, c, 1.0, true), 0.0);
}

#[test]
fn smooth_spot_ramps_between_angles() {
    let co = 30f32.to_radians().cos();
    let ci = 20f32.to_radians().cos();
    assert_eq!(spot_factor(co - 0.01, co, ci, false), 0.0);
    assert_eq!(spot_factor(ci + 0.001, co, ci, false), 1.0);
    let m = spot_factor((co + ci) * 0.5, co, ci, false);
    assert!((m - 0.25).abs() < 1e-4);
    // Zero-width ramp stays finite.
    assert!(spot_factor(co, co, co, false).is_finite());
}

#[test]
fn reflectance_zero_is_pure_lambert() {
    let s = SurfaceParams {
        base_color: Vec3::splat(0.5),
        metallic: 0.0,
        perceptual_roughness: 0.5,
        reflectance: 0.0,
    };
    let n = Vec3::Y;
    for (v, l) in [
        (Vec3::Y, Vec3::Y),
        (
            Vec3::new(0.9, 0.1, 0.0).normalize(),
            Vec3::new(-0.3, 0.7, 0.1).normalize(),
        ),
    ] {
        let f = brdf_times_n_dot_l(&s, n, v, l);
        let expected = 0.5 / std::f32::consts::PI * n.dot(l);
        assert!((f.x - expected).abs() < 1e-6, "{f} vs {expected}");
    }
}

#[test]
fn ggx_integrates_to_one_over_projected_hemisphere() {
    // ∫ D(h) (n·h) dω_h = 1 for a normalised NDF.
    for alpha in [0.1f32, 0.5, 1.0] {
        let n = 2000;
        let mut sum = 0.0f64;
        for i in 0..n {
            let theta = (i as f32 + 0.5) / n as f32 * std::f32::consts::FRAC_PI_2;
            let d = d_ggx(theta.cos(), alpha);
            sum += (d * theta.cos() * theta.sin()) as f64
                * (std::f32::consts::FRAC_PI_2 / n as f32) as f64
                * std::f64::consts::TAU;
        }
        assert!((sum - 1.0).abs() < 0.02, "alpha {alpha}: {sum}");
    }
}

#[test]
fn brdf_is_finite_at_extremes() {
    for rough in [0.0, 0.045, 1.0] {
        let s = SurfaceParams {
            base_color: Vec3::ONE,
            metallic: 1.0,
            perceptual_roughness: rough,
            reflectance: 0.5,
        };
        let grazing = Vec3::new(1.0, 1e-7, 0.0).normalize();
        for (v, l) in [
            (Vec3::Y, Vec3::Y),
            (grazing, Vec3::Y),
            (Vec3::Y, grazing),
            (grazing, grazing),
        ] {
            assert!(brdf_times_n_dot_l(&s, Vec3::Y, v, l).is_finite());
        }
    }
}

#[test]
fn exposure_and_tonemap() {
    assert!((exposure_from_ev100(0.0) - 1.0 / 1.2).abs() < 1e-6);
    assert!((exposure_from_ev100(1.0) * 2.0 - exposure_from_ev100(0.0)).abs() < 1e-6);
    let t = tonemap_pbr_neutral(Vec3::splat(1e6));
    assert!(t.max_element() <= 1.0 && t.is_finite());
    let low = tonemap_pbr_neutral(Vec3::new(0.3, 0.2, 0.1));
    assert!(low.x > low.y && low.y > low.z);
    assert!((srgb_encode(1.0) - 1.0).abs() < 1e-6);
    assert_eq!(srgb_encode(0.0), 0.0);
}
