//! The CPU-typed light of one frame: what `cull_and_collect_lights` extracts and every CPU
//! consumer (shadows, the inspector, the renderer's packing) reads.
//!
//! Consumes nothing (plain data); produces [`ExtractedLight`] and the last guard
//! [`sanitize_light`] / [`sanitize_frame_lights`]. Invariants after sanitizing: position,
//! direction, range, radius and angles are finite; directions of directional and spot lights are
//! unit length; intensities are in `[0, MAX_INTENSITY]`; `range_m > 0` for point and spot lights
//! (an unbounded light has `unbounded` set and its finite culling radius in `range_m`); a spot's
//! outer angle is at least what f32 resolves (`shading::MIN_SPOT_ANGLE_RAD`). Why: the GPU
//! layout (`render::gpu_types::GpuLight`, cosines, flags, camera-relative f32 positions) is made
//! only by the renderer's prepare step; the ECS side speaks metres, radians and an enum, so no
//! CPU code decodes a GPU struct again (e.g. the cone from `acos(cos_outer)`).

use bevy_ecs::entity::Entity;
use glam::{DVec3, Vec3};

use crate::shading;
use crate::shading::sanitize::{MAX_INTENSITY, max_spot_cos_outer};

/// What kind of light, with a spot's cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ExtractedLightKind {
    Directional,
    Point,
    Spot {
        /// Half-angle where the falloff starts, radians. For a `SpotMode::Hard` spot this is
        /// the outer angle as the user set it (no falloff).
        inner_angle_rad: f32,
        /// Half-angle of the cone, radians (widened to `MIN_SPOT_ANGLE_RAD` when narrower).
        outer_angle_rad: f32,
        /// `SpotMode::Hard`: a binary cone edge.
        hard: bool,
    },
    /// A one-sided rectangle (`RectLight`) centred on `position`, emitting along `direction`.
    Rect {
        half_width_m: f32,
        half_height_m: f32,
        /// Unit local X of the light (the width's axis), perpendicular to `direction`.
        tangent: Vec3,
    },
    /// A one-sided disk (`DiskLight`) centred on `position`, emitting along `direction`.
    Disk {
        radius_m: f32,
        /// Unit local X of the light, perpendicular to `direction`.
        tangent: Vec3,
    },
}

/// One light of `FrameLights`, in world space and physical units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractedLight {
    pub kind: ExtractedLightKind,
    /// World position, metres (f64; zero for directional lights).
    pub position: DVec3,
    /// Unit direction the light travels (spot axis; for directional lights, from the sun);
    /// zero for point lights.
    pub direction: Vec3,
    /// Range, metres: the window reaches 0 here. With `unbounded`, the finite culling radius
    /// (`shading::unbounded_cull_radius_m`). Zero for directional lights.
    pub range_m: f32,
    /// The light has no range window (pure inverse-square).
    pub unbounded: bool,
    /// Linear colour × intensity (after IES normalisation): candela for point and spot
    /// lights, lux for directional ones.
    pub intensity: Vec3,
    /// Source radius, metres (zero for directional lights).
    pub radius_m: f32,
    /// Index of the light's record in `FrameShaping::shapes` (cookie, IES), if shaped.
    pub shaping: Option<u32>,
}

impl ExtractedLight {
    /// A directional light of `illuminance` (colour × lux) travelling along `direction`.
    pub fn directional(direction: Vec3, illuminance: Vec3) -> Self {
        Self {
            kind: ExtractedLightKind::Directional,
            position: DVec3::ZERO,
            direction,
            range_m: 0.0,
            unbounded: false,
            intensity: illuminance,
            radius_m: 0.0,
            shaping: None,
        }
    }

    /// A point light of `intensity` (colour × cd).
    pub fn point(position: DVec3, range_m: f32, intensity: Vec3, radius_m: f32) -> Self {
        Self {
            kind: ExtractedLightKind::Point,
            position,
            direction: Vec3::ZERO,
            range_m,
            unbounded: false,
            intensity,
            radius_m,
            shaping: None,
        }
    }

    pub fn is_directional(&self) -> bool {
        self.kind == ExtractedLightKind::Directional
    }

    /// A rectangle or disk light (`light::area`).
    pub fn is_area(&self) -> bool {
        matches!(
            self.kind,
            ExtractedLightKind::Rect { .. } | ExtractedLightKind::Disk { .. }
        )
    }

    /// An area light's emitter (`shading::area`), at its f32 world position.
    pub fn area_geometry(&self) -> Option<shading::area::AreaGeometry> {
        let (half_size, tangent, disk) = match self.kind {
            ExtractedLightKind::Rect {
                half_width_m,
                half_height_m,
                tangent,
            } => (glam::Vec2::new(half_width_m, half_height_m), tangent, false),
            ExtractedLightKind::Disk { radius_m, tangent } => {
                (glam::Vec2::splat(radius_m), tangent, true)
            }
            _ => return None,
        };
        Some(shading::area::AreaGeometry {
            center: self.position.as_vec3(),
            normal: self.direction,
            tangent,
            half_size,
            disk,
        })
    }

    /// Half-diagonal (rectangle) or radius (disk) of an area light, metres; 0 otherwise.
    pub fn area_extent_m(&self) -> f32 {
        match self.kind {
            ExtractedLightKind::Rect {
                half_width_m,
                half_height_m,
                ..
            } => half_width_m.hypot(half_height_m),
            ExtractedLightKind::Disk { radius_m, .. } => radius_m,
            _ => 0.0,
        }
    }

    /// Emitting area of an area light, m² (0 otherwise).
    pub fn area_m2(&self) -> f32 {
        match self.kind {
            ExtractedLightKind::Rect {
                half_width_m,
                half_height_m,
                ..
            } => 4.0 * half_width_m * half_height_m,
            ExtractedLightKind::Disk { radius_m, .. } => std::f32::consts::PI * radius_m * radius_m,
            _ => 0.0,
        }
    }

    /// The spot cone `(inner, outer)` half-angles in radians, for spot lights.
    pub fn spot_angles_rad(&self) -> Option<(f32, f32)> {
        match self.kind {
            ExtractedLightKind::Spot {
                inner_angle_rad,
                outer_angle_rad,
                ..
            } => Some((inner_angle_rad, outer_angle_rad)),
            _ => None,
        }
    }

    /// Position as f32 (world space; for CPU tests near the origin, e.g. shadow reach).
    pub fn position_f32(&self) -> Vec3 {
        self.position.as_vec3()
    }
}

/// Makes one light safe for the shaders, or `None` when it cannot be: non-finite positions,
/// directions, ranges or angles (a NaN transform, a zero quaternion) drop the light;
/// intensities are capped at [`MAX_INTENSITY`]; directions are renormalised; spot cones
/// narrower than f32 resolves are widened to `shading::MIN_SPOT_ANGLE_RAD`; an infinite range
/// becomes `unbounded` plus its finite culling radius. Validation refuses bad component values
/// earlier; this catches what validation cannot see (transforms, products such as colour ×
/// intensity that overflow).
pub fn sanitize_light(mut l: ExtractedLight) -> Option<ExtractedLight> {
    if l.intensity.is_nan() {
        return None;
    }
    l.intensity = l.intensity.clamp(Vec3::ZERO, Vec3::splat(MAX_INTENSITY));
    let needs_dir = !matches!(l.kind, ExtractedLightKind::Point);
    if needs_dir {
        let d = shading::normalize_or(l.direction, Vec3::ZERO);
        if d == Vec3::ZERO {
            return None;
        }
        l.direction = d;
    }
    if !l.is_directional() {
        if !l.position.is_finite() || l.range_m.is_nan() || l.range_m <= 0.0 {
            return None;
        }
        if !l.radius_m.is_finite() {
            return None;
        }
        // An unbounded light (range +∞): no window on the GPU and, for culling, the finite
        // radius where its brightest channel falls to the cut-off illuminance.
        if l.range_m == f32::INFINITY {
            // An area light's intensity is a luminance: its peak intensity is L·A (cd).
            let peak = if l.is_area() {
                l.intensity.max_element() * l.area_m2()
            } else {
                l.intensity.max_element()
            };
            l.range_m = shading::unbounded_cull_radius_m(peak);
            l.unbounded = true;
        }
    }
    if let ExtractedLightKind::Rect { tangent, .. } | ExtractedLightKind::Disk { tangent, .. } =
        l.kind
    {
        let sizes_ok = l.area_extent_m().is_finite() && l.area_m2() > 0.0;
        if !(tangent.is_finite() && tangent.length_squared() > 0.5 && sizes_ok) {
            return None;
        }
    }
    if let ExtractedLightKind::Spot {
        inner_angle_rad,
        outer_angle_rad,
        hard,
    } = l.kind
    {
        if !(inner_angle_rad.cos().is_finite() && outer_angle_rad.cos().is_finite()) {
            return None;
        }
        // The GPU compares cosines: an outer cosine above what f32 resolves is lowered to
        // that of the narrowest cone (`shading::spot_cone_cosines`).
        let outer_angle_rad = if outer_angle_rad.cos() > max_spot_cos_outer() {
            shading::MIN_SPOT_ANGLE_RAD
        } else {
            outer_angle_rad
        };
        l.kind = ExtractedLightKind::Spot {
            inner_angle_rad,
            outer_angle_rad,
            hard,
        };
    }
    Some(l)
}

/// Applies [`sanitize_light`] to a frame's list, keeping `entities` aligned; returns how many
/// lights were dropped.
pub fn sanitize_frame_lights(lights: &mut Vec<ExtractedLight>, entities: &mut Vec<Entity>) -> u32 {
    debug_assert_eq!(lights.len(), entities.len());
    let mut dropped = 0;
    let mut keep = 0;
    for i in 0..lights.len() {
        match sanitize_light(lights[i]) {
            Some(l) => {
                lights[keep] = l;
                if i < entities.len() {
                    entities[keep] = entities[i];
                }
                keep += 1;
            }
            None => dropped += 1,
        }
    }
    lights.truncate(keep);
    entities.truncate(keep.min(entities.len()));
    dropped
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point() -> ExtractedLight {
        ExtractedLight::point(DVec3::new(0.0, 1.0, 0.0), 5.0, Vec3::ONE, 0.0)
    }

    #[test]
    fn nonfinite_lights_are_dropped_and_entities_stay_aligned() {
        let mut nan = point();
        nan.position.x = f64::NAN;
        let mut sun = ExtractedLight::directional(Vec3::ZERO, Vec3::new(f32::INFINITY, 1.0, 1.0));
        let mut lights = vec![point(), nan, sun, point()];
        let mut entities: Vec<Entity> = (1..=4)
            .map(Entity::from_raw_u32)
            .map(Option::unwrap)
            .collect();
        let dropped = sanitize_frame_lights(&mut lights, &mut entities);
        assert_eq!(dropped, 2);
        assert_eq!(lights.len(), 2);
        assert_eq!(
            entities,
            vec![
                Entity::from_raw_u32(1).unwrap(),
                Entity::from_raw_u32(4).unwrap()
            ]
        );
        sun.direction = Vec3::new(0.0, -2.0, 0.0);
        let s = sanitize_light(sun).unwrap();
        assert_eq!(s.intensity.x, MAX_INTENSITY);
        assert_eq!(s.direction, Vec3::NEG_Y);
    }

    /// An infinite range never leaves extraction: it becomes the flag plus the finite culling
    /// radius of the brightest channel (after the intensity cap).
    #[test]
    fn infinite_range_becomes_unbounded_and_a_finite_radius() {
        let mut l = point();
        l.range_m = f32::INFINITY;
        l.intensity = Vec3::new(40.0, 90.0, 10.0);
        let s = sanitize_light(l).unwrap();
        assert!(s.unbounded);
        assert_eq!(s.range_m, shading::unbounded_cull_radius_m(90.0));
        assert!((s.range_m - 300.0).abs() < 1e-3, "{}", s.range_m);
        l.intensity = Vec3::splat(f32::INFINITY);
        let s = sanitize_light(l).unwrap();
        assert!(
            s.range_m.is_finite() && (s.range_m * s.range_m).is_finite(),
            "{}",
            s.range_m
        );
        let s = sanitize_light(point()).unwrap();
        assert_eq!((s.range_m, s.unbounded), (5.0, false));
        l.range_m = f32::NEG_INFINITY;
        assert!(sanitize_light(l).is_none());
    }

    #[test]
    fn narrow_spot_cones_are_widened_to_what_f32_resolves() {
        let spot = ExtractedLight {
            kind: ExtractedLightKind::Spot {
                inner_angle_rad: 0.0,
                outer_angle_rad: 0.001f32.to_radians(),
                hard: false,
            },
            direction: Vec3::NEG_Y,
            ..point()
        };
        assert_eq!(
            0.001f32.to_radians().cos(),
            1.0,
            "f32 rounds cos 0.001° to 1"
        );
        let s = sanitize_light(spot).unwrap();
        let (_, outer) = s.spot_angles_rad().unwrap();
        assert_eq!(outer, shading::MIN_SPOT_ANGLE_RAD);
        assert!(outer.cos() < 1.0);
        // A wide cone is left exactly as it was (the shadows read this angle).
        let wide = ExtractedLight {
            kind: ExtractedLightKind::Spot {
                inner_angle_rad: 0.3,
                outer_angle_rad: 0.7,
                hard: false,
            },
            ..spot
        };
        assert_eq!(
            sanitize_light(wide).unwrap().spot_angles_rad(),
            Some((0.3, 0.7))
        );
        let mut bad = wide;
        bad.kind = ExtractedLightKind::Spot {
            inner_angle_rad: f32::INFINITY,
            outer_angle_rad: 0.7,
            hard: false,
        };
        assert!(sanitize_light(bad).is_none());
    }
}
