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
fn infinite_range_is_pure_inverse_square() {
    for d2 in [0.0, 1e-6, 1.0, 2.5e3, 1e12, 1e30, f32::MAX] {
        assert_eq!(range_window(d2, f32::INFINITY), 1.0, "{d2}");
        assert_eq!(
            punctual_attenuation(d2, f32::INFINITY, 0.0),
            inverse_square(d2, 0.0),
            "{d2}"
        );
    }
    // NaN and non-positive ranges stay off; −∞ is not "unbounded".
    for r in [f32::NAN, f32::NEG_INFINITY, -1.0, 0.0] {
        assert_eq!(range_window(1.0, r), 0.0, "{r}");
    }
}

/// The culling radius of an unbounded light is where its inverse-square illuminance meets
/// the cut-off (so the culled part is below it), tight to f32 rounding, and finite for every
/// peak the GPU list carries.
#[test]
fn unbounded_cull_radius_bounds_the_dropped_illuminance() {
    let max_peak = super::sanitize::MAX_INTENSITY;
    for peak in [1e-3, 0.5, 1.0, 10.0, 1234.5, 1e6, 1e12, max_peak] {
        let r = unbounded_cull_radius_m(peak);
        assert!(r.is_finite() && r > 0.0, "{peak}: {r}");
        // Dropped (at and beyond r): at most the cut-off, to f32 rounding.
        let at = f64::from(peak) / (f64::from(r) * f64::from(r));
        assert!(
            at <= f64::from(UNBOUNDED_CUTOFF_LUX) * (1.0 + 1e-6),
            "{peak}: {at}"
        );
        // Kept (just inside r): above it, so the radius is not looser than stated.
        let inside = f64::from(peak) / (f64::from(r) * 0.999).powi(2);
        assert!(inside > f64::from(UNBOUNDED_CUTOFF_LUX), "{peak}: {inside}");
    }
    // A light too dim to reach the cut-off anywhere keeps the smallest radius, not 0 (a 0
    // range would read as invalid).
    assert_eq!(unbounded_cull_radius_m(0.0), MIN_LIGHT_DISTANCE_M);
    assert_eq!(unbounded_cull_radius_m(f32::NAN), MIN_LIGHT_DISTANCE_M);
    assert!(unbounded_cull_radius_m(f32::INFINITY).is_finite());
}

/// The stated display bound of the cut-off: what culling drops from a white Lambertian
/// surface is below one 8-bit output step for every EV100 ≥ 0 (0.87 of a step at EV100 0,
/// where the sRGB curve's 12.92 slope applies), and the tonemapper does not amplify it.
#[test]
fn unbounded_cutoff_is_below_one_output_step_from_ev100_0() {
    for ev100 in [0.0f32, 3.0, 8.0, 15.0] {
        let exposure = exposure_from_ev100(ev100);
        let err = unbounded_cutoff_exposed_error(1.0, exposure);
        let steps = srgb_encode(err) * 255.0;
        assert!(steps < 1.0, "EV100 {ev100}: {steps} steps");
        // Through the tonemapper, for a saturated (red) and a white light on black.
        for colour in [Vec3::X, Vec3::ONE] {
            let shown = tonemap_pbr_neutral(colour * err);
            assert!(
                srgb_encode(shown.max_element()) * 255.0 < 1.0,
                "{ev100} {colour}"
            );
        }
        if ev100 == 0.0 {
            assert!((steps - 0.874).abs() < 0.01, "{steps}");
        }
    }
    // And one EV below, the bound is no longer met: the statement is tight.
    let err = unbounded_cutoff_exposed_error(1.0, exposure_from_ev100(-1.0));
    assert!(srgb_encode(err) * 255.0 > 1.0);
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
