//! The "game" part of the window: a day/night cycle for the sun, a torch carried by the
//! camera, and switching lights on and off by clicking them or with keys.
//!
//! Consumes the world's first `DirectionalLight` (the sun), the active camera's `Transform`
//! and `Camera`, the frame time, key presses and clicks (cursor position and window size);
//! produces writes of the sun's rotation and illuminance, the torch entity (a `SpotLight`
//! following the camera, game-owned: `Unsaved`, so the inspector's Save leaves it out) and
//! lights switched with the inspector's `set_enabled` (parked in `DisabledLight`).
//!
//! Keys: `P` pauses the day (then inspector edits of the sun stick), `N` skips half a day,
//! `T` toggles the torch, `L` toggles the light under the screen centre, `G` all scene point
//! and spot lights. A left click (press and release within 4 px) toggles the light under the
//! cursor: the view ray against each light's pick sphere (its `radius_m`, at least 0.35 m).

use std::f32::consts::TAU;

use antumbra::camera::Camera;
use antumbra::inspector::world::{Unsaved, read_light, set_enabled};
use antumbra::light::{DirectionalLight, LuminousIntensity, SpotLight, SpotMode};
use antumbra::transform::Transform;
use bevy_ecs::prelude::*;
use glam::{Quat, Vec2, Vec3};
use winit::keyboard::KeyCode;

/// One day–night turn, seconds.
pub const DAY_S: f32 = 120.0;
/// The sun's highest elevation, at noon.
const NOON_ELEVATION_RAD: f32 = 60.0 * std::f32::consts::PI / 180.0;
/// Smallest pick radius around a light, metres: bulbs are points, a cursor is not.
const PICK_RADIUS_M: f32 = 0.35;

/// The sun at day time `phase` (0..1; 0.25 = noon, 0.75 = midnight), its path starting from
/// azimuth `azimuth_rad` (about +Y, 0 = towards −Z): the direction its light travels and the
/// sine of its elevation (≤ 0 at night).
pub fn sun_at(phase: f32, azimuth_rad: f32) -> (Vec3, f32) {
    let sin_e = (phase * TAU).sin() * NOON_ELEVATION_RAD.sin();
    let e = sin_e.asin();
    // The sun crosses the sky through half a turn of azimuth per day.
    let a = azimuth_rad + phase * std::f32::consts::PI;
    let to_sun = Vec3::new(-e.cos() * a.sin(), sin_e, -e.cos() * a.cos());
    (-to_sun, sin_e)
}

/// The day phase and azimuth that reproduce a sun shining along `dir` (for the first frame).
pub fn phase_of(dir: Vec3) -> (f32, f32) {
    let to_sun = -dir.normalize_or(Vec3::NEG_Y);
    let sin_e = to_sun.y.clamp(-1.0, 1.0);
    let phase = (sin_e / NOON_ELEVATION_RAD.sin()).clamp(-1.0, 1.0).asin() / TAU;
    let azimuth = (-to_sun.x).atan2(-to_sun.z);
    (
        phase.rem_euclid(1.0),
        azimuth - phase * std::f32::consts::PI,
    )
}

/// The view ray through pixel `cursor` of a `size` viewport: (origin, unit direction).
pub fn pick_ray(camera: &Transform, fov_y_rad: f32, size: Vec2, cursor: Vec2) -> (Vec3, Vec3) {
    let ndc = Vec2::new(2.0 * cursor.x / size.x - 1.0, 1.0 - 2.0 * cursor.y / size.y);
    let t = (fov_y_rad * 0.5).tan();
    let local = Vec3::new(ndc.x * t * size.x / size.y, ndc.y * t, -1.0);
    (camera.translation, (camera.rotation * local).normalize())
}

/// Distance along the unit ray `d` from `o` to the sphere (`c`, `r`), if it is hit ahead.
pub fn ray_sphere(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Option<f32> {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    let t = if t > 0.0 { t } else { -b + disc.sqrt() };
    (t > 0.0).then_some(t)
}

struct Sun {
    entity: Entity,
    base_lux: f32,
    base_sin_e: f32,
    azimuth_rad: f32,
}

#[derive(Default)]
pub struct Play {
    sun: Option<Sun>,
    /// Day time, 0..1 (see [`sun_at`]).
    phase: f32,
    pub day_paused: bool,
    torch: Option<Entity>,
    /// Where the left button went down, for telling clicks from drags.
    pub press: Option<Vec2>,
}

impl Play {
    pub fn new(world: &mut World) -> Self {
        let mut play = Self::default();
        play.find_sun(world);
        play
    }

    /// (Re)finds the sun, e.g. after a hot reload replaced it; the day time stays.
    pub fn find_sun(&mut self, world: &mut World) {
        let mut q = world.query::<(Entity, &DirectionalLight, &Transform)>();
        let first = q.iter(world).min_by_key(|(e, ..)| *e);
        self.sun = first.map(|(entity, l, t)| {
            let (phase, azimuth_rad) = phase_of(t.forward());
            self.phase = phase;
            Sun {
                entity,
                base_lux: l.illuminance_lux,
                base_sin_e: sun_at(phase, azimuth_rad).1.max(0.1),
                azimuth_rad,
            }
        });
    }

    /// Advances the day and moves the torch with the camera.
    pub fn update(&mut self, world: &mut World, camera: Option<Entity>, dt_s: f32) {
        if !self.day_paused
            && let Some(sun) = &self.sun
        {
            self.phase = (self.phase + dt_s / DAY_S).rem_euclid(1.0);
            let (dir, sin_e) = sun_at(self.phase, sun.azimuth_rad);
            // Illuminance follows the elevation (0 at night), the scene's value at the start.
            let lux = sun.base_lux * (sin_e.max(0.0) / sun.base_sin_e).min(1.5);
            if let Some(mut t) = world.get_mut::<Transform>(sun.entity) {
                t.rotation = Transform::looking_at(Vec3::ZERO, dir, Vec3::Y).rotation;
            }
            if let Some(mut l) = world.get_mut::<DirectionalLight>(sun.entity)
                && l.illuminance_lux != lux
            {
                l.illuminance_lux = lux;
            }
        }
        if let (Some(torch), Some(cam)) = (self.torch, camera)
            && let Some(c) = world.get::<Transform>(cam).copied()
            && let Some(mut t) = world.get_mut::<Transform>(torch)
        {
            // Held low and to the right, aimed along the view.
            let held = c.translation + c.rotation * Vec3::new(0.25, -0.2, 0.0);
            let next = Transform {
                translation: held,
                rotation: c.rotation * Quat::from_rotation_x(-0.03),
                scale: Vec3::ONE,
            };
            if *t != next {
                *t = next;
            }
        }
    }

    /// Handles the game's keys; the message to print when one was used.
    pub fn key(
        &mut self,
        world: &mut World,
        code: KeyCode,
        camera: Option<Entity>,
        centre_ray: Option<(Vec3, Vec3)>,
    ) -> Option<String> {
        match code {
            KeyCode::KeyP => {
                self.day_paused = !self.day_paused;
                Some(format!(
                    "day cycle {}",
                    if self.day_paused { "paused" } else { "running" }
                ))
            }
            KeyCode::KeyN => {
                self.phase = (self.phase + 0.5).rem_euclid(1.0);
                Some("skipped half a day".into())
            }
            KeyCode::KeyT => Some(self.toggle_torch(world, camera)),
            KeyCode::KeyL => centre_ray.and_then(|(o, d)| toggle_hit(world, o, d)),
            KeyCode::KeyG => Some(toggle_all(world)),
            _ => None,
        }
    }

    fn toggle_torch(&mut self, world: &mut World, camera: Option<Entity>) -> String {
        let torch = *self.torch.get_or_insert_with(|| spawn_torch(world, camera));
        let on = !read_light(world, torch).is_some_and(|(_, enabled)| enabled);
        set_enabled(world, torch, on);
        format!("torch {}", if on { "on" } else { "off" })
    }
}

/// A warm spot light, bright enough to read a 0.5-albedo wall 4 m away at the camera's
/// exposure (display value ≈ 0.5 before tone mapping); created switched off.
fn spawn_torch(world: &mut World, camera: Option<Entity>) -> Entity {
    let scale = camera
        .and_then(|c| world.get::<Camera>(c))
        .map_or(1e-3, |c| c.exposure.scale());
    // L = I/d² · albedo/π · scale = 0.5 with d = 4 m, albedo 0.5.
    let candela = 0.5 * 16.0 * std::f32::consts::PI / (0.5 * scale);
    let torch = world
        .spawn((
            SpotLight {
                color: Vec3::new(1.0, 0.85, 0.6),
                intensity: LuminousIntensity::Candela(candela),
                range_m: 25.0,
                radius_m: 0.02,
                inner_angle_rad: 12f32.to_radians(),
                outer_angle_rad: 22f32.to_radians(),
                mode: SpotMode::Smooth,
            },
            Transform::IDENTITY,
            Name::new("torch"),
            Unsaved,
        ))
        .id();
    set_enabled(world, torch, false);
    torch
}

/// Toggles the nearest light whose pick sphere the ray hits; the message, if one was hit.
pub fn toggle_hit(world: &mut World, o: Vec3, d: Vec3) -> Option<String> {
    let mut q = world.query_filtered::<(Entity, &Transform, Option<&Name>), Without<Unsaved>>();
    let candidates: Vec<(Entity, Vec3, String)> = q
        .iter(world)
        .map(|(e, t, n)| {
            (
                e,
                t.translation,
                n.map_or(format!("{e}"), |n| n.as_str().into()),
            )
        })
        .collect();
    let hit = candidates
        .into_iter()
        .filter_map(|(e, p, name)| {
            let (value, _) = read_light(world, e)?;
            let radius = match value {
                antumbra::inspector::LightValue::Point(l) => l.radius_m,
                antumbra::inspector::LightValue::Spot(l) => l.radius_m,
                _ => return None, // ambient and directional lights have no place to click
            };
            let t = ray_sphere(o, d, p, radius.max(PICK_RADIUS_M))?;
            Some((t, e, name))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))?;
    let (_, e, name) = hit;
    let on = !read_light(world, e).is_some_and(|(_, enabled)| enabled);
    set_enabled(world, e, on);
    Some(format!("light {name} {}", if on { "on" } else { "off" }))
}

/// Switches every scene point and spot light off, or all on again when all are off.
fn toggle_all(world: &mut World) -> String {
    let mut q = world.query_filtered::<Entity, Without<Unsaved>>();
    let entities: Vec<Entity> = q.iter(world).collect();
    let lights: Vec<(Entity, bool)> = entities
        .into_iter()
        .filter_map(|e| {
            let (v, on) = read_light(world, e)?;
            matches!(
                v,
                antumbra::inspector::LightValue::Point(_)
                    | antumbra::inspector::LightValue::Spot(_)
            )
            .then_some((e, on))
        })
        .collect();
    let on = lights.iter().all(|(_, on)| !on);
    for (e, _) in &lights {
        set_enabled(world, *e, on);
    }
    format!(
        "{} point/spot lights {}",
        lights.len(),
        if on { "on" } else { "off" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use antumbra::light::PointLight;

    #[test]
    fn sun_rises_peaks_at_noon_and_sets() {
        let (noon, s) = sun_at(0.25, 0.0);
        assert!((s - NOON_ELEVATION_RAD.sin()).abs() < 1e-5);
        assert!(noon.y < 0.0, "daylight shines downwards");
        assert!(sun_at(0.75, 0.0).1 < -0.8, "midnight is below the horizon");
        assert!(sun_at(0.0, 0.0).1.abs() < 1e-5 && sun_at(0.5, 0.0).1.abs() < 1e-5);
        // phase_of inverts sun_at on the morning half.
        let (dir, _) = sun_at(0.1, 0.7);
        let (phase, azimuth) = phase_of(dir);
        assert!(
            (sun_at(phase, azimuth).0 - dir).length() < 1e-4,
            "{phase} {azimuth}"
        );
    }

    #[test]
    fn clicking_at_a_light_hits_it_and_beside_it_misses() {
        let cam =
            Transform::looking_at(Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        let size = Vec2::new(200.0, 100.0);
        let (o, d) = pick_ray(&cam, 1.0, size, size * 0.5);
        assert!((d - Vec3::NEG_Z).length() < 1e-5);
        assert!((ray_sphere(o, d, Vec3::new(0.0, 1.0, 0.0), 0.35).unwrap() - 4.65).abs() < 1e-4);
        // The right edge of the view, at tan(0.5)·2 horizontally, misses a light on the axis.
        let (o, d) = pick_ray(&cam, 1.0, size, Vec2::new(199.0, 50.0));
        assert!(ray_sphere(o, d, Vec3::new(0.0, 1.0, 0.0), 0.35).is_none());
        assert!(ray_sphere(o, -d, Vec3::new(0.0, 1.0, 10.0), 0.35).is_none() || d.z < 0.0);

        let mut world = World::new();
        let lamp = world
            .spawn((
                PointLight::default(),
                Transform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
            ))
            .id();
        let (o, d) = pick_ray(&cam, 1.0, size, size * 0.5);
        assert!(toggle_hit(&mut world, o, d).unwrap().ends_with("off"));
        assert!(world.get::<PointLight>(lamp).is_none());
        assert!(toggle_hit(&mut world, o, d).unwrap().ends_with("on"));
        assert!(world.get::<PointLight>(lamp).is_some());
    }

    #[test]
    fn torch_follows_the_camera_and_toggles() {
        let mut world = World::new();
        let cam = world
            .spawn((
                Camera::default(),
                Transform::from_translation(Vec3::new(1.0, 2.0, 3.0)),
            ))
            .id();
        let mut play = Play::new(&mut world);
        assert_eq!(
            play.key(&mut world, KeyCode::KeyT, Some(cam), None)
                .unwrap(),
            "torch on"
        );
        play.update(&mut world, Some(cam), 0.016);
        let torch = play.torch.unwrap();
        let t = world.get::<Transform>(torch).unwrap();
        assert!((t.translation - Vec3::new(1.25, 1.8, 3.0)).length() < 1e-5);
        assert!(world.get::<SpotLight>(torch).is_some());
        assert_eq!(
            play.key(&mut world, KeyCode::KeyT, Some(cam), None)
                .unwrap(),
            "torch off"
        );
        assert!(world.get::<SpotLight>(torch).is_none());
    }
}
