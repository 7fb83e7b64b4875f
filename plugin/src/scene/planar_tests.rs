//! Planar shadows in RON scenes: `technique: Planar(...)` and `planar_receiver` load, spawn
//! the components, and every refusal names `file:line:column`, the field path and the rule.

use bevy_ecs::prelude::*;

use super::position_tests::{check, scene};
use super::tests::assets_root;
use super::*;
use crate::shadow::{PlanarMode, PlanarShadowReceiver, ShadowSettings, ShadowTechnique};

#[test]
fn the_planar_scene_spawns_receivers_and_planar_lights() {
    let path = assets_root().join("scenes/planar.ron");
    let desc = load_scene_file(&path).unwrap();
    let mut world = World::new();
    spawn_scene(&mut world, &desc, path.parent().unwrap()).unwrap();
    let receivers = world.query::<&PlanarShadowReceiver>().iter(&world).count();
    assert_eq!(receivers, 2);
    let planar: Vec<ShadowTechnique> = world
        .query::<&ShadowSettings>()
        .iter(&world)
        .map(|s| s.technique)
        .collect();
    assert_eq!(planar.len(), 3);
    assert!(planar.iter().all(|t| *t
        == ShadowTechnique::Planar {
            mode: PlanarMode::Correct
        }));
}

#[test]
fn planar_rules_point_at_their_field() {
    let objects = |entries: &str| scene(&format!("    objects: [\n{entries}    ],\n"));
    check(
        &objects("        (mesh: Cube(1, 1, 1), @planar_receiver: ()),\n"),
        "objects[0].planar_receiver",
        "not flat",
    );
    check(
        &objects("        (mesh: Sphere(1), @planar_receiver: ()),\n"),
        "objects[0].planar_receiver",
        "must be flat",
    );
    check(
        &objects("        (mesh: Plane(1, 1), planar_receiver: (plane: (@normal: (0, 0, 0)))),\n"),
        "objects[0].planar_receiver.plane.normal",
        "non-zero",
    );
    let lights = |entries: &str| scene(&format!("    lights: [\n{entries}    ],\n"));
    check(
        &lights("        Spot(shadows: (technique: Planar(mode: Cheap(@opacity: 0)))),\n"),
        "lights[0].shadows.technique.mode.opacity",
        "got 0",
    );
}

#[test]
fn a_given_plane_and_cheap_mode_round_trip() {
    let text = scene(
        "    lights: [Spot(shadows: (technique: Planar(mode: Cheap(opacity: 0.6))))],\n    objects: [(mesh: Cube(1, 0.1, 1), planar_receiver: (plane: (normal: (0, 1, 0), offset_m: 0.05)))],\n",
    );
    let desc = load_scene_str(&text, "test.ron", &assets_root()).unwrap();
    let again = scene_to_ron(&desc).unwrap();
    let back = load_scene_str(&again, "again.ron", &assets_root()).unwrap();
    assert_eq!(desc, back);
    let plane = desc.objects[0].planar_receiver.unwrap().plane.unwrap();
    assert_eq!(plane.offset_m, 0.05);
}
