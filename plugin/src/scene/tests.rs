//! Tests of the scene format, loader and spawner (no GPU); glTF importer tests live in
//! `gltf/tests.rs`.
//!
//! Consumes the shipped assets (`assets/scenes/*.ron`, `assets/models/pillar.glb`) and files
//! written to a per-test temp directory; produces nothing but test results (and, with `ANTUMBRA_REGENERATE_ASSETS=1`,
//! regenerated assets).

use std::path::{Path, PathBuf};

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::*;
use crate::light::{DirectionalLight, LuminousIntensity, PointLight, SpotLight, SpotMode};
use crate::mesh::{Mesh3d, MeshStore, TextureStore};
use crate::prelude::{AmbientLight, Camera, FrameLights};

pub(crate) fn assets_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
}

/// `assets/scenes`: the assets root of the shipped scenes (paths relative to the scene file).
pub(crate) fn scenes_dir() -> PathBuf {
    assets_root().join("scenes")
}

pub(crate) fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("antumbra-scene-{}-{test}", std::process::id()));
    std::fs::create_dir_all(dir.join("models")).unwrap();
    dir
}

pub(crate) fn count<C: Component>(world: &mut World) -> usize {
    world.query::<&C>().iter(world).count()
}

fn load(text: &str) -> Result<SceneDesc, SceneError> {
    load_scene_str(text, "test.ron", &assets_root())
}

#[test]
fn showcase_loads_and_spawns() {
    let scene = load_scene_file(assets_root().join("scenes/showcase.ron"))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    let spawned = spawn_scene(&mut world, &scene, &scenes_dir()).unwrap_or_else(|e| panic!("{e}"));

    assert_eq!(count::<Camera>(&mut world), 1);
    // The evening sky replaces a constant ambient; every light casts shadows.
    assert_eq!(count::<AmbientLight>(&mut world), 0);
    assert_eq!(count::<crate::light::EnvironmentLight>(&mut world), 1);
    assert_eq!(count::<crate::shadow::ShadowSettings>(&mut world), 6);
    assert_eq!(count::<DirectionalLight>(&mut world), 1);
    assert_eq!(count::<PointLight>(&mut world), 3);
    let modes: Vec<SpotMode> = world
        .query::<&SpotLight>()
        .iter(&world)
        .map(|s| s.mode)
        .collect();
    assert_eq!(modes.len(), 2);
    assert!(modes.contains(&SpotMode::Hard) && modes.contains(&SpotMode::Smooth));
    // 4 whole pillars (3 primitives each) + 1 shaft + 11 generated shapes.
    let pillars = scene
        .objects
        .iter()
        .filter(|o| matches!(o.mesh, MeshDesc::Gltf { .. }))
        .count();
    assert!(pillars >= 2);
    assert_eq!(
        count::<Mesh3d>(&mut world),
        4 * 3 + 1 + (scene.objects.len() - pillars)
    );
    assert_eq!(spawned.objects.len(), count::<Mesh3d>(&mut world));
    assert_eq!(world.resource::<MeshStore>().len(), spawned.meshes.len());
    assert_eq!(
        world.resource::<TextureStore>().len(),
        1,
        "the pillar's marble, shared by all instances"
    );
    let names: Vec<String> = world
        .query::<&Name>()
        .iter(&world)
        .map(|n| n.as_str().to_owned())
        .collect();
    assert!(
        names.iter().any(|n| n == "sun") && names.iter().any(|n| n.starts_with("pillar_2/Shaft"))
    );

    // The plugin accepts every light.
    schedule.run(&mut world);
    let frame = world.resource::<FrameLights>();
    assert_eq!((frame.total, frame.invalid), (6, 0));

    // Exposure sanity: sunlit floor radiance × exposure lands in a well-exposed range.
    let LightDesc::Directional(sun) = &scene.lights[0] else {
        panic!("sun first")
    };
    let floor = scene.objects[0].material.as_ref().unwrap().base_color.x;
    let down = sun.orientation.rotation(Vec3::ZERO) * Vec3::NEG_Z;
    let nits = sun.illuminance_lux * (-down.y) * floor / std::f32::consts::PI;
    let exposed = nits * scene.camera.exposure.scale();
    assert!(
        (0.12..0.4).contains(&exposed),
        "sunlit floor exposes to {exposed}"
    );

    assert_eq!(
        despawn_scene(&mut world, &spawned),
        spawned.entities().count()
    );
    assert_eq!(
        count::<Mesh3d>(&mut world) + count::<PointLight>(&mut world),
        0
    );
}

#[test]
fn round_trip_gives_the_same_scene() {
    let showcase = load_scene_file(assets_root().join("scenes/showcase.ron")).unwrap();
    // shaping.ron: cookies, an IES profile, the environment and an irradiance volume.
    let shaping = load_scene_file(assets_root().join("scenes/shaping.ron")).unwrap();
    for scene in [showcase, many_lights_scene(5), shaping] {
        let text = scene_to_ron(&scene).unwrap();
        let back = load_scene_str(&text, "test.ron", &scenes_dir());
        assert_eq!(back.unwrap_or_else(|e| panic!("{e}\n{text}")), scene);
    }
}

#[test]
fn module_doc_example_parses() {
    let src = include_str!("mod.rs");
    let block: String = src
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .skip_while(|l| l.trim() != "```ron")
        .skip(1)
        .take_while(|l| l.trim() != "```")
        .map(|l| format!("{l}\n"))
        .collect();
    let scene = load(&block).unwrap_or_else(|e| panic!("{e}\n{block}"));
    assert_eq!((scene.lights.len(), scene.objects.len()), (3, 3));
}

/// 1-based line and column of `needle` in `text`.
fn position_of(text: &str, needle: &str) -> (usize, usize) {
    let (i, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(needle))
        .unwrap();
    (i + 1, line.find(needle).unwrap() + 1)
}

#[test]
fn syntax_error_reports_line_and_column() {
    let text = "(\n    camera: (position: (0, 1, 2) look_at: (0, 0, 0)),\n)\n";
    let err = load(text).unwrap_err();
    let (line, col) = position_of(text, "look_at");
    let SceneError::Syntax {
        line: l, column: c, ..
    } = &err
    else {
        panic!("{err:?}")
    };
    assert_eq!((*l, *c), (line, col));
    assert!(
        err.to_string()
            .starts_with(&format!("test.ron:{line}:{col}: ")),
        "{err}"
    );
}

#[test]
fn unknown_field_reports_position_and_name() {
    let text = "(\n    camera: (look_at: (0, 1, 0)),\n    lights: [\n        Point(name: \"lamp\", colour: (1, 0, 0)),\n    ],\n)\n";
    let err = load(text).unwrap_err();
    let (line, col) = position_of(text, "colour");
    let SceneError::Syntax { field, .. } = &err else {
        panic!("{err:?}")
    };
    assert_eq!(field.as_deref(), Some("colour"));
    let msg = err.to_string();
    assert!(
        msg.starts_with(&format!("test.ron:{line}:{col}: unknown field `colour`")),
        "{msg}"
    );
    assert!(
        msg.contains("expected one of") && msg.contains("`color`"),
        "{msg}"
    );
}

/// Loads a scene made of `lights` and `objects` RON and returns its validation error.
fn invalid(lights: &str, objects: &str) -> (String, String, String) {
    let text = format!("(camera: (look_at: (0, 1, 0)), lights: [{lights}], objects: [{objects}])");
    match load(&text) {
        Err(e @ SceneError::Invalid { .. }) => {
            let SceneError::Invalid { entity, field, .. } = &e else {
                unreachable!()
            };
            (entity.clone(), field.clone(), e.to_string())
        }
        other => panic!("expected a validation error for {text}, got {other:?}"),
    }
}

#[test]
fn bad_values_name_the_entity_and_field() {
    let cases = [
        (
            "Point(name: \"lamp\", intensity: Lumens(NaN))",
            "",
            "lights[0]",
            "intensity",
        ),
        (
            "Point(name: \"lamp\", intensity: Candela(-5))",
            "",
            "lights[0]",
            "intensity",
        ),
        (
            "Point(), Point(name: \"far\", range_m: -1)",
            "",
            "lights[1]",
            "range_m",
        ),
        (
            "Spot(name: \"s\", inner_angle_deg: 40, outer_angle_deg: 30)",
            "",
            "lights[0]",
            "inner_angle_deg",
        ),
        (
            "Spot(name: \"s\", outer_angle_deg: 90)",
            "",
            "lights[0]",
            "outer_angle_deg",
        ),
        (
            "Spot(position: (1, 2, 3), orientation: LookAt(1, 2, 3))",
            "",
            "lights[0]",
            "orientation",
        ),
        (
            "Directional(name: \"sun\", orientation: Direction(0, 0, 0))",
            "",
            "lights[0]",
            "orientation",
        ),
        (
            "Directional(name: \"sun\", illuminance_lux: inf)",
            "",
            "lights[0]",
            "illuminance_lux",
        ),
        (
            "",
            "(name: \"ball\", mesh: Sphere(1), material: (roughness: 2))",
            "objects[0]",
            "material.roughness",
        ),
        ("", "(mesh: Sphere(-1))", "objects[0]", "mesh"),
        (
            "",
            "(name: \"flat\", mesh: Cube(1, 1, 1), scale: (1, 0, 1))",
            "objects[0]",
            "scale",
        ),
    ];
    for (lights, objects, entity, field) in cases {
        let (e, f, msg) = invalid(lights, objects);
        assert_eq!((e.as_str(), f.as_str()), (entity, field), "{msg}");
        // One line of text: line 1, and the field's path in the message.
        assert!(
            msg.starts_with("test.ron:1:") && msg.contains(&format!("{entity}.{field}")),
            "{msg}"
        );
    }
    let err = load("(camera: (position: (1, 1, 1), look_at: (1, 1, 1)))").unwrap_err();
    assert!(
        matches!(&err, SceneError::Invalid { entity, field, .. } if entity == "camera" && field == "look_at"),
        "{err}"
    );
}

#[test]
fn invalid_scene_spawns_nothing() {
    let mut scene = many_lights_scene(3);
    let LightDesc::Point(p) = &mut scene.lights[2] else {
        unreachable!()
    };
    p.range_m = -1.0;
    let mut world = World::new();
    let before = world.entity_count(); // bevy_ecs may keep internal entities
    let err = spawn_scene(&mut world, &scene, &assets_root()).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("lights[2].range_m (light \"light_2\"): "),
        "{err}"
    );
    assert_eq!(world.entity_count(), before);
    assert!(world.get_resource::<MeshStore>().is_none());
}

/// A scene with a valid cube and pillar first, then the glTF object under test.
pub(crate) fn scene_with_gltf(path: &str) -> SceneDesc {
    let mut scene = many_lights_scene(1);
    scene.objects.truncate(2);
    let pillar = MeshDesc::Gltf {
        path: "models/pillar.glb".into(),
        node: None,
        import_lights: false,
    };
    let bad = MeshDesc::Gltf {
        path: path.into(),
        node: None,
        import_lights: false,
    };
    for (name, mesh) in [("pillar", pillar), ("bad", bad)] {
        scene.objects.push(ObjectDesc {
            name: name.into(),
            mesh,
            material: None,
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            scale: Vec3::ONE,
            casts_shadows: true,
            receives_shadows: true,
            planar_receiver: None,
        });
    }
    scene
}

/// Spawns into a world that already holds things; asserts the failed spawn changed nothing.
fn spawn_fails_cleanly(scene: &SceneDesc, root: &Path) -> SceneError {
    let mut world = World::new();
    spawn_scene(&mut world, &many_lights_scene(2), &assets_root()).unwrap();
    let (entities, meshes, textures) = (
        world.entity_count(),
        world.resource::<MeshStore>().len(),
        world.resource::<TextureStore>().len(),
    );
    let err = spawn_scene(&mut world, scene, root).unwrap_err();
    assert_eq!(world.entity_count(), entities);
    assert_eq!(world.resource::<MeshStore>().len(), meshes);
    assert_eq!(world.resource::<TextureStore>().len(), textures);
    err
}

#[test]
fn missing_gltf_is_a_clear_error() {
    let scene = scene_with_gltf("models/nope.glb");
    let text = scene_to_ron(&scene).unwrap();
    let err = load(&text).unwrap_err();
    let msg = err.to_string();
    let (line, col) = text
        .lines()
        .enumerate()
        .find_map(|(i, l)| l.find("path: \"models/nope.glb\"").map(|c| (i + 1, c + 1)))
        .unwrap();
    let expected = format!(
        "test.ron:{line}:{col}: objects[3].mesh.path (object \"bad\"): \"models/nope.glb\": file not found"
    );
    assert!(msg.starts_with(&expected), "{msg}\nexpected {expected}");
    let msg = spawn_fails_cleanly(&scene, &assets_root()).to_string();
    assert!(
        msg.contains("objects[3].mesh.path (object \"bad\")")
            && msg.contains("nope.glb")
            && msg.contains("file not found"),
        "{msg}"
    );
}

#[test]
fn truncated_glb_is_a_clear_error() {
    let dir = temp_dir("truncated");
    let full = std::fs::read(assets_root().join("models/pillar.glb")).unwrap();
    std::fs::copy(
        assets_root().join("models/pillar.glb"),
        dir.join("models/pillar.glb"),
    )
    .unwrap();
    std::fs::write(dir.join("models/cut.glb"), &full[..full.len() / 2]).unwrap();
    let msg = spawn_fails_cleanly(&scene_with_gltf("models/cut.glb"), &dir).to_string();
    assert!(
        msg.contains("objects[3].mesh.path (object \"bad\")") && msg.contains("cut.glb"),
        "{msg}"
    );
    assert!(msg.contains("truncated"), "{msg}");
}

#[test]
fn base_color_textures_load_once_and_bad_images_fail_cleanly() {
    let dir = temp_dir("textures");
    std::fs::create_dir_all(dir.join("textures")).unwrap();
    let img = image::RgbaImage::from_fn(4, 2, |x, y| {
        image::Rgba([x as u8 * 60, y as u8 * 100, 7, 255])
    });
    img.save(dir.join("textures/checker.png")).unwrap();
    std::fs::write(
        dir.join("textures/broken.png"),
        b"\x89PNG\r\n\x1a\nnot really",
    )
    .unwrap();
    let mut scene = many_lights_scene(0);
    scene.objects.truncate(3);
    for o in &mut scene.objects[1..] {
        o.material.as_mut().unwrap().base_color_texture = Some("textures/checker.png".into());
    }
    let mut world = World::new();
    let spawned = spawn_scene(&mut world, &scene, &dir).unwrap();
    let store = world.resource::<TextureStore>();
    assert_eq!(store.len(), 1);
    let t = store.get(spawned.textures[0]).unwrap();
    assert_eq!(
        (t.width, t.height, t.srgb, &t.rgba8[4..8]),
        (4, 2, true, &[60u8, 0, 7, 255][..])
    );
    let textured = world
        .query::<&crate::mesh::Material>()
        .iter(&world)
        .filter(|m| m.base_color_texture.is_some())
        .count();
    assert_eq!(textured, 2);

    scene.objects[2]
        .material
        .as_mut()
        .unwrap()
        .base_color_texture = Some("textures/broken.png".into());
    let msg = spawn_fails_cleanly(&scene, &dir).to_string();
    assert!(
        msg.contains(
            "objects[2].material.base_color_texture (object \"cube_0_1\"): \"textures/broken.png\": cannot decode image"
        ),
        "{msg}"
    );
}

#[test]
fn many_lights_first_light_matches_hand_computation() {
    let scene = many_lights_scene(100);
    assert_eq!((scene.lights.len(), scene.objects.len()), (100, 65));
    assert!(
        scene.ambient.is_none()
            && !scene
                .lights
                .iter()
                .any(|l| matches!(l, LightDesc::Directional(_)))
    );
    let LightDesc::Point(p) = &scene.lights[0] else {
        panic!()
    };
    // xorshift32 from 0x9E3779B9: u = 0.31659353, 0.87570697, 0.48330015, 0.00591516, (0.8992222).
    let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 1e-5;
    assert!(
        close(p.position, Vec3::new(-5.869007, 1.12161, 12.022623)),
        "{}",
        p.position
    );
    // Hue 2.129°: red-dominant; HSV(2.129°, 0.8, 1) = (1, 0.228393, 0.2).
    assert!(close(p.color, Vec3::new(1.0, 0.228393, 0.2)), "{}", p.color);
    assert_eq!(
        (p.intensity, p.range_m, p.radius_m),
        (LuminousIntensity::Lumens(800.0), 4.0, 0.0)
    );
    // The state restarts for each N: a smaller scene shares its lights' prefix.
    assert_eq!(many_lights_scene(3).lights[..], scene.lights[..3]);
    for l in &scene.lights {
        let LightDesc::Point(p) = l else { panic!() };
        assert!(
            p.position.x.abs() <= 16.0
                && p.position.z.abs() <= 16.0
                && (0.3..2.0).contains(&p.position.y)
        );
    }
    validate_scene(&scene, "").unwrap();
}

const MANY_LIGHTS_HEADER: &str = "// The many-lights benchmark scene, N = 64. Generated by antumbra::scene::many_lights_scene(64);\n// regenerate with `ANTUMBRA_REGENERATE_ASSETS=1 cargo test -p antumbra many_lights_file_matches_generator`.\n";

/// With `ANTUMBRA_REGENERATE_ASSETS=1` this writes `assets/scenes/many_lights.ron` first.
#[test]
fn many_lights_file_matches_generator() {
    if crate::tests::regenerate_assets() {
        let text = format!(
            "{MANY_LIGHTS_HEADER}{}\n",
            scene_to_ron(&many_lights_scene(64)).unwrap()
        );
        std::fs::write(assets_root().join("scenes/many_lights.ron"), text).unwrap();
    }
    let scene = load_scene_file(assets_root().join("scenes/many_lights.ron")).unwrap();
    assert_eq!(scene, many_lights_scene(64));
}

#[test]
fn pillar_triangles_wind_counter_clockwise_outward() {
    // Back-face culling on the GPU and two-sided hits in the reference disagree on any
    // triangle whose winding contradicts its normals.
    let model = gltf::load_gltf(&assets_root().join("models/pillar.glb"), None).unwrap();
    let mut bad = Vec::new();
    for p in &model.primitives {
        let m = &p.mesh;
        for tri in m.indices.chunks_exact(3) {
            let [a, b, c] =
                [tri[0], tri[1], tri[2]].map(|i| Vec3::from_array(m.vertices[i as usize].position));
            let face = (b - a).cross(c - a);
            let n: Vec3 = tri
                .iter()
                .map(|&i| Vec3::from_array(m.vertices[i as usize].normal))
                .sum();
            if face.length_squared() > 1e-12 && face.dot(n) <= 0.0 {
                bad.push(format!("{} {tri:?}", p.name));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "{} inward triangles, first: {:?}",
        bad.len(),
        &bad[..bad.len().min(3)]
    );
}

#[test]
fn render_mode_field_parses_and_defaults_to_none() {
    let text = "(camera: (position: (0, 1, 5), look_at: (0, 0, 0)), render_mode: TiledDeferred)";
    let scene = load(text).unwrap();
    assert_eq!(
        scene.render_mode,
        Some(crate::render::RenderMode::TiledDeferred)
    );
    let bad = load("(camera: (position: (0, 1, 5), look_at: (0, 0, 0)), render_mode: Tiled)")
        .unwrap_err();
    assert!(bad.to_string().contains("1:"), "{bad}");
    assert_eq!(
        load("(camera: (position: (0, 1, 5), look_at: (0, 0, 0)))")
            .unwrap()
            .render_mode,
        None
    );
}

#[test]
fn shadow_fields_spawn_their_components() {
    let text = r#"(
        camera: (position: (0, 1, 5), look_at: (0, 0, 0)),
        lights: [Spot(name: "s", position: (0, 3, 0), orientation: LookAt(0, 0, 0),
                      shadows: (technique: Pcf(kernel: 3), resolution: 512))],
        objects: [(name: "ghost", mesh: Cube(1, 1, 1), casts_shadows: false),
                  (name: "floor", mesh: Plane(4, 4), receives_shadows: false)],
    )"#;
    let scene = load(text).unwrap();
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    spawn_scene(&mut world, &scene, &assets_root()).unwrap();
    let mut q = world.query::<&crate::shadow::ShadowSettings>();
    let settings: Vec<_> = q.iter(&world).collect();
    assert_eq!(settings.len(), 1);
    assert_eq!(settings[0].resolution, 512);
    assert_eq!(count::<crate::shadow::NotShadowCaster>(&mut world), 1);
    assert_eq!(count::<crate::shadow::NotShadowReceiver>(&mut world), 1);
    let bad = load(
        r#"(camera: (position: (0, 1, 5), look_at: (0, 0, 0)),
        lights: [Point(name: "p", shadows: (resolution: 3))])"#,
    )
    .unwrap_err()
    .to_string();
    assert!(
        bad.contains("lights[0].shadows.resolution (light \"p\")") && bad.contains("got 3"),
        "{bad}"
    );
}

/// `technique: Volume` in a scene file spawns a light whose settings say `Volume`, and
/// the technique takes a mask layer and no atlas tiles.
#[test]
fn volume_technique_loads_from_ron_and_uses_the_mask() {
    let text = r#"(
        camera: (position: (0, 1, 5), look_at: (0, 0, 0)),
        lights: [Spot(name: "s", position: (0, 3, 0), orientation: LookAt(0, 0, 0),
                      shadows: (technique: Volume))],
    )"#;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets");
    let scene = load_scene_str(text, "test.ron", &root).unwrap();
    let mut world = bevy_ecs::world::World::new();
    let mut schedule = bevy_ecs::schedule::Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    spawn_scene(&mut world, &scene, &root).unwrap();
    let mut q = world.query::<&crate::shadow::ShadowSettings>();
    let techniques: Vec<crate::shadow::ShadowTechnique> =
        q.iter(&world).map(|s| s.technique).collect();
    assert_eq!(techniques, vec![crate::shadow::ShadowTechnique::Volume]);
    assert!(crate::shadow::ShadowTechnique::Volume.uses_screen_mask());
    assert_eq!(crate::shadow::ShadowTechnique::Volume.name(), "volume");
    assert_eq!(
        crate::shadow::ShadowTechnique::Volume.filter_radius_texels(),
        0
    );
}
