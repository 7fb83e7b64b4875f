//! `prepare_shadow_views` in a real World + Schedule (no GPU).

use std::collections::BTreeSet;

use bevy_ecs::prelude::*;
use glam::{Mat4, Vec3};

use super::views::{Frustum, world_aabb};
use super::*;
use crate::mesh::{MeshId, primitives};
use crate::prelude::*;
use crate::render::shadow::schedule::{CpuAtlas, Scheduled};

fn setup() -> (World, Schedule, MeshId) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 8.0, 20.0), Vec3::ZERO, Vec3::Y),
    ));
    let cube = world
        .resource_mut::<MeshStore>()
        .add(primitives::cuboid(Vec3::ONE));
    (world, schedule, cube)
}

fn spawn_cube(world: &mut World, mesh: MeshId, at: Vec3) -> Entity {
    world
        .spawn((Mesh3d(mesh), Transform::from_translation(at)))
        .id()
}

fn spot_at(world: &mut World, at: Vec3) -> Entity {
    world
        .spawn((
            SpotLight::default(),
            ShadowSettings::default(),
            Transform::looking_at(at, at - Vec3::Y, Vec3::Z),
        ))
        .id()
}

/// The entity of every draw, in `FrameDraws` order.
fn draw_entities(world: &World) -> Vec<Entity> {
    let items = &world.resource::<FrameDraws>().items;
    items.iter().map(|d| d.entity).collect()
}

/// The casters of the first shadowed light's first view.
fn first_view_casters(world: &World) -> Vec<Entity> {
    let items = draw_entities(world);
    let view = &shadows(world).lights[0].views[0];
    view.casters.iter().map(|&i| items[i as usize]).collect()
}

fn shadows(world: &World) -> &FrameShadows {
    world.resource::<FrameShadows>()
}

/// One frame: the ECS systems, then what a renderer's atlas cache renders of it (the keys
/// and the plan; `CpuAtlas` stands in for the atlas).
fn run(
    world: &mut World,
    schedule: &mut Schedule,
    atlas: &mut CpuAtlas,
) -> (BTreeSet<TileKey>, Scheduled) {
    schedule.run(world);
    atlas.frame(shadows(world))
}

/// A plane, three cubes, a spot, a point and a 4-cascade directional light.
fn static_scene(world: &mut World, cube: MeshId) {
    let plane = world
        .resource_mut::<MeshStore>()
        .add(primitives::plane(40.0, 40.0));
    world.spawn((Mesh3d(plane), Transform::default()));
    for x in [-4.0, 0.0, 4.0] {
        spawn_cube(world, cube, Vec3::new(x, 0.5, 0.0));
    }
    spot_at(world, Vec3::new(-4.0, 5.0, 0.0));
    world.spawn((
        PointLight::default(),
        ShadowSettings::default(),
        Transform::from_translation(Vec3::new(4.0, 3.0, 0.0)),
    ));
    world.spawn((
        DirectionalLight::default(),
        ShadowSettings::default(),
        Transform::looking_at(Vec3::ZERO, Vec3::new(0.3, -1.0, -0.2), Vec3::Y),
    ));
}

#[test]
fn static_scene_renders_every_view_once_then_none() {
    let (mut world, mut schedule, cube) = setup();
    let mut atlas = CpuAtlas::default();
    static_scene(&mut world, cube);
    let (_, plan) = run(&mut world, &mut schedule, &mut atlas);
    let c = shadows(&world).counts;
    assert_eq!(c.lights, 3);
    assert_eq!(c.views_total, 1 + 6 + 4);
    assert_eq!(plan.rendered, c.views_total);
    for _ in 0..3 {
        let (_, plan) = run(&mut world, &mut schedule, &mut atlas);
        let c = shadows(&world).counts;
        assert_eq!((c.views_total, plan.rendered, plan.deferred), (11, 0, 0));
    }
    // Every view has casters (the plane is under all of them) and lies inside the atlas.
    let s = shadows(&world);
    for v in s.lights.iter().flat_map(|l| &l.views) {
        assert!(v.rect.x + v.rect.size <= s.atlas_size && v.rect.y + v.rect.size <= s.atlas_size);
        assert!(v.clip_from_world.is_finite());
    }
    assert!(
        s.lights
            .iter()
            .all(|l| l.views.iter().any(|v| !v.casters.is_empty()))
    );
    assert_eq!(s.receives_shadow, vec![true; 4]);
}

#[test]
fn moving_one_caster_marks_only_the_views_that_see_it() {
    let (mut world, mut schedule, cube) = setup();
    let mut atlas = CpuAtlas::default();
    let plane = world
        .resource_mut::<MeshStore>()
        .add(primitives::plane(4.0, 4.0));
    let mut movers = Vec::new();
    for x in [-10.0, 0.0, 10.0] {
        world.spawn((
            Mesh3d(plane),
            Transform::from_translation(Vec3::new(x, 0.0, 0.0)),
        ));
        movers.push(spawn_cube(&mut world, cube, Vec3::new(x, 0.5, 0.0)));
        spot_at(&mut world, Vec3::new(x, 5.0, 0.0));
    }
    world.spawn((
        PointLight {
            range_m: 6.0,
            ..Default::default()
        },
        ShadowSettings::default(),
        Transform::from_translation(Vec3::new(10.0, 2.0, 2.0)),
    ));
    run(&mut world, &mut schedule, &mut atlas);
    let (dirty, _) = run(&mut world, &mut schedule, &mut atlas);
    assert!(dirty.is_empty());
    let before = shadows(&world).clone();

    let target = movers[2];
    let old = world.get::<GlobalTransform>(target).unwrap().0;
    world.get_mut::<Transform>(target).unwrap().translation.x += 0.25;
    let (dirty, _) = run(&mut world, &mut schedule, &mut atlas);
    let new = world.get::<GlobalTransform>(target).unwrap().0;

    // Expected: every view whose frustum meets the cube's old or new bounds.
    let boxes = [
        world_aabb(Vec3::splat(-0.5), Vec3::splat(0.5), &Mat4::from(old)),
        world_aabb(Vec3::splat(-0.5), Vec3::splat(0.5), &Mat4::from(new)),
    ];
    let expected: BTreeSet<TileKey> = before
        .lights
        .iter()
        .flat_map(|l| &l.views)
        .filter(|v| {
            let f = Frustum::from_clip(&v.clip_from_world.as_dmat4());
            boxes.iter().any(|(lo, hi)| f.intersects_aabb(*lo, *hi))
        })
        .map(|v| v.key)
        .collect();

    assert_eq!(dirty, expected);
    assert!(
        !expected.is_empty() && expected.len() < before.counts.views_total as usize,
        "{expected:?}"
    );
    // The spots over the other two cubes were not touched.
    let untouched = before
        .lights
        .iter()
        .filter(|l| l.kind == ShadowLightKind::Spot)
        .filter(|l| !dirty.contains(&l.views[0].key))
        .count();
    assert_eq!(untouched, 2);
    run(&mut world, &mut schedule, &mut atlas);
    assert!(run(&mut world, &mut schedule, &mut atlas).0.is_empty());

    // Despawning a caster dirties the views that contained it, and only those.
    world.despawn(movers[0]);
    let (dirty, _) = run(&mut world, &mut schedule, &mut atlas);

    assert_eq!(dirty.len(), 1, "{dirty:?}");
}

#[test]
fn directional_light_gets_count_cascades() {
    for count in 1..=4 {
        let (mut world, mut schedule, cube) = setup();
        spawn_cube(&mut world, cube, Vec3::ZERO);
        let mut s = ShadowSettings::default();
        s.cascades.count = count;
        // The configured range (fitting to receivers is `cascades::fit_split_range`'s test).
        s.cascades.fit_to_receivers = false;
        world.spawn((
            DirectionalLight::default(),
            s,
            Transform::looking_at(Vec3::ZERO, Vec3::NEG_Y, Vec3::Z),
        ));
        schedule.run(&mut world);
        let l = &shadows(&world).lights[0];
        assert_eq!(l.kind, ShadowLightKind::Directional);
        assert_eq!(l.views.len(), count as usize);
        let ranges: Vec<CascadeRange> = l.views.iter().map(|v| v.cascade.unwrap()).collect();
        assert!(
            l.views
                .iter()
                .all(|v| v.orthographic && v.clip_from_world.is_finite())
        );
        assert!(
            (ranges[0].near_m - 0.1).abs() < 1e-6
                && (ranges[count as usize - 1].far_m - 100.0).abs() < 1e-3
        );
        assert!(ranges.windows(2).all(|w| w[0].far_m < w[1].far_m));
    }
}

#[test]
fn a_thousand_spots_overflow_the_atlas_gracefully() {
    let (mut world, mut schedule, cube) = setup();
    let mut atlas = CpuAtlas::default();
    world.resource_mut::<ShadowConfig>().atlas = AtlasConfig {
        size: 1024,
        min_tile: 64,
        max_tile: 1024,
    };
    spawn_cube(&mut world, cube, Vec3::ZERO);
    for i in 0..1000 {
        let (x, z) = ((i % 40) as f32 - 20.0, -((i / 40) as f32) * 2.0);
        spot_at(&mut world, Vec3::new(x, 4.0, z));
    }
    for frame in 0..2 {
        let (_, plan) = run(&mut world, &mut schedule, &mut atlas);
        let s = shadows(&world);
        let visible = world.resource::<FrameLights>().lights.len() as u32;
        let c = s.counts;
        assert!(visible > 256, "{visible} spots visible");
        assert_eq!(c.lights + c.lights_dropped, visible);
        assert_eq!(c.views_total, 256, "every 64² tile of the 1024² atlas used");
        assert!(c.views_lowered > 0 && c.views_dropped > 0, "{c:?}");
        assert_eq!(plan.rendered, if frame == 0 { 256 } else { 0 });
        let rects: Vec<AtlasRect> = s.lights.iter().map(|l| l.views[0].rect).collect();
        for (i, a) in rects.iter().enumerate() {
            assert!(rects[i + 1..].iter().all(|b| !a.overlaps(b)));
        }
        assert!(s.light_shadow.iter().filter(|x| x.is_some()).count() == c.lights as usize);
        let stats = world.resource::<FrameStats>();
        let ms = stats
            .cpu_ms
            .iter()
            .find(|(k, _)| *k == "prepare_shadow_views")
            .map(|e| e.1);
        eprintln!("frame {frame}: prepare_shadow_views {ms:?} ms for {visible} spots");
    }
}

#[test]
fn markers_exclude_casters_and_receivers() {
    let (mut world, mut schedule, cube) = setup();
    let a = spawn_cube(&mut world, cube, Vec3::ZERO);
    // Between the spot and `a`, so that once it casts, its shadow reaches a receiver.
    let b = world
        .spawn((
            Mesh3d(cube),
            Transform::from_translation(Vec3::new(0.0, 2.0, 0.0)),
            NotShadowCaster,
            NotShadowReceiver,
        ))
        .id();
    spot_at(&mut world, Vec3::new(0.0, 4.0, 0.0));
    schedule.run(&mut world);
    assert_eq!(first_view_casters(&world), vec![a]);
    let items = draw_entities(&world);
    let s = shadows(&world);
    let receives: Vec<(Entity, bool)> = items
        .iter()
        .copied()
        .zip(s.receives_shadow.iter().copied())
        .collect();
    assert!(receives.contains(&(a, true)) && receives.contains(&(b, false)));
    // Removing the marker makes it a caster again, and re-renders the view.
    world.entity_mut(b).remove::<NotShadowCaster>();
    schedule.run(&mut world);
    let s = shadows(&world);
    assert_eq!(s.lights[0].views[0].casters.len(), 2);
    assert!(s.lights[0].views[0].changed);
}

#[test]
fn update_budget_defers_stale_views_on_their_old_matrices() {
    let (mut world, mut schedule, cube) = setup();
    let mut atlas = CpuAtlas::default();
    world.resource_mut::<ShadowConfig>().update_budget = 2;
    let mover = spawn_cube(&mut world, cube, Vec3::new(0.0, 0.5, 0.0));
    let mut spots = Vec::new();
    for x in [-1.0, 0.0, 1.0, 2.0, -2.0] {
        spots.push(spot_at(&mut world, Vec3::new(x, 5.0, 0.0)));
    }
    let (_, plan) = run(&mut world, &mut schedule, &mut atlas);
    assert_eq!(plan.rendered, 5, "tiles without content ignore the budget");
    let before = shadows(&world).clone();
    // Move every light a little: all five views are stale.
    for &s in &spots {
        world.get_mut::<Transform>(s).unwrap().translation.y += 0.5;
    }
    let _ = mover;
    let mut total = 0;
    for frame in 0..3 {
        let (rendered, plan) = run(&mut world, &mut schedule, &mut atlas);
        let s = shadows(&world);
        assert_eq!(plan.rendered, 2.min(5 - total), "frame {frame}");
        total += plan.rendered;
        assert_eq!(plan.deferred, 5 - total);
        for (l, old) in s.lights.iter().zip(&before.lights) {
            let v = &l.views[0];
            if frame == 0 && !rendered.contains(&v.key) {
                assert_eq!(
                    atlas.schedule.sampled(v).clip_from_world,
                    old.views[0].clip_from_world,
                    "deferred keeps its content's matrix"
                );
            }
        }
    }
    assert_eq!(total, 5);
    let (_, plan) = run(&mut world, &mut schedule, &mut atlas);
    assert_eq!(plan.rendered, 0);
}

#[test]
fn invalid_settings_leave_the_light_unshadowed() {
    let (mut world, mut schedule, cube) = setup();
    spawn_cube(&mut world, cube, Vec3::ZERO);
    let e = spot_at(&mut world, Vec3::new(0.0, 4.0, 0.0));
    world.get_mut::<ShadowSettings>(e).unwrap().priority = f32::NAN;
    schedule.run(&mut world);
    assert_eq!(shadows(&world).counts.invalid_settings, 1);
    assert!(shadows(&world).lights.is_empty() && shadows(&world).light_shadow == vec![None]);
    world.get_mut::<ShadowSettings>(e).unwrap().priority = 1.0;
    schedule.run(&mut world);
    assert_eq!(shadows(&world).counts.lights, 1);
}

#[test]
fn pcf_bias_grows_with_the_kernel_footprint() {
    let b = ShadowBias::default();
    let pcf = |kernel| ShadowTechnique::Pcf { kernel };
    assert_eq!(b.for_technique(&pcf(3)), b);
    assert_eq!(b.for_technique(&ShadowTechnique::Hard), b);
    let wide = b.for_technique(&pcf(7));
    assert_eq!(wide.constant, b.constant);
    assert_eq!(wide.slope_scaled, 2.0 * b.slope_scaled);
    assert_eq!(wide.normal_offset_texels, 2.0 * b.normal_offset_texels);
    assert_eq!(
        b.for_technique(&pcf(5)).normal_offset_texels,
        1.5 * b.normal_offset_texels
    );
    // The shader's limit on the offset holds after scaling.
    let big = ShadowBias {
        normal_offset_texels: 6.0,
        ..b
    };
    assert_eq!(big.for_technique(&pcf(7)).normal_offset_texels, 8.0);
}

/// A floor under everything casts onto no receiver, so it is in no view's caster list (it
/// would fill every tile for nothing); a cube over it is. With a moment technique (VSM) the
/// floor stays: its depth is what the moments blend with at the cube's shadow edge.
#[test]
fn casters_whose_shadow_reaches_no_receiver_are_left_out() {
    for (technique, floor_listed) in [
        (ShadowTechnique::Pcf { kernel: 3 }, false),
        (ShadowTechnique::Hard, false),
        (
            ShadowTechnique::Vsm {
                blur_radius: 1,
                bleed_reduction: 0.2,
            },
            true,
        ),
    ] {
        let (mut world, mut schedule, cube) = setup();
        let plane = world
            .resource_mut::<MeshStore>()
            .add(primitives::plane(20.0, 20.0));
        let floor = world.spawn((Mesh3d(plane), Transform::default())).id();
        let c = spawn_cube(&mut world, cube, Vec3::new(0.0, 0.5, 0.0));
        let spot = spot_at(&mut world, Vec3::new(0.0, 4.0, 0.0));
        world.get_mut::<ShadowSettings>(spot).unwrap().technique = technique;
        schedule.run(&mut world);
        let casters = first_view_casters(&world);
        assert!(casters.contains(&c), "{technique:?}");
        assert_eq!(casters.contains(&floor), floor_listed, "{technique:?}");
    }
}

#[test]
fn screen_mask_lights_take_layers_and_no_atlas_tiles() {
    let (mut world, mut schedule, cube) = setup();
    spawn_cube(&mut world, cube, Vec3::ZERO);
    let masked = |world: &mut World, at: Vec3| {
        let e = spot_at(world, at);
        world.get_mut::<ShadowSettings>(e).unwrap().technique = ShadowTechnique::ScreenMask;
        e
    };
    let a = masked(&mut world, Vec3::new(-2.0, 5.0, 0.0));
    let mapped = spot_at(&mut world, Vec3::new(0.0, 5.0, 0.0));
    let b = masked(&mut world, Vec3::new(2.0, 5.0, 0.0));
    schedule.run(&mut world);
    let s = shadows(&world);
    let by_entity = |e| s.lights.iter().find(|l| l.entity == e).expect("shadowed");
    let layers: BTreeSet<u32> = [a, b]
        .iter()
        .map(|&e| {
            let l = by_entity(e);
            assert!(l.views.is_empty(), "a masked light has no atlas views");
            l.mask_layer.expect("a masked light has a layer")
        })
        .collect();
    assert_eq!(layers, BTreeSet::from([0, 1]));
    assert_eq!(s.mask_layer_count(), 2);
    let m = by_entity(mapped);
    assert_eq!((m.views.len(), m.mask_layer), (1, None));
    assert_eq!(world.resource::<ShadowCache>().tiles_allocated(), 1);
}
