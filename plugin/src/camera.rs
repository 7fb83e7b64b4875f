//! The camera component and the per-frame view it produces.
//!
//! Consumes a `Camera` (+ `GlobalTransform`) and the size of its viewport; produces an
//! `ExtractedView` (matrices, exposure, frustum, where it is drawn) that culling and the renderer
//! read. Every active camera is a view: [`crate::views`] extracts them all into `ExtractedViews`
//! and keeps the `ExtractedView` resource as the first one (the single-camera API).
//! Projection: reverse-Z with an infinite far plane (depth 1 at the near plane, → 0 at
//! infinity), which keeps Depth32Float precise from centimetres to kilometres.

use bevy_ecs::prelude::*;
use glam::{DVec3, Mat4, UVec2, Vec3, Vec4};
use serde::{Deserialize, Serialize};

use crate::shading;
use crate::transform::{GlobalTransform, Transform};

/// How linear radiance (nits) is scaled before tonemapping.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Exposure {
    /// Photographic exposure value at ISO 100: scale = 1 / (1.2 · 2^EV100).
    /// Sunny outdoor ≈ 15, indoor ≈ 7–9.
    Ev100(f32),
    /// A plain multiplier applied to radiance.
    Multiplier(f32),
}

impl Default for Exposure {
    fn default() -> Self {
        Exposure::Ev100(9.0)
    }
}

impl Exposure {
    /// The factor radiance (nits) is multiplied by before tonemapping.
    pub fn scale(&self) -> f32 {
        match *self {
            Exposure::Ev100(ev) => shading::exposure_from_ev100(ev),
            Exposure::Multiplier(m) => m,
        }
    }
}

/// A pixel rectangle inside a camera's target (origin top left).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct ViewportRect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl ViewportRect {
    pub fn new(x: u32, y: u32, width: u32, height: u32) -> Self {
        Self {
            x,
            y,
            width,
            height,
        }
    }

    /// The whole of a `size` target.
    pub fn full(size: UVec2) -> Self {
        Self::new(0, 0, size.x, size.y)
    }

    pub fn origin(&self) -> UVec2 {
        UVec2::new(self.x, self.y)
    }

    pub fn size(&self) -> UVec2 {
        UVec2::new(self.width, self.height)
    }
}

/// Where a camera's image goes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CameraTarget {
    /// The target the game passes to `Renderer::render_world` (its size is `ViewportSize`).
    #[default]
    Main,
    /// A `width × height` texture the renderer owns for this camera (the renderer's output
    /// format), readable with `Renderer::camera_texture`: picture-in-picture, reflection
    /// captures.
    Offscreen { width: u32, height: u32 },
}

/// A perspective camera looking along its transform's −Z. Every active camera is a view of
/// the frame (see [`crate::views`]).
#[derive(Component, Clone, Copy, Debug, PartialEq)]
#[require(Transform)]
pub struct Camera {
    /// Vertical field of view, radians, in (0, π).
    pub fov_y_rad: f32,
    /// Near plane, metres (> 0). There is no far plane.
    pub near_m: f32,
    pub exposure: Exposure,
    /// Inactive cameras are not rendered. The first active camera (by `order`, then entity)
    /// is also the `ExtractedView` resource.
    pub active: bool,
    /// The pixel rectangle of the target this camera draws into; None: the whole target. A
    /// rectangle reaching past the target is clamped (with a warning); one starting outside
    /// it leaves the camera out (with an error).
    pub viewport: Option<ViewportRect>,
    /// Draw order among the frame's cameras (lower first; ties by entity). A later camera on
    /// the same target draws over an earlier one inside its viewport and keeps the rest.
    pub order: i32,
    /// The render mode of this camera's view; None: the renderer's (`Renderer::set_mode`).
    pub mode: Option<crate::render::RenderMode>,
    pub target: CameraTarget,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            fov_y_rad: 60f32.to_radians(),
            near_m: 0.1,
            exposure: Exposure::default(),
            active: true,
            viewport: None,
            order: 0,
            mode: None,
            target: CameraTarget::Main,
        }
    }
}

impl Camera {
    pub fn validate(&self) -> Result<(), String> {
        if !(self.fov_y_rad.is_finite()
            && self.fov_y_rad > 0.0
            && self.fov_y_rad < std::f32::consts::PI)
        {
            return Err(format!(
                "fov_y must be in (0°, 180°), got {} rad",
                self.fov_y_rad
            ));
        }
        if !(self.near_m.is_finite() && self.near_m > 0.0) {
            return Err(format!(
                "near must be finite and > 0 m, got {}",
                self.near_m
            ));
        }
        let s = self.exposure.scale();
        if !(s.is_finite() && s > 0.0) {
            return Err(format!(
                "exposure must give a finite positive scale, got {s}"
            ));
        }
        if let CameraTarget::Offscreen { width, height } = self.target
            && (width == 0 || height == 0 || width > 8192 || height > 8192)
        {
            return Err(format!(
                "an offscreen camera target must be 1..=8192 px on each side, got {width}×{height}"
            ));
        }
        Ok(())
    }
}

/// Size in pixels of the target the renderer draws into; the game sets it on resize.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ViewportSize(pub UVec2);

impl Default for ViewportSize {
    fn default() -> Self {
        Self(UVec2::new(1280, 720))
    }
}

/// A plane `n·p + d ≥ 0` on the inside.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Plane(pub Vec4);

impl Plane {
    pub fn signed_distance(&self, p: Vec3) -> f32 {
        self.0.truncate().dot(p) + self.0.w
    }
}

/// One view of the frame (plain data for culling and the renderer).
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct ExtractedView {
    pub clip_from_world: Mat4,
    pub clip_from_view: Mat4,
    pub view_from_world: Mat4,
    pub world_from_view: Mat4,
    /// Camera position, metres, world space, in f64 (the renderer rebases around it; the f32
    /// matrices above are only precise near the world origin).
    pub position: DVec3,
    pub exposure: f32,
    pub fov_y_rad: f32,
    pub near_m: f32,
    /// Size of the view, pixels (its viewport's size).
    pub viewport: UVec2,
    /// Top-left corner of the viewport in its target, pixels.
    pub viewport_origin: UVec2,
    /// The camera entity (`Entity::PLACEHOLDER` for views not made from a camera).
    pub entity: Entity,
    /// `Camera::order`.
    pub order: i32,
    /// `Camera::mode` (None: the renderer's mode).
    pub mode: Option<crate::render::RenderMode>,
    pub target: CameraTarget,
    /// Left, right, bottom, top, near (no far plane), inside ≥ 0, normalised.
    pub frustum: [Plane; 5],
    /// False until a valid active camera exists.
    pub valid: bool,
}

impl Default for ExtractedView {
    fn default() -> Self {
        Self::new(
            &Camera::default(),
            &GlobalTransform::default(),
            UVec2::new(1, 1),
        )
    }
}

impl ExtractedView {
    pub fn new(camera: &Camera, transform: &GlobalTransform, viewport: UVec2) -> Self {
        let aspect = viewport.x.max(1) as f32 / viewport.y.max(1) as f32;
        let clip_from_view =
            perspective_infinite_reverse_rh(camera.fov_y_rad, aspect, camera.near_m);
        // Cameras ignore scale: rebuild an orthonormal world_from_view.
        let (_, rotation, translation) = transform.0.to_scale_rotation_translation();
        let world_from_view = Mat4::from_rotation_translation(rotation.normalize(), translation);
        let view_from_world = world_from_view.inverse();
        let clip_from_world = clip_from_view * view_from_world;
        Self {
            clip_from_world,
            clip_from_view,
            view_from_world,
            world_from_view,
            position: translation.as_dvec3(),
            exposure: camera.exposure.scale(),
            fov_y_rad: camera.fov_y_rad,
            near_m: camera.near_m,
            viewport,
            viewport_origin: UVec2::ZERO,
            entity: Entity::PLACEHOLDER,
            order: camera.order,
            mode: camera.mode,
            target: camera.target,
            frustum: frustum_planes(&clip_from_world),
            valid: true,
        }
    }

    /// The camera position in f32 (precise near the world origin only).
    pub fn position_f32(&self) -> Vec3 {
        self.position.as_vec3()
    }

    /// The same view with world coordinates measured from `origin` (camera-relative
    /// rendering): the camera sits at `position − origin`, computed in f64, and the matrices are
    /// rebuilt from the rotation and that small offset, so they hold no large translation whose
    /// f32 products would cancel on the GPU.
    pub fn rebased(&self, origin: DVec3) -> ExtractedView {
        let offset = (self.position - origin).as_vec3();
        let mut world_from_view = self.world_from_view;
        world_from_view.w_axis = offset.extend(1.0);
        let view_from_world = world_from_view.inverse();
        let clip_from_world = self.clip_from_view * view_from_world;
        ExtractedView {
            clip_from_world,
            view_from_world,
            world_from_view,
            position: offset.as_dvec3(),
            frustum: frustum_planes(&clip_from_world),
            ..self.clone()
        }
    }

    /// Is a sphere at least partly inside the view frustum?
    pub fn sphere_visible(&self, center: Vec3, radius: f32) -> bool {
        self.frustum
            .iter()
            .all(|p| p.signed_distance(center) >= -radius)
    }
}

/// Right-handed perspective with reverse Z and no far plane: view-space z = −near maps to
/// depth 1, z → −∞ to depth 0.
pub fn perspective_infinite_reverse_rh(fov_y_rad: f32, aspect: f32, near: f32) -> Mat4 {
    let f = 1.0 / (0.5 * fov_y_rad).tan();
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 0.0, -1.0),
        Vec4::new(0.0, 0.0, near, 0.0),
    )
}

/// Frustum planes of a reverse-Z infinite projection (Gribb–Hartmann on the rows).
fn frustum_planes(clip_from_world: &Mat4) -> [Plane; 5] {
    let m = clip_from_world.transpose();
    let (r0, r1, r2, r3) = (m.x_axis, m.y_axis, m.z_axis, m.w_axis);
    let norm = |v: Vec4| {
        let l = v.truncate().length();
        Plane(if l > 0.0 { v / l } else { v })
    };
    // Reverse-Z: near plane is z_clip ≤ w_clip, i.e. (r3 − r2)·p ≥ 0.
    [
        norm(r3 + r0),
        norm(r3 - r0),
        norm(r3 + r1),
        norm(r3 - r1),
        norm(r3 - r2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frustum_contains_points_in_front_only() {
        let cam = Camera::default();
        let t = GlobalTransform(
            Transform::looking_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y).to_affine(),
        );
        let v = ExtractedView::new(&cam, &t, UVec2::new(16, 9));
        assert!(v.sphere_visible(Vec3::ZERO, 0.1));
        assert!(v.sphere_visible(Vec3::new(0.0, 0.0, -1e5), 0.1));
        assert!(!v.sphere_visible(Vec3::new(0.0, 0.0, 10.0), 1.0));
        assert!(!v.sphere_visible(Vec3::new(100.0, 0.0, 0.0), 1.0));
        assert!(v.sphere_visible(Vec3::new(0.0, 0.0, 10.0), 6.0));
    }

    #[test]
    fn reverse_z_maps_near_to_one() {
        let cam = Camera::default();
        let v = ExtractedView::new(&cam, &GlobalTransform::default(), UVec2::new(1, 1));
        let p = v.clip_from_world * Vec4::new(0.0, 0.0, -cam.near_m, 1.0);
        assert!((p.z / p.w - 1.0).abs() < 1e-6);
        let far = v.clip_from_world * Vec4::new(0.0, 0.0, -1e6, 1.0);
        assert!(far.z / far.w > 0.0 && far.z / far.w < 1e-6);
    }
}
