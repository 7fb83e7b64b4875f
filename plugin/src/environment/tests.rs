//! Conventions, basis, quadrature and file handling of `environment` (accuracy against the
//! papers' numbers is in `accuracy_tests.rs`).

use super::*;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::path::{Path, PathBuf};

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// A temporary file path, unique to this process and test, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let file = format!("antumbra-env-{}-{name}", std::process::id());
        Scratch(std::env::temp_dir().join(file))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

#[test]
fn equirect_mapping_matches_the_documented_anchors() {
    let anchors = [
        (Vec3::NEG_Z, Vec2::new(0.5, 0.5)),
        (Vec3::X, Vec2::new(0.75, 0.5)),
        (Vec3::NEG_X, Vec2::new(0.25, 0.5)),
        (Vec3::Y, Vec2::new(0.5, 0.0)), // u is arbitrary at the poles; we give 0.5
        (Vec3::NEG_Y, Vec2::new(0.5, 1.0)),
    ];
    for (dir, uv) in anchors {
        assert!((dir_to_uv(dir) - uv).abs().max_element() < 1e-6, "{dir}");
        assert!(close(uv_to_dir(uv), dir, 1e-6), "{uv}");
    }
    // +Z is the seam: u = 0 or 1.
    let u = dir_to_uv(Vec3::Z).x;
    assert!(!(1e-6..=1.0 - 1e-6).contains(&u), "{u}");
    for d in fibonacci_sphere(200) {
        assert!(close(uv_to_dir(dir_to_uv(d)), d, 1e-5), "{d}");
    }
}

#[test]
fn texel_solid_angles_sum_to_four_pi() {
    let env = EnvironmentMap::from_fn(128, 64, |_| Vec3::ZERO);
    let sum: f64 = (0..64)
        .map(|y| env.texel_solid_angle(y) as f64 * 128.0)
        .sum();
    assert!((sum - 4.0 * std::f64::consts::PI).abs() < 1e-5, "{sum}");
    // The pole rows are the smallest and the equator rows the largest.
    assert!(env.texel_solid_angle(0) < env.texel_solid_angle(31));
    for n in [1, 7, 32] {
        let mut cube = 0.0f64;
        for y in 0..n {
            for x in 0..n {
                cube += 6.0 * CubeMap::texel_solid_angle(n, x, y) as f64;
            }
        }
        assert!(
            (cube - 4.0 * std::f64::consts::PI).abs() < 1e-5,
            "{n}: {cube}"
        );
    }
}

#[test]
fn bilinear_sample_hits_texel_centres_and_wraps_at_the_seam() {
    let env = EnvironmentMap::from_fn(16, 8, |d| Vec3::new(d.x.max(0.0), d.y.abs(), 1.0));
    for (x, y) in [(0, 0), (5, 3), (15, 7)] {
        assert!(close(
            env.sample(env.texel_dir(x, y)),
            env.texel(x, y),
            1e-5
        ));
    }
    // Halfway between the last and first columns: the average of the two.
    let seam = uv_to_dir(Vec2::new(1.0, 3.5 / 8.0));
    let mean = (env.texel(0, 3) + env.texel(15, 3)) * 0.5;
    assert!(close(env.sample(seam), mean, 1e-5));
}

#[test]
fn cube_faces_follow_the_wgpu_convention() {
    // Face centres are the axes; corners of +X and +Y as in the documented table.
    let axes = [
        Vec3::X,
        Vec3::NEG_X,
        Vec3::Y,
        Vec3::NEG_Y,
        Vec3::Z,
        Vec3::NEG_Z,
    ];
    for (face, axis) in CubeFace::ALL.iter().zip(axes) {
        assert_eq!(face.direction(0.0, 0.0), axis);
        assert_eq!(CubeFace::from_direction(axis).0, *face);
    }
    assert_eq!(
        CubeFace::PosX.direction(-1.0, -1.0),
        Vec3::new(1.0, 1.0, 1.0)
    );
    assert_eq!(
        CubeFace::PosY.direction(-1.0, -1.0),
        Vec3::new(-1.0, 1.0, -1.0)
    );
    for d in fibonacci_sphere(300) {
        let (face, st) = CubeFace::from_direction(d);
        assert!(close(face.direction(st.x, st.y).normalize(), d, 1e-5));
    }
    let cube = CubeMap::from_fn(8, |d| d.abs() * 3.0);
    for face in CubeFace::ALL {
        let dir = CubeMap::texel_dir(8, face, 2, 5);
        assert!(close(cube.sample(dir), cube.texel(face, 2, 5), 1e-5));
    }
    let bad = CubeMap::from_faces(2, std::array::from_fn(|i| vec![Vec3::ONE; 4 + i / 5]));
    assert!(bad.unwrap_err().contains("NegZ"));
}

#[test]
fn basis_uses_the_stated_axes_and_r_h_constants() {
    // Y1,-1 ∝ SH y = world −Z; Y1,0 ∝ SH z = world +Y (up); Y1,1 ∝ SH x = world +X.
    let up = sh9_basis(Vec3::Y);
    assert!((up[Sh9::index(1, 0)] - 0.488603).abs() < 1e-6);
    assert!((up[Sh9::index(2, 0)] - 2.0 * 0.315392).abs() < 1e-6);
    assert!((sh9_basis(Vec3::NEG_Z)[Sh9::index(1, -1)] - 0.488603).abs() < 1e-6);
    assert!((sh9_basis(Vec3::X)[Sh9::index(1, 1)] - 0.488603).abs() < 1e-6);
    let d = Vec3::new(1.0, 1.0, -1.0).normalize(); // SH frame (1, 1, 1)/√3
    let b = sh9_basis(d);
    for (l, m) in [(2, -2), (2, -1), (2, 1)] {
        assert!((b[Sh9::index(l, m)] - 1.092548 / 3.0).abs() < 1e-6);
    }
    assert!(b[Sh9::index(2, 2)].abs() < 1e-6);
}

#[test]
fn basis_is_orthonormal_under_both_quadratures() {
    // Integrate Y_i·Y_j: the equirect quadrature on a fine grid, and the cube one.
    let mut gram_e = [[0.0f64; 9]; 9];
    let (w, h) = (256, 128);
    for y in 0..h {
        let omega = row_solid_angle(w, h, y) as f64;
        for x in 0..w {
            let b = sh9_basis(texel_dir(w, h, x, y));
            for i in 0..9 {
                for j in 0..9 {
                    gram_e[i][j] += (b[i] * b[j]) as f64 * omega;
                }
            }
        }
    }
    let mut gram_c = [[0.0f64; 9]; 9];
    let n = 48;
    for face in CubeFace::ALL {
        for y in 0..n {
            for x in 0..n {
                let b = sh9_basis(CubeMap::texel_dir(n, face, x, y));
                let omega = CubeMap::texel_solid_angle(n, x, y) as f64;
                for i in 0..9 {
                    for j in 0..9 {
                        gram_c[i][j] += (b[i] * b[j]) as f64 * omega;
                    }
                }
            }
        }
    }
    for i in 0..9 {
        for j in 0..9 {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!(
                (gram_e[i][j] - want).abs() < 1e-3,
                "equirect {i},{j}: {}",
                gram_e[i][j]
            );
            assert!(
                (gram_c[i][j] - want).abs() < 1e-3,
                "cube {i},{j}: {}",
                gram_c[i][j]
            );
        }
    }
}

#[test]
fn cube_and_equirect_projections_agree() {
    let env = maps::soft_lobes(128, 64);
    let a = Sh9::project_equirect(&env);
    let b = Sh9::project_cube(&CubeMap::from_fn(32, |d| env.sample(d)));
    let scale = a.coeffs[0].max_element();
    for (x, y) in a.coeffs.iter().zip(&b.coeffs) {
        assert!(close(*x, *y, 2e-3 * scale), "{x} vs {y}");
    }
}

#[test]
fn uniform_environment_gives_pi_l_everywhere() {
    let l = Vec3::new(2.0, 1.0, 0.5);
    let env = EnvironmentMap::from_fn(64, 32, |_| l);
    let sh = Sh9::project_equirect(&env);
    assert!(close(sh.coeffs[0], l * (4.0 * PI).sqrt(), 1e-4));
    assert!(close(ambient_radiance(&env), l, 1e-5));
    let normals = fibonacci_sphere(64);
    let exact = exact_irradiance(&env, &normals);
    // Quadrature residue of the 64×32 midpoint rule (texel-centre basis values, exact texel
    // solid angles): L20 comes out at ~1e-3 of L00 instead of 0, so the reconstructed radiance
    // is ~0.2 % off; the irradiance (Â2 = π/4 damps it) and the brute-force sum less so.
    let (mut worst_sh, mut worst_exact) = (0.0f32, 0.0f32);
    for (n, e) in normals.iter().zip(&exact) {
        worst_sh = worst_sh.max((sh.irradiance(*n) / (l * PI) - 1.0).abs().max_element());
        worst_exact = worst_exact.max((*e / (l * PI) - 1.0).abs().max_element());
        assert!(
            close(sh.radiance(*n), l, 3e-3 * l.max_element()),
            "{}",
            sh.radiance(*n)
        );
    }
    println!("uniform: SH9 rel. error {worst_sh:e}, brute force {worst_exact:e}");
    assert!(
        worst_sh < 1e-3 && worst_exact < 3e-3,
        "{worst_sh} {worst_exact}"
    );
    assert!(close(ambient_irradiance(&env), l * PI, 1e-5));
}

#[test]
fn quadratic_form_convolution_and_matrices_agree() {
    let sh = Sh9::project_equirect(&maps::sky_gradient_sun(128, 64));
    let m = sh.irradiance_matrices();
    let peak = sh.irradiance(maps::sun_dir()).max_element();
    for n in fibonacci_sphere(500) {
        let a = sh.irradiance(n);
        let b = sh.irradiance_convolved(n);
        let h = n.extend(1.0);
        let c = Vec3::new(h.dot(m[0] * h), h.dot(m[1] * h), h.dot(m[2] * h));
        assert!(close(a, b, 2e-5 * peak), "{n}: {a} vs {b}");
        assert!(close(a, c, 2e-5 * peak), "{n}: {a} vs {c}");
    }
}

#[test]
fn window_factors_follow_the_documented_formulas() {
    for w in [Window::None, Window::Hanning { strength: 0.0 }] {
        assert_eq!([w.factor(0), w.factor(1), w.factor(2)], [1.0; 3]);
    }
    let h = Window::Hanning { strength: 1.0 };
    assert!((h.factor(1) - 0.75).abs() < 1e-6 && (h.factor(2) - 0.25).abs() < 1e-6);
    let l = Window::Lanczos { strength: 1.0 };
    let sinc = |t: f32| (PI * t).sin() / (PI * t);
    assert!((l.factor(1) - sinc(1.0 / 3.0)).abs() < 1e-6);
    assert!((l.factor(2) - sinc(2.0 / 3.0)).abs() < 1e-6);
    assert_eq!(Window::Hanning { strength: 1.5 }.factor(2), 0.0);
    // σ0 = 1 keeps the ambient (l = 0) term.
    let sh = Sh9::project_equirect(&maps::sky_gradient(32, 16));
    assert_eq!(sh.windowed(h).coeffs[0], sh.coeffs[0]);
}

#[test]
fn add_disc_delivers_the_requested_illuminance() {
    let mut env = EnvironmentMap::from_fn(128, 64, |_| Vec3::ZERO);
    let dir = Vec3::new(0.3, 0.8, -0.5).normalize();
    env.add_disc(dir, 5f32.to_radians(), Vec3::splat(1000.0));
    let e = exact_irradiance(&env, &[dir])[0];
    assert!(close(e, Vec3::splat(1000.0), 0.5), "{e}");
    // Several texels share a 5° disc; a 0.27° one stays in one texel.
    assert!(env.texels().iter().filter(|t| t.x > 0.0).count() > 10);
    let one = maps::single_sun(128, 64, 80, 20, 1.0);
    assert_eq!(one.texels().iter().filter(|t| t.x > 0.0).count(), 1);
}

#[test]
fn downsampling_preserves_energy_and_the_sun() {
    let env = maps::sky_gradient_sun(256, 128);
    let small = env.downsampled(64);
    assert_eq!((small.width(), small.height()), (64, 32));
    let (a, b) = (ambient_radiance(&env), ambient_radiance(&small));
    assert!(close(a, b, 1e-4 * a.max_element()), "{a} vs {b}");
    let e_full = exact_irradiance(&env, &[maps::sun_dir()])[0];
    let e_small = exact_irradiance(&small, &[maps::sun_dir()])[0];
    assert!(close(e_full, e_small, 2e-3 * e_full.max_element()));
}

#[test]
fn exr_round_trip_is_exact() {
    let env = maps::sky_gradient_sun(32, 16);
    let scratch = Scratch::new("round_trip.exr");
    let path = &scratch.0;
    env.save_exr(path).unwrap();
    assert_eq!(EnvironmentMap::load(path).unwrap(), env);
}

#[test]
fn bad_files_are_errors_that_name_the_file() {
    let cases: [(&str, &[u8], &str); 4] = [
        ("empty.exr", b"", "empty file"),
        ("text.exr", b"hello world, not an image", "not an OpenEXR"),
        (
            "sky.hdr",
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n",
            "Radiance",
        ),
        (
            "trunc.exr",
            &[0x76, 0x2f, 0x31, 0x01, 2, 0, 0],
            "bad OpenEXR",
        ),
    ];
    for (name, bytes, want) in cases {
        let scratch = Scratch::new(name);
        std::fs::write(&scratch.0, bytes).unwrap();
        let err = EnvironmentMap::load(&scratch.0).unwrap_err().to_string();
        assert!(err.contains(name) && err.contains(want), "{err}");
    }
    let missing = EnvironmentMap::load(Path::new("/nonexistent/sky.exr")).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("/nonexistent/sky.exr: cannot open")
    );
}

#[test]
fn huge_claimed_size_is_refused_before_allocating() {
    // A valid 8×4 file whose displayWindow is patched to claim 100 000 × 4.
    let scratch = Scratch::new("huge.exr");
    let path = &scratch.0;
    maps::sky_gradient(8, 4).save_exr(path).unwrap();
    let mut bytes = std::fs::read(path).unwrap();
    let key = b"displayWindow\0box2i\0";
    let at = bytes.windows(key.len()).position(|w| w == key).unwrap() + key.len() + 4;
    bytes[at + 8..at + 12].copy_from_slice(&99_999i32.to_le_bytes()); // xMax
    std::fs::write(path, &bytes).unwrap();
    let err = EnvironmentMap::load(path).unwrap_err().to_string();
    assert!(err.contains("100000×4 is larger than"), "{err}");
    // And a sane size with the wrong shape.
    let strip = Scratch::new("strip.exr");
    EnvironmentMap::from_fn(24, 4, |_| Vec3::ONE)
        .save_exr(&strip.0)
        .unwrap();
    let err = EnvironmentMap::load(&strip.0).unwrap_err().to_string();
    assert!(err.contains("not an equirectangular"), "{err}");
}

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets/textures")
        .join(name)
}

fn asset_maps() -> [(&'static str, EnvironmentMap); 3] {
    [
        ("sky_gradient_sun.exr", maps::sky_gradient_sun(128, 64)),
        ("soft_lobes.exr", maps::soft_lobes(128, 64)),
        ("sky_dusk.exr", maps::dusk_sky(128, 64)),
    ]
}

/// With `ANTUMBRA_REGENERATE_ASSETS=1` this writes the test maps in `assets/textures/` from
/// their generators first: `ANTUMBRA_REGENERATE_ASSETS=1 cargo test -p antumbra committed_test_maps`.
#[test]
fn committed_test_maps_match_their_generators() {
    for (name, env) in asset_maps() {
        if crate::tests::regenerate_assets() {
            env.save_exr(&asset(name)).unwrap();
        }
        let loaded = EnvironmentMap::load(&asset(name)).unwrap();
        let worst = loaded
            .texels()
            .iter()
            .zip(env.texels())
            .map(|(a, b)| ((*a - *b).abs() / b.max(Vec3::splat(1e-3))).max_element())
            .fold(0.0, f32::max);
        // Exact on this machine; a little slack for another platform's libm in the generator.
        assert!(worst < 1e-4, "{name} differs from its generator by {worst}");
        assert!(std::fs::metadata(asset(name)).unwrap().len() < 200_000);
    }
}
