//! `scene-info FILE`: loads a RON scene or a glTF/GLB file without rendering and prints one line
//! per light in world space with SI/photometric units, so authors can check what the loader
//! understood:
//! `light kind=spot pos=x,y,z dir=x,y,z color=r,g,b intensity_cd=… range_m=… inner_deg=… outer_deg=…`
//! (`intensity_lux=… range_m=inf` for directional lights, which have no position). A glTF light
//! without `range` is unbounded (KHR_lights_punctual: infinite, pure inverse-square) and prints
//! `range_m=inf`, as does a RON light with `range_m: inf`. Area lights print
//! `light kind=rect pos=… dir=… color=… luminance_nits=… lumens=… width_m=… height_m=… range_m=…`
//! and `light kind=disk … radius_m=… range_m=…` (lumens = π·L·A; `dir` the emission
//! direction). A bad file prints the error and exits non-zero.

use std::path::Path;

use antumbra::prelude::*;
use antumbra::scene::{CameraDesc, MeshDesc, ObjectDesc, Orientation, SceneDesc};
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

use crate::setup::Game;

/// Four decimals, with −0.0000 (from rounding noise like cos 90°) printed as 0.0000.
fn num(x: f32) -> String {
    let r = (x * 1e4).round() / 1e4 + 0.0;
    format!("{r:.4}")
}

fn v3(v: Vec3) -> String {
    format!("{},{},{}", num(v.x), num(v.y), num(v.z))
}

/// A scene holding just the glTF file (with its KHR_lights_punctual lights).
fn gltf_scene(path: &Path) -> SceneDesc {
    SceneDesc {
        camera: CameraDesc {
            position: Vec3::new(0.0, 0.0, 10.0),
            look_at: Vec3::ZERO,
            fov_y_deg: 60.0,
            near_m: 0.1,
            exposure: Exposure::default(),
        },
        ambient: None,
        lights: Vec::new(),
        objects: vec![ObjectDesc {
            name: "model".into(),
            mesh: MeshDesc::Gltf {
                path: path.display().to_string(),
                node: None,
                import_lights: true,
            },
            material: None,
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            scale: Vec3::ONE,
            casts_shadows: true,
            receives_shadows: true,
            planar_receiver: None,
        }],
        render_mode: None,
        environment: None,
        irradiance_volumes: Vec::new(),
    }
}

pub fn run(path: &Path) -> Result<(), String> {
    for line in describe(path)? {
        println!("{line}");
    }
    Ok(())
}

/// The lines `scene-info` prints: ambient terms, one line per light (in spawn order), a summary.
pub fn describe(path: &Path) -> Result<Vec<String>, String> {
    let is_gltf = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"));
    let mut game = if is_gltf {
        if !path.is_file() {
            return Err(format!("{}: no such file", path.display()));
        }
        let mut game = Game::empty(UVec2::new(16, 16));
        let desc =
            gltf_scene(&std::path::absolute(path).map_err(|e| format!("{}: {e}", path.display()))?);
        let spawned = antumbra::scene::spawn_scene(&mut game.world, &desc, Path::new("/"))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        game.scene = Some((desc, spawned));
        game
    } else {
        Game::load(path, UVec2::new(16, 16), false)?
    };
    // Lines follow the file: scene lights in order, then lights imported from glTF files.
    let order: Vec<Entity> = game
        .scene
        .as_ref()
        .map(|(_, s)| s.lights.clone())
        .unwrap_or_default();
    game.advance(0.0);
    let world = &mut game.world;
    let mut lines = Vec::new();
    let mut q = world.query::<(Entity, &DirectionalLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=directional dir={} color={} intensity_lux={} range_m=inf",
                v3(t.forward()),
                v3(l.color),
                num(l.illuminance_lux)
            ),
        ));
    }
    let mut q = world.query::<(Entity, &PointLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=point pos={} color={} intensity_cd={} range_m={}",
                v3(t.translation()),
                v3(l.color),
                num(l.intensity.candela()),
                num(l.range_m),
            ),
        ));
    }
    let mut q = world.query::<(Entity, &SpotLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=spot pos={} dir={} color={} intensity_cd={} range_m={} inner_deg={} outer_deg={}",
                v3(t.translation()),
                v3(t.forward()),
                v3(l.color),
                num(l.intensity.candela()),
                num(l.range_m),
                num(l.inner_angle_rad.to_degrees()),
                num(l.outer_angle_rad.to_degrees()),
            ),
        ));
    }
    let mut q = world.query::<(Entity, &antumbra::light::RectLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=rect pos={} dir={} color={} luminance_nits={} lumens={} width_m={} height_m={} range_m={}",
                v3(t.translation()),
                v3(t.forward()),
                v3(l.color),
                num(l.luminance_nits()),
                num(std::f32::consts::PI * l.luminance_nits() * l.area_m2()),
                num(l.width_m),
                num(l.height_m),
                num(l.range_m),
            ),
        ));
    }
    let mut q = world.query::<(Entity, &antumbra::light::DiskLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=disk pos={} dir={} color={} luminance_nits={} lumens={} radius_m={} range_m={}",
                v3(t.translation()),
                v3(t.forward()),
                v3(l.color),
                num(l.luminance_nits()),
                num(std::f32::consts::PI * l.luminance_nits() * l.area_m2()),
                num(l.radius_m),
                num(l.range_m),
            ),
        ));
    }
    let mut out = Vec::new();
    let mut q = world.query::<&AmbientLight>();
    for a in q.iter(world) {
        out.push(format!(
            "light kind=ambient color={} intensity_nits={}",
            v3(a.color),
            num(a.intensity_nits)
        ));
    }
    // ` shadow=NAME` (`ShadowTechnique::name`) on the lights whose shadows are on.
    // An area light whose technique cannot shadow it prints ` shadow=ignored`
    // (`shadow::area::area_technique_supported`).
    for (e, line) in &mut lines {
        if let Some(s) = world.get::<ShadowSettings>(*e).filter(|s| s.enabled) {
            let area = line.starts_with("light kind=rect") || line.starts_with("light kind=disk");
            if area && !antumbra::shadow::area::area_technique_supported(s.technique) {
                line.push_str(" shadow=ignored");
            } else {
                line.push_str(&format!(" shadow={}", s.technique.name()));
            }
        }
    }
    lines.sort_by_key(|(e, _)| (order.iter().position(|o| o == e).unwrap_or(usize::MAX), *e));
    let n = lines.len();
    out.extend(lines.into_iter().map(|(_, l)| l));
    let meshes = world.resource::<MeshStore>().len();
    let planar = world.query::<&PlanarShadowReceiver>().iter(world).count();
    out.push(format!(
        "scene file={} lights={n} meshes={meshes}{}",
        path.display(),
        if planar > 0 {
            format!(" planar_receivers={planar}")
        } else {
            String::new()
        }
    ));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assets() -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets")
    }

    /// The shipped glTF light scene in the issue's format: world positions through the
    /// rotated `Gantry` parent, the spot along the node's −Z, glTF cd / lux kept, cone
    /// half-angles 0.3/0.5 rad in degrees (values worked out in `lights_demo.rs`).
    #[test]
    fn gltf_lights_print_in_the_issue_format() {
        let path = assets().join("models/lights_demo.gltf");
        let lines = describe(&path).unwrap();
        let expected = [
            "light kind=point pos=2.0000,1.5000,1.0000 color=1.0000,0.8000,0.6000 intensity_cd=80.0000 range_m=6.0000",
            "light kind=spot pos=0.0000,3.0000,-1.0000 dir=-0.5000,-0.8660,0.0000 color=0.6000,0.8000,1.0000 intensity_cd=300.0000 range_m=8.0000 inner_deg=17.1887 outer_deg=28.6479",
            "light kind=directional dir=0.3536,-0.7071,-0.6124 color=1.0000,0.9500,0.9000 intensity_lux=2000.0000 range_m=inf",
            // No `range` in the file: infinite (KHR_lights_punctual).
            "light kind=point pos=-2.0000,0.3000,-1.0000 color=1.0000,0.3000,0.1000 intensity_cd=5.0000 range_m=inf",
        ];
        assert_eq!(lines[..4], expected, "{lines:#?}");
        assert_eq!(
            lines[4],
            format!("scene file={} lights=4 meshes=2", path.display())
        );
    }

    /// The RON scene that places the glTF file prints the same lights, plus its ambient term.
    #[test]
    fn ron_scene_with_the_gltf_prints_its_lights() {
        let lines = describe(&assets().join("scenes/gltf_lights.ron")).unwrap();
        assert!(lines[0].starts_with("light kind=ambient "), "{lines:#?}");
        assert!(
            lines.iter().any(|l| l.starts_with(
                "light kind=spot pos=0.0000,3.0000,-1.0000 dir=-0.5000,-0.8660,0.0000 "
            )),
            "{lines:#?}"
        );
        assert_eq!(lines.len(), 1 + 4 + 1, "{lines:#?}");
    }

    /// A shadowed light's line ends with its technique's name: `shadow=volume` for stencil
    /// shadow volumes, nothing for an unshadowed light.
    #[test]
    fn shadowed_lights_print_their_technique() {
        let text = "(camera: (position: (0, 2, 6), look_at: (0, 0, 0)), lights: [\
             Point(name: \"p\", position: (0, 2, 0), intensity: Candela(40), range_m: 5,\
             shadows: (technique: Volume)),\
             Spot(name: \"s\", position: (0, 3, 0), orientation: LookAt(0, 0, 0), \
             intensity: Candela(90), range_m: 5, inner_angle_deg: 10, outer_angle_deg: 20)],\
             objects: [(name: \"floor\", mesh: Plane(4, 4))])";
        let path = std::env::temp_dir().join(format!("antumbra-vol-{}.ron", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let lines = describe(&path);
        let _ = std::fs::remove_file(&path);
        let lines = lines.unwrap();
        assert!(
            lines[0].ends_with(" range_m=5.0000 shadow=volume"),
            "{lines:#?}"
        );
        assert!(!lines[1].contains("shadow="), "{lines:#?}");
    }

    /// Area lights print their size, luminance and power (Φ = π·L·A) and their shadow
    /// technique; one that cannot shadow an area light (a shadow volume) is reported ignored.
    #[test]
    fn area_lights_print_size_and_units() {
        let text = "(camera: (position: (0, 2, 6), look_at: (0, 0, 0)), lights: [\
             Rect(name: \"panel\", position: (0, 3, 0), orientation: LookAt(0, 0, 0), \
             intensity: Nits(100), width_m: 2, height_m: 0.5, range_m: 6, \
             shadows: (technique: Raytraced(rays: 4))),\
             Disk(name: \"disk\", position: (1, 3, 0), orientation: LookAt(1, 0, 0), \
             intensity: Lumens(1000), radius_m: 0.25, range_m: inf),\
             Rect(name: \"vol\", position: (0, 3, 2), orientation: LookAt(0, 0, 2), \
             intensity: Nits(100), width_m: 1, height_m: 1, range_m: 6, \
             shadows: (technique: Volume))],\
             objects: [(name: \"floor\", mesh: Plane(4, 4))])";
        let path = std::env::temp_dir().join(format!("antumbra-area-{}.ron", std::process::id()));
        std::fs::write(&path, text).unwrap();
        let lines = describe(&path);
        let _ = std::fs::remove_file(&path);
        let lines = lines.unwrap();
        assert_eq!(
            lines[0],
            "light kind=rect pos=0.0000,3.0000,0.0000 dir=0.0000,-1.0000,0.0000 \
             color=1.0000,1.0000,1.0000 luminance_nits=100.0000 lumens=314.1593 width_m=2.0000 \
             height_m=0.5000 range_m=6.0000 shadow=raytraced",
            "{lines:#?}"
        );
        assert!(
            lines
                .iter()
                .any(|l| l.contains("pos=0.0000,3.0000,2.0000") && l.ends_with(" shadow=ignored")),
            "{lines:#?}"
        );
        assert!(
            lines[1].starts_with("light kind=disk pos=1.0000,3.0000,0.0000 ")
                && lines[1].ends_with(" radius_m=0.2500 range_m=inf"),
            "{lines:#?}"
        );
        let field = |name: &str| -> f32 {
            let start = lines[1].find(name).unwrap() + name.len();
            lines[1][start..]
                .split(' ')
                .next()
                .unwrap()
                .parse()
                .unwrap()
        };
        // L = Φ / (π·A) = 1000 / (π² · 0.0625) = 1621.14 nits, and back to 1000 lm.
        assert!(
            (field(" luminance_nits=") - 1621.14).abs() < 0.01,
            "{lines:#?}"
        );
        assert!((field(" lumens=") - 1000.0).abs() < 0.01, "{lines:#?}");
    }

    /// RON's `inf` literal is an unbounded light, the same as a glTF light without `range`;
    /// a negative or NaN range is still refused.
    #[test]
    fn ron_range_inf_is_an_unbounded_light() {
        let scene = |range: &str| {
            format!(
                "(camera: (position: (0, 2, 6), look_at: (0, 0, 0)), lights: [\
                 Point(name: \"far\", position: (0, 2, 0), intensity: Candela(40), range_m: {range}),\
                 Spot(name: \"cone\", position: (0, 3, 0), orientation: LookAt(0, 0, 0), \
                 intensity: Candela(90), range_m: {range}, inner_angle_deg: 10, outer_angle_deg: 20)],\
                 objects: [(name: \"floor\", mesh: Plane(4, 4))])"
            )
        };
        let path = std::env::temp_dir().join(format!("antumbra-inf-{}.ron", std::process::id()));
        std::fs::write(&path, scene("inf")).unwrap();
        let lines = describe(&path);
        let _ = std::fs::remove_file(&path);
        let lines = lines.unwrap();
        assert!(
            lines[0].starts_with("light kind=point pos=0.0000,2.0000,0.0000 ")
                && lines[0].ends_with("intensity_cd=40.0000 range_m=inf"),
            "{lines:#?}"
        );
        assert!(
            lines[1].starts_with("light kind=spot ") && lines[1].contains(" range_m=inf "),
            "{lines:#?}"
        );
        for bad in ["-inf", "NaN", "0"] {
            std::fs::write(&path, scene(bad)).unwrap();
            let err = describe(&path);
            let _ = std::fs::remove_file(&path);
            let err = err.unwrap_err();
            assert!(err.contains("range_m"), "{bad}: {err}");
        }
    }

    #[test]
    fn a_bad_file_is_an_error() {
        let err = describe(&assets().join("models/missing.gltf")).unwrap_err();
        assert!(err.contains("no such file"), "{err}");
    }
}
