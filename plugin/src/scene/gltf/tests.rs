//! Tests of the glTF importer on the shipped pillar and on small generated files.
//!
//! Consumes `assets/models/pillar.glb` and files written to a per-test temp directory;
//! produces only test results.

use std::path::{Path, PathBuf};

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::{GltfLightKind, load_gltf};
use crate::light::{LuminousIntensity, PointLight, SpotLight};
use crate::scene::glb_writer::GlbBuilder;
use crate::scene::tests::{assets_root, count, scene_with_gltf, temp_dir};
use crate::scene::{MeshDesc, spawn_scene};

#[test]
fn malformed_gltf_never_panics() {
    let dir = temp_dir("fuzz");
    let full = std::fs::read(assets_root().join("models/pillar.glb")).unwrap();
    let path = dir.join("models/x.glb");
    let mut variants: Vec<Vec<u8>> = (0..full.len())
        .step_by(211)
        .map(|n| full[..n].to_vec())
        .collect();
    // Flip digits inside the JSON (offsets, counts, indices) one at a time.
    let json_len = u32::from_le_bytes(full[12..16].try_into().unwrap()) as usize;
    for i in (20..20 + json_len)
        .filter(|&i| full[i].is_ascii_digit())
        .step_by(7)
    {
        let mut v = full.clone();
        v[i] = if v[i] == b'9' { b'1' } else { b'9' };
        variants.push(v);
    }
    for bytes in variants {
        std::fs::write(&path, &bytes).unwrap();
        if let Err(e) = load_gltf(&path, None) {
            assert!(!e.problem.contains("panicked"), "{e}");
        }
    }
}

#[test]
fn pillar_loads_with_normals_indices_and_texture() {
    let model = load_gltf(&assets_root().join("models/pillar.glb"), None).unwrap();
    assert_eq!(model.primitives.len(), 3);
    let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for p in &model.primitives {
        let m = &p.mesh;
        assert!(
            !m.indices.is_empty() && m.indices.len() % 3 == 0,
            "{}",
            p.name
        );
        assert!(m.indices.iter().all(|&i| (i as usize) < m.vertices.len()));
        assert!(
            m.vertices
                .iter()
                .all(|v| (Vec3::from_array(v.normal).length() - 1.0).abs() < 1e-4)
        );
        let (a, b) = m.aabb();
        (lo, hi) = (lo.min(a), hi.max(b));
        p.material.validate().unwrap();
    }
    assert!(lo.y.abs() < 1e-5 && (hi.y - 2.96).abs() < 1e-3, "{lo} {hi}");
    let triangles: usize = model
        .primitives
        .iter()
        .map(|p| p.mesh.indices.len() / 3)
        .sum();
    assert!((300..1000).contains(&triangles), "{triangles}");
    assert_eq!(model.textures.len(), 1);
    let t = &model.textures[0];
    assert!(t.srgb && t.rgba8.len() == (t.width * t.height * 4) as usize);
    let shaft = model
        .primitives
        .iter()
        .find(|p| p.name.starts_with("Shaft"))
        .unwrap();
    assert_eq!(shaft.texture, Some(0));
    assert!(
        std::fs::metadata(assets_root().join("models/pillar.glb"))
            .unwrap()
            .len()
            < 200_000
    );

    // Picking a node keeps its world transform; the shaft's normals face away from its axis.
    let only = load_gltf(&assets_root().join("models/pillar.glb"), Some("Shaft")).unwrap();
    assert_eq!(only.primitives.len(), 1);
    assert!((only.primitives[0].mesh.aabb().0.y - 0.36).abs() < 1e-5);
    for v in &only.primitives[0].mesh.vertices {
        let (p, n) = (Vec3::from_array(v.position), Vec3::from_array(v.normal));
        assert!(p.x * n.x + p.z * n.z > 0.0);
    }
    let err = load_gltf(&assets_root().join("models/pillar.glb"), Some("Nope")).unwrap_err();
    assert!(
        err.to_string().contains("no node named \"Nope\"") && err.problem.contains("Shaft"),
        "{err}"
    );
}

/// A .gltf + .bin pair: a non-indexed, normal-less triangle (XZ plane, facing +Y when CCW from
/// above) under a translated node and a mirrored node, plus a point and a spot light.
fn write_test_gltf(dir: &Path) -> PathBuf {
    let mut b = GlbBuilder::default();
    let p = b.vec3(&[[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]], true);
    let idx = b.indices_u32(&[0, 1, 2]);
    let rest = format!(
        "\"extensionsUsed\":[\"KHR_lights_punctual\"],\
         \"extensions\":{{\"KHR_lights_punctual\":{{\"lights\":[\
           {{\"name\":\"bulb\",\"type\":\"point\",\"color\":[1,0.5,0.25],\"intensity\":50,\"range\":5}},\
           {{\"type\":\"spot\",\"intensity\":100,\"spot\":{{\"innerConeAngle\":0.2,\"outerConeAngle\":0.5}}}}]}}}},\
         \"scenes\":[{{\"nodes\":[0,1,2,3]}}],\
         \"nodes\":[{{\"name\":\"Tri\",\"mesh\":0,\"translation\":[2,0,0]}},\
           {{\"name\":\"Mirror\",\"mesh\":1,\"scale\":[-1,1,1]}},\
           {{\"name\":\"Lamp\",\"translation\":[0,3,0],\"extensions\":{{\"KHR_lights_punctual\":{{\"light\":0}}}}}},\
           {{\"name\":\"Spot\",\"rotation\":[-0.7071068,0,0,0.7071068],\"extensions\":{{\"KHR_lights_punctual\":{{\"light\":1}}}}}}],\
         \"meshes\":[{{\"primitives\":[{{\"attributes\":{{\"POSITION\":{p}}}}}]}},\
           {{\"primitives\":[{{\"attributes\":{{\"POSITION\":{p}}},\"indices\":{idx}}}]}}]"
    );
    std::fs::write(dir.join("models/test.bin"), &b.bin).unwrap();
    std::fs::write(
        dir.join("models/test.gltf"),
        b.json(&rest, Some("test.bin")),
    )
    .unwrap();
    dir.join("models/test.gltf")
}

#[test]
fn gltf_generates_indices_normals_and_reads_lights() {
    let dir = temp_dir("lights");
    let model = load_gltf(&write_test_gltf(&dir), None).unwrap();
    let [tri, mirror] = &model.primitives[..] else {
        panic!("{:?}", model.primitives)
    };
    assert_eq!(tri.mesh.indices, vec![0, 1, 2]);
    assert_eq!(tri.mesh.vertices[2].position, [3.0, 0.0, 0.0]);
    // Mirroring reverses the winding; the importer flips it back, so both face +Y.
    for m in [&tri.mesh, &mirror.mesh] {
        assert!(
            m.vertices
                .iter()
                .all(|v| (Vec3::from_array(v.normal) - Vec3::Y).length() < 1e-6),
            "{m:?}"
        );
    }
    let [bulb, spot] = &model.lights[..] else {
        panic!("{:?}", model.lights)
    };
    let GltfLightKind::Point(p) = bulb.light else {
        panic!()
    };
    assert_eq!(
        (p.intensity, p.range_m, p.color),
        (
            LuminousIntensity::Candela(50.0),
            5.0,
            Vec3::new(1.0, 0.5, 0.25)
        )
    );
    assert_eq!(bulb.transform.translation, Vec3::new(0.0, 3.0, 0.0));
    let GltfLightKind::Spot(s) = spot.light else {
        panic!()
    };
    assert_eq!((s.inner_angle_rad, s.outer_angle_rad), (0.2, 0.5));
    // No `range`: infinite (KHR_lights_punctual), not a derived distance.
    assert_eq!(s.range_m, f32::INFINITY);
    // −90° about X turns −Z (the spot's axis) to −Y: it points straight down.
    assert!((spot.transform.forward() - Vec3::NEG_Y).length() < 1e-5);

    // Through a scene, with lights imported and the object moved.
    let mut scene = scene_with_gltf("models/test.gltf");
    scene.objects.remove(2); // the pillar: this test's temp assets root has none
    if let MeshDesc::Gltf { import_lights, .. } = &mut scene.objects[2].mesh {
        *import_lights = true;
    }
    scene.objects[2].position = Vec3::new(0.0, 1.0, 0.0);
    let mut world = World::new();
    let spawned = spawn_scene(&mut world, &scene, &dir).unwrap();
    assert_eq!(count::<PointLight>(&mut world), 2);
    assert_eq!(count::<SpotLight>(&mut world), 1);
    assert_eq!(spawned.lights.len(), 3);
    let lamp = world
        .query::<(&Name, &crate::transform::Transform)>()
        .iter(&world)
        .find(|(n, _)| n.as_str() == "bad/bulb")
        .map(|(_, t)| *t);
    assert_eq!(lamp.unwrap().translation, Vec3::new(0.0, 4.0, 0.0));
}

/// The shipped `assets/models/lights_demo.gltf` (see `scene/lights_demo.rs`): every light in
/// model space with glTF's units, the spot along its node's −Z through a rotated parent, and
/// the block's material maps and emissive strength.
#[test]
fn lights_demo_lights_and_materials_arrive() {
    let model = load_gltf(&assets_root().join("models/lights_demo.gltf"), None).unwrap();
    let names: Vec<&str> = model.lights.iter().map(|l| l.name.as_str()).collect();
    assert_eq!(names, ["bulb", "spot", "sun", "glow"]);
    let close = |a: Vec3, b: Vec3| (a - b).length() < 1e-5;

    let [bulb, spot, sun, glow] = &model.lights[..] else {
        unreachable!()
    };
    let GltfLightKind::Point(p) = bulb.light else {
        panic!("{bulb:?}")
    };
    assert_eq!(
        (p.intensity, p.range_m, p.color),
        (
            LuminousIntensity::Candela(80.0),
            6.0,
            Vec3::new(1.0, 0.8, 0.6)
        )
    );
    assert!(close(bulb.transform.translation, Vec3::new(2.0, 1.5, 1.0)));

    // SpotHead: pitched −60° about X, under Gantry (yaw +90° about Y, at (0, 3, 0)), 1 m
    // along the gantry's +X. −Z pitched down 60° is (0, −sin 60°, −cos 60°); the yaw turns
    // (x, y, z) into (z, y, −x): (−0.5, −0.866, 0). Its position: (0, 3, 0) + (0, 0, −1).
    let GltfLightKind::Spot(s) = spot.light else {
        panic!("{spot:?}")
    };
    assert_eq!(s.intensity, LuminousIntensity::Candela(300.0));
    assert_eq!(
        (s.range_m, s.inner_angle_rad, s.outer_angle_rad),
        (8.0, 0.3, 0.5)
    );
    assert!(close(spot.transform.translation, Vec3::new(0.0, 3.0, -1.0)));
    let axis = Vec3::new(-0.5, -(3f32.sqrt()) / 2.0, 0.0);
    assert!(
        close(spot.transform.forward(), axis),
        "{}",
        spot.transform.forward()
    );

    // Sun: yaw −30°, pitch −45°: (sin 30°·cos 45°, −sin 45°, −cos 30°·cos 45°).
    let GltfLightKind::Directional(d) = sun.light else {
        panic!("{sun:?}")
    };
    assert_eq!(d.illuminance_lux, 2000.0);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let dir = Vec3::new(0.5 * h, -h, -(3f32.sqrt()) / 2.0 * h);
    assert!(
        close(sun.transform.forward(), dir),
        "{}",
        sun.transform.forward()
    );

    // Glow: no range → infinite; node scale dropped.
    let GltfLightKind::Point(g) = glow.light else {
        panic!("{glow:?}")
    };
    assert_eq!(g.intensity, LuminousIntensity::Candela(5.0));
    assert_eq!(g.range_m, f32::INFINITY);
    assert_eq!(glow.transform.scale, Vec3::ONE);
    assert!(close(
        glow.transform.translation,
        Vec3::new(-2.0, 0.3, -1.0)
    ));

    // The block: emissive factor × KHR_materials_emissive_strength, base colour texture
    // (sRGB), and its metallic-roughness / normal (linear) and emissive (sRGB) maps kept.
    let block = model
        .primitives
        .iter()
        .find(|p| p.name.starts_with("Block"))
        .unwrap();
    assert_eq!(block.material.emissive_nits, Vec3::new(4.0, 2.0, 1.0));
    assert_eq!(
        (block.material.metallic, block.material.roughness),
        (0.5, 0.8)
    );
    assert!(block.texture.is_some_and(|t| model.textures[t].srgb));
    let maps = block.maps;
    let mr = &model.material_maps[maps.metallic_roughness.unwrap()];
    assert!(
        !mr.srgb && mr.rgba8[..4] == [0, 128, 255, 255],
        "{:?}",
        &mr.rgba8[..4]
    );
    let (n, scale) = maps.normal.unwrap();
    assert!(!model.material_maps[n].srgb && scale == 0.5);
    assert!(model.material_maps[maps.emissive.unwrap()].srgb);
    assert_eq!(model.material_maps.len(), 3);
    let floor = model
        .primitives
        .iter()
        .find(|p| p.name.starts_with("Floor"));
    assert!(!floor.unwrap().maps.any());
}

/// Through the RON scene that places it: the same lights, spawned with world transforms.
#[test]
fn gltf_lights_scene_spawns_the_files_lights() {
    let scene = crate::scene::load_scene_file(assets_root().join("scenes/gltf_lights.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new();
    let spawned = spawn_scene(&mut world, &scene, &assets_root().join("scenes")).unwrap();
    assert_eq!(spawned.lights.len(), 4);
    assert_eq!(count::<PointLight>(&mut world), 2);
    assert_eq!(count::<SpotLight>(&mut world), 1);
    assert_eq!(count::<crate::light::DirectionalLight>(&mut world), 1);
    let spot = world
        .query::<(&Name, &crate::transform::Transform)>()
        .iter(&world)
        .find(|(n, _)| n.as_str() == "demo/spot")
        .map(|(_, t)| *t)
        .unwrap();
    assert!((spot.translation - Vec3::new(0.0, 3.0, -1.0)).length() < 1e-5);
}
