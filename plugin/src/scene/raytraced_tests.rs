//! Ray-traced shadows in RON scenes: `technique: Raytraced(rays: N, denoise: B)` loads,
//! spawns, round-trips, and a ray count out of range is refused at its field.

use bevy_ecs::prelude::*;

use super::position_tests::{check, scene};
use super::tests::assets_root;
use super::*;
use crate::shadow::{ShadowSettings, ShadowTechnique};

#[test]
fn raytraced_technique_loads_spawns_and_round_trips() {
    let text = scene(
        "    lights: [Spot(shadows: (technique: Raytraced(rays: 8, denoise: true))), Directional(shadows: (technique: Raytraced(rays: 1)))],\n",
    );
    let desc = load_scene_str(&text, "test.ron", &assets_root()).unwrap();
    let again = scene_to_ron(&desc).unwrap();
    assert_eq!(
        load_scene_str(&again, "again.ron", &assets_root()).unwrap(),
        desc
    );
    let mut world = World::new();
    spawn_scene(&mut world, &desc, &assets_root()).unwrap();
    let mut techniques: Vec<ShadowTechnique> = world
        .query::<&ShadowSettings>()
        .iter(&world)
        .map(|s| s.technique)
        .collect();
    techniques.sort_by_key(|t| match t {
        ShadowTechnique::Raytraced { rays, .. } => *rays,
        _ => 0,
    });
    assert_eq!(
        techniques,
        vec![
            ShadowTechnique::Raytraced {
                rays: 1,
                denoise: false
            },
            ShadowTechnique::Raytraced {
                rays: 8,
                denoise: true
            }
        ]
    );
    assert!(
        techniques.iter().all(|t| t.uses_screen_mask()
            && t.name() == "raytraced"
            && t.filter_radius_texels() == 0)
    );
}

#[test]
fn raytraced_ray_counts_out_of_range_are_refused() {
    let lights = |entries: &str| scene(&format!("    lights: [\n{entries}    ],\n"));
    check(
        &lights("        Spot(shadows: (technique: Raytraced(@rays: 0))),\n"),
        "lights[0].shadows.technique.rays",
        "got 0",
    );
    check(
        &lights("        Spot(shadows: (technique: Raytraced(@rays: 65, denoise: true))),\n"),
        "lights[0].shadows.technique.rays",
        "got 65",
    );
}
