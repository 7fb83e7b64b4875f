//! One source of light math: the WGSL mirrors of `antumbra::shading` run in a compute shader
//! on the GPU (lavapipe in CI) over 10,000 random inputs plus hand-picked edge cases, and must
//! agree with the Rust functions.
//!
//! Criterion: |gpu − cpu| ≤ 1e-4 · max(|cpu|, floor), where `floor` (per function, below) is
//! the magnitude under which a value counts as tiny. Measured worst cases are printed.

use antumbra::shading::{self, SurfaceParams};
use antumbra_tests::run_mirror_kernel;
use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Sample([[f32; 4]; 10]);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Output([[f32; 4]; 8]);

use antumbra_tests::MirrorRng as Rng;

fn samples() -> Vec<Sample> {
    let mut rng = Rng(0x1234_5678);
    let mut out = Vec::new();
    for i in 0..10_000 {
        let range = rng.range(0.1, 50.0);
        // Distances from ~0 (inside the light) to beyond range; every 10th exactly at range.
        let d = match i % 10 {
            0 => range,
            1 => rng.range(0.0, 1e-3),
            _ => rng.range(0.0, 1.2) * range,
        };
        let radius = if i % 3 == 0 { 0.0 } else { rng.range(0.0, 0.5) };
        let outer = rng.range(0.001f32.to_radians(), 89.9f32.to_radians());
        let inner = outer * rng.uniform();
        let (co, ci) = (outer.cos(), inner.cos());
        // Spot cosines clustered at the cone edges.
        let cd = match i % 4 {
            0 => co,
            1 => ci,
            _ => rng.range(co - 0.05, 1.0).min(1.0),
        };
        let roughness = match i % 5 {
            0 => 0.0,
            1 => 1.0,
            2 => rng.range(0.0, 0.06),
            _ => rng.uniform(),
        };
        let alpha = roughness
            .clamp(shading::MIN_PERCEPTUAL_ROUGHNESS, 1.0)
            .powi(2);
        let n = rng.unit();
        let mut v = rng.unit();
        let mut l = rng.unit();
        if v.dot(n) < 0.0 {
            v = -v;
        }
        if l.dot(n) < 0.0 {
            l = -l;
        }
        if i % 7 == 0 {
            // Grazing: nearly perpendicular to n.
            l = (l - n * l.dot(n) + n * 1e-4).normalize();
        }
        let base = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
        let metallic = if i % 2 == 0 { rng.uniform() } else { 0.0 };
        let reflectance = if i % 6 == 0 { 0.0 } else { rng.uniform() };
        let tone = Vec3::new(
            rng.range(0.0, 20.0),
            rng.range(0.0, 2.0),
            rng.range(0.0, 0.1),
        );
        out.push(Sample([
            [d * d, range, radius, cd],
            [
                co,
                ci,
                rng.range(0.0, 1.0)
                    .sqrt()
                    .max(if i % 8 == 0 { 0.9999 } else { 0.0 }),
                alpha,
            ],
            [
                rng.range(1e-4, 1.0),
                rng.range(1e-4, 1.0),
                rng.uniform(),
                roughness,
            ],
            [base.x, base.y, base.z, metallic],
            [n.x, n.y, n.z, reflectance],
            [v.x, v.y, v.z, rng.uniform()],
            [l.x, l.y, l.z, 0.0],
            [tone.x, tone.y, tone.z, 0.0],
            {
                // Vectors from denormal to huge lengths (normalize_or).
                let u = rng.unit() * 10f32.powf(rng.range(-25.0, 15.0));
                [u.x, u.y, u.z, 0.0]
            },
            [
                rng.range(-10.0, 1e5),
                rng.range(-1.0, 70000.0),
                rng.range(0.0, 2.0),
                0.0,
            ],
        ]));
    }
    out.extend(edge_cases());
    out
}

/// Hand-picked singular inputs: each guard of `antumbra::shading` (and its WGSL mirror) is hit
/// here, and both sides must return the same finite value.
fn edge_cases() -> Vec<Sample> {
    let nan = f32::NAN;
    let inf = f32::INFINITY;
    let cos_tiny = 0.001f32.to_radians().cos(); // rounds to 1.0
    let cos_wide = 89.9f32.to_radians().cos();
    let base = Sample([
        [1.0, 5.0, 0.0, 0.9],
        [0.8, 0.9, 0.9, 0.25],
        [0.5, 0.5, 0.5, 0.5],
        [0.8, 0.8, 0.8, 0.0],
        [0.0, 1.0, 0.0, 0.5],
        [0.0, 0.6, 0.8, 0.5],
        [0.6, 0.8, 0.0, 0.0],
        [1.0, 1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [1.0, 1.0, 1.0, 0.0],
    ]);
    let with = |f: &dyn Fn(&mut [[f32; 4]; 10])| {
        let mut s = base;
        f(&mut s.0);
        s
    };
    vec![
        // r → 0 (point light inside the surface), with and without a source radius.
        with(&|s| s[0] = [0.0, 5.0, 0.0, 1.0]),
        with(&|s| s[0] = [0.0, 5.0, 0.3, 1.0]),
        // range → 0, NaN, denormal-squared, huge, f32::MAX.
        with(&|s| s[0][1] = 0.0),
        with(&|s| s[0][1] = nan),
        with(&|s| s[0] = [0.0, 1e-30, 0.0, 1.0]),
        with(&|s| s[0] = [1e-12, 1e-30, 0.0, 1.0]),
        with(&|s| s[0][1] = 1e30),
        with(&|s| s[0][1] = f32::MAX),
        // Spot cones of 0.001° (cos rounds to 1) and 89.9°, NaN cd, zero-width ramps.
        with(&|s| {
            s[0][3] = 1.0;
            s[1][0] = cos_tiny;
            s[1][1] = 1.0;
        }),
        with(&|s| {
            s[0][3] = 0.9999;
            s[1][0] = cos_tiny;
            s[1][1] = cos_tiny;
        }),
        with(&|s| {
            s[0][3] = 0.01;
            s[1][0] = cos_wide;
            s[1][1] = 0.9;
        }),
        with(&|s| s[0][3] = nan),
        with(&|s| {
            s[0][3] = 0.5;
            s[1][0] = 0.5;
            s[1][1] = 0.5;
        }),
        // roughness → 0 at the GGX peak; alpha = 0 passed straight to d_ggx.
        with(&|s| {
            s[1][2] = 1.0;
            s[1][3] = 0.0;
            s[2][3] = 0.0;
            s[5] = [0.0, 1.0, 0.0, 0.0];
            s[6] = [0.0, 1.0, 0.0, 0.0];
        }),
        // Grazing N·L and N·V (0 and denormal).
        with(&|s| {
            s[2][0] = 0.0;
            s[2][1] = 1e-30;
            s[5] = [1.0, 0.0, 0.0, 0.0];
            s[6] = [0.0, 1e-7, 1.0, 0.0];
        }),
        with(&|s| {
            s[2][0] = 1e-30;
            s[2][1] = 0.0;
        }),
        // v = −l (half vector of length 0), and a zero normal in the BRDF.
        with(&|s| {
            s[5] = [0.6, 0.8, 0.0, 0.0];
            s[6] = [-0.6, -0.8, 0.0, 0.0];
        }),
        with(&|s| s[4] = [0.0, 0.0, 0.0, 0.5]),
        // Zero, denormal, NaN and huge normals (normalize_or falls back to +Z).
        with(&|s| s[8] = [0.0, 0.0, 0.0, 0.0]),
        with(&|s| s[8] = [1e-40, 0.0, 0.0, 0.0]),
        with(&|s| s[8] = [1e-20, 1e-20, 0.0, 0.0]),
        with(&|s| s[8] = [nan, 1.0, 0.0, 0.0]),
        with(&|s| s[8] = [inf, 0.0, 0.0, 0.0]),
        with(&|s| s[8] = [1e-10, 0.0, 0.0, 0.0]),
        // Non-finite and out-of-range exposed radiance (clamp_hdr, tonemap, sRGB).
        with(&|s| s[9] = [nan, inf, -inf, 0.0]),
        with(&|s| s[9] = [1e30, -1.0, 65504.0, 0.0]),
        with(&|s| s[7] = [inf, nan, 1e30, 0.0]),
        with(&|s| s[7] = [nan, nan, nan, 0.0]),
        with(&|s| s[5][3] = nan),
        with(&|s| s[5][3] = inf),
    ]
}

fn cpu(s: &Sample) -> Output {
    let [i0, i1, i2, i3, i4, i5, i6, i7, i8, i9] = s.0;
    let surface = SurfaceParams {
        base_color: Vec3::new(i3[0], i3[1], i3[2]),
        metallic: i3[3],
        perceptual_roughness: i2[3],
        reflectance: i4[3],
    };
    let v3 = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
    let f = shading::f_schlick(surface.f0(), i2[2]);
    let brdf = shading::brdf_times_n_dot_l(&surface, v3(i4), v3(i5), v3(i6));
    let tone = shading::tonemap_pbr_neutral(v3(i7));
    Output([
        [
            shading::range_window(i0[0], i0[1]),
            shading::inverse_square(i0[0], i0[2]),
            shading::punctual_attenuation(i0[0], i0[1], i0[2]),
            shading::spot_factor(i0[3], i1[0], i1[1], true),
        ],
        [
            shading::spot_factor(i0[3], i1[0], i1[1], false),
            shading::d_ggx(i1[2], i1[3]),
            shading::v_smith_ggx_correlated(i2[0], i2[1], i1[3]),
            shading::srgb_encode(i5[3]),
        ],
        Vec4::from((f, 0.0)).to_array(),
        Vec4::from((brdf, 0.0)).to_array(),
        Vec4::from((tone, 0.0)).to_array(),
        Vec4::from((shading::normalize_or(v3(i8), Vec3::Z), 0.0)).to_array(),
        Vec4::from((shading::clamp_hdr(v3(i9)), 0.0)).to_array(),
        // The WGSL side passes `unbounded = true` with the sample's finite range.
        [
            shading::range_window(i0[0], f32::INFINITY),
            shading::punctual_attenuation(i0[0], f32::INFINITY, i0[2]),
            0.0,
            0.0,
        ],
    ])
}

fn gpu(samples: &[Sample]) -> Vec<Output> {
    run_mirror_kernel(
        "shading mirror",
        include_str!("shading_mirror.wgsl"),
        samples,
    )
}

#[test]
fn wgsl_light_math_matches_rust() {
    let samples = samples();
    let results = gpu(&samples);
    // (name, output vector, lane, floor below which a value is tiny)
    let checks: [(&str, usize, usize, f32); 24] = [
        ("range_window", 0, 0, 1e-3),
        ("inverse_square", 0, 1, 1e-3),
        ("punctual_attenuation", 0, 2, 1e-4),
        ("spot_hard", 0, 3, 1e-3),
        ("spot_smooth", 1, 0, 1e-3),
        ("d_ggx", 1, 1, 1e-3),
        ("v_smith", 1, 2, 1e-3),
        ("srgb_encode", 1, 3, 1e-3),
        ("f_schlick.r", 2, 0, 1e-3),
        ("f_schlick.g", 2, 1, 1e-3),
        ("brdf.r", 3, 0, 1e-3),
        ("brdf.g", 3, 1, 1e-3),
        ("brdf.b", 3, 2, 1e-3),
        ("tonemap.r", 4, 0, 1e-3),
        ("tonemap.g", 4, 1, 1e-3),
        ("tonemap.b", 4, 2, 1e-3),
        ("normalize_or.x", 5, 0, 1e-3),
        ("normalize_or.y", 5, 1, 1e-3),
        ("normalize_or.z", 5, 2, 1e-3),
        ("clamp_hdr.r", 6, 0, 1e-3),
        ("clamp_hdr.g", 6, 1, 1e-3),
        ("clamp_hdr.b", 6, 2, 1e-3),
        ("range_window_unbounded", 7, 0, 1e-3),
        ("punctual_attenuation_unbounded", 7, 1, 1e-4),
    ];
    let mut failures = Vec::new();
    for (name, vec, lane, floor) in checks {
        let mut worst = (0.0f32, 0usize);
        for (i, (s, g)) in samples.iter().zip(&results).enumerate() {
            let c = cpu(s).0[vec][lane];
            let gv = g.0[vec][lane];
            let err = (gv - c).abs() / c.abs().max(floor);
            if err.is_nan() || err > worst.0 {
                worst = (if err.is_nan() { f32::INFINITY } else { err }, i);
            }
        }
        println!(
            "{name:<22} max rel diff {:.3e} (sample {})",
            worst.0, worst.1
        );
        if worst.0 > 1e-4 {
            let c = cpu(&samples[worst.1]).0[vec][lane];
            failures.push(format!(
                "{name}: {:.3e} at sample {} (cpu {c}, gpu {}) {:?}",
                worst.0, worst.1, results[worst.1].0[vec][lane], samples[worst.1]
            ));
        }
    }
    // Every guard: both sides finite on every singular input.
    let edges = samples.len() - edge_cases().len();
    for (i, (s, g)) in samples.iter().zip(&results).enumerate().skip(edges) {
        let c = cpu(s);
        for (vec, (cv, gv)) in c.0.iter().zip(g.0.iter()).enumerate() {
            if !cv.iter().chain(gv.iter()).all(|x| x.is_finite()) {
                failures.push(format!(
                    "edge case {} output {vec}: cpu {cv:?} gpu {gv:?} for {:?}",
                    i - edges,
                    s
                ));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "WGSL and Rust disagree:\n{}",
        failures.join("\n")
    );
}
