//! The many-lights benchmark scene, generated so any light count can be benchmarked and the
//! same N always gives bit-identical light positions and colours.
//!
//! Consumes a light count N; produces a [`SceneDesc`]: a 40 × 40 m floor, 64 unit cubes on an
//! 8 × 8 grid and N point lights (800 lm, range 4 m) scattered by a xorshift32 generator.
//! `assets/scenes/many_lights.ron` is this scene for N = 64 (a test keeps them equal).

use glam::Vec3;

use super::format::*;
use crate::camera::Exposure;
use crate::light::LuminousIntensity;

/// 800 lm ≈ 64 cd: 1 m under a light the floor gets ≈ 64 lx, radiance ≈ 0.8·64/π ≈ 16 nits;
/// at EV100 3.5 (scale ≈ 0.074) that is ≈ 1.2 before tonemapping, and the dimmer floor
/// between lights (a few nits) stays visible.
pub const MANY_LIGHTS_EV100: f32 = 3.5;

/// Seed of the light scatter; the state is restarted for every N.
const SEED: u32 = 0x9E37_79B9;

struct XorShift32(u32);

impl XorShift32 {
    /// Next number in [0, 1) with 24 bits of resolution (exact in f32).
    fn next_unit(&mut self) -> f32 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        self.0 = x;
        (x >> 8) as f32 / 16_777_216.0
    }
}

/// HSV (hue in degrees) to RGB; the result is used directly as linear RGB.
pub(crate) fn hsv_to_rgb(hue_deg: f32, s: f32, v: f32) -> Vec3 {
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

/// The benchmark scene with `n` point lights.
pub fn many_lights_scene(n: usize) -> SceneDesc {
    let grey = |c: f32, roughness: f32| MaterialDesc {
        base_color: Vec3::splat(c),
        metallic: 0.0,
        roughness,
        ..Default::default()
    };
    let mut objects = vec![ObjectDesc {
        name: "floor".into(),
        mesh: MeshDesc::Plane(40.0, 40.0),
        material: Some(grey(0.8, 0.6)),
        position: Vec3::ZERO,
        orientation: Orientation::default(),
        scale: Vec3::ONE,
        casts_shadows: true,
        receives_shadows: true,
        planar_receiver: None,
    }];
    let grid = [-14.0, -10.0, -6.0, -2.0, 2.0, 6.0, 10.0, 14.0];
    for (row, &z) in grid.iter().enumerate() {
        for (col, &x) in grid.iter().enumerate() {
            objects.push(ObjectDesc {
                name: format!("cube_{row}_{col}"),
                mesh: MeshDesc::Cube(1.0, 1.0, 1.0),
                material: Some(grey(0.7, 0.5)),
                position: Vec3::new(x, 0.5, z),
                orientation: Orientation::default(),
                scale: Vec3::ONE,
                casts_shadows: true,
                receives_shadows: true,
                planar_receiver: None,
            });
        }
    }
    let mut rng = XorShift32(SEED);
    let lights = (0..n)
        .map(|i| {
            let u: [f32; 5] = std::array::from_fn(|_| rng.next_unit()); // u[4] drawn, unused
            LightDesc::Point(PointDesc {
                name: format!("light_{i}"),
                position: Vec3::new(-16.0 + 32.0 * u[0], 0.3 + 1.7 * u[2], -16.0 + 32.0 * u[1]),
                color: hsv_to_rgb(360.0 * u[3], 0.8, 1.0),
                intensity: LuminousIntensity::Lumens(800.0),
                range_m: 4.0,
                radius_m: 0.0,
                shadows: None,
                cookie: None,
                profile: None,
            })
        })
        .collect();
    SceneDesc {
        camera: CameraDesc {
            position: Vec3::new(0.0, 12.0, 18.0),
            look_at: Vec3::ZERO,
            fov_y_deg: 60.0,
            near_m: 0.1,
            exposure: Exposure::Ev100(MANY_LIGHTS_EV100),
        },
        ambient: None,
        lights,
        objects,
        render_mode: None,
        environment: None,
        irradiance_volumes: Vec::new(),
    }
}
