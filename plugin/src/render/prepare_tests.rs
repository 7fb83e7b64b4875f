//! Packing matches the path it replaced: the ECS used to build `GpuLight`s itself, sanitize
//! them in cosine space and the renderer rebased copies of them (`upload::Rebase`). That old
//! path is written out here once, as the reference the packing must equal bit for bit.

use glam::{DVec3, Mat4, Vec3};

use super::*;
use crate::light::{ExtractedLightKind, sanitize_light};
use crate::shading;
use crate::shading::sanitize::{MAX_INTENSITY, max_spot_cos_outer};
use crate::shadow::test_rng::Rng;

/// The inputs of one light as `cull_and_collect_lights` sees them.
#[derive(Clone, Copy, Debug)]
struct Input {
    kind: u32,
    position: Vec3,
    forward: Vec3,
    range_m: f32,
    intensity: Vec3,
    radius_m: f32,
    inner: f32,
    outer: f32,
    hard: bool,
    shaping: Option<u32>,
}

/// The GpuLight the old extraction built (before its sanitizing).
fn old_build(i: &Input) -> GpuLight {
    let flags_shaped = if i.shaping.is_some() {
        LIGHT_FLAG_SHAPED
    } else {
        0
    };
    let shaping = i.shaping.unwrap_or(0);
    match i.kind {
        LIGHT_DIRECTIONAL => GpuLight {
            direction: i.forward.to_array(),
            kind: LIGHT_DIRECTIONAL,
            intensity: i.intensity.to_array(),
            flags: flags_shaped,
            shaping,
            ..Default::default()
        },
        LIGHT_POINT => GpuLight {
            position: i.position.to_array(),
            range: i.range_m,
            kind: LIGHT_POINT,
            intensity: i.intensity.to_array(),
            radius: i.radius_m,
            flags: flags_shaped,
            shaping,
            ..Default::default()
        },
        _ => GpuLight {
            position: i.position.to_array(),
            range: i.range_m,
            direction: i.forward.to_array(),
            kind: LIGHT_SPOT,
            intensity: i.intensity.to_array(),
            spot_cos_outer: i.outer.cos(),
            spot_cos_inner: if i.hard { i.outer.cos() } else { i.inner.cos() },
            radius: i.radius_m,
            flags: if i.hard { LIGHT_FLAG_SPOT_HARD } else { 0 } | flags_shaped,
            shaping,
        },
    }
}

/// The old `shading::sanitize::sanitize_light`, on a GpuLight.
fn old_sanitize(mut l: GpuLight) -> Option<GpuLight> {
    let intensity = Vec3::from_array(l.intensity);
    if intensity.is_nan() {
        return None;
    }
    l.intensity = intensity
        .clamp(Vec3::ZERO, Vec3::splat(MAX_INTENSITY))
        .to_array();
    if l.kind == LIGHT_DIRECTIONAL || l.kind == LIGHT_SPOT {
        let d = shading::normalize_or(Vec3::from_array(l.direction), Vec3::ZERO);
        if d == Vec3::ZERO {
            return None;
        }
        l.direction = d.to_array();
    }
    if l.kind != LIGHT_DIRECTIONAL {
        let p = Vec3::from_array(l.position);
        if !p.is_finite() || l.range.is_nan() || l.range <= 0.0 || !l.radius.is_finite() {
            return None;
        }
        if l.range == f32::INFINITY {
            let peak = Vec3::from_array(l.intensity).max_element();
            l.range = shading::unbounded_cull_radius_m(peak);
            l.flags |= LIGHT_FLAG_UNBOUNDED;
        }
    }
    if l.kind == LIGHT_SPOT {
        if !(l.spot_cos_outer.is_finite() && l.spot_cos_inner.is_finite()) {
            return None;
        }
        let max_outer = max_spot_cos_outer();
        if l.spot_cos_outer > max_outer {
            l.spot_cos_outer = max_outer;
        }
        l.spot_cos_inner = l.spot_cos_inner.clamp(l.spot_cos_outer, 1.0);
    }
    Some(l)
}

/// The old `Rebase`: positions of non-directional lights moved by `origin` in f64.
fn old_rebase(mut l: GpuLight, origin: DVec3) -> GpuLight {
    if origin != DVec3::ZERO && l.kind != LIGHT_DIRECTIONAL {
        l.position = (Vec3::from_array(l.position).as_dvec3() - origin)
            .as_vec3()
            .to_array();
    }
    l
}

/// The new path: extract (as `light::collect` does), sanitize, pack.
fn new_path(i: &Input, origin: DVec3) -> Option<GpuLight> {
    let point = ExtractedLight::point(i.position.as_dvec3(), i.range_m, i.intensity, i.radius_m);
    let l = match i.kind {
        LIGHT_DIRECTIONAL => ExtractedLight::directional(i.forward, i.intensity),
        LIGHT_POINT => point,
        _ => ExtractedLight {
            kind: ExtractedLightKind::Spot {
                inner_angle_rad: if i.hard { i.outer } else { i.inner },
                outer_angle_rad: i.outer,
                hard: i.hard,
            },
            direction: i.forward,
            ..point
        },
    };
    let l = ExtractedLight {
        shaping: i.shaping,
        ..l
    };
    sanitize_light(l).map(|l| pack_light(&l, origin))
}

fn random_input(rng: &mut Rng) -> Input {
    let kind = rng.range(0, 3);
    let far = if rng.chance(0.5) { 1e6 } else { 50.0 };
    let v =
        |rng: &mut Rng, s: f32| Vec3::new(rng.f32_in(-s, s), rng.f32_in(-s, s), rng.f32_in(-s, s));
    let outer = if rng.chance(0.1) {
        rng.f32_in(0.0, 0.002)
    } else {
        rng.f32_in(0.01, 1.5)
    };
    Input {
        kind,
        position: v(rng, far),
        forward: if rng.chance(0.05) {
            Vec3::ZERO
        } else {
            v(rng, 2.0)
        },
        range_m: match rng.range(0, 10) {
            0 => f32::INFINITY,
            1 => -1.0,
            _ => rng.f32_in(0.1, 100.0),
        },
        intensity: if rng.chance(0.05) {
            Vec3::splat(f32::INFINITY)
        } else {
            v(rng, 1e4).abs()
        },
        radius_m: rng.f32_in(0.0, 0.5),
        inner: rng.f32_in(0.0, outer),
        outer,
        hard: rng.chance(0.3),
        shaping: rng.chance(0.3).then(|| rng.range(0, 8)),
    }
}

/// On random lights (far from the origin and near it, unbounded, narrow and hard cones,
/// degenerate directions), extract → sanitize → pack gives the GpuLight the old
/// build → sanitize → rebase gave, bit for bit.
#[test]
fn packing_equals_the_old_path_bit_for_bit_on_random_lights() {
    for seed in 0..4000u64 {
        let mut rng = Rng::new(seed);
        let input = random_input(&mut rng);
        let origin = if rng.chance(0.5) {
            crate::render::upload::render_origin(input.position.as_dvec3())
        } else {
            DVec3::ZERO
        };
        let old = old_sanitize(old_build(&input)).map(|l| old_rebase(l, origin));
        let new = new_path(&input, origin);
        let (Some(old), Some(new)) = (old, new) else {
            assert_eq!(old.is_some(), new.is_some(), "seed {seed}: {input:?}");
            continue;
        };
        assert_eq!(
            bytemuck::bytes_of(&old),
            bytemuck::bytes_of(&new),
            "seed {seed}: {input:?}\nold {old:?}\nnew {new:?}"
        );
    }
}

/// The cone angle survives extraction exactly (the shadows read it), and the packed cosine
/// is its cosine; a cone too narrow for f32 is widened to the narrowest one rendered.
#[test]
fn cone_angles_round_trip_through_extraction_and_packing() {
    let mut rng = Rng::new(7);
    for _ in 0..1000 {
        let outer = rng.f32_in(0.01, 1.55);
        let inner = rng.f32_in(0.0, outer);
        let input = Input {
            kind: LIGHT_SPOT,
            position: Vec3::ZERO,
            forward: Vec3::NEG_Y,
            range_m: 10.0,
            intensity: Vec3::ONE,
            radius_m: 0.0,
            inner,
            outer,
            hard: false,
            shaping: None,
        };
        let g = new_path(&input, DVec3::ZERO).unwrap();
        assert_eq!(g.spot_cos_outer, outer.cos());
        assert_eq!(g.spot_cos_inner, inner.cos());
        // What the shadows used to recover: within a few ulp of the angle only away from 0.
        let recovered = g.spot_cos_outer.acos();
        assert!((recovered - outer).abs() <= 4e-4, "{outer} vs {recovered}");
    }
    let narrow = ExtractedLight {
        kind: ExtractedLightKind::Spot {
            inner_angle_rad: 0.0,
            outer_angle_rad: 1e-5,
            hard: false,
        },
        direction: Vec3::NEG_Y,
        ..ExtractedLight::point(DVec3::ZERO, 1.0, Vec3::ONE, 0.0)
    };
    let s = sanitize_light(narrow).unwrap();
    assert_eq!(s.spot_angles_rad().unwrap().1, shading::MIN_SPOT_ANGLE_RAD);
    assert_eq!(
        pack_light(&s, DVec3::ZERO).spot_cos_outer,
        max_spot_cos_outer()
    );
}

/// The old draw path: `draws::gpu_draw` (the ECS packed the constants) then `pack_draw` on the
/// packed struct (translation rebased), as they were before the draw list became CPU-typed.
fn old_draw(material: &crate::mesh::Material, world_from_local: Mat4, origin: DVec3) -> GpuDraw {
    let normal = glam::Mat3::from_mat4(world_from_local);
    let normal_from_local = if normal.determinant().abs() > 1e-30 {
        normal.inverse().transpose()
    } else {
        normal
    };
    let mut d = GpuDraw {
        world_from_local: world_from_local.to_cols_array_2d(),
        normal_from_local: [
            normal_from_local.x_axis.extend(0.0).to_array(),
            normal_from_local.y_axis.extend(0.0).to_array(),
            normal_from_local.z_axis.extend(0.0).to_array(),
        ],
        base_color: material.base_color.to_array(),
        emissive: material.emissive_nits.to_array(),
        metallic: material.metallic,
        perceptual_roughness: material.roughness,
        reflectance: material.reflectance,
        normal_scale: if material.normal_texture.is_some() {
            material.normal_scale
        } else {
            0.0
        },
        _pad: 0.0,
    };
    if origin == DVec3::ZERO {
        return d;
    }
    let t = &mut d.world_from_local[3];
    let p = rebase_point(Vec3::new(t[0], t[1], t[2]).as_dvec3(), origin);
    t[..3].copy_from_slice(&p.to_array());
    d
}

/// 4,000 seeded random draws (near and far from the origin, rotated, scaled, mirrored and
/// zero-scale transforms, with and without a normal map) pack byte for byte like the old path.
#[test]
fn draws_pack_byte_for_byte_like_the_old_path() {
    for seed in 0..4000u64 {
        let mut rng = Rng::new(seed);
        let far = if rng.chance(0.5) { 1e6 } else { 50.0 };
        let t = Vec3::new(
            rng.f32_in(-far, far),
            rng.f32_in(-far, far),
            rng.f32_in(-far, far),
        );
        let scale = match rng.range(0, 4) {
            0 => Vec3::ZERO,
            1 => Vec3::new(-1.0, 2.0, 0.5),
            _ => Vec3::new(
                rng.f32_in(0.01, 10.0),
                rng.f32_in(0.01, 10.0),
                rng.f32_in(0.01, 10.0),
            ),
        };
        let rotation = glam::Quat::from_euler(
            glam::EulerRot::XYZ,
            rng.f32_in(-3.2, 3.2),
            rng.f32_in(-3.2, 3.2),
            rng.f32_in(-3.2, 3.2),
        );
        let m = Mat4::from_scale_rotation_translation(scale, rotation, t);
        let material = crate::mesh::Material {
            base_color: glam::Vec4::new(
                rng.f32_in(0.0, 1.0),
                rng.f32_in(0.0, 1.0),
                rng.f32_in(0.0, 1.0),
                rng.f32_in(0.0, 1.0),
            ),
            emissive_nits: Vec3::splat(rng.f32_in(0.0, 1e4)),
            metallic: rng.f32_in(0.0, 1.0),
            roughness: rng.f32_in(0.0, 1.0),
            reflectance: rng.f32_in(0.0, 1.0),
            normal_scale: rng.f32_in(0.0, 2.0),
            normal_texture: rng.chance(0.5).then_some(crate::mesh::TextureId(1)),
            ..Default::default()
        };
        let item = crate::draws::DrawItem {
            entity: bevy_ecs::entity::Entity::PLACEHOLDER,
            mesh: crate::mesh::MeshId(0),
            textures: None,
            blend: false,
            world_from_local: m,
            factors: crate::draws::DrawFactors::of(&material),
        };
        for origin in [
            DVec3::ZERO,
            crate::render::upload::render_origin(t.as_dvec3()),
        ] {
            let new = pack_draw(&item, origin);
            let old = old_draw(&material, m, origin);
            assert_eq!(
                bytemuck::bytes_of(&new),
                bytemuck::bytes_of(&old),
                "seed {seed}, origin {origin}"
            );
        }
    }
}
