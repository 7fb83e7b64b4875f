//! The window's camera control: orbit around a focus or fly, from mouse and keys.
//!
//! Consumes held keys, mouse buttons, cursor motion, wheel lines and frame times; produces the
//! active camera's `Transform` (`Control::transform`). Pure functions (orbit, fly, yaw/pitch
//! round trips, the look target on the ground) are unit-tested; pitch stays inside ±90°.

use std::collections::HashSet;

use antumbra::transform::Transform;
use glam::{EulerRot, Quat, Vec2, Vec3};
use winit::event::MouseButton;
use winit::keyboard::KeyCode;

const PITCH_LIMIT: f32 = std::f32::consts::FRAC_PI_2 - 0.01;
const RAD_PER_PIXEL: f32 = 0.005;
const FLY_SPEED_M_S: f32 = 3.0;

/// Rotation looking along yaw (about +Y, 0 = −Z) and pitch (up positive), no roll.
pub fn yaw_pitch_rotation(yaw: f32, pitch: f32) -> Quat {
    Quat::from_euler(EulerRot::YXZ, yaw, pitch, 0.0)
}

/// Yaw and pitch of a forward direction (inverse of [`yaw_pitch_rotation`]).
pub fn yaw_pitch_from_forward(forward: Vec3) -> (f32, f32) {
    let f = forward.normalize_or(Vec3::NEG_Z);
    let pitch = f.y.clamp(-1.0, 1.0).asin().clamp(-PITCH_LIMIT, PITCH_LIMIT);
    ((-f.x).atan2(-f.z), pitch)
}

/// A camera `distance` m from `focus`, looking at it along yaw/pitch.
pub fn orbit_transform(focus: Vec3, yaw: f32, pitch: f32, distance: f32) -> Transform {
    let eye = focus - yaw_pitch_rotation(yaw, pitch) * Vec3::NEG_Z * distance;
    fly_transform(eye, yaw, pitch)
}

/// A camera at `position` looking along yaw/pitch.
pub fn fly_transform(position: Vec3, yaw: f32, pitch: f32) -> Transform {
    let mut t = Transform::from_translation(position);
    t.rotation = yaw_pitch_rotation(yaw, pitch);
    t
}

/// The point a camera looks at: where its forward ray meets y = 0 within 100 m, else 10 m ahead.
pub fn look_target(camera: &Transform) -> Vec3 {
    let (o, f) = (camera.translation, camera.forward());
    let t = if f.y < -1e-3 { -o.y / f.y } else { -1.0 };
    o + f * if t > 0.5 && t < 100.0 { t } else { 10.0 }
}

/// World-space fly displacement for `input` = (right, up, forward) axes in −1..1.
pub fn fly_step(yaw: f32, pitch: f32, input: Vec3, speed_m_s: f32, dt_s: f32) -> Vec3 {
    let rotation = yaw_pitch_rotation(yaw, pitch);
    let dir = rotation * Vec3::X * input.x + Vec3::Y * input.y + rotation * Vec3::NEG_Z * input.z;
    dir.normalize_or_zero() * speed_m_s * dt_s
}

/// Inserts `item` into `set` while it is held down, removes it on release.
pub(super) fn hold<T: std::hash::Hash + Eq>(set: &mut HashSet<T>, item: T, down: bool) {
    if down {
        set.insert(item);
    } else {
        set.remove(&item);
    }
}

/// Camera-control state; `transform()` turns it into the camera's `Transform`.
#[derive(Default)]
pub(super) struct Control {
    pub(super) fly: bool,
    pub(super) focus: Vec3,
    pub(super) position: Vec3,
    pub(super) yaw: f32,
    pub(super) pitch: f32,
    pub(super) distance: f32,
    pub(super) keys: HashSet<KeyCode>,
    pub(super) buttons: HashSet<MouseButton>,
    pub(super) cursor: Option<Vec2>,
    /// Set by input; the camera stays as the scene placed it until the user moves it.
    pub(super) dirty: bool,
}

impl Control {
    pub(super) fn new(camera: &Transform) -> Self {
        let mut c = Self::default();
        (c.yaw, c.pitch) = yaw_pitch_from_forward(camera.forward());
        (c.focus, c.position) = (look_target(camera), camera.translation);
        c.distance = (c.focus - c.position).length().max(0.2);
        c
    }

    pub(super) fn transform(&self) -> Transform {
        match self.fly {
            false => orbit_transform(self.focus, self.yaw, self.pitch, self.distance),
            true => fly_transform(self.position, self.yaw, self.pitch),
        }
    }

    /// Switches mode, keeping the view: fly starts at the orbit eye, orbit resumes around
    /// the point `distance` ahead.
    pub(super) fn toggle_mode(&mut self) {
        let forward = yaw_pitch_rotation(self.yaw, self.pitch) * Vec3::NEG_Z;
        self.position = self.transform().translation;
        self.focus = self.position + forward * self.distance;
        self.fly = !self.fly;
        self.dirty = true;
    }

    pub(super) fn cursor_moved(&mut self, p: Vec2) {
        let button = [MouseButton::Left, MouseButton::Right][self.fly as usize];
        if let Some(last) = self.cursor.replace(p)
            && self.buttons.contains(&button)
        {
            let d = (p - last) * RAD_PER_PIXEL;
            self.yaw -= d.x;
            self.pitch = (self.pitch - d.y).clamp(-PITCH_LIMIT, PITCH_LIMIT);
            self.dirty = true;
        }
    }

    pub(super) fn wheel(&mut self, lines: f32) {
        if !self.fly {
            self.distance = (self.distance * 0.9f32.powf(lines)).clamp(0.2, 500.0);
            self.dirty = true;
        }
    }

    pub(super) fn update(&mut self, dt_s: f32) {
        let held = |k: KeyCode| self.keys.contains(&k) as i32 as f32;
        let axis = |pos, neg| held(pos) - held(neg);
        let input = Vec3::new(
            axis(KeyCode::KeyD, KeyCode::KeyA),
            axis(KeyCode::KeyE, KeyCode::KeyQ),
            axis(KeyCode::KeyW, KeyCode::KeyS),
        );
        if self.fly && input != Vec3::ZERO {
            let fast = held(KeyCode::ShiftLeft) + held(KeyCode::ShiftRight) > 0.0;
            let speed = FLY_SPEED_M_S * if fast { 4.0 } else { 1.0 };
            self.position += fly_step(self.yaw, self.pitch, input, speed, dt_s);
            self.dirty = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbit_looks_at_focus_from_distance() {
        let focus = Vec3::new(1.0, 0.5, -2.0);
        let t = orbit_transform(focus, 0.7, -0.4, 5.0);
        assert!(((t.translation - focus).length() - 5.0).abs() < 1e-4);
        assert!((t.translation + t.forward() * 5.0 - focus).length() < 1e-4);
        // Negative pitch looks down, so the camera sits above the focus.
        assert!(t.translation.y > focus.y);
    }

    #[test]
    fn yaw_pitch_round_trip_and_look_target() {
        let cam = Transform::looking_at(Vec3::new(0.0, 4.0, 11.0), Vec3::Y, Vec3::Y);
        let (yaw, pitch) = yaw_pitch_from_forward(cam.forward());
        let back = fly_transform(cam.translation, yaw, pitch);
        assert!((back.forward() - cam.forward()).length() < 1e-5);
        assert!(
            (back.rotation * Vec3::X - cam.rotation * Vec3::X).length() < 1e-5,
            "roll"
        );
        // The forward ray meets y = 0 on the z axis.
        let target = look_target(&cam);
        assert!(target.y.abs() < 1e-4 && target.x.abs() < 1e-4, "{target}");
        // Looking up never meets the ground: the focus is 10 m ahead.
        let up = Transform::looking_at(Vec3::ZERO, Vec3::new(0.0, 1.0, -1.0), Vec3::Y);
        assert!((look_target(&up) - up.forward() * 10.0).length() < 1e-4);
    }

    #[test]
    fn fly_step_moves_along_view_and_world_up() {
        let d = fly_step(0.0, 0.0, Vec3::new(0.0, 0.0, 1.0), 2.0, 0.5);
        assert!((d - Vec3::new(0.0, 0.0, -1.0)).length() < 1e-5);
        let up = fly_step(1.0, 0.3, Vec3::Y, 1.0, 1.0);
        assert!((up - Vec3::Y).length() < 1e-5);
        assert_eq!(fly_step(0.0, 0.0, Vec3::ZERO, 1.0, 1.0), Vec3::ZERO);
    }
}
