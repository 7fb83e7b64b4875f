//! The CPU decisions of the shadow-volume pass (pure): z-pass or z-fail per caster and light,
//! and the light's screen scissor.
//!
//! Consumes camera-relative geometry (the renderer's rebased frame: the camera near the
//! origin, f32): the caster's world box, the light, the eye and its near-plane radius;
//! produces a [`Method`] and a scissor rectangle. Invariants: [`choose_method`] returns
//! `ZFail` whenever any point of the camera's near rectangle may lie inside the caster's
//! infinite shadow volume (conservative; `ZPass` is then provably correct); the scissor
//! contains every pixel the light can reach (its range sphere), or is the whole target.
//! Why: z-pass (Heidmann 1991) needs no caps and counts correctly only when the near plane
//! is outside every volume; z-fail (Everitt & Kilgard 2002) is correct everywhere but draws
//! both caps and fills more. Doom 3 BFG makes the same choice per caster and light: the
//! occluder bounds extruded from the light, expanded by the near distance, against the eye.

use glam::{Mat4, Vec3, Vec4};

/// How one caster's volume is counted in the stencil.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// Count the volume faces in front of the surface (no caps).
    ZPass,
    /// Count the volume faces behind the surface (light and dark caps).
    ZFail,
}

/// Where a light's shadow rays go, camera-relative.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightGeometry {
    /// Light travelling along `direction` (unit): rays to it go along −direction forever.
    Directional { direction: Vec3 },
    /// A point (point and spot lights).
    Point { position: Vec3 },
}

/// Distance from the eye to the near rectangle's corners: every near-plane point is within
/// it (the sphere Doom 3 BFG expands the occluder bounds by).
pub fn near_radius(fov_y_rad: f32, aspect: f32, near_m: f32) -> f32 {
    let ty = (0.5 * fov_y_rad).tan();
    let tx = ty * aspect;
    near_m * (1.0 + tx * tx + ty * ty).sqrt()
}

/// Does the segment `origin + t·dir`, `t ∈ [0, t_max]`, meet the box (slab test)?
fn segment_hits_box(origin: Vec3, dir: Vec3, t_max: f32, lo: Vec3, hi: Vec3) -> bool {
    let (mut t0, mut t1) = (0.0f32, t_max);
    for i in 0..3 {
        if dir[i].abs() < 1e-30 {
            if origin[i] < lo[i] || origin[i] > hi[i] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[i] - origin[i]) / dir[i], (hi[i] - origin[i]) / dir[i]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// z-pass or z-fail for a caster whose world box is `(lo, hi)`: a point X is in the
/// caster's shadow volume only if the ray from X toward the light meets the box; every
/// near-plane point is within `near_radius` of `eye`, and a ray from such a point meets the
/// box only if the parallel ray from the eye meets the box grown by `near_radius` (the two
/// rays stay within that distance of each other up to the light). So when the eye's ray to
/// the light misses the grown box, the near plane is outside the volume and z-pass is exact.
/// Non-finite input chooses z-fail (correct in every case).
pub fn choose_method(
    caster: (Vec3, Vec3),
    light: LightGeometry,
    eye: Vec3,
    near_radius: f32,
) -> Method {
    let grow = Vec3::splat(near_radius.max(0.0) * 1.01 + 1e-6);
    let (lo, hi) = (caster.0 - grow, caster.1 + grow);
    let (dir, t_max) = match light {
        LightGeometry::Directional { direction } => (-direction, f32::INFINITY),
        LightGeometry::Point { position } => (position - eye, 1.0),
    };
    if !(lo.is_finite() && hi.is_finite() && dir.is_finite() && eye.is_finite()) {
        return Method::ZFail;
    }
    if segment_hits_box(eye, dir, t_max, lo, hi) {
        Method::ZFail
    } else {
        Method::ZPass
    }
}

/// A scissor rectangle, pixels of the target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Scissor {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

/// The pixels a light of reach `range` at `position` (camera-relative) can light on a
/// `size` target seen through `clip_from_world`: the projection of the range sphere's box,
/// the whole target when the box reaches behind the near plane or the light is unbounded
/// (`range` infinite, directional lights: pass `None`). `None` when the box is off-screen.
pub fn light_scissor(
    clip_from_world: &Mat4,
    size: (u32, u32),
    sphere: Option<(Vec3, f32)>,
) -> Option<Scissor> {
    let full = Scissor {
        x: 0,
        y: 0,
        width: size.0,
        height: size.1,
    };
    if size.0 == 0 || size.1 == 0 {
        return None;
    }
    let Some((center, range)) = sphere.filter(|(c, r)| c.is_finite() && r.is_finite()) else {
        return Some(full);
    };
    let (mut lo, mut hi) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::NEG_INFINITY);
    for corner in 0..8 {
        let s = Vec3::new(
            if corner & 1 == 0 { -1.0 } else { 1.0 },
            if corner & 2 == 0 { -1.0 } else { 1.0 },
            if corner & 4 == 0 { -1.0 } else { 1.0 },
        );
        let clip = *clip_from_world * Vec4::from((center + s * range, 1.0));
        // Reverse-Z infinite: w is the distance in front of the eye; z > w is before the
        // near plane. A corner there could project anywhere: the whole target.
        if clip.w <= 0.0 || clip.z > clip.w {
            return Some(full);
        }
        let ndc = glam::Vec2::new(clip.x, clip.y) / clip.w;
        lo = lo.min(ndc);
        hi = hi.max(ndc);
    }
    // NDC → pixels (y down), one pixel of margin for rasterization at the border.
    let to_px = |x: f32, y: f32| {
        (
            (x * 0.5 + 0.5) * size.0 as f32,
            (0.5 - y * 0.5) * size.1 as f32,
        )
    };
    let (x0, y1) = to_px(lo.x, lo.y);
    let (x1, y0) = to_px(hi.x, hi.y);
    let clamp = |v: f32, max: u32| (v.max(0.0) as u32).min(max);
    let (x0, x1) = (clamp(x0 - 1.0, size.0), clamp(x1.ceil() + 1.0, size.0));
    let (y0, y1) = (clamp(y0 - 1.0, size.1), clamp(y1.ceil() + 1.0, size.1));
    (x1 > x0 && y1 > y0).then_some(Scissor {
        x: x0,
        y: y0,
        width: x1 - x0,
        height: y1 - y0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::perspective_infinite_reverse_rh;

    const BOX: (Vec3, Vec3) = (Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0));
    const SUN: LightGeometry = LightGeometry::Directional {
        direction: Vec3::NEG_Y,
    };

    #[test]
    fn an_eye_beside_the_volume_takes_z_pass() {
        assert_eq!(
            choose_method(BOX, SUN, Vec3::new(4.0, 1.0, 0.0), 0.1),
            Method::ZPass
        );
        // Above the caster, toward the light: outside the volume too.
        assert_eq!(
            choose_method(BOX, SUN, Vec3::new(0.0, 5.0, 0.0), 0.1),
            Method::ZPass
        );
    }

    #[test]
    fn an_eye_in_the_shadow_or_inside_the_caster_takes_z_fail() {
        for eye in [Vec3::new(0.0, -3.0, 0.0), Vec3::new(0.2, 1.0, 0.3)] {
            assert_eq!(choose_method(BOX, SUN, eye, 0.1), Method::ZFail, "{eye}");
        }
    }

    /// Just outside the volume, but the near plane (radius 0.3) may reach into it.
    #[test]
    fn the_near_plane_radius_grows_the_box() {
        let eye = Vec3::new(1.2, -3.0, 0.0);
        assert_eq!(choose_method(BOX, SUN, eye, 0.1), Method::ZPass);
        assert_eq!(choose_method(BOX, SUN, eye, 0.3), Method::ZFail);
    }

    #[test]
    fn point_lights_extrude_from_the_light_and_only_beyond_the_caster() {
        let light = LightGeometry::Point {
            position: Vec3::new(0.0, 4.0, 0.0),
        };
        // Between the light and the caster: not in its shadow.
        assert_eq!(
            choose_method(BOX, light, Vec3::new(0.0, 3.0, 0.0), 0.1),
            Method::ZPass
        );
        // Below it, and off to the side where the diverging volume still reaches.
        for eye in [Vec3::new(0.0, -2.0, 0.0), Vec3::new(2.5, -6.0, 0.0)] {
            assert_eq!(choose_method(BOX, light, eye, 0.1), Method::ZFail, "{eye}");
        }
        assert_eq!(
            choose_method(BOX, light, Vec3::new(6.0, -6.0, 0.0), 0.1),
            Method::ZPass
        );
        // The light inside the caster: everything may be in its volume.
        let inside = LightGeometry::Point {
            position: Vec3::new(0.0, 1.0, 0.0),
        };
        assert_eq!(
            choose_method(BOX, inside, Vec3::new(0.0, 1.0, 9.0), 0.1),
            Method::ZFail
        );
    }

    #[test]
    fn non_finite_input_takes_z_fail() {
        let bad = (Vec3::splat(f32::NAN), Vec3::ONE);
        assert_eq!(choose_method(bad, SUN, Vec3::ZERO, 0.1), Method::ZFail);
    }

    #[test]
    fn near_radius_reaches_the_near_rectangle_corners() {
        let r = near_radius(90f32.to_radians(), 1.0, 0.1);
        assert!((r - 0.1 * 3f32.sqrt()).abs() < 1e-6, "{r}");
    }

    fn view() -> Mat4 {
        let proj = perspective_infinite_reverse_rh(60f32.to_radians(), 2.0, 0.1);
        // The eye at z = 5 looking down −z.
        proj * Mat4::from_translation(Vec3::new(0.0, 0.0, -5.0))
    }

    #[test]
    fn scissor_bounds_the_range_sphere_and_falls_back_to_the_target() {
        let size = (200, 100);
        let full = Scissor {
            x: 0,
            y: 0,
            width: 200,
            height: 100,
        };
        assert_eq!(light_scissor(&view(), size, None), Some(full));
        // A small sphere at the centre of the view: a small rectangle around the centre.
        let s = light_scissor(&view(), size, Some((Vec3::ZERO, 0.5))).unwrap();
        assert!(s.width < 60 && s.height < 60, "{s:?}");
        assert!(s.x < 100 && s.x + s.width > 100 && s.y < 50 && s.y + s.height > 50);
        // The eye inside the sphere: the whole target.
        assert_eq!(
            light_scissor(&view(), size, Some((Vec3::new(0.0, 0.0, 5.0), 1.0))),
            Some(full)
        );
        // Far off to the side: nothing to draw.
        assert_eq!(
            light_scissor(&view(), size, Some((Vec3::new(100.0, 0.0, 0.0), 1.0))),
            None
        );
    }
}
