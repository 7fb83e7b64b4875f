//! naga validation of every multi-pass permutation, the per-object light lists, and on the
//! GPU: the accumulation bias against Forward and light changes in the next frame.

use glam::{Mat4, Vec3};

use super::pairs::*;
use super::*;
#[cfg(feature = "scene")]
use crate::render::RenderMode;
use crate::render::clustered::tests::validate;
use crate::render::gpu_types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_POINT, LIGHT_SPOT};

#[test]
fn every_multipass_permutation_validates() {
    for (key, shadows) in ForwardKey::all()
        .into_iter()
        .flat_map(|k| [(k, false), (k, true)])
    {
        let module = validate(&label(key, shadows), &source(key, shadows));
        assert_eq!(module_uses_shadows(&source(key, shadows)), shadows);
        for entry in ["vs_base", "vs_light", "fs_base", "fs_light"] {
            assert!(
                module.entry_points.iter().any(|e| e.name == entry),
                "{entry}"
            );
        }
    }
    validate("multipass resolve", &resolve_source(1));
    let msaa = resolve_source(4);
    validate("multipass resolve msaa", &msaa);
    assert!(
        msaa.contains("@builtin(sample_index)")
            && !resolve_source(1).contains("@builtin(sample_index)")
    );
}

fn module_uses_shadows(source: &crate::render::shaders::ShaderSpec) -> bool {
    source.contains("shadow_atlas")
}

#[test]
fn world_aabb_bounds_the_transformed_corners() {
    let m = Mat4::from_scale_rotation_translation(
        Vec3::new(1.0, 2.0, 0.5),
        glam::Quat::from_euler(glam::EulerRot::XYZ, 0.3, 0.7, -0.2),
        Vec3::new(3.0, -1.0, 2.0),
    );
    let local = (Vec3::new(-1.0, 0.0, -0.5), Vec3::new(1.0, 1.0, 0.5));
    let (lo, hi) = world_aabb(&m, local);
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { local.0.x } else { local.1.x },
            if i & 2 == 0 { local.0.y } else { local.1.y },
            if i & 4 == 0 { local.0.z } else { local.1.z },
        );
        let p = m.transform_point3(c);
        assert!(
            p.cmpge(lo - 1e-5).all() && p.cmple(hi + 1e-5).all(),
            "{p} outside {lo}..{hi}"
        );
    }
}

#[test]
fn pairs_hold_each_light_touching_each_mesh() {
    let unit = |x: f32| Some((Vec3::new(x - 0.5, 0.0, -0.5), Vec3::new(x + 0.5, 1.0, 0.5)));
    let bounds = [unit(0.0), None, unit(10.0)];
    let dir = GpuLight {
        kind: LIGHT_DIRECTIONAL,
        ..Default::default()
    };
    let near = GpuLight {
        position: [1.5, 0.5, 0.0],
        range: 1.1,
        kind: LIGHT_POINT,
        ..Default::default()
    };
    let short = GpuLight { range: 0.9, ..near };
    // A spot at x = 8 pointing toward +x: its cone's sphere reaches the far mesh only.
    let spot = GpuLight {
        position: [8.0, 0.5, 0.0],
        direction: [1.0, 0.0, 0.0],
        range: 2.0,
        kind: LIGHT_SPOT,
        spot_cos_outer: 0.5f32.cos(),
        ..Default::default()
    };
    let pairs = object_light_pairs(&bounds, &[dir, near, short, spot]);
    assert_eq!(pairs, vec![[0, 0], [0, 1], [2, 0], [2, 3]]);
}

/// Mean signed relative error of multi-pass against Forward on many_lights_256 (256×144),
/// with the given workarounds, and whether this adapter's blends truncate (its probe).
#[cfg(feature = "scene")]
fn accumulation_bias(workarounds: crate::render::workarounds::Workarounds) -> (f64, bool) {
    use crate::render::clustered::tests::scene_world;
    let mut r = crate::render::Renderer::headless().unwrap();
    r.set_workarounds(workarounds);
    let truncates = r.blend_probe().expect("probe ran").truncates();
    let (mut world, _) = scene_world(Some(256), glam::UVec2::new(256, 144));
    let mut hdr = |mode| {
        r.set_mode(mode);
        r.render_world_to_image(&mut world, 256, 144).unwrap();
        r.read_hdr().unwrap()
    };
    let f = hdr(RenderMode::Forward);
    let m = hdr(RenderMode::ForwardMultiPass);
    let (mut sum, mut n, mut pos, mut neg) = (0.0f64, 0, 0, 0);
    for (a, b) in f.rgb.iter().zip(&m.rgb) {
        for c in 0..3 {
            if a[c] > 1e-3 {
                let e = (b[c] - a[c]) / a[c];
                sum += e as f64;
                n += 1;
                if e > 0.0 {
                    pos += 1
                } else if e < 0.0 {
                    neg += 1
                }
            }
        }
    }
    let mean = sum / n as f64;
    println!("{workarounds:?}: mean signed rel {mean:.5} pos {pos} neg {neg} n {n}");
    (mean, truncates)
}

/// Four f16 accumulators keep lavapipe's truncating f16 blend from darkening the sum.
#[cfg(feature = "scene")]
#[test]
fn accumulation_bias_against_forward() {
    let (mean, _) = accumulation_bias(crate::render::workarounds::Workarounds::ALL);
    // Measured −0.0007 with four accumulators; one accumulator gave −0.0016 (module docs).
    assert!(mean.abs() <= 0.0012, "accumulation bias {mean:.5}");
}

/// Without `multipass_accumulators` the lights add straight into HDR: on a truncating adapter
/// (lavapipe) darker than with the accumulators, within the bias the truncation explains.
#[cfg(feature = "scene")]
#[test]
fn without_accumulators_the_bias_is_the_blend_truncation() {
    use crate::render::workarounds::Workarounds;
    let (with, _) = accumulation_bias(Workarounds::ALL);
    let (without, truncates) = accumulation_bias(Workarounds::NONE);
    // Measured on lavapipe: −0.0016 (docs/driver-workarounds.md); an adapter that rounds
    // blends to nearest has no bias to speak of.
    assert!(
        without.abs() <= 0.0025,
        "bias without accumulators {without:.5}"
    );
    if truncates {
        assert!(without < with, "{without:.5} vs {with:.5}");
    } else {
        assert!(without.abs() <= 0.0012, "bias {without:.5}");
    }
}

#[cfg(all(feature = "scene", feature = "metrics"))]
#[test]
fn multipass_shows_light_changes_in_the_next_frame() {
    crate::render::clustered::tests::light_and_view_changes_match_forward(
        RenderMode::ForwardMultiPass,
    );
}
