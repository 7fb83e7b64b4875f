//! The planar projection and the receiver planes, without a GPU.

use glam::{DMat4, DVec3, DVec4, Vec3};

use super::*;
use crate::mesh::{MeshData, Vertex};

/// Projects world point `x` with `s` and divides by w.
fn project(s: DMat4, x: DVec3) -> (DVec3, f64) {
    let h = s * DVec4::from((x, 1.0));
    (h.truncate() / h.w, h.w)
}

/// Where the ray from the light through `x` meets the plane, computed directly.
fn ray_hit(plane: DVec4, light: DVec4, x: DVec3) -> DVec3 {
    let n = plane.truncate();
    let dir = if light.w == 0.0 {
        -light.truncate()
    } else {
        x - light.truncate()
    };
    let t = -(n.dot(x) + plane.w) / n.dot(dir);
    x + dir * t
}

const FLOOR: DVec4 = DVec4::new(0.0, 1.0, 0.0, 0.0);

#[test]
fn projection_lands_on_the_plane_where_the_ray_does() {
    let planes = [
        FLOOR,
        DVec4::new(0.0, 1.0, 0.0, -2.5),
        DVec4::new(0.3, 0.9, -0.2, 1.0),
    ];
    let lights = [
        DVec4::new(1.0, 5.0, -2.0, 1.0),
        DVec4::from((DVec3::new(0.3, 1.0, 0.5).normalize(), 0.0)),
    ];
    let points = [
        DVec3::new(0.5, 1.0, 0.25),
        DVec3::new(-1.0, 2.0, 3.0),
        DVec3::new(0.0, 0.1, 0.0),
    ];
    for p in planes {
        let plane = DVec4::from((p.truncate().normalize(), p.w / p.truncate().length()));
        for l in lights {
            let plane = orient_toward_light(plane, l).unwrap();
            let s = planar_projection(plane, l);
            for x in points {
                if plane.dot(DVec4::from((x, 1.0))) <= 0.0
                    || plane.dot(DVec4::from((x, 1.0))) >= plane.dot(l) && l.w == 1.0
                {
                    continue;
                }
                let (got, w) = project(s, x);
                assert!(w > 0.0, "between light and plane: w > 0");
                let want = ray_hit(plane, l, x);
                assert!((got - want).length() < 1e-9, "{got} vs {want}");
                assert!(
                    plane.dot(DVec4::from((got, 1.0))).abs() < 1e-9,
                    "on the plane"
                );
            }
        }
    }
}

#[test]
fn points_on_the_plane_stay_put() {
    let l = DVec4::new(1.0, 3.0, 1.0, 1.0);
    let s = planar_projection(FLOOR, l);
    let x = DVec3::new(2.0, 0.0, -7.0);
    assert!((project(s, x).0 - x).length() < 1e-12);
}

#[test]
fn points_beyond_a_point_light_get_w_at_most_zero() {
    let l = DVec4::new(0.0, 2.0, 0.0, 1.0);
    let s = planar_projection(FLOOR, l);
    assert!(
        project(s, DVec3::new(0.3, 2.5, 0.0)).1 < 0.0,
        "above the light"
    );
    assert!(
        project(s, DVec3::new(5.0, 2.0, 0.0)).1.abs() < 1e-12,
        "at its height"
    );
    assert!(project(s, DVec3::new(0.3, 1.5, 0.0)).1 > 0.0, "below it");
}

#[test]
fn orientation_puts_the_light_on_the_positive_side() {
    let below = DVec4::new(0.0, -3.0, 0.0, 1.0);
    let p = orient_toward_light(FLOOR, below).unwrap();
    assert!(p.dot(below) > 0.0);
    let s = planar_projection(p, below);
    assert!(project(s, DVec3::new(0.0, -1.0, 0.0)).1 > 0.0);
    // Directional from below the floor: also flipped.
    let sun = DVec4::new(0.0, -1.0, 0.0, 0.0);
    assert!(orient_toward_light(FLOOR, sun).unwrap().dot(sun) > 0.0);
}

#[test]
fn a_light_in_the_plane_projects_nothing() {
    assert!(orient_toward_light(FLOOR, DVec4::new(4.0, 0.0, 1.0, 1.0)).is_none());
    assert!(orient_toward_light(FLOOR, DVec4::new(1.0, 0.0, 0.0, 0.0)).is_none());
    assert!(orient_toward_light(FLOOR, DVec4::new(f64::NAN, 1.0, 0.0, 1.0)).is_none());
}

#[test]
fn a_light_close_to_the_plane_still_projects_exactly() {
    // 1 mm above the floor: casters under 1 mm project far, exactly on the ray.
    let l = DVec4::new(0.0, 1e-3, 0.0, 1.0);
    let s = planar_projection(orient_toward_light(FLOOR, l).unwrap(), l);
    let x = DVec3::new(0.01, 5e-4, 0.0);
    let (got, w) = project(s, x);
    assert!(w > 0.0);
    assert!((got - ray_hit(FLOOR, l, x)).length() < 1e-9, "{got}");
    assert!((got.x - 0.02).abs() < 1e-9);
}

#[test]
fn grazing_directional_light_projects_far_but_finite() {
    // 0.01° above the horizon.
    let e = 0.01f64.to_radians();
    let l = DVec4::new(e.cos(), e.sin(), 0.0, 0.0);
    let s = normalized_projection(orient_toward_light(FLOOR, l).unwrap(), l);
    let x = DVec3::new(0.0, 1.0, 0.0);
    let (got, w) = project(s, x);
    assert!(w > 0.0 && got.is_finite());
    let want = ray_hit(FLOOR, l, x);
    assert!(
        (got - want).length() / want.length() < 1e-9,
        "{got} vs {want}"
    );
    // In f32 (what the GPU gets): still the right direction and distance to 1e-3.
    let s32 = s.as_mat4();
    let h = s32 * glam::Vec4::new(0.0, 1.0, 0.0, 1.0);
    let got32 = (h.truncate() / h.w).as_dvec3();
    assert!(
        (got32 - want).length() / want.length() < 1e-3,
        "{got32} vs {want}"
    );
}

#[test]
fn far_from_the_origin_after_rebasing_matches_near_the_origin() {
    // A floor at y = 3 and a light 1e7 m from the world origin; the renderer rebases both.
    let origin = DVec3::new(1.0e7, 0.0, -2.0e7);
    let plane = DVec4::new(0.0, 1.0, 0.0, -3.0);
    let light_world = origin + DVec3::new(1.0, 8.0, 2.0);
    let local_plane = rebase_plane(plane, origin);
    let light = DVec4::from((light_world - origin, 1.0));
    let s = normalized_projection(orient_toward_light(local_plane, light).unwrap(), light);
    let s32 = s.as_mat4();
    let x = glam::Vec4::new(0.5, 5.0, 0.5, 1.0);
    let h = s32 * x;
    let got = (h.truncate() / h.w).as_dvec3();
    let want = ray_hit(local_plane, light, x.truncate().as_dvec3());
    assert!((got - want).length() < 1e-5, "{got} vs {want}");
    assert!((got.y - 3.0).abs() < 1e-5);
    // The same point in world coordinates without rebasing: f32 cannot hold it to 1 m.
    let raw = planar_projection(plane, DVec4::from((light_world, 1.0))).as_mat4();
    let xw = (origin + x.truncate().as_dvec3()).as_vec3().extend(1.0);
    let hw = raw * xw;
    let gw = (hw.truncate() / hw.w).as_dvec3() - origin;
    assert!(
        (gw - want).length() > 1e-3,
        "rebasing is what makes it exact"
    );
}

#[test]
fn normalized_projection_is_the_same_projection() {
    let l = DVec4::new(1e5, 2e5, -3e5, 1.0);
    let p = orient_toward_light(FLOOR, l).unwrap();
    let (a, b) = (planar_projection(p, l), normalized_projection(p, l));
    let x = DVec3::new(3.0, 1.0, 4.0);
    assert!((project(a, x).0 - project(b, x).0).length() < 1e-6);
    assert!(b.to_cols_array().iter().all(|v| v.abs() <= 1.0));
}

fn quad(y: impl Fn(f32, f32) -> f32, name: &str) -> MeshData {
    let vertices = [
        (-1.0, -1.0),
        (1.0, -1.0),
        (1.0, 1.0),
        (-1.0, 1.0),
        (0.0, 0.0),
    ]
    .map(|(x, z)| Vertex {
        position: [x, y(x, z), z],
        normal: [0.0, 1.0, 0.0],
        uv: [0.0, 0.0],
    })
    .to_vec();
    MeshData {
        name: name.into(),
        vertices,
        indices: vec![0, 4, 1, 1, 4, 2, 2, 4, 3, 3, 4, 0],
        tangents: Vec::new(),
    }
}

#[test]
fn flat_mesh_gives_its_plane_and_a_bent_one_is_refused_by_name() {
    let p = mesh_plane(&quad(|_, _| 0.5, "floor")).unwrap();
    assert!((p.truncate().y.abs() - 1.0).abs() < 1e-12);
    assert!((p.dot(DVec4::new(3.0, 0.5, 2.0, 1.0))).abs() < 1e-12);
    let err = mesh_plane(&quad(
        |x, z| if x == 0.0 && z == 0.0 { 0.1 } else { 0.0 },
        "tent",
    ))
    .unwrap_err();
    assert!(matches!(err, PlaneError::NotFlat { .. }));
    assert!(err.to_string().contains("\"tent\""), "{err}");
    let empty = MeshData {
        name: "dot".into(),
        ..Default::default()
    };
    assert!(
        mesh_plane(&empty)
            .unwrap_err()
            .to_string()
            .contains("\"dot\"")
    );
}

#[test]
fn planes_follow_the_transform() {
    let m = DMat4::from_scale_rotation_translation(
        DVec3::new(2.0, 3.0, 0.5),
        glam::DQuat::from_rotation_z(0.4),
        DVec3::new(1.0, 2.0, 3.0),
    );
    let local = DVec4::new(0.0, 1.0, 0.0, -0.25); // y = 0.25
    let world = plane_to_world(local, m).unwrap();
    for p in [DVec3::new(0.0, 0.25, 0.0), DVec3::new(4.0, 0.25, -2.0)] {
        let w = m.transform_point3(p);
        assert!(world.dot(DVec4::from((w, 1.0))).abs() < 1e-12);
    }
    assert!((world.truncate().length() - 1.0).abs() < 1e-12);
    assert!(plane_to_world(local, DMat4::ZERO).is_none());
}

#[test]
fn given_planes_are_validated() {
    let ok = ReceiverPlane {
        normal: Vec3::new(0.0, 2.0, 0.0),
        offset_m: 1.0,
    };
    ok.validate().unwrap();
    assert!((ok.to_vec4() - DVec4::new(0.0, 1.0, 0.0, -0.5)).length() < 1e-12);
    assert!(
        ReceiverPlane {
            normal: Vec3::ZERO,
            offset_m: 0.0
        }
        .validate()
        .is_err()
    );
    assert!(
        ReceiverPlane {
            normal: Vec3::Y,
            offset_m: f32::INFINITY
        }
        .validate()
        .is_err()
    );
}

/// In a World: the floor is a receiver (plane y = 0.25 through its transform), a cube marked
/// as receiver is refused by name, the `NotShadowCaster` cube casts nothing, and without a
/// planar light nothing is collected.
#[test]
fn the_system_collects_receivers_refuses_bent_ones_and_honours_caster_flags() {
    use bevy_ecs::prelude::*;

    use crate::mesh::{Mesh3d, primitives};
    use crate::prelude::*;

    let mut world = World::new();
    let mut schedule = Schedule::default();
    crate::add_plugin(&mut world, &mut schedule);
    world.spawn((
        Camera::default(),
        Transform::looking_at(Vec3::new(0.0, 8.0, 20.0), Vec3::ZERO, Vec3::Y),
    ));
    let (floor_mesh, cube_mesh) = {
        let mut store = world.resource_mut::<MeshStore>();
        let mut cube = primitives::cuboid(Vec3::ONE);
        cube.name = "crate".into();
        (store.add(primitives::plane(10.0, 10.0)), store.add(cube))
    };
    let floor = world
        .spawn((
            Mesh3d(floor_mesh),
            Transform::from_translation(Vec3::new(0.0, 0.25, 0.0)),
            PlanarShadowReceiver::default(),
        ))
        .id();
    let bent = world
        .spawn((
            Mesh3d(cube_mesh),
            Transform::from_translation(Vec3::new(2.0, 0.5, 0.0)),
            PlanarShadowReceiver::default(),
        ))
        .id();
    let ghost = world
        .spawn((
            Mesh3d(cube_mesh),
            Transform::from_translation(Vec3::new(-2.0, 0.5, 0.0)),
            NotShadowCaster,
        ))
        .id();
    let light = world
        .spawn((
            PointLight::default(),
            ShadowSettings {
                technique: ShadowTechnique::Planar {
                    mode: PlanarMode::Correct,
                },
                ..Default::default()
            },
            Transform::from_translation(Vec3::new(0.0, 4.0, 0.0)),
        ))
        .id();
    schedule.run(&mut world);
    let fs = world.resource::<FrameShadows>();
    let items = &world.resource::<FrameDraws>().items;
    assert_eq!(fs.lights.len(), 1);
    assert!(fs.lights[0].views.is_empty() && fs.lights[0].mask_layer == Some(0));
    assert_eq!(fs.planar.receivers.len(), 1);
    let r = fs.planar.receivers[0];
    assert_eq!(r.entity, floor);
    assert_eq!(items[r.draw as usize].entity, floor);
    assert!((r.plane.dot(DVec4::new(3.0, 0.25, -1.0, 1.0))).abs() < 1e-6);
    assert_eq!(fs.planar.refused.len(), 1);
    assert_eq!(fs.planar.refused[0].0, bent);
    assert!(
        fs.planar.refused[0].1.contains("\"crate\" is not flat"),
        "{:?}",
        fs.planar.refused
    );
    let casters: Vec<Entity> = fs
        .planar
        .casters
        .iter()
        .map(|&i| items[i as usize].entity)
        .collect();
    assert!(casters.contains(&floor) && casters.contains(&bent) && !casters.contains(&ghost));
    // Another technique: nothing planar is collected.
    world.get_mut::<ShadowSettings>(light).unwrap().technique = ShadowTechnique::Hard;
    schedule.run(&mut world);
    assert_eq!(
        world.resource::<FrameShadows>().planar,
        FramePlanar::default()
    );
}
