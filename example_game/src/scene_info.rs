//! `scene-info FILE`: loads a RON scene or a glTF/GLB file without rendering and prints one line
//! per light in world space with SI/photometric units, so authors can check what the loader
//! understood:
//! `light kind=spot pos=x,y,z dir=x,y,z color=r,g,b intensity_cd=… range_m=… inner_deg=… outer_deg=…`
//! (`intensity_lux=…` for directional lights). A bad file prints the error and exits non-zero.

use std::path::Path;

use antumbra::prelude::*;
use antumbra::scene::{CameraDesc, MeshDesc, ObjectDesc, Orientation, SceneDesc};
use bevy_ecs::prelude::*;
use glam::{UVec2, Vec3};

use crate::setup::Game;

fn v3(v: Vec3) -> String {
    format!("{:.4},{:.4},{:.4}", v.x, v.y, v.z)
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
        }],
        render_mode: None,
    }
}

pub fn run(path: &Path) -> Result<(), String> {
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
        antumbra::scene::spawn_scene(&mut game.world, &desc, Path::new("/"))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        game
    } else {
        Game::load(path, UVec2::new(16, 16), false)?
    };
    game.advance(0.0);
    let world = &mut game.world;
    let mut lines = Vec::new();
    let mut q = world.query::<(Entity, &DirectionalLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=directional dir={} color={} intensity_lux={:.4}",
                v3(t.forward()),
                v3(l.color),
                l.illuminance_lux
            ),
        ));
    }
    let mut q = world.query::<(Entity, &PointLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=point pos={} color={} intensity_cd={:.4} range_m={:.4} radius_m={:.4}",
                v3(t.translation()),
                v3(l.color),
                l.intensity.candela(),
                l.range_m,
                l.radius_m
            ),
        ));
    }
    let mut q = world.query::<(Entity, &SpotLight, &GlobalTransform)>();
    for (e, l, t) in q.iter(world) {
        lines.push((
            e,
            format!(
                "light kind=spot pos={} dir={} color={} intensity_cd={:.4} range_m={:.4} inner_deg={:.4} outer_deg={:.4} mode={:?}",
                v3(t.translation()),
                v3(t.forward()),
                v3(l.color),
                l.intensity.candela(),
                l.range_m,
                l.inner_angle_rad.to_degrees(),
                l.outer_angle_rad.to_degrees(),
                l.mode
            ),
        ));
    }
    let mut q = world.query::<&AmbientLight>();
    for a in q.iter(world) {
        println!(
            "light kind=ambient color={} intensity_nits={:.4}",
            v3(a.color),
            a.intensity_nits
        );
    }
    lines.sort_by_key(|(e, _)| *e);
    for (_, line) in &lines {
        println!("{line}");
    }
    let meshes = world.resource::<MeshStore>().len();
    println!(
        "scene file={} lights={} meshes={meshes}",
        path.display(),
        lines.len()
    );
    Ok(())
}
