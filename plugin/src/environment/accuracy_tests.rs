//! SH9 irradiance against the exact clamped-cosine convolution: the numbers of Ramamoorthi &
//! Hanrahan 2001 (≈ 9.4 % worst case for one directional light, ≈ 1 % on average for real
//! lighting) and of windowing against ringing. Maps are 128×64 and errors are taken over 2 048
//! Fibonacci normals, so each test stays well under a second in the dev profile.

use super::*;

const NORMALS: usize = 2048;

fn sh_error(env: &EnvironmentMap) -> (Sh9, IrradianceError) {
    let normals = fibonacci_sphere(NORMALS);
    let exact = exact_irradiance(env, &normals);
    let sh = Sh9::project_equirect(env);
    let err = irradiance_error(&normals, &exact, |n| sh.irradiance(n));
    (sh, err)
}

#[test]
fn directional_light_worst_error_is_about_9_4_percent() {
    // Analytically, a delta light's SH9 irradiance is E·(¼ + ½c + (5/16)P₂(c)), c = n·l, vs the
    // exact E·max(0, c): at c = 0 it is E·3/32 = 9.375 % of the peak, the worst anywhere.
    let env = maps::single_sun(128, 64, 80, 20, 1.0);
    let (_, err) = sh_error(&env);
    println!(
        "directional light: SH9 max error {:.3} % of peak, mean {:.3} %",
        err.max * 100.0,
        err.mean * 100.0
    );
    assert!(
        (0.085..=0.105).contains(&err.max),
        "worst error {} % of peak",
        err.max * 100.0
    );
    assert!((err.peak - 1.0).abs() < 1e-3, "sun irradiance {}", err.peak);
}

#[test]
fn smooth_lighting_mean_error_is_about_one_percent_or_less() {
    for (name, env) in [
        ("sky gradient", maps::sky_gradient(128, 64)),
        ("soft lobes", maps::soft_lobes(128, 64)),
    ] {
        let (_, err) = sh_error(&env);
        println!(
            "{name}: SH9 mean error {:.3} %, max {:.3} % of peak",
            err.mean * 100.0,
            err.max * 100.0
        );
        assert!(err.mean < 0.01, "{name}: mean {}", err.mean);
        // Smooth lighting is far inside the ≈ 3 % average bound quoted for any lighting (Basri &
        // Jacobs; the delta light, the extreme, measures 3.1 % mean here): even its worst normal is.
        assert!(err.max < 0.03, "{name}: max {}", err.max);
    }
}

#[test]
fn sky_with_a_sun_stays_within_the_directional_bound() {
    let (_, err) = sh_error(&maps::sky_gradient_sun(128, 64));
    println!(
        "sky + sun: SH9 mean error {:.3} %, max {:.3} % of peak",
        err.mean * 100.0,
        err.max * 100.0
    );
    assert!(err.max < 0.094 && err.mean < 0.03, "{err:?}");
}

#[test]
fn ambient_constant_is_the_l0_term_and_much_worse_than_sh9() {
    let env = maps::sky_gradient_sun(128, 64);
    let normals = fibonacci_sphere(NORMALS);
    let exact = exact_irradiance(&env, &normals);
    let sh = Sh9::project_equirect(&env);
    let ambient = ambient_irradiance(&env);
    let c4_l00 = sh.coeffs[0] * R_H_C[3];
    assert!((ambient - c4_l00).abs().max_element() < 1e-4 * ambient.max_element());
    let amb = irradiance_error(&normals, &exact, |_| ambient);
    let sh9 = irradiance_error(&normals, &exact, |n| sh.irradiance(n));
    println!(
        "sky + sun: ambient mean error {:.1} % vs SH9 {:.2} %",
        amb.mean * 100.0,
        sh9.mean * 100.0
    );
    assert!(amb.mean > 5.0 * sh9.mean);
}

#[test]
fn exact_irradiance_map_is_the_reference_at_its_texels() {
    let env = maps::soft_lobes(128, 64);
    let map = exact_irradiance_map(&env, 32, 16);
    assert_eq!((map.width(), map.height()), (32, 16));
    let n = map.texel_dir(7, 3);
    let e = exact_irradiance(&env, &[n])[0];
    assert_eq!(map.texel(7, 3), e);
    // Irradiance is smooth: bilinear lookups between texels stay within 1 % of exact.
    let normals = fibonacci_sphere(256);
    let exact = exact_irradiance(&env, &normals);
    let err = irradiance_error(&normals, &exact, |n| map.sample(n));
    assert!(err.max < 0.01, "{err:?}");
}

#[test]
fn windowing_reduces_the_negative_lobe_of_a_sun() {
    // Measured on the delta light (the cleanest case) and on the sky + sun asset. The sun's
    // ring is −3.7 % of its peak; the sky's own irradiance fills part of it in.
    let normals = fibonacci_sphere(NORMALS);
    for (name, env) in [
        ("single sun", maps::single_sun(128, 64, 80, 20, 1.0)),
        ("sky + sun", maps::sky_gradient_sun(128, 64)),
    ] {
        let sh = Sh9::project_equirect(&env);
        let raw = negative_lobe(&sh, &normals);
        for window in [
            Window::Hanning { strength: 0.6 },
            Window::Lanczos { strength: 0.75 },
        ] {
            let windowed = negative_lobe(&sh.windowed(window), &normals);
            println!(
                "{name}: negative lobe {:.2} % → {:.2} % with {window:?}",
                raw * 100.0,
                windowed * 100.0
            );
            assert!(windowed > raw, "{name} {window:?}: {raw} → {windowed}");
        }
        if name == "single sun" {
            assert!((raw + 0.0373).abs() < 0.002, "delta-light ring {raw}");
        }
        // Hanning at strength 1.5 keeps only σ = (1, ½, 0): a delta light then has
        // irradiance ¼(1 + cos γ) ≥ 0.
        let cut = negative_lobe(&sh.windowed(Window::Hanning { strength: 1.5 }), &normals);
        assert!(cut > -1e-4, "{name}: {cut}");
    }
}
