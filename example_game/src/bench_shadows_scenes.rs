//! The scenes of `bench shadows` (as `SceneDesc`, built in code so they are exact):
//! a sphere over a plane (spot), a room (a spot or a point light, one at a time so the GPU's
//! visibility is a ratio of two images), a 140 m courtyard (directional), and the shadowed
//! scene of shared/bench/shadowed-scene.md (copied here; the file is not read at run time).

use antumbra::prelude::*;
use antumbra::scene::*;
use antumbra::shadow::ShadowSettings;
use glam::Vec3;

fn object(name: &str, mesh: MeshDesc, position: Vec3, grey: f32) -> ObjectDesc {
    ObjectDesc {
        name: name.into(),
        mesh,
        material: Some(MaterialDesc {
            base_color: Vec3::splat(grey),
            roughness: 0.6,
            metallic: 0.0,
            ..Default::default()
        }),
        position,
        orientation: Orientation::default(),
        scale: Vec3::ONE,
        casts_shadows: true,
        receives_shadows: true,
        planar_receiver: None,
    }
}

/// `object` as a planar shadow receiver (for `Planar` lights; ignored by every other
/// technique): the local plane y = `top_m` (its top face).
fn planar(mut object: ObjectDesc, top_m: f32) -> ObjectDesc {
    object.planar_receiver = Some(antumbra::shadow::PlanarShadowReceiver {
        plane: Some(antumbra::shadow::ReceiverPlane {
            normal: Vec3::Y,
            offset_m: top_m,
        }),
    });
    object
}

fn camera(position: Vec3, look_at: Vec3, ev100: f32) -> CameraDesc {
    CameraDesc {
        position,
        look_at,
        fov_y_deg: 60.0,
        near_m: 0.1,
        exposure: Exposure::Ev100(ev100),
    }
}

fn spot(position: Vec3, at: Vec3, candela: f32, range_m: f32, s: ShadowSettings) -> LightDesc {
    LightDesc::Spot(SpotDesc {
        name: "spot".into(),
        position,
        orientation: Orientation::LookAt(at.x, at.y, at.z),
        intensity: LuminousIntensity::Candela(candela),
        range_m,
        radius_m: 0.05,
        inner_angle_deg: 30.0,
        outer_angle_deg: 45.0,
        shadows: Some(s),
        ..Default::default()
    })
}

/// The unit test's scene: a 1 m sphere 1.5 m over a 20 m plane and a cube, one spot.
pub fn sphere_over_plane(s: ShadowSettings) -> SceneDesc {
    SceneDesc {
        camera: camera(Vec3::new(0.0, 4.0, 7.0), Vec3::new(0.0, 0.5, 0.0), 6.0),
        ambient: None,
        lights: vec![spot(Vec3::new(1.5, 5.0, 1.0), Vec3::ZERO, 2000.0, 15.0, s)],
        objects: vec![
            planar(
                object("floor", MeshDesc::Plane(20.0, 20.0), Vec3::ZERO, 0.7),
                0.0,
            ),
            object(
                "sphere",
                MeshDesc::Sphere(1.0),
                Vec3::new(0.0, 1.5, 0.0),
                0.6,
            ),
            object(
                "cube",
                MeshDesc::Cube(0.8, 0.8, 0.8),
                Vec3::new(-2.2, 0.4, 0.8),
                0.5,
            ),
        ],
        render_mode: None,
        environment: None,
        irradiance_volumes: Vec::new(),
    }
}

/// An 8 × 3 × 6 m room (box walls, both faces cast) with a table, a box and a ball, lit by a
/// ceiling spot (`point == false`) or a point light.
pub fn room(point: bool, s: ShadowSettings) -> SceneDesc {
    let mut objects = vec![
        planar(
            object(
                "floor",
                MeshDesc::Cube(8.0, 0.1, 6.0),
                Vec3::new(0.0, -0.05, 0.0),
                0.7,
            ),
            0.05,
        ),
        object(
            "ceiling",
            MeshDesc::Cube(8.0, 0.1, 6.0),
            Vec3::new(0.0, 3.05, 0.0),
            0.8,
        ),
        object(
            "wall_n",
            MeshDesc::Cube(8.0, 3.0, 0.1),
            Vec3::new(0.0, 1.5, -3.05),
            0.75,
        ),
        object(
            "wall_s",
            MeshDesc::Cube(8.0, 3.0, 0.1),
            Vec3::new(0.0, 1.5, 3.05),
            0.75,
        ),
        object(
            "wall_w",
            MeshDesc::Cube(0.1, 3.0, 6.0),
            Vec3::new(-4.05, 1.5, 0.0),
            0.75,
        ),
        object(
            "wall_e",
            MeshDesc::Cube(0.1, 3.0, 6.0),
            Vec3::new(4.05, 1.5, 0.0),
            0.75,
        ),
        object(
            "table",
            MeshDesc::Cube(1.6, 0.08, 0.9),
            Vec3::new(-0.8, 0.76, -0.6),
            0.5,
        ),
        object(
            "box",
            MeshDesc::Cube(0.6, 0.6, 0.6),
            Vec3::new(1.4, 0.3, 0.4),
            0.55,
        ),
        object(
            "ball",
            MeshDesc::Sphere(0.3),
            Vec3::new(-0.4, 1.1, -0.5),
            0.6,
        ),
    ];
    for (i, (x, z)) in [(-1.5, -0.95), (-0.1, -0.95), (-1.5, -0.25), (-0.1, -0.25)]
        .into_iter()
        .enumerate()
    {
        objects.push(object(
            &format!("leg_{i}"),
            MeshDesc::Cube(0.08, 0.72, 0.08),
            Vec3::new(x, 0.36, z),
            0.4,
        ));
    }
    let light = if point {
        LightDesc::Point(PointDesc {
            name: "point".into(),
            position: Vec3::new(-1.6, 2.2, 0.8),
            intensity: LuminousIntensity::Lumens(6000.0),
            range_m: 10.0,
            radius_m: 0.05,
            shadows: Some(s),
            ..Default::default()
        })
    } else {
        spot(
            Vec3::new(2.5, 2.9, 1.5),
            Vec3::new(-0.8, 0.5, -0.6),
            1500.0,
            10.0,
            s,
        )
    };
    SceneDesc {
        camera: camera(Vec3::new(3.6, 2.0, 2.6), Vec3::new(-1.0, 0.5, -1.0), 4.0),
        ambient: None,
        lights: vec![light],
        objects,
        render_mode: None,
        environment: None,
        irradiance_volumes: Vec::new(),
    }
}

/// A 30 × 140 m courtyard between two long walls with pillars every 10 m, boxes along the
/// middle, a low sun; the camera looks down its length (cascades out to 120 m).
pub fn courtyard(s: ShadowSettings) -> SceneDesc {
    let mut objects = vec![
        planar(
            object("ground", MeshDesc::Plane(30.0, 140.0), Vec3::ZERO, 0.7),
            0.0,
        ),
        object(
            "wall_w",
            MeshDesc::Cube(1.0, 6.0, 140.0),
            Vec3::new(-15.5, 3.0, 0.0),
            0.6,
        ),
        object(
            "wall_e",
            MeshDesc::Cube(1.0, 6.0, 140.0),
            Vec3::new(15.5, 3.0, 0.0),
            0.6,
        ),
    ];
    for i in 0..14 {
        let z = -65.0 + 10.0 * i as f32;
        for x in [-11.0f32, 11.0] {
            objects.push(object(
                &format!("pillar_{i}_{x}"),
                MeshDesc::Cube(1.0, 5.0, 1.0),
                Vec3::new(x, 2.5, z),
                0.55,
            ));
        }
        objects.push(object(
            &format!("box_{i}"),
            MeshDesc::Cube(1.5, 1.5, 1.5),
            Vec3::new(if i % 2 == 0 { -3.0 } else { 3.0 }, 0.75, z + 5.0),
            0.5,
        ));
    }
    let mut s = s;
    s.cascades.max_distance_m = 120.0;
    SceneDesc {
        camera: camera(Vec3::new(0.0, 2.0, 68.0), Vec3::new(0.0, 0.5, 0.0), 11.0),
        ambient: None,
        lights: vec![LightDesc::Directional(DirectionalDesc {
            name: "sun".into(),
            orientation: Orientation::Direction(0.6, -0.7, 0.35),
            illuminance_lux: 10_000.0,
            shadows: Some(s),
            ..Default::default()
        })],
        objects,
        render_mode: None,
        environment: None,
        irradiance_volumes: Vec::new(),
    }
}

/// xorshift32 of many-lights-scene.md, seeded 0x9E3779B9.
struct XorShift32(u32);

impl XorShift32 {
    fn next_unit(&mut self) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        (x >> 8) as f32 / 16_777_216.0
    }
}

fn hsv_to_rgb(hue_deg: f32, s: f32, v: f32) -> Vec3 {
    let h = (hue_deg / 60.0).rem_euclid(6.0);
    let c = v * s;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    Vec3::new(r, g, b) + Vec3::splat(v - c)
}

/// shared/bench/shadowed-scene.md: the many-lights geometry and camera, a 10 000 lux sun along
/// (−1, −2, −1) with 4 cascades of 2048² to 40 m (Zhang λ = 0.527 puts the first split at 5 m),
/// `spots` spots (2048²) and `points` points (6 × 1024²), all with `technique`. Priorities are
/// huge so importance never lowers a tile below its stated size.
pub fn shadowed(spots: usize, points: usize, technique: ShadowTechnique) -> SceneDesc {
    let mut scene = many_lights_scene(0);
    if let ShadowTechnique::Planar { .. } = technique {
        // The floor receives the planar lights' shadows (its plane fitted: it is flat).
        for o in scene.objects.iter_mut().filter(|o| o.name == "floor") {
            o.planar_receiver = Some(Default::default());
        }
    }
    let settings = |resolution| ShadowSettings {
        technique,
        resolution,
        priority: 1e6,
        ..Default::default()
    };
    let mut sun = settings(2048);
    sun.cascades.count = 4;
    sun.cascades.max_distance_m = 40.0;
    // C_1 = λ n (f/n)^(1/4) + (1 − λ)(n + (f − n)/4) = 5 m with n = 0.1, f = 40:
    // 0.447 λ + 10.075 (1 − λ) = 5 → λ = 0.527.
    sun.cascades.lambda = 0.527;
    let mut lights = vec![LightDesc::Directional(DirectionalDesc {
        name: "sun".into(),
        orientation: Orientation::Direction(-1.0, -2.0, -1.0),
        illuminance_lux: 10_000.0,
        shadows: Some(sun),
        ..Default::default()
    })];
    let mut rng = XorShift32(0x9E37_79B9);
    for i in 0..spots {
        let u: [f32; 5] = std::array::from_fn(|_| rng.next_unit());
        lights.push(LightDesc::Spot(SpotDesc {
            name: format!("spot_{i}"),
            position: Vec3::new(-16.0 + 32.0 * u[0], 4.0 + 2.0 * u[2], -16.0 + 32.0 * u[1]),
            orientation: Orientation::Direction(0.0, -1.0, 0.0),
            color: hsv_to_rgb(360.0 * u[3], 0.3, 1.0),
            intensity: LuminousIntensity::Lumens(2000.0),
            range_m: 12.0,
            radius_m: 0.0,
            inner_angle_deg: 30.0,
            outer_angle_deg: 40.0,
            shadows: Some(settings(2048)),
            ..Default::default()
        }));
    }
    for i in 0..points {
        let u: [f32; 5] = std::array::from_fn(|_| rng.next_unit());
        lights.push(LightDesc::Point(PointDesc {
            name: format!("point_{i}"),
            position: Vec3::new(-16.0 + 32.0 * u[0], 1.5 + 1.0 * u[2], -16.0 + 32.0 * u[1]),
            color: hsv_to_rgb(360.0 * u[3], 0.3, 1.0),
            intensity: LuminousIntensity::Lumens(1500.0),
            range_m: 8.0,
            radius_m: 0.0,
            shadows: Some(settings(1024)),
            cookie: None,
            profile: None,
        }));
    }
    scene.lights = lights;
    scene.camera.exposure = Exposure::Ev100(12.0);
    scene
}
