//! Tests of the scene format's shaping fields (`format_shaping`, `scene::shaping`): the
//! example scene `assets/scenes/shaping.ron` loads, spawns all four features and round-trips;
//! bad values are errors at `file:line:column` naming the field; missing or mismatched files
//! name the file. `committed_shaping_volume_matches_a_bake` checks (and regenerates) the scene's
//! `shaping.irrvol` with the CPU reference.

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::tests::{assets_root, count, scenes_dir};
use super::*;
use crate::irradiance::IrradianceVolume;
use crate::light::{Cookie, CookieKind, EnvironmentLight, FrameLights, LightProfile};

fn shaping_scene() -> SceneDesc {
    load_scene_file(scenes_dir().join("shaping.ron")).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn shaping_scene_spawns_all_four_features_and_round_trips() {
    let scene = shaping_scene();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    let spawned = spawn_scene(&mut world, &scene, &scenes_dir()).unwrap_or_else(|e| panic!("{e}"));
    let mut kinds: Vec<CookieKind> = world
        .query::<&Cookie>()
        .iter(&world)
        .map(|c| c.image.kind)
        .collect();
    kinds.sort_by_key(|k| *k as u8);
    assert_eq!(
        kinds,
        [CookieKind::Projected, CookieKind::Cube, CookieKind::Tiled]
    );
    let tiled = world
        .query::<&Cookie>()
        .iter(&world)
        .find(|c| c.image.kind == CookieKind::Tiled)
        .unwrap()
        .tiling;
    assert_eq!(tiled.scale_m, 8.0);
    assert_eq!(tiled.scroll_m_per_s, glam::Vec2::new(0.8, 0.3));
    assert_eq!(count::<LightProfile>(&mut world), 1);
    let env = world
        .query::<&EnvironmentLight>()
        .single(&world)
        .unwrap()
        .clone();
    println!(
        "environment irradiance up {} lx, down {} lx",
        env.irradiance(Vec3::Y),
        env.irradiance(Vec3::NEG_Y)
    );
    let volume = world
        .query::<&IrradianceVolume>()
        .single(&world)
        .unwrap()
        .clone();
    assert!(volume.probes.is_some(), "the .irrvol was loaded");
    schedule.run(&mut world);
    let frame = world.resource::<FrameLights>();
    assert!(
        frame.kinds.cookie_tiled
            && frame.kinds.cookie_projected
            && frame.kinds.cookie_cube
            && frame.kinds.ies
            && frame.kinds.environment.is_some()
            && frame.kinds.irradiance_volume,
        "{:?}",
        frame.kinds
    );
    assert_eq!((frame.total, frame.invalid), (4, 0));
    // Save → load gives the same description (all shaping fields included).
    let text = scene_to_ron(&scene).unwrap();
    for needle in ["cookie:", "profile:", "environment:", "irradiance_volumes:"] {
        assert!(text.contains(needle), "{needle} missing from\n{text}");
    }
    let again = load_scene_str(&text, "saved.ron", &scenes_dir()).unwrap();
    assert_eq!(again, scene);
    assert_eq!(
        despawn_scene(&mut world, &spawned),
        spawned.entities().count()
    );
    assert_eq!(
        count::<EnvironmentLight>(&mut world) + count::<IrradianceVolume>(&mut world),
        0
    );
}

/// A scene without shaping saves exactly as before (no new fields written).
#[test]
fn scenes_without_shaping_write_no_shaping_fields() {
    let text = scene_to_ron(&many_lights_scene(3)).unwrap();
    for needle in ["cookie", "profile", "environment", "irradiance_volumes"] {
        assert!(!text.contains(needle), "{needle} in\n{text}");
    }
}

const BASE: &str = "(\n    camera: (look_at: (0, 1, 0)),\n";

/// `with_position`'s message for `text`, which must fail validation or asset checks.
fn positioned(text: &str) -> String {
    let err = load_scene_str(text, "test.ron", &assets_root()).unwrap_err();
    super::with_position(text, "test.ron", &err)
}

fn line_col(text: &str, needle: &str) -> (usize, usize) {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle} not in text"));
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |p| p + 1) + 1;
    (line, col)
}

#[test]
fn bad_shaping_values_are_located_and_name_the_field() {
    let cases = [
        (
            "    lights: [\n        Directional(\n            name: \"sun\",\n            cookie: (path: \"textures/cookie_clouds.png\", scale_m: -2),\n        ),\n    ],\n)\n",
            "scale_m",
            "lights[0].cookie.scale_m (light \"sun\"): must be finite and > 0 m, got -2",
        ),
        (
            "    lights: [\n        Spot(\n            name: \"s\",\n            profile: (path: \" \"),\n        ),\n    ],\n)\n",
            "path",
            "lights[0].profile.path (light \"s\"): path is empty, got \" \"",
        ),
        (
            "    environment: (\n        path: \"textures/sky_gradient_sun.exr\",\n        intensity_scale: -1,\n    ),\n)\n",
            "intensity_scale",
            "environment.intensity_scale: must be finite and ≥ 0, got -1",
        ),
        (
            "    environment: (\n        path: \"textures/sky_gradient_sun.exr\",\n        window: Lanczos(0),\n    ),\n)\n",
            "window",
            "environment.window: strength must be finite and > 0, got 0",
        ),
        (
            "    irradiance_volumes: [\n        (\n            name: \"v\",\n            resolution: (1, 4, 4),\n        ),\n    ],\n)\n",
            "resolution",
            "irradiance_volumes[0].resolution (volume \"v\"): probes per axis must be in 2..=32, got (1, 4, 4)",
        ),
        (
            "    irradiance_volumes: [\n        (\n            name: \"v\",\n            size_m: (1, 0, 1),\n        ),\n    ],\n)\n",
            "size_m",
            "irradiance_volumes[0].size_m (volume \"v\"): every extent must be finite and > 0 m",
        ),
    ];
    for (body, field, expected) in cases {
        let text = format!("{BASE}{body}");
        let msg = positioned(&text);
        let (line, col) = line_col(&text, &format!("{field}:"));
        assert!(
            msg.starts_with(&format!("test.ron:{line}:{col}: {expected}")),
            "{msg}\nexpected at {line}:{col}: {expected}"
        );
    }
}

#[test]
fn missing_or_mismatched_shaping_files_name_the_file() {
    let text = format!(
        "{BASE}    lights: [Point(name: \"p\", cookie: (path: \"textures/nope.png\"))],\n)\n"
    );
    let msg = positioned(&text);
    assert!(
        msg.contains("lights[0].cookie.path (light \"p\"): \"textures/nope.png\": file not found"),
        "{msg}"
    );
    // A volume whose file holds another resolution: an asset error at spawn, naming the file.
    let mut scene = shaping_scene();
    scene.irradiance_volumes[0].resolution = (4, 4, 4);
    let mut world = World::new();
    let err = spawn_scene(&mut world, &scene, &scenes_dir()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("shaping.irrvol") && msg.contains("resolution"),
        "{msg}"
    );
    assert_eq!(
        world.query::<&Name>().iter(&world).count(),
        0,
        "nothing was spawned"
    );
    // A point light's cookie must be a 6:1 strip: the window image is refused by name.
    let mut scene = shaping_scene();
    let LightDesc::Point(p) = &mut scene.lights[2] else {
        panic!("lantern third")
    };
    p.cookie.as_mut().unwrap().path = "../textures/cookie_window.png".into();
    let msg = spawn_scene(&mut World::new(), &scene, &scenes_dir())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("textures/cookie_window.png") && msg.contains("6:1"),
        "{msg}"
    );
}

/// `assets/scenes/shaping.irrvol` is the scene's volume baked with the CPU reference (one
/// bounce + sky, 256 directions per probe): bake it again and compare. With
/// `ANTUMBRA_REGENERATE_ASSETS=1` the bake is written to the file first.
#[cfg(feature = "reference")]
#[test]
fn committed_shaping_volume_matches_a_bake() {
    // Without the volume's file (it is what this writes).
    let text = std::fs::read_to_string(scenes_dir().join("shaping.ron")).unwrap();
    let text = text.replace("file: \"shaping.irrvol\",", "");
    let mut scene = load_scene_str(&text, "shaping.ron", &scenes_dir()).unwrap();
    let v = scene.irradiance_volumes[0].clone();
    assert!(v.file.is_none());
    scene.irradiance_volumes.clear();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    spawn_scene(&mut world, &scene, &scenes_dir()).unwrap();
    schedule.run(&mut world);
    let reference = crate::reference::ReferenceScene::from_world(&mut world).unwrap();
    let (probes, report) = crate::reference::bake::bake_volume(
        &reference,
        v.to_transform().to_affine().into(),
        glam::UVec3::new(v.resolution.0, v.resolution.1, v.resolution.2),
        crate::reference::bake::BakeOptions {
            directions: 256,
            samples_per_light: 1,
        },
        &|_, _| {},
    );
    println!(
        "baked {} probes, {:.2} ms/probe",
        report.probes,
        report.ms_per_probe()
    );
    let path = scenes_dir().join("shaping.irrvol");
    if crate::tests::regenerate_assets() {
        crate::irradiance::file::save(&path, &probes).unwrap();
    }
    let committed = crate::irradiance::file::load(&path).unwrap();
    assert_eq!(committed.resolution, probes.resolution);
    let worst = committed
        .probes
        .iter()
        .zip(&probes.probes)
        .flat_map(|(a, b)| a.coeffs.iter().zip(&b.coeffs))
        .map(|(a, b)| (*a - *b).abs().max_element())
        .fold(0.0f32, f32::max);
    // The bake is deterministic (seeded per probe); the file stores f32 exactly.
    assert!(
        worst <= 1e-5,
        "shaping.irrvol differs from a bake by {worst}: regenerate it"
    );
}
