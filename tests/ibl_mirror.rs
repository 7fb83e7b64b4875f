//! The image-based specular math exists once in Rust (`antumbra::shading::ibl`) and is
//! mirrored in WGSL (`ibl.inc.wgsl`): both evaluate the same 4 096 random inputs plus edge
//! cases (N·V → 0, roughness 0 and 1, normals along ±Z where the frame switches sign) in a
//! compute shader on the GPU (lavapipe in CI) and must agree.
//!
//! Criterion: |gpu − cpu| ≤ 2e-4 · max(|cpu|, floor), floor 1 for unit vectors and DFG (GPU
//! sin/cos differ from libm by ~5e-5 absolute), 1e-3 otherwise; the DFG sums (64 samples)
//! within 3e-3 absolute: measured worst 1.9e-3 (dfg.b at N·V = 0, roughness 0.045, where the
//! integrand is a spike), 1.1e-4 elsewhere. Measured worst cases are printed.

use antumbra::shading::{SurfaceParams, ibl};
use antumbra_tests::run_mirror_kernel;
use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3, Vec4};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Sample([[f32; 4]; 7]);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Output([[f32; 4]; 7]);

use antumbra_tests::MirrorRng as Rng;

fn samples() -> Vec<Sample> {
    let mut rng = Rng(0x9e37_79b9);
    let mut out = Vec::new();
    for i in 0..4096u32 {
        let roughness = match i % 5 {
            0 => 0.0,
            1 => 1.0,
            _ => rng.uniform(),
        };
        let n_dot_v = if i % 7 == 0 { 0.0 } else { rng.uniform() };
        let n = match i % 11 {
            0 => Vec3::Z,
            1 => Vec3::NEG_Z,
            _ => rng.unit(),
        };
        let local = rng.unit();
        let v = rng.unit();
        let base = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform());
        let metallic = if i % 2 == 0 { rng.uniform() } else { 0.0 };
        let reflectance = if i % 6 == 0 { 0.0 } else { rng.uniform() };
        let radiance = Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 1000.0;
        let count = 1 + i % 300;
        out.push(Sample([
            [n_dot_v, roughness, rng.uniform(), rng.uniform()],
            [n.x, n.y, n.z, ibl::ibl_alpha(rng.uniform())],
            [local.x, local.y, local.z, (1 + i % 8) as f32],
            [base.x, base.y, base.z, metallic],
            [
                reflectance,
                rng.uniform(),
                rng.uniform(),
                (i % count) as f32,
            ],
            [radiance.x, radiance.y, radiance.z, count as f32],
            [v.x, v.y, v.z, 0.0],
        ]));
    }
    out
}

fn cpu(s: &Sample) -> Output {
    let [i0, i1, i2, i3, i4, i5, i6] = s.0;
    let v3 = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
    let surface = SurfaceParams {
        base_color: v3(i3),
        metallic: i3[3],
        perceptual_roughness: i0[1],
        reflectance: i4[0],
    };
    let dfg = ibl::dfg(i0[0], i0[1], 64);
    let spec = ibl::env_specular(&surface, Vec2::new(i4[1], i4[2]), v3(i5));
    let h = ibl::hammersley(i4[3] as u32, i5[3] as u32);
    Output([
        [
            dfg.x,
            dfg.y,
            ibl::specular_lod(i0[1], i2[3] as u32),
            ibl::ibl_alpha(i0[1]),
        ],
        Vec4::from((
            ibl::importance_sample_ggx(Vec2::new(i0[2], i0[3]), i1[3]),
            0.0,
        ))
        .to_array(),
        Vec4::from((ibl::to_world(v3(i2), v3(i1)), 0.0)).to_array(),
        Vec4::from((spec, 0.0)).to_array(),
        Vec4::from((ibl::reflect_view(v3(i6), v3(i1)), 0.0)).to_array(),
        [h.x, h.y, 0.0, 0.0],
        Vec4::from((ibl::specular_dominant_direction(v3(i1), v3(i6), i0[1]), 0.0)).to_array(),
    ])
}

fn gpu(samples: &[Sample]) -> Vec<Output> {
    run_mirror_kernel("ibl mirror", include_str!("ibl_mirror.wgsl"), samples)
}

#[test]
fn wgsl_ibl_math_matches_rust() {
    let samples = samples();
    let results = gpu(&samples);
    let names = [
        ["dfg.a", "dfg.b", "specular_lod", "ibl_alpha"],
        ["ggx_sample.x", "ggx_sample.y", "ggx_sample.z", ""],
        ["to_world.x", "to_world.y", "to_world.z", ""],
        ["env_specular.r", "env_specular.g", "env_specular.b", ""],
        ["reflect_view.x", "reflect_view.y", "reflect_view.z", ""],
        ["hammersley.x", "hammersley.y", "", ""],
        ["dominant_dir.x", "dominant_dir.y", "dominant_dir.z", ""],
    ];
    let mut failures = Vec::new();
    for (vec, lanes) in names.iter().enumerate() {
        for (lane, name) in lanes.iter().enumerate().filter(|(_, n)| !n.is_empty()) {
            // Unit vectors and the DFG sums are compared absolutely (floor 1): lavapipe's sin/cos
            // differ from libm by ~5e-5 absolute, which is large relative to a component near 0.
            let floor = if vec <= 2 || vec == 4 || vec == 6 {
                1.0
            } else {
                1e-3
            };
            let tolerance = if vec == 0 && lane < 2 { 3e-3 } else { 2e-4 };
            let mut worst = (0.0f32, 0usize);
            for (i, (s, g)) in samples.iter().zip(&results).enumerate() {
                let c = cpu(s).0[vec][lane];
                let err = (g.0[vec][lane] - c).abs() / c.abs().max(floor);
                if err.is_nan() || err > worst.0 {
                    worst = (if err.is_nan() { f32::INFINITY } else { err }, i);
                }
            }
            println!(
                "{name:<16} max rel diff {:.3e} (sample {})",
                worst.0, worst.1
            );
            if worst.0 > tolerance {
                failures.push(format!(
                    "{name}: {:.3e} at sample {} (cpu {}, gpu {}) {:?}",
                    worst.0,
                    worst.1,
                    cpu(&samples[worst.1]).0[vec][lane],
                    results[worst.1].0[vec][lane],
                    samples[worst.1]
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
