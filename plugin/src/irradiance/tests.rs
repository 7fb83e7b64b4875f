//! CPU tests of the volume math and the file format.

use glam::{Mat4, UVec3, Vec3};

use super::*;
use crate::environment::Sh9;

fn constant_probes(res: UVec3, radiance: Vec3) -> VolumeProbes {
    let mut sh = Sh9::default();
    // A constant radiance L has L_00 = L·√(4π)·... : L_00 = ∫ L Y_00 = L · 2√π.
    sh.coeffs[0] = radiance * (2.0 * std::f32::consts::PI.sqrt());
    VolumeProbes {
        resolution: res,
        probes: vec![sh; (res.x * res.y * res.z) as usize],
    }
}

fn frame(
    probes: VolumeProbes,
    world_from_local: Mat4,
    priority: i32,
) -> (IrradianceVolume, GlobalTransform) {
    let v = IrradianceVolume {
        priority,
        normal_offset_m: 0.0,
        ..Default::default()
    }
    .with_probes(probes);
    (
        v,
        GlobalTransform(glam::Affine3A::from_mat4(world_from_local)),
    )
}

#[test]
fn a_constant_volume_gives_pi_times_radiance_inside_and_none_outside() {
    let (v, t) = frame(
        constant_probes(UVec3::new(3, 2, 4), Vec3::splat(2.0)),
        Mat4::from_scale(Vec3::splat(4.0)),
        0,
    );
    let e = bevy_ecs::entity::Entity::from_raw_u32(1).unwrap();
    let f = FrameVolumes::collect(vec![(e, v, t)]);
    let inside = f.irradiance(Vec3::new(0.3, -1.2, 1.7), Vec3::Y).unwrap();
    assert!(
        (inside - Vec3::splat(2.0 * std::f32::consts::PI))
            .abs()
            .max_element()
            < 1e-3,
        "{inside}"
    );
    assert!(f.irradiance(Vec3::new(2.1, 0.0, 0.0), Vec3::Y).is_none());
}

#[test]
fn overlapping_volumes_use_the_higher_priority() {
    let e1 = bevy_ecs::entity::Entity::from_raw_u32(1).unwrap();
    let e2 = bevy_ecs::entity::Entity::from_raw_u32(2).unwrap();
    let (a, ta) = frame(
        constant_probes(UVec3::splat(2), Vec3::ONE),
        Mat4::from_scale(Vec3::splat(4.0)),
        0,
    );
    let (b, tb) = frame(
        constant_probes(UVec3::splat(2), Vec3::splat(3.0)),
        Mat4::from_scale(Vec3::splat(8.0)),
        5,
    );
    let f = FrameVolumes::collect(vec![(e1, a, ta), (e2, b, tb)]);
    let e = f.irradiance(Vec3::ZERO, Vec3::Y).unwrap();
    assert!((e.x - 3.0 * std::f32::consts::PI).abs() < 1e-3, "{e}");
}

#[test]
fn trilinear_blend_interpolates_between_probes() {
    // Two probes along x: radiance 0 at x = −½, 4 at x = +½ (in a unit box).
    let mut p = constant_probes(UVec3::new(2, 2, 2), Vec3::ZERO);
    for z in 0..2 {
        for y in 0..2 {
            let i = p.index(1, y, z);
            p.probes[i].coeffs[0] = Vec3::splat(4.0 * 2.0 * std::f32::consts::PI.sqrt());
        }
    }
    let (v, t) = frame(p, Mat4::IDENTITY, 0);
    let e = bevy_ecs::entity::Entity::from_raw_u32(1).unwrap();
    let f = FrameVolumes::collect(vec![(e, v, t)]);
    // Plain trilinear gives 0.75 of the +x probes' value; the back-face weights tilt it
    // towards the nearer (+x) probes, measured +3.3 % here.
    let mid = f.irradiance(Vec3::new(0.25, 0.0, 0.0), Vec3::Y).unwrap();
    let expected = 0.75 * 4.0 * std::f32::consts::PI;
    assert!(
        mid.x > expected && (mid.x - expected) / expected < 0.05,
        "{mid} vs {expected}"
    );
    // At a probe plane the blend is that plane's value exactly (only its weights are > 0).
    let at = f.irradiance(Vec3::new(0.5, 0.0, 0.0), Vec3::Y).unwrap();
    assert!((at.x - 4.0 * std::f32::consts::PI).abs() < 1e-3, "{at}");
}

#[test]
fn the_file_round_trips_and_rejects_bad_headers() {
    let p = constant_probes(UVec3::new(2, 3, 2), Vec3::new(1.0, 2.0, 3.0));
    let bytes = file::to_bytes(&p);
    assert_eq!(file::from_bytes(&bytes).unwrap(), p);
    assert!(
        file::from_bytes(&bytes[..bytes.len() - 4])
            .unwrap_err()
            .contains("bytes")
    );
    let mut huge = bytes.clone();
    huge[12..16].copy_from_slice(&100000u32.to_le_bytes());
    assert!(
        file::from_bytes(&huge)
            .unwrap_err()
            .contains("out of range")
    );
    let mut v2 = bytes;
    v2[8] = 2;
    assert!(file::from_bytes(&v2).unwrap_err().contains("version"));
    let err = file::load(std::path::Path::new("/nonexistent/scene.irrvol")).unwrap_err();
    assert!(err.to_string().contains("scene.irrvol"));
}

/// The leak-reduction test scene: a thin wall at x = 0 between a bright half (probes at
/// x = +½ see 10 nits) and a dark half (probes at x = −½ see 0); a surface on the dark face
/// of the wall (x = −1 cm, normal −x). Measured: plain trilinear 49 % of the bright value,
/// normal offset alone 39 %, normal offset + back-face weights 3.0 %.
#[test]
fn normal_offset_and_back_face_weights_reduce_leaks_through_a_thin_wall() {
    let mut p = constant_probes(UVec3::new(2, 2, 2), Vec3::ZERO);
    for z in 0..2 {
        for y in 0..2 {
            let i = p.index(1, y, z);
            p.probes[i].coeffs[0] = Vec3::splat(10.0 * 2.0 * std::f32::consts::PI.sqrt());
        }
    }
    let bright = 10.0 * std::f32::consts::PI;
    let e = bevy_ecs::entity::Entity::from_raw_u32(1).unwrap();
    let surface = Vec3::new(-0.01, 0.0, 0.0);
    let n = Vec3::NEG_X;
    let leak = |offset: f32, back_face: bool| {
        let (mut v, t) = frame(p.clone(), Mat4::IDENTITY, 0);
        v.normal_offset_m = offset;
        let f = FrameVolumes::collect(vec![(e, v, t)]);
        if back_face {
            f.irradiance(surface, n).unwrap().x / bright
        } else {
            // Plain trilinear of the probes' irradiance (no back-face weights).
            let q = surface + n * offset;
            let t = q.x + 0.5;
            (t * p.probes[1].irradiance(n).x + (1.0 - t) * p.probes[0].irradiance(n).x) / bright
        }
    };
    let (plain, offset_only, both) = (leak(0.0, false), leak(0.1, false), leak(0.1, true));
    println!(
        "leak: plain {plain:.3}, normal offset {offset_only:.3}, offset + back-face {both:.3}"
    );
    assert!(
        plain > 0.4 && offset_only < plain && both < 0.05,
        "{plain} {offset_only} {both}"
    );
}
