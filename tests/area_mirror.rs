//! The area-light math exists once in Rust (`antumbra::shading::area`) and is mirrored in
//! WGSL (`area.inc.wgsl`): both evaluate the same 10,000 random emitters, surfaces and shading
//! points (rectangles and disks, in front of and behind the emitter, straddling the horizon,
//! bounded and unbounded, roughness 0 to 1, N·V down to 0) plus edge cases in a compute shader
//! on the GPU (lavapipe in CI) and must agree, with the LTC table bound as the renderer binds it.
//!
//! Criterion: |gpu − cpu| ≤ TOL · max(|cpu|, floor) per output (floors below: form factors and
//! radiance are sums of edge terms that cancel, and the low-roughness inverse LTC matrix
//! scales a vertex by up to ~1/α² = 2,400, so rounding grows with it). Measured worst cases
//! are printed; the tolerances are set from them (values next to each).

use antumbra::shading::SurfaceParams;
use antumbra::shading::area::{self, AreaGeometry};
use antumbra_tests::run_mirror_kernel_with;
use bytemuck::{Pod, Zeroable};
use glam::{Vec2, Vec3};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Sample([[f32; 4]; 8]);

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Default, Debug)]
struct Output([[f32; 4]; 4]);

use antumbra_tests::MirrorRng as Rng;

struct Case {
    g: AreaGeometry,
    range: f32,
    unbounded: bool,
    s: SurfaceParams,
    p: Vec3,
    n: Vec3,
    v: Vec3,
}

fn cases() -> Vec<Case> {
    let mut rng = Rng(0x2545_f491);
    let mut out = Vec::new();
    for i in 0..10_000u32 {
        let p = Vec3::new(
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
            rng.range(-3.0, 3.0),
        );
        let center = p + rng.unit() * rng.range(0.05, 6.0);
        // The emitter faces p nine times in ten (one-sided: the rest give 0 on both sides).
        let mut normal = rng.unit();
        if (i % 10 != 0) == ((p - center).dot(normal) < 0.0) {
            normal = -normal;
        }
        let t = rng.unit();
        let tangent = (t - normal * t.dot(normal)).normalize_or(area::any_tangent(normal));
        let disk = i % 3 == 0;
        let half = Vec2::new(rng.range(0.02, 2.0), rng.range(0.02, 2.0));
        let half_size = if disk { Vec2::splat(half.x) } else { half };
        let n = rng.unit();
        let mut v = rng.unit();
        if v.dot(n) < 0.0 && i % 7 != 0 {
            v = -v;
        }
        if i % 11 == 0 {
            // Grazing and normal views.
            v = (v - n * v.dot(n)).normalize_or(area::any_tangent(n));
        } else if i % 13 == 0 {
            v = n;
        }
        let roughness = match i % 5 {
            0 => 0.0,
            1 => 1.0,
            2 => rng.range(0.0, 0.1),
            _ => rng.uniform(),
        };
        let s = SurfaceParams {
            base_color: Vec3::new(rng.uniform(), rng.uniform(), rng.uniform()),
            metallic: if i % 4 == 0 { 1.0 } else { rng.uniform() * 0.2 },
            perceptual_roughness: roughness,
            reflectance: rng.uniform(),
        };
        out.push(Case {
            g: AreaGeometry {
                center,
                normal,
                tangent,
                half_size,
                disk,
            },
            range: rng.range(0.2, 12.0),
            unbounded: i % 9 == 0,
            s,
            p,
            n,
            v,
        });
    }
    out
}

fn pack(c: &Case) -> Sample {
    let g = &c.g;
    Sample([
        g.center.extend(if g.disk { 1.0 } else { 0.0 }).to_array(),
        g.normal.extend(c.range).to_array(),
        g.tangent
            .extend(if c.unbounded { 1.0 } else { 0.0 })
            .to_array(),
        [
            g.half_size.x,
            g.half_size.y,
            c.s.perceptual_roughness,
            c.s.metallic,
        ],
        c.s.base_color.extend(c.s.reflectance).to_array(),
        c.p.extend(0.0).to_array(),
        c.n.extend(0.0).to_array(),
        c.v.extend(0.0).to_array(),
    ])
}

fn expected(c: &Case) -> Output {
    let range = if c.unbounded { f32::INFINITY } else { c.range };
    let luminance = Vec3::new(1.0, 0.5, 0.25);
    let radiance = area::area_light_radiance(&c.s, &c.g, luminance, range, c.p, c.n, c.v);
    let (d, s, mag) = area::area_form_factors(&c.s, &c.g, c.p, c.n, c.v);
    let (m, magnitude) = area::ltc_lookup(c.s.perceptual_roughness, c.n.dot(c.v));
    let edge = area::edge_integral(c.p, c.n);
    Output([
        radiance.extend(c.g.distance_sq(c.p)).to_array(),
        [d, s, mag.x, mag.y],
        m.to_array(),
        [magnitude.x, magnitude.y, edge, magnitude.z],
    ])
}

/// Worst relative error per output row (|gpu − cpu| / max(|cpu|, floor)).
fn compare(cases: &[Case], gpu: &[Output]) -> [f32; 4] {
    let floors = [1e-3, 1e-2, 1.0, 1e-2];
    let mut worst = [0.0f32; 4];
    for (c, g) in cases.iter().zip(gpu) {
        let e = expected(c);
        for row in 0..4 {
            for k in 0..4 {
                let (a, b) = (e.0[row][k], g.0[row][k]);
                let scale = a.abs().max(floors[row]);
                let err = (a - b).abs() / scale;
                if err.is_nan() {
                    worst[row] = f32::INFINITY;
                } else if err > worst[row] {
                    worst[row] = err;
                }
            }
        }
    }
    worst
}

#[test]
fn area_light_math_matches_its_wgsl_mirror() {
    let cases = cases();
    let samples: Vec<Sample> = cases.iter().map(pack).collect();
    let gpu: Vec<Output> = run_mirror_kernel_with(
        "area mirror",
        include_str!("area_mirror.wgsl"),
        &samples,
        true,
    );
    let worst = compare(&cases, &gpu);
    println!(
        "area mirror worst rel: radiance/distance {:.2e} form factors {:.2e} ltc matrix {:.2e} magnitude/edge {:.2e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    // Tolerances (measured worst in the comment of the test's report, docs/area-lights.md).
    let tol = [2e-3, 2e-3, 1e-5, 1e-4];
    for row in 0..4 {
        assert!(
            worst[row] <= tol[row],
            "row {row}: worst relative error {} > {}",
            worst[row],
            tol[row]
        );
    }
    // The cases are not all trivial: most emitters light their point.
    let lit = cases.iter().filter(|c| expected(c).0[0][0] > 0.0).count();
    assert!(lit > 5_000, "{lit}");
}
