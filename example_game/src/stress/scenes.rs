//! The hostile scenes of `stress`: each fills a fresh world (camera, props, lights) with one
//! kind of extreme input. Consumes the plugin's API only; produces nothing but world contents.

use antumbra::prelude::*;
use antumbra::scene::format::{Orientation, SceneDesc};
use glam::Vec3;

use crate::setup::Game;

/// Spawns a camera at `eye` looking at `target`.
pub(super) fn camera(game: &mut Game, eye: Vec3, target: Vec3, near_m: f32) {
    game.world.spawn((
        Camera {
            near_m,
            exposure: Exposure::Ev100(9.0),
            ..Default::default()
        },
        Transform::looking_at(eye, target, Vec3::Y),
    ));
}

/// A floor, a cube and a sphere around `origin`, through the scene loader (so meshes are real).
pub(super) fn props(game: &mut Game, origin: Vec3) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    let object = |name: &str, mesh, position: Vec3| ObjectDesc {
        name: name.into(),
        mesh,
        casts_shadows: true,
        receives_shadows: true,
        planar_receiver: None,
        material: None,
        position: origin + position,
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    };
    let mut desc = empty_desc();
    desc.objects = vec![
        object("floor", MeshDesc::Plane(20.0, 20.0), Vec3::ZERO),
        object(
            "cube",
            MeshDesc::Cube(1.0, 1.0, 1.0),
            Vec3::new(-1.0, 0.5, 0.0),
        ),
        object("sphere", MeshDesc::Sphere(0.6), Vec3::new(1.2, 0.6, 0.5)),
    ];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new("."))
        .expect("generated props are valid");
}

pub(super) fn empty_desc() -> SceneDesc {
    let mut d = antumbra::scene::many_lights_scene(0);
    d.objects.clear();
    d.lights.clear();
    d
}

pub(super) fn point(game: &mut Game, p: Vec3, cd: f32, range_m: f32) {
    game.world.spawn((
        PointLight {
            intensity: LuminousIntensity::Candela(cd),
            range_m,
            ..Default::default()
        },
        Transform::from_translation(p),
    ));
}

pub(super) fn spot(
    game: &mut Game,
    p: Vec3,
    target: Vec3,
    outer_deg: f32,
    inner_deg: f32,
    mode: SpotMode,
) {
    game.world.spawn((
        SpotLight {
            intensity: LuminousIntensity::Candela(500.0),
            range_m: 12.0,
            inner_angle_rad: inner_deg.to_radians(),
            outer_angle_rad: outer_deg.to_radians(),
            mode,
            ..Default::default()
        },
        Transform::looking_at(p, target, Vec3::Y),
    ));
}

pub(super) fn sun(game: &mut Game, lux: f32, dir: Vec3) {
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: lux,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, dir, Vec3::Y),
    ));
}

pub(super) fn base_scene(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    point(game, Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        Vec3::new(2.0, 3.0, 2.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
}

pub(super) fn far_from_origin(game: &mut Game) {
    let o = Vec3::new(1.0e6, 0.0, 1.0e6);
    props(game, o);
    camera(game, o + Vec3::new(0.0, 3.0, 6.0), o, 0.1);
    point(game, o + Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        o + Vec3::new(2.0, 3.0, 2.0),
        o,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
    shadow_all(game);
}

pub(super) fn huge_intensity(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    sun(game, 1.0e9, Vec3::new(-0.3, -1.0, -0.2));
    point(game, Vec3::new(0.0, 1.0, 0.9), 1.0e9, 8.0);
    // Sixteen overlapping 1e9 cd lights: additive modes sum sixteen saturated contributions.
    for i in 0..16 {
        point(game, Vec3::new(0.1 * i as f32 - 0.8, 0.3, 2.0), 1.0e9, 8.0);
    }
    spot(
        game,
        Vec3::new(1.2, 1.2, 1.2),
        Vec3::new(1.2, 0.6, 0.5),
        20.0,
        10.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

pub(super) fn tiny_intensity(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    sun(game, 1.0e-3, Vec3::new(-0.3, -1.0, -0.2));
    point(game, Vec3::new(0.0, 2.0, 1.0), 1.0e-3, 8.0);
    // Denormal intensities: the f32 path must not produce NaN from 0·Inf.
    point(game, Vec3::new(-1.0, 1.0, 1.0), 1.0e-40, 8.0);
}

pub(super) fn ranges(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    point(game, Vec3::new(0.0, 1.0, 0.0), 100.0, 0.0); // refused: range must be > 0
    point(game, Vec3::new(0.5, 0.7, 0.5), 100.0, 1.0e-6);
    point(game, Vec3::new(-0.5, 0.7, 0.5), 100.0, 1.0e-30);
    point(game, Vec3::new(-1.5, 2.0, 1.5), 100.0, 1.0e30);
    point(game, Vec3::new(1.5, 2.0, -1.5), 100.0, f32::MAX);
    shadow_all(game);
}

pub(super) fn spot_angles(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    spot(
        game,
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::ZERO,
        0.001,
        0.0005,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(1.0, 3.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        0.001,
        0.001,
        SpotMode::Hard,
    );
    spot(
        game,
        Vec3::new(-1.0, 2.0, 0.0),
        Vec3::new(-1.0, 0.0, 0.0),
        89.9,
        89.8,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(-2.0, 2.0, 1.0),
        Vec3::new(-2.0, 0.0, 1.0),
        89.9,
        0.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

pub(super) fn light_parallel_up(game: &mut Game) {
    props(game, Vec3::ZERO);
    // Camera straight down: its forward ∥ up.
    camera(game, Vec3::new(0.0, 8.0, 0.0), Vec3::ZERO, 0.1);
    sun(game, 5000.0, Vec3::NEG_Y);
    sun(game, 500.0, Vec3::Y);
    spot(
        game,
        Vec3::new(0.0, 3.0, 0.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    spot(
        game,
        Vec3::new(1.0, 0.1, 0.0),
        Vec3::new(1.0, 5.0, 0.0),
        30.0,
        20.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

pub(super) fn hundred_k_lights(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 6.0, 9.0), Vec3::ZERO, 0.1);
    let mut s = 0x9e37_79b9u32;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        s as f32 / u32::MAX as f32
    };
    let batch: Vec<_> = (0..100_000)
        .map(|_| {
            let p = Vec3::new(rnd() * 16.0 - 8.0, rnd() * 2.0 + 0.1, rnd() * 16.0 - 8.0);
            (
                PointLight {
                    intensity: LuminousIntensity::Candela(0.05),
                    range_m: 1.0 + rnd() * 2.0,
                    color: Vec3::new(rnd(), rnd(), rnd()),
                    ..Default::default()
                },
                Transform::from_translation(p),
            )
        })
        .collect();
    game.world.spawn_batch(batch);
}

pub(super) fn thousand_shadowed_spots(game: &mut Game) {
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 6.0, 9.0), Vec3::ZERO, 0.1);
    for i in 0..1000 {
        let (x, z) = ((i % 32) as f32 * 0.5 - 8.0, (i / 32) as f32 * 0.5 - 8.0);
        let p = Vec3::new(x, 3.0, z);
        game.world.spawn((
            SpotLight {
                intensity: LuminousIntensity::Candela(5.0),
                range_m: 6.0,
                ..Default::default()
            },
            Transform::looking_at(p, Vec3::new(x, 0.0, z + 0.1), Vec3::Y),
            ShadowSettings {
                resolution: 1024,
                ..Default::default()
            },
        ));
    }
}

pub(super) fn degenerate_geometry(game: &mut Game) {
    use antumbra::mesh::{MeshData, MeshStore, Vertex};
    props(game, Vec3::ZERO);
    camera(game, Vec3::new(0.0, 3.0, 6.0), Vec3::ZERO, 0.1);
    base_lights(game);
    let v = |p: [f32; 3], n: [f32; 3]| Vertex {
        position: p,
        normal: n,
        uv: [0.0, 0.0],
    };
    let mesh = MeshData {
        name: "degenerate".into(),
        vertices: vec![
            // A zero-area triangle (all three on a line) and one collapsed to a point.
            v([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([2.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
            v([0.5, 0.5, 0.5], [0.0, 0.0, 0.0]),
            // A proper triangle with zero-length and denormal normals.
            v([-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            v([0.0, 1.0, 0.0], [1.0e-40, 0.0, 0.0]),
            v([1.0, 1.0, 0.0], [0.0, -1.0e-39, 0.0]),
        ],
        indices: vec![0, 1, 2, 3, 3, 3, 4, 5, 6],
        tangents: Vec::new(),
    };
    let id = game.world.resource_mut::<MeshStore>().add(mesh);
    for (t, s) in [
        (Vec3::new(0.0, 1.0, 1.0), Vec3::ONE),
        (Vec3::new(-1.5, 1.0, 1.0), Vec3::new(3.0, 0.01, 1.0)),
        (Vec3::new(1.5, 1.0, 1.0), Vec3::new(-1.0, 2.0, 1.0)),
        (Vec3::new(0.0, 2.0, 0.0), Vec3::new(-1.0, -1.0, -1.0)),
        (Vec3::new(0.0, 2.0, 2.0), Vec3::ZERO),
        (Vec3::new(0.0, 2.0, 2.0), Vec3::new(1.0e-20, 1.0, 1.0)),
    ] {
        game.world.spawn((
            antumbra::mesh::Mesh3d(id),
            Material::default(),
            Transform::from_translation(t).with_scale(s),
        ));
    }
    shadow_all(game);
}

/// Puts default shadow settings on every light that has none: the shadow views of hostile
/// lights (huge ranges, 89.9° cones, light ∥ up, 10⁶ m away) must stay finite too.
pub(super) fn shadow_all(game: &mut Game) {
    let mut q = game.world.query_filtered::<bevy_ecs::entity::Entity, (
        bevy_ecs::query::Or<(
            bevy_ecs::query::With<PointLight>,
            bevy_ecs::query::With<SpotLight>,
            bevy_ecs::query::With<DirectionalLight>,
        )>,
        bevy_ecs::query::Without<ShadowSettings>,
    )>();
    let lights: Vec<_> = q.iter(&game.world).collect();
    for e in lights {
        game.world.entity_mut(e).insert(ShadowSettings {
            resolution: 256,
            ..Default::default()
        });
    }
}

/// A sun with 4 cascades over a long floor seen at a grazing angle: every split (and its
/// blend band) crosses the image, and the camera sits exactly at a split distance from a cube.
pub(super) fn cascade_boundaries(game: &mut Game) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    let mut desc = empty_desc();
    desc.objects = vec![ObjectDesc {
        name: "long floor".into(),
        mesh: MeshDesc::Plane(40.0, 400.0),
        casts_shadows: true,
        receives_shadows: true,
        planar_receiver: None,
        material: None,
        position: Vec3::new(0.0, 0.0, -150.0),
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    }];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new(".")).expect("valid");
    props(game, Vec3::ZERO);
    camera(
        game,
        Vec3::new(0.0, 1.0, 4.0),
        Vec3::new(0.0, 0.0, -100.0),
        0.1,
    );
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: 5000.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::new(-0.4, -1.0, -0.3), Vec3::Y),
        ShadowSettings {
            resolution: 512,
            ..Default::default()
        },
    ));
    // Light ∥ up with cascades: the cascade basis must not degenerate.
    game.world.spawn((
        DirectionalLight {
            illuminance_lux: 100.0,
            ..Default::default()
        },
        Transform::looking_at(Vec3::ZERO, Vec3::NEG_Y, Vec3::Y),
        ShadowSettings {
            resolution: 256,
            ..Default::default()
        },
    ));
}

/// Lights and meshes whose transforms hold NaN/Inf or a zero scale (a game bug the plugin
/// must contain: such entities are left out, the rest of the frame renders).
pub(super) fn nonfinite_transforms(game: &mut Game) {
    base_scene(game);
    let bad = [
        Transform::from_translation(Vec3::new(f32::NAN, 1.0, 0.0)),
        Transform::from_translation(Vec3::new(f32::INFINITY, 1.0, 0.0)),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)).with_scale(Vec3::ZERO),
        Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)).with_scale(Vec3::splat(f32::NAN)),
        Transform {
            rotation: glam::Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
            ..Transform::from_translation(Vec3::new(0.5, 1.0, 0.0))
        },
    ];
    let cube = {
        let mut store = game.world.resource_mut::<antumbra::mesh::MeshStore>();
        store.add(antumbra::mesh::primitives::cuboid(Vec3::ONE))
    };
    for t in bad {
        game.world.spawn((
            PointLight {
                range_m: 5.0,
                ..Default::default()
            },
            t,
        ));
        game.world
            .spawn((SpotLight::default(), t, ShadowSettings::default()));
        game.world
            .spawn((antumbra::mesh::Mesh3d(cube), Material::default(), t));
    }
}

pub(super) fn base_lights(game: &mut Game) {
    point(game, Vec3::new(0.0, 2.0, 1.0), 100.0, 8.0);
    spot(
        game,
        Vec3::new(2.0, 3.0, 2.0),
        Vec3::ZERO,
        30.0,
        20.0,
        SpotMode::Smooth,
    );
    sun(game, 2000.0, Vec3::new(-0.3, -1.0, -0.2));
}

pub(super) fn camera_inside_lights(game: &mut Game) {
    props(game, Vec3::ZERO);
    let eye = Vec3::new(0.0, 1.5, 3.0);
    camera(game, eye, Vec3::ZERO, 0.1);
    // The camera sits inside a point light's range sphere, on a light, and inside a spot cone.
    point(game, eye + Vec3::new(0.2, 0.0, 0.0), 50.0, 10.0);
    point(game, eye, 50.0, 4.0);
    spot(
        game,
        eye + Vec3::new(0.0, 0.5, 1.0),
        Vec3::ZERO,
        40.0,
        30.0,
        SpotMode::Smooth,
    );
    spot(
        game,
        eye,
        Vec3::new(0.0, 0.0, 0.0),
        25.0,
        20.0,
        SpotMode::Hard,
    );
    shadow_all(game);
}

pub(super) fn near_and_far(game: &mut Game) {
    use antumbra::scene::format::{MeshDesc, ObjectDesc};
    props(game, Vec3::ZERO);
    camera(
        game,
        Vec3::new(0.0, 1.0, 3.0),
        Vec3::new(0.0, 1.0, -1.0e5),
        1.0e-4,
    );
    base_lights(game);
    let mut desc = empty_desc();
    desc.objects = vec![ObjectDesc {
        name: "far wall".into(),
        mesh: MeshDesc::Cube(2.0e4, 2.0e4, 10.0),
        casts_shadows: true,
        receives_shadows: true,
        planar_receiver: None,
        material: None,
        position: Vec3::new(0.0, 0.0, -1.0e5),
        orientation: Orientation::default(),
        scale: Vec3::ONE,
    }];
    antumbra::scene::spawn_scene(&mut game.world, &desc, std::path::Path::new(".")).expect("valid");
    point(game, Vec3::new(0.0, 1.0, -1.0e5 + 100.0), 1.0e7, 1.0e3);
    sun(game, 2000.0, Vec3::new(0.0, -0.2, -1.0));
    shadow_all(game);
}
