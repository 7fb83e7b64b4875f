//! Plugin-level tests of the ECS systems (no GPU).

use bevy_ecs::prelude::*;
use glam::Vec3;

use crate::prelude::*;

/// Whether asset-checking tests rewrite the committed generated assets from their generators
/// before comparing (`ANTUMBRA_REGENERATE_ASSETS=1`): the one way to regenerate them.
pub(crate) fn regenerate_assets() -> bool {
    std::env::var_os("ANTUMBRA_REGENERATE_ASSETS").is_some_and(|v| v == "1")
}

fn setup() -> (World, Schedule) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    add_plugin(&mut world, &mut schedule);
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 2.0, 10.0), Vec3::ZERO, Vec3::Y),
    ));
    (world, schedule)
}

#[test]
fn lights_are_culled_and_collected() {
    let (mut world, mut schedule) = setup();
    world.spawn((
        PointLight::default(),
        Transform::from_translation(Vec3::ZERO),
    ));
    world.spawn((
        PointLight::default(),
        Transform::from_translation(Vec3::new(0.0, 0.0, 100.0)),
    ));
    world.spawn((
        SpotLight::default(),
        Transform::looking_at(Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, Vec3::Z),
    ));
    world.spawn((DirectionalLight::default(), Transform::default()));
    schedule.run(&mut world);
    let frame = world.resource::<FrameLights>();
    assert_eq!(frame.total, 4);
    assert_eq!(frame.culled, 1);
    assert_eq!(frame.lights.len(), 3);
    assert!(
        frame.kinds.point && frame.kinds.spot && frame.kinds.directional && !frame.kinds.ambient
    );
}

#[test]
fn unchanged_world_rebuilds_nothing_and_moves_are_seen() {
    let (mut world, mut schedule) = setup();
    let light = world
        .spawn((
            PointLight::default(),
            Transform::from_translation(Vec3::ZERO),
        ))
        .id();
    schedule.run(&mut world);
    let rebuilds = world.resource::<FrameStats>().light_list_rebuilds;
    for _ in 0..5 {
        schedule.run(&mut world);
    }
    assert_eq!(world.resource::<FrameStats>().light_list_rebuilds, rebuilds);
    world.get_mut::<Transform>(light).unwrap().translation.x = 1.5;
    schedule.run(&mut world);
    assert_eq!(
        world.resource::<FrameStats>().light_list_rebuilds,
        rebuilds + 1
    );
    assert_eq!(world.resource::<FrameLights>().lights[0].position[0], 1.5);
}

#[test]
fn invalid_lights_are_refused_and_recover() {
    let (mut world, mut schedule) = setup();
    let e = world
        .spawn((
            PointLight {
                range_m: f32::NAN,
                ..Default::default()
            },
            Transform::default(),
        ))
        .id();
    schedule.run(&mut world);
    schedule.run(&mut world);
    assert!(world.get::<InvalidLight>(e).is_some());
    assert_eq!(world.resource::<FrameLights>().lights.len(), 0);
    world.get_mut::<PointLight>(e).unwrap().range_m = 5.0;
    schedule.run(&mut world);
    schedule.run(&mut world);
    assert!(world.get::<InvalidLight>(e).is_none());
    assert_eq!(world.resource::<FrameLights>().lights.len(), 1);
}

#[test]
fn children_follow_parents() {
    let (mut world, mut schedule) = setup();
    let parent = world
        .spawn(Transform::from_translation(Vec3::new(1.0, 0.0, 0.0)))
        .id();
    let child = world
        .spawn((
            PointLight::default(),
            Transform::from_translation(Vec3::new(0.0, 2.0, 0.0)),
            ChildOf(parent),
        ))
        .id();
    schedule.run(&mut world);
    assert_eq!(
        world.get::<GlobalTransform>(child).unwrap().translation(),
        Vec3::new(1.0, 2.0, 0.0)
    );
    world.get_mut::<Transform>(parent).unwrap().translation.z = 3.0;
    schedule.run(&mut world);
    assert_eq!(
        world.get::<GlobalTransform>(child).unwrap().translation(),
        Vec3::new(1.0, 2.0, 3.0)
    );
}

#[test]
fn spot_inner_greater_than_outer_is_refused() {
    let s = SpotLight {
        inner_angle_rad: 0.6,
        outer_angle_rad: 0.5,
        ..Default::default()
    };
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "inner_angle");
}
