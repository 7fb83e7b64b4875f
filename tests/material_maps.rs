//! glTF material maps on the GPU (lavapipe) against closed forms and the CPU reference:
//! a normal-mapped plane lit at an angle, an emissive texture × strength, a metallic-roughness
//! map changing the specular as the reference predicts, every render mode against Forward,
//! and the committed glTF asset `assets/models/material_maps.gltf` (made by
//! `assets/models/material_maps.py`) arriving with all its maps.

use antumbra::mesh::{TextureData, TextureStore, primitives};
use antumbra::metrics::{self, CompareOptions};
use antumbra::prelude::*;
use antumbra::reference::{self, ReferenceOptions};
use antumbra::render::RenderMode;
use antumbra_tests::*;
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3, Vec4};

const SIZE: UVec2 = UVec2::new(64, 64);

fn texture(
    world: &mut World,
    name: &str,
    w: u32,
    h: u32,
    srgb: bool,
    f: impl Fn(u32, u32) -> [u8; 4],
) -> antumbra::mesh::TextureId {
    let mut rgba8 = Vec::new();
    for y in 0..h {
        for x in 0..w {
            rgba8.extend(f(x, y));
        }
    }
    world.resource_mut::<TextureStore>().add(TextureData {
        name: name.into(),
        width: w,
        height: h,
        rgba8,
        srgb,
    })
}

/// A camera straight above the origin looking down (−Y), 4 m up, the 4 m plane filling it.
fn top_down(world: &mut World, exposure: f32) {
    world.spawn((
        Camera {
            exposure: Exposure::Multiplier(exposure),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 4.0, 0.0), Vec3::ZERO, Vec3::NEG_Z),
    ));
}

fn sun(world: &mut World, towards_light: Vec3, lux: f32) {
    world.spawn((
        DirectionalLight {
            illuminance_lux: lux,
            ..Default::default()
        },
        Transform::looking_at(towards_light, Vec3::ZERO, Vec3::Y),
    ));
}

fn centre_mean(img: &antumbra::render::HdrImage, r: u32) -> Vec3 {
    let (cx, cy) = (img.width / 2, img.height / 2);
    let mut sum = Vec3::ZERO;
    for y in cy - r..cy + r {
        for x in cx - r..cx + r {
            sum += Vec3::from(img.at(x, y));
        }
    }
    sum / (4 * r * r) as f32
}

/// A uniform normal map tilting the plane's normal; Lambert under a sun at an angle:
/// L = ρ/π · E · max(0, n'·l) with n' = normalize(x·T + y·B + z·N), T = +X (u), B = −Z (up the
/// image, since the plane's v runs along +Z), N = +Y, computed here by hand.
#[test]
fn normal_mapped_plane_matches_the_perturbed_normal() {
    // Texel (200, 90, 220): tangent-space (0.569, −0.294, 0.725) before the scale.
    let texel = [200u8, 90, 220, 255];
    for scale in [1.0f32, 0.5] {
        let (mut world, mut schedule) = world(SIZE);
        top_down(&mut world, 0.01);
        let l = Vec3::new(0.6, 1.0, 0.3).normalize();
        sun(&mut world, l, 1000.0);
        let normal = texture(&mut world, "normal", 2, 2, false, |_, _| texel);
        spawn_mesh(
            &mut world,
            primitives::plane(4.0, 4.0),
            Material {
                normal_texture: Some(normal),
                normal_scale: scale,
                ..lambert(0.5)
            },
            Transform::default(),
        );
        let img = render_hdr(&mut world, &mut schedule);
        let c = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
        let ts = Vec3::new(c(texel[0]) * scale, c(texel[1]) * scale, c(texel[2])).normalize();
        let n = (Vec3::X * ts.x + Vec3::NEG_Z * ts.y + Vec3::Y * ts.z).normalize();
        let expected = 0.5 / std::f32::consts::PI * 1000.0 * n.dot(l).max(0.0);
        let flat = 0.5 / std::f32::consts::PI * 1000.0 * l.y;
        let got = centre_mean(&img, 8).x;
        let err = (got - expected).abs() / expected;
        // Measured (lavapipe, 2 cores): rel error 0.00030 (scale 1), 0.00045 (scale 0.5); the
        // flat plane would read 132.2 against 157.8.
        println!(
            "normal map scale {scale}: got {got:.3} expected {expected:.3} flat {flat:.3} rel {err:.5}"
        );
        assert!(
            err < 0.005,
            "got {got}, expected {expected} (flat would be {flat})"
        );
        assert!((got - flat).abs() / flat > 0.05, "the map changed nothing");
    }
}

/// An emissive texture (sRGB) × emissive_nits (factor × strength): no lights, radiance is the
/// decoded texel times the nits.
#[test]
fn emissive_texture_shows_its_value_times_strength() {
    let (mut world, mut schedule) = world(SIZE);
    top_down(&mut world, 0.01);
    let emissive = texture(&mut world, "emissive", 2, 2, true, |_, _| {
        [188, 128, 64, 255]
    });
    let strength = 40.0;
    spawn_mesh(
        &mut world,
        primitives::plane(4.0, 4.0),
        Material {
            emissive_texture: Some(emissive),
            emissive_nits: Vec3::new(1.0, 0.5, 1.0) * strength,
            base_color: Vec4::new(0.0, 0.0, 0.0, 1.0),
            ..lambert(0.0)
        },
        Transform::default(),
    );
    let img = render_hdr(&mut world, &mut schedule);
    let decode = |v: u8| antumbra::shading::srgb_decode(v as f32 / 255.0);
    let expected = Vec3::new(decode(188), decode(128) * 0.5, decode(64)) * strength;
    let got = centre_mean(&img, 8);
    let err = ((got - expected).abs() / expected).max_element();
    // Measured (lavapipe, 2 cores): worst channel 0.0045 (blue; lavapipe's sRGB decode in
    // the texture unit, plus f16 rounding of the HDR target).
    println!("emissive: got {got} expected {expected} rel {err:.5}");
    assert!(err < 0.01, "got {got}, expected {expected}");
}

/// A scene with every map: a sphere with a metallic-roughness gradient and a normal map, a
/// plane with base-colour, emissive and metallic-roughness checker maps, a point light.
fn maps_scene(world: &mut World, with_mr: bool) {
    world.spawn((
        Camera {
            exposure: Exposure::Multiplier(0.02),
            ..Default::default()
        },
        Transform::looking_at(Vec3::new(0.0, 2.0, 3.5), Vec3::new(0.0, 0.3, 0.0), Vec3::Y),
    ));
    world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(400.0),
            range_m: 12.0,
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(1.2, 2.5, 1.5)),
    ));
    // Smooth gradients (magnified: the reference has no mipmaps).
    let mr = texture(world, "mr", 8, 8, false, |x, y| {
        [0, (40 + 25 * x) as u8, (30 * y) as u8, 255]
    });
    let normal = texture(world, "normal", 8, 8, false, |x, y| {
        [
            (128 + 8 * x as i32 - 28) as u8,
            (128 + 6 * y as i32 - 21) as u8,
            240,
            255,
        ]
    });
    let base = texture(world, "base", 4, 4, true, |x, y| {
        if (x + y) % 2 == 0 {
            [230, 200, 160, 255]
        } else {
            [120, 140, 200, 255]
        }
    });
    let emissive = texture(world, "emissive", 4, 4, true, |x, _| {
        [40 * x as u8, 30, 10, 255]
    });
    spawn_mesh(
        world,
        primitives::uv_sphere(0.6, 48, 24),
        Material {
            base_color: Vec4::new(0.9, 0.7, 0.4, 1.0),
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: with_mr.then_some(mr),
            normal_texture: Some(normal),
            ..Default::default()
        },
        Transform::from_translation(Vec3::new(0.0, 0.6, 0.0)),
    );
    spawn_mesh(
        world,
        primitives::plane(6.0, 6.0),
        Material {
            base_color_texture: Some(base),
            emissive_texture: Some(emissive),
            emissive_nits: Vec3::splat(2.0),
            metallic: 0.5,
            roughness: 0.8,
            metallic_roughness_texture: with_mr.then_some(mr),
            ..Default::default()
        },
        Transform::default(),
    );
}

fn gpu_vs_reference(world: &mut World, schedule: &mut Schedule) -> metrics::CompareReport {
    let gpu = render_hdr(world, schedule);
    let reference = reference::render_world(
        world,
        &ReferenceOptions {
            width: SIZE.x,
            height: SIZE.y,
            samples_per_light: 1,
            shadows: false,
        },
    )
    .expect("reference");
    let mask = metrics::edge_mask(SIZE.x, SIZE.y, &reference.hit_id);
    let mut options = CompareOptions::new(reference.exposure);
    options.exclude = Some(&mask);
    metrics::compare(SIZE.x, SIZE.y, &reference.radiance, &gpu.rgb, &options)
}

/// The metallic-roughness map changes the picture, and the GPU follows the reference both
/// with and without it (the reference samples the same texels with `sample_bilinear` and
/// combines them with `surface::apply_maps`).
#[test]
fn metallic_roughness_changes_the_specular_as_the_reference_predicts() {
    let mut reports = Vec::new();
    let mut images = Vec::new();
    for with_mr in [false, true] {
        let (mut world, mut schedule) = world(SIZE);
        maps_scene(&mut world, with_mr);
        let r = gpu_vs_reference(&mut world, &mut schedule);
        println!(
            "maps scene (mr {with_mr}) vs reference: flip_mean {:.5} hdr_rel_p99 {:.5}",
            r.flip_mean, r.hdr_rel_p99
        );
        reports.push(r);
        images.push(render_hdr(&mut world, &mut schedule));
    }
    let change = metrics::compare(
        SIZE.x,
        SIZE.y,
        &images[0].rgb,
        &images[1].rgb,
        &CompareOptions::new(0.02),
    );
    println!("mr map on vs off: flip_mean {:.5}", change.flip_mean);
    // Measured (lavapipe, 2 cores): GPU vs reference flip_mean 0.0041 (no map) / 0.0047
    // (map), hdr_rel_p99 0.0054 / 0.0090; the map itself moves FLIP by 0.100.
    for r in &reports {
        assert!(r.flip_mean < 0.01 && r.hdr_rel_p99 < 0.02, "{r:?}");
    }
    assert!(change.flip_mean > 5.0 * reports[1].flip_mean, "{change:?}");
}

/// Every mode draws the textured scene like Forward (G-buffer normal, metal, roughness and
/// emissive come from the same `surface_point`).
#[test]
fn every_mode_agrees_with_forward_on_material_maps() {
    let (mut world, mut schedule) = world(SIZE);
    maps_scene(&mut world, true);
    let forward = render_hdr_mode(&mut world, &mut schedule, RenderMode::Forward);
    for mode in RenderMode::ALL {
        if mode == RenderMode::Forward {
            continue;
        }
        let img = render_hdr_mode(&mut world, &mut schedule, mode);
        let c = metrics::compare(
            SIZE.x,
            SIZE.y,
            &forward.rgb,
            &img.rgb,
            &CompareOptions::new(0.02),
        );
        println!(
            "{mode} vs forward: flip_mean {:.5} hdr_rel_p99 {:.5}",
            c.flip_mean, c.hdr_rel_p99
        );
        // Measured (lavapipe, 2 cores): flip_mean 0.00009 multi-pass, 0.00091 deferred,
        // 0.00296 deferred-lighting, 0.00130 tiled-deferred, 0 tiled-forward and clustered;
        // worst hdr_rel_p99 0.00102 (deferred-lighting).
        assert!(
            c.flip_mean < 0.005 && c.hdr_rel_p99 < 0.005,
            "{mode}: {c:?}"
        );
    }
}

/// The committed glTF asset: every map and the normal scale reach the material, its TANGENT
/// attribute the mesh, and it renders like the reference.
#[test]
fn gltf_material_maps_asset_arrives_with_every_map() {
    let root = assets_dir();
    let model = antumbra::scene::gltf::load_gltf(&root.join("models/material_maps.gltf"), None)
        .expect("load");
    assert_eq!(model.primitives.len(), 1);
    let p = &model.primitives[0];
    assert!(p.texture.is_some());
    assert!(p.maps.metallic_roughness.is_some() && p.maps.emissive.is_some());
    assert_eq!(p.maps.normal.map(|n| n.1), Some(0.8));
    assert_eq!(p.mesh.tangents.len(), p.mesh.vertices.len());
    assert_eq!(p.mesh.tangents[0], [1.0, 0.0, 0.0, 1.0]);
    // KHR_materials_emissive_strength 4 × emissiveFactor (1, 0.5, 0.25).
    assert_eq!(p.material.emissive_nits, Vec3::new(4.0, 2.0, 1.0));

    let (mut world, mut schedule) = world(SIZE);
    let scene = antumbra::scene::load_scene_str(
        r#"(camera: (position: (0, 3, 2), look_at: (0, 0, 0), exposure: Multiplier(0.02)),
            lights: [Point(position: (1, 2, 1), intensity: Candela(300), range_m: 10)],
            objects: [(mesh: Gltf(path: "models/material_maps.gltf"))])"#,
        "material_maps",
        &root,
    )
    .expect("scene");
    antumbra::scene::spawn_scene(&mut world, &scene, &root).expect("spawn");
    let material = world
        .query::<&Material>()
        .single(&world)
        .expect("one material")
        .to_owned();
    assert!(material.normal_texture.is_some() && material.emissive_texture.is_some());
    assert!(material.metallic_roughness_texture.is_some() && material.base_color_texture.is_some());
    assert_eq!(material.normal_scale, 0.8);
    let r = gpu_vs_reference(&mut world, &mut schedule);
    println!(
        "gltf asset vs reference: flip_mean {:.5} hdr_rel_p99 {:.5}",
        r.flip_mean, r.hdr_rel_p99
    );
    // Measured (lavapipe, 2 cores): flip_mean 0.0068, hdr_rel_p99 0.023 (a 4×4 map over the
    // whole plane: bilinear texel edges at grazing light).
    assert!(r.flip_mean < 0.01 && r.hdr_rel_p99 < 0.04, "{r:?}");
}
