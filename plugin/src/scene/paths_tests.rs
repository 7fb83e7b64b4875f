//! Where a scene's asset paths resolve (`scene_assets_root`): the scene file's own folder for
//! `load_scene_file` and the example game, the caller's root otherwise.
//!
//! Consumes the shipped scenes and files copied to a per-test temp directory; produces nothing
//! but test results.

use std::path::Path;

use bevy_ecs::prelude::*;

use super::tests::{assets_root, scenes_dir, temp_dir};
use super::*;

/// Every shipped scene loads by its path alone and spawns with the root the library derives
/// for it (its own folder), as the example game does.
#[test]
fn every_shipped_scene_loads_and_spawns_from_its_folder() {
    let mut n = 0;
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "ron") {
            continue;
        }
        n += 1;
        let scene = load_scene_file(&path).unwrap_or_else(|e| panic!("{e}"));
        spawn_scene(&mut World::new(), &scene, &scene_assets_root(&path))
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
    assert!(n >= 4, "{n} scenes in {}", scenes_dir().display());
}

/// Paths resolve against the scene file's folder, whatever it is called: a folder named
/// `scenes` is not special (the example game once resolved from its parent).
#[test]
fn asset_paths_resolve_relative_to_the_scene_file() {
    let top = temp_dir("relative-paths");
    let dir = top.join("scenes");
    std::fs::create_dir_all(&dir).unwrap();
    let pillar = assets_root().join("models/pillar.glb");
    std::fs::copy(&pillar, dir.join("pillar.glb")).unwrap();
    std::fs::copy(&pillar, top.join("models/pillar.glb")).unwrap();
    let path = dir.join("s.ron");
    let scene = |mesh: &str| {
        format!("(camera: (look_at: (0, 1, 0)), objects: [(mesh: Gltf(path: \"{mesh}\"))])")
    };
    std::fs::write(&path, scene("pillar.glb")).unwrap();
    assert_eq!(scene_assets_root(&path), dir);
    let desc = load_scene_file(&path).unwrap_or_else(|e| panic!("{e}"));
    spawn_scene(&mut World::new(), &desc, &scene_assets_root(&path)).unwrap();
    // `models/pillar.glb` exists beside `scenes/`, not inside it: refused.
    std::fs::write(&path, scene("models/pillar.glb")).unwrap();
    let err = load_scene_file(&path).unwrap_err().to_string();
    assert!(err.contains("file not found"), "{err}");
    // An explicit root wins.
    load_scene_file_in(&path, &top).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(scene_assets_root(Path::new("s.ron")), Path::new("."));
}
