//! Every refusal of a scene names `file:line:column` of the field at fault, its path
//! (`lights[1].cookie.path`), the value and the rule: one case per validation rule and per
//! kind of file problem, each written with `@` just before the position it must report.
//!
//! Consumes the shipped assets (under `assets/`, the root these texts are loaded with);
//! produces nothing but test results.

use bevy_ecs::prelude::*;

use super::tests::assets_root;
use super::*;

/// The text without its `@` marker, and the marker's 1-based (line, column).
fn unmark(marked: &str) -> (String, (usize, usize)) {
    let at = marked
        .find('@')
        .unwrap_or_else(|| panic!("no @ in {marked}"));
    (marked.replacen('@', "", 1), locate::line_col(marked, at))
}

pub(super) fn scene(body: &str) -> String {
    format!("(\n    camera: (look_at: (0, 1, 0)),\n{body})\n")
}

/// Loads `marked` (and spawns it if it loads); the error, located as the example game does.
fn refusal(marked: &str) -> (SceneError, String, (usize, usize)) {
    let (text, at) = unmark(marked);
    let err = match load_scene_str(&text, "test.ron", &assets_root()) {
        Err(e) => e,
        Ok(desc) => match spawn_scene(&mut World::new(), &desc, &assets_root()) {
            Err(e) => e.with_origin("test.ron").located(&text),
            Ok(_) => panic!("accepted:\n{text}"),
        },
    };
    let msg = super::with_position(&text, "test.ron", &err);
    assert_eq!(msg, err.to_string(), "already located");
    (err, msg, at)
}

/// Asserts the error of `marked` is at its `@`, names `path` first (a name may follow it:
/// `objects[0].scale (object "flat")`), and mentions `value`.
pub(super) fn check(marked: &str, path: &str, value: &str) {
    let (err, msg, (line, col)) = refusal(marked);
    let head = format!("test.ron:{line}:{col}: {path}");
    assert!(
        msg.starts_with(&head) && msg.contains(value),
        "\n{msg}\nexpected it to start with `{head}` and contain `{value}`; text:\n{marked}"
    );
    let bare = path.split(' ').next();
    assert_eq!(err.field_path().as_deref(), bare, "{msg}");
}

#[test]
fn camera_and_ambient_rules() {
    let camera = [
        (
            "@position: (0, NaN, 0), look_at: (0, 1, 0)",
            "camera.position",
            "NaN",
        ),
        ("@look_at: (0, inf, 0)", "camera.look_at", "inf"),
        (
            "position: (1, 1, 1), @look_at: (1, 1, 1)",
            "camera.look_at",
            "equals position",
        ),
        (
            "look_at: (0, 1, 0), @fov_y_deg: 180",
            "camera.fov_y_deg",
            "got 180",
        ),
        ("look_at: (0, 1, 0), @near_m: 0", "camera.near_m", "got 0"),
        (
            "look_at: (0, 1, 0), @exposure: Ev100(inf)",
            "camera.exposure",
            "got inf",
        ),
        (
            "look_at: (0, 1, 0), @exposure: Multiplier(-1)",
            "camera.exposure",
            "got -1",
        ),
        (
            "look_at: (0, 1, 0), @exposure: Ev100(200)",
            "camera.exposure",
            "got 0",
        ),
    ];
    for (fields, path, value) in camera {
        check(
            &format!("(\n  camera: (\n    {fields}\n  ),\n)"),
            path,
            value,
        );
    }
    check(
        &scene("    ambient: (@color: (1, -1, 1)),\n"),
        "ambient.color",
        "-1",
    );
    check(
        &scene("    ambient: (\n        @intensity_nits: -3,\n    ),\n"),
        "ambient.intensity_nits",
        "got -3",
    );
}

#[test]
fn light_rules() {
    let lights = |entries: &str| scene(&format!("    lights: [\n{entries}    ],\n"));
    let cases = [
        // The second of two lights with one name is located as itself.
        (
            "        Point(name: \"lamp\"),\n        Point(name: \"lamp\", @range_m: -1),\n",
            "lights[1].range_m",
            "got -1",
        ),
        // An unnamed light is located too.
        (
            "        Point(\n            @radius_m: -1,\n        ),\n",
            "lights[0].radius_m",
            "got -1",
        ),
        (
            "        Point(@intensity: Lumens(-5)),\n",
            "lights[0].intensity",
            "got -5",
        ),
        (
            "        Rect(width_m: 2, @height_m: 0),\n",
            "lights[0].height_m",
            "got 0",
        ),
        (
            "        Rect(@intensity: Nits(-1)),\n",
            "lights[0].intensity",
            "got -1",
        ),
        (
            "        Disk(@radius_m: -0.5),\n",
            "lights[0].radius_m",
            "got -0.5",
        ),
        (
            "        Disk(radius_m: 0.5, @range_m: 0),\n",
            "lights[0].range_m",
            "got 0",
        ),
        (
            "        Point(@color: (NaN, 0, 0)),\n",
            "lights[0].color",
            "NaN",
        ),
        (
            "        Point(@position: (inf, 0, 0)),\n",
            "lights[0].position",
            "inf",
        ),
        (
            "        Spot(@inner_angle_deg: 40, outer_angle_deg: 30),\n",
            "lights[0].inner_angle_deg",
            "40",
        ),
        (
            "        Spot(@inner_angle_deg: -1),\n",
            "lights[0].inner_angle_deg",
            "-1",
        ),
        (
            "        Spot(@outer_angle_deg: 90),\n",
            "lights[0].outer_angle_deg",
            "90",
        ),
        (
            "        Spot(position: (1, 2, 3), @orientation: LookAt(1, 2, 3)),\n",
            "lights[0].orientation",
            "[1, 2, 3]",
        ),
        (
            "        Directional(@orientation: Direction(0, 0, 0)),\n",
            "lights[0].orientation",
            "[0, 0, 0]",
        ),
        (
            "        Directional(@orientation: YawPitchRollDeg(NaN, 0, 0)),\n",
            "lights[0].orientation",
            "NaN",
        ),
        (
            "        Directional(@illuminance_lux: -1),\n",
            "lights[0].illuminance_lux",
            "got -1",
        ),
        (
            "        Directional(@angular_diameter_deg: -1),\n",
            "lights[0].angular_diameter_deg",
            "got -1",
        ),
        (
            "        Spot(shadows: (@resolution: 3)),\n",
            "lights[0].shadows.resolution",
            "got 3",
        ),
        (
            "        Spot(shadows: (technique: Pcf(@kernel: 4))),\n",
            "lights[0].shadows.technique.kernel",
            "got 4",
        ),
        (
            "        Directional(shadows: (cascades: (@count: 9))),\n",
            "lights[0].shadows.cascades.count",
            "got 9",
        ),
        (
            "        Spot(shadows: (bias: (@constant: -1))),\n",
            "lights[0].shadows.bias.constant",
            "-1",
        ),
        (
            "        Spot(shadows: (@priority: 0)),\n",
            "lights[0].shadows.priority",
            "got 0",
        ),
        (
            "        Directional(cookie: (path: \"textures/cookie_clouds.png\", @scale_m: -2)),\n",
            "lights[0].cookie.scale_m",
            "got -2",
        ),
        (
            "        Directional(cookie: (path: \"textures/cookie_clouds.png\", @scroll_m_per_s: (NaN, 0))),\n",
            "lights[0].cookie.scroll_m_per_s",
            "NaN",
        ),
        (
            "        Spot(cookie: (@path: \"\")),\n",
            "lights[0].cookie.path",
            "path is empty",
        ),
        (
            "        Spot(profile: (@path: \" \")),\n",
            "lights[0].profile.path",
            "path is empty",
        ),
    ];
    for (entries, path, value) in cases {
        check(&lights(entries), path, value);
    }
}

#[test]
fn object_rules() {
    let objects = |entries: &str| scene(&format!("    objects: [\n{entries}    ],\n"));
    let cases = [
        (
            "        (@mesh: Plane(0, 1)),\n",
            "objects[0].mesh",
            "got 0",
        ),
        (
            "        (@mesh: Cube(1, -1, 1)),\n",
            "objects[0].mesh",
            "got -1",
        ),
        ("        (@mesh: Sphere(NaN)),\n", "objects[0].mesh", "NaN"),
        (
            "        (mesh: Gltf(@path: \"\")),\n",
            "objects[0].mesh.path",
            "path is empty",
        ),
        (
            "        (mesh: Gltf(path: \"models/pillar.glb\", @node: \"\")),\n",
            "objects[0].mesh.node",
            "empty",
        ),
        (
            "        (mesh: Sphere(1), material: (@base_color: (2, 0, 0))),\n",
            "objects[0].material.base_color",
            "[2, 0, 0]",
        ),
        (
            "        (mesh: Sphere(1), material: (@alpha: 2)),\n",
            "objects[0].material.alpha",
            "got 2",
        ),
        (
            "        (mesh: Sphere(1), material: (@base_color_texture: \"\")),\n",
            "objects[0].material.base_color_texture",
            "path is empty",
        ),
        (
            "        (mesh: Sphere(1), material: (@metallic: 2)),\n",
            "objects[0].material.metallic",
            "got 2",
        ),
        (
            "        (mesh: Sphere(1), material: (@roughness: -1)),\n",
            "objects[0].material.roughness",
            "got -1",
        ),
        (
            "        (mesh: Sphere(1), material: (@reflectance: 2)),\n",
            "objects[0].material.reflectance",
            "got 2",
        ),
        (
            "        (mesh: Sphere(1), material: (@emissive_nits: (-1, 0, 0))),\n",
            "objects[0].material.emissive_nits",
            "-1",
        ),
        (
            "        (mesh: Sphere(1), @position: (NaN, 0, 0)),\n",
            "objects[0].position",
            "NaN",
        ),
        (
            "        (mesh: Sphere(1), @orientation: LookAt(0, 0, 0)),\n",
            "objects[0].orientation",
            "zero length",
        ),
        (
            "        (mesh: Sphere(1), @scale: (inf, 1, 1)),\n",
            "objects[0].scale",
            "inf",
        ),
        (
            "        (name: \"flat\", mesh: Sphere(1), @scale: (1, 0, 1)),\n",
            "objects[0].scale (object \"flat\")",
            "[1, 0, 1]",
        ),
    ];
    for (entries, path, value) in cases {
        check(&objects(entries), path, value);
    }
}

#[test]
fn environment_and_volume_rules() {
    let env = |fields: &str| scene(&format!("    environment: (\n        {fields}\n    ),\n"));
    check(&env("@path: \"\","), "environment.path", "path is empty");
    check(
        &env("path: \"textures/soft_lobes.exr\", @intensity_scale: -1,"),
        "environment.intensity_scale",
        "got -1",
    );
    check(
        &env("path: \"textures/soft_lobes.exr\", @window: Hanning(0),"),
        "environment.window",
        "got 0",
    );
    let volume = |fields: &str| {
        scene(&format!(
            "    irradiance_volumes: [\n        (name: \"v\", {fields}),\n    ],\n"
        ))
    };
    let cases = [
        (
            "@position: (NaN, 0, 0)",
            "irradiance_volumes[0].position",
            "NaN",
        ),
        (
            "@orientation: Direction(0, 0, 0)",
            "irradiance_volumes[0].orientation",
            "[0, 0, 0]",
        ),
        (
            "@size_m: (1, 0, 1)",
            "irradiance_volumes[0].size_m",
            "[1, 0, 1]",
        ),
        (
            "@resolution: (1, 4, 4)",
            "irradiance_volumes[0].resolution",
            "(1, 4, 4)",
        ),
        (
            "@normal_offset_m: -1",
            "irradiance_volumes[0].normal_offset_m",
            "got -1",
        ),
        ("@file: \"\"", "irradiance_volumes[0].file", "path is empty"),
    ];
    for (fields, path, value) in cases {
        check(&volume(fields), path, value);
    }
}

/// The cases: a missing file, a folder, or a file that is not what the field needs
/// points at the field holding the path (not the light's first line or another object's
/// `mesh:`), names the field and the file.
#[test]
fn file_problems_point_at_the_path_field() {
    // An object with a glTF mesh comes first, so a text search for `mesh:` would find it.
    let with = |lights: &str, objects: &str| {
        scene(&format!(
            "    objects: [\n        (name: \"p\", mesh: Gltf(path: \"models/pillar.glb\")),\n{objects}    ],\n    lights: [\n        Spot(name: \"lamp\"),\n{lights}    ],\n"
        ))
    };
    let light = |entry: &str| with(&format!("        {entry},\n"), "");
    let object = |entry: &str| with("", &format!("        {entry},\n"));
    let missing = "file not found";
    let cases = [
        // Second of two lights named "lamp"; then an unnamed light.
        (
            light("Spot(name: \"lamp\", cookie: (@path: \"textures/nope.png\"))"),
            "lights[1].cookie.path",
            "\"textures/nope.png\": file not found",
        ),
        (
            light(
                "Spot(\n            cookie: (\n                @path: \"textures\",\n            ),\n        )",
            ),
            "lights[1].cookie.path",
            "is a folder",
        ),
        (
            light("Spot(cookie: (@path: \"profiles/bilateral_2019_lambert.ies\"))"),
            "lights[1].cookie.path",
            "bilateral_2019_lambert.ies",
        ),
        (
            light("Point(profile: (@path: \"profiles/nope.ies\"))"),
            "lights[1].profile.path",
            missing,
        ),
        (
            light("Point(profile: (@path: \"textures/cookie_window.png\"))"),
            "lights[1].profile.path",
            "cookie_window.png",
        ),
        (
            object("(mesh: Gltf(@path: \"models/nope.glb\"))"),
            "objects[1].mesh.path",
            missing,
        ),
        (
            object("(mesh: Gltf(@path: \"models\"))"),
            "objects[1].mesh.path",
            "is a folder",
        ),
        (
            object("(mesh: Gltf(@path: \"textures/cookie_window.png\"))"),
            "objects[1].mesh.path",
            "cookie_window.png",
        ),
        (
            object("(mesh: Gltf(path: \"models/pillar.glb\", @node: \"Nope\"))"),
            "objects[1].mesh.node",
            "no node named \"Nope\"",
        ),
        (
            object("(mesh: Sphere(1), material: (@base_color_texture: \"textures/nope.png\"))"),
            "objects[1].material.base_color_texture",
            missing,
        ),
        (
            object(
                "(mesh: Sphere(1), material: (@base_color_texture: \"profiles/bilateral_2019_lambert.ies\"))",
            ),
            "objects[1].material.base_color_texture",
            "cannot decode image",
        ),
    ];
    for (text, path, value) in cases {
        check(&text, path, value);
    }
    let env = |path: &str| {
        scene(&format!(
            "    environment: (\n        @path: \"{path}\",\n    ),\n"
        ))
    };
    check(&env("textures/nope.exr"), "environment.path", missing);
    check(&env("profiles"), "environment.path", "is a folder");
    check(
        &env("profiles/bilateral_2019_lambert.ies"),
        "environment.path",
        "bilateral_2019_lambert.ies",
    );
    let volume = |file: &str| {
        scene(&format!(
            "    irradiance_volumes: [\n        (resolution: (4, 4, 4), @file: \"{file}\"),\n    ],\n"
        ))
    };
    check(
        &volume("scenes/nope.irrvol"),
        "irradiance_volumes[0].file",
        missing,
    );
    // shaping.irrvol holds 5×3×5 probes.
    check(
        &volume("scenes/shaping.irrvol"),
        "irradiance_volumes[0].file",
        "resolution",
    );
}

/// A field left at its default has no text of its own: the entry that holds it is named.
#[test]
fn an_unwritten_field_is_located_at_its_entry() {
    let text =
        scene("    lights: [\n        Point(),\n        @Spot(outer_angle_deg: 10),\n    ],\n");
    check(
        &text,
        "lights[1].inner_angle_deg",
        "greater than outer angle",
    );
}

/// Errors of `spawn_scene` alone (no text) name the path without a position.
#[test]
fn spawn_errors_without_text_have_no_position() {
    let text =
        scene("    lights: [Spot(cookie: (path: \"profiles/bilateral_2019_lambert.ies\"))],\n");
    let desc = load_scene_str(&text, "test.ron", &assets_root()).unwrap();
    let err = spawn_scene(&mut World::new(), &desc, &assets_root()).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("lights[0].cookie.path: \"profiles/"),
        "{err}"
    );
}
