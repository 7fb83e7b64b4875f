//! One source of light math: the WGSL mirrors of `antumbra::shading` run in a compute shader
//! on the GPU (lavapipe in CI) over 10,000 random inputs plus hand-picked edge cases, and must
//! agree with the Rust functions.
//!
//! Criterion: |gpu − cpu| ≤ 1e-4 · max(|cpu|, floor), where `floor` (per function, below) is
//! the magnitude under which a value counts as tiny. Measured worst cases are printed.

use std::collections::BTreeSet;

use antumbra::render::shaders;
use antumbra::shading::{self, SurfaceParams};
use antumbra_tests::renderer;
use bytemuck::{Pod, Zeroable};
use glam::{Vec3, Vec4};
use wgpu::util::DeviceExt;

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Sample([[f32; 4]; 8]);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Output([[f32; 4]; 5]);

struct Rng(u32);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if v.length_squared() > 1e-4 && v.length_squared() <= 1.0 {
                return v.normalize();
            }
        }
    }
}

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
        let inner = outer * rng.next();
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
            _ => rng.next(),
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
        let base = Vec3::new(rng.next(), rng.next(), rng.next());
        let metallic = if i % 2 == 0 { rng.next() } else { 0.0 };
        let reflectance = if i % 6 == 0 { 0.0 } else { rng.next() };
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
                rng.next(),
                roughness,
            ],
            [base.x, base.y, base.z, metallic],
            [n.x, n.y, n.z, reflectance],
            [v.x, v.y, v.z, rng.next()],
            [l.x, l.y, l.z, 0.0],
            [tone.x, tone.y, tone.z, 0.0],
        ]));
    }
    out
}

fn cpu(s: &Sample) -> Output {
    let [i0, i1, i2, i3, i4, i5, i6, i7] = s.0;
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
    ])
}

fn gpu(samples: &[Sample]) -> Vec<Output> {
    let r = renderer();
    let (device, queue) = (&r.device, &r.queue);
    let source = shaders::compose(include_str!("shading_mirror.wgsl"), &BTreeSet::new());
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("shading mirror"),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("shading mirror"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let input = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("mirror samples"),
        contents: bytemuck::cast_slice(samples),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let size = std::mem::size_of_val(&vec![Output::default(); samples.len()][..]) as u64;
    let output = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mirror results"),
        size,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("mirror staging"),
        size,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("mirror group"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: input.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: output.as_entire_binding(),
            },
        ],
    });
    let mut enc = device.create_command_encoder(&Default::default());
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("mirror"),
            timestamp_writes: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups((samples.len() as u32).div_ceil(64), 1, 1);
    }
    enc.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
    queue.submit([enc.finish()]);
    let slice = staging.slice(..);
    slice.map_async(wgpu::MapMode::Read, |_| {});
    device
        .poll(wgpu::PollType::Wait {
            submission_index: None,
            timeout: None,
        })
        .unwrap();
    let data = slice.get_mapped_range().unwrap();
    bytemuck::cast_slice(&data).to_vec()
}

#[test]
fn wgsl_light_math_matches_rust() {
    let samples = samples();
    let results = gpu(&samples);
    // (name, output vector, lane, floor below which a value is tiny)
    let checks: [(&str, usize, usize, f32); 16] = [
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
    assert!(
        failures.is_empty(),
        "WGSL and Rust disagree:\n{}",
        failures.join("\n")
    );
}
