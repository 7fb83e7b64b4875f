//! Area lights: `RectLight` and `DiskLight`, one-sided Lambertian emitters with a size.
//!
//! Consumes nothing (components a game or a RON scene puts on entities); produces their
//! validation, their [`AreaIntensity`] → luminance conversion and [`extract_area`], the
//! CPU-typed `ExtractedLight` the frame carries. Invariants: the emitter lies in the entity's
//! local XY plane, centred on its translation, and emits along its local −Z (like a spot's
//! axis), from one side only; the transform's scale is ignored (the size is the component's).
//! Why: area lights are shaded with linearly transformed cosines (`shading::area`), whose
//! inputs are the emitter's corners and its uniform luminance, so the component stores a
//! luminance and everything else is geometry.
//!
//! Units: a one-sided Lambertian emitter of luminance L (nits) and area A (m²) emits
//! Φ = π·L·A lumens, so `AreaIntensity::Lumens(Φ)` is L = Φ / (π·A).

use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{ExtractedLight, ExtractedLightKind, LightBounds, LightError, check_color};
use crate::transform::{GlobalTransform, Transform};

/// How bright an area light is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum AreaIntensity {
    /// Total luminous power, lumens, leaving the emitting side: L = Φ / (π·A).
    Lumens(f32),
    /// Luminance of the emitting surface, nits (cd/m²), the same in every direction.
    Nits(f32),
}

impl AreaIntensity {
    /// Luminance in nits of an emitter of `area_m2` (a zero area gives 0 for `Lumens`).
    pub fn nits(&self, area_m2: f32) -> f32 {
        match *self {
            AreaIntensity::Lumens(lm) if area_m2 > 0.0 => lm / (std::f32::consts::PI * area_m2),
            AreaIntensity::Lumens(_) => 0.0,
            AreaIntensity::Nits(l) => l,
        }
    }
    pub fn value(&self) -> f32 {
        match *self {
            AreaIntensity::Lumens(v) | AreaIntensity::Nits(v) => v,
        }
    }
}

/// A rectangle of `width_m` (along local X) × `height_m` (along local Y) centred on the
/// entity, emitting along local −Z from one side. `range_m` windows it like a point light's
/// range, on the distance to the nearest point of the rectangle: exactly 0 at `range_m` from
/// it (`f32::INFINITY`: unbounded). Unshadowed for now (a `ShadowSettings` on it is ignored
/// with a warning); ray-traced area shadows come with issue #18's ray-traced path.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(Transform, LightBounds)]
#[serde(default, deny_unknown_fields)]
pub struct RectLight {
    pub color: Vec3,
    pub intensity: AreaIntensity,
    pub width_m: f32,
    pub height_m: f32,
    pub range_m: f32,
}

impl Default for RectLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity: AreaIntensity::Lumens(2000.0),
            width_m: 1.0,
            height_m: 0.5,
            range_m: 10.0,
        }
    }
}

/// A disk of `radius_m` in the entity's local XY plane, emitting along local −Z from one
/// side; otherwise as [`RectLight`].
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(Transform, LightBounds)]
#[serde(default, deny_unknown_fields)]
pub struct DiskLight {
    pub color: Vec3,
    pub intensity: AreaIntensity,
    pub radius_m: f32,
    pub range_m: f32,
}

impl Default for DiskLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity: AreaIntensity::Lumens(2000.0),
            radius_m: 0.3,
            range_m: 10.0,
        }
    }
}

fn err(field: &'static str, reason: String) -> LightError {
    LightError { field, reason }
}

fn check_size(field: &'static str, v: f32) -> Result<(), LightError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(err(field, format!("must be finite and > 0 m, got {v}")));
    }
    Ok(())
}

fn check_area_intensity(i: &AreaIntensity) -> Result<(), LightError> {
    let (v, unit) = match i {
        AreaIntensity::Lumens(v) => (*v, "lm"),
        AreaIntensity::Nits(v) => (*v, "nits"),
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(err(
            "intensity",
            format!("must be finite and ≥ 0 {unit}, got {v}"),
        ));
    }
    Ok(())
}

fn check_area_range(v: f32) -> Result<(), LightError> {
    if v == f32::INFINITY || (v.is_finite() && v > 0.0) {
        return Ok(());
    }
    Err(err(
        "range_m",
        format!("must be > 0 m (or inf for an unbounded light), got {v}"),
    ))
}

impl RectLight {
    pub fn area_m2(&self) -> f32 {
        self.width_m * self.height_m
    }
    pub fn luminance_nits(&self) -> f32 {
        self.intensity.nits(self.area_m2())
    }
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_area_intensity(&self.intensity)?;
        check_size("width_m", self.width_m)?;
        check_size("height_m", self.height_m)?;
        check_area_range(self.range_m)
    }
}

impl DiskLight {
    pub fn area_m2(&self) -> f32 {
        std::f32::consts::PI * self.radius_m * self.radius_m
    }
    pub fn luminance_nits(&self) -> f32 {
        self.intensity.nits(self.area_m2())
    }
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_area_intensity(&self.intensity)?;
        check_size("radius_m", self.radius_m)?;
        check_area_range(self.range_m)
    }
}

/// The world-space frame of an area light: its emission normal (local −Z) and its unit
/// local X, orthogonalised against the normal (a degenerate transform gives `None`).
pub fn area_frame(transform: &GlobalTransform) -> Option<(Vec3, Vec3)> {
    let normal = transform.forward();
    let x = transform.0.transform_vector3(Vec3::X);
    let x = (x - normal * x.dot(normal)).normalize_or_zero();
    if x == Vec3::ZERO || !normal.is_finite() {
        return None;
    }
    Some((normal, x))
}

/// What the frame carries of an area light: centre, emission normal, the rectangle's half
/// sizes (a disk: its radius twice) and its unit local X.
pub fn extract_area(
    kind: ExtractedLightKind,
    transform: &GlobalTransform,
    color: Vec3,
    nits: f32,
    range_m: f32,
) -> Option<ExtractedLight> {
    let (normal, tangent) = area_frame(transform)?;
    let kind = match kind {
        ExtractedLightKind::Rect {
            half_width_m,
            half_height_m,
            ..
        } => ExtractedLightKind::Rect {
            half_width_m,
            half_height_m,
            tangent,
        },
        ExtractedLightKind::Disk { radius_m, .. } => ExtractedLightKind::Disk { radius_m, tangent },
        _ => return None,
    };
    Some(ExtractedLight {
        kind,
        position: transform.translation().as_dvec3(),
        direction: normal,
        range_m,
        unbounded: false,
        intensity: color * nits,
        radius_m: 0.0,
        shaping: None,
    })
}

impl RectLight {
    pub fn extract(&self, transform: &GlobalTransform) -> Option<ExtractedLight> {
        extract_area(
            ExtractedLightKind::Rect {
                half_width_m: 0.5 * self.width_m,
                half_height_m: 0.5 * self.height_m,
                tangent: Vec3::X,
            },
            transform,
            self.color,
            self.luminance_nits(),
            self.range_m,
        )
    }
    /// Half-diagonal, metres: the emitter's bounding radius around its centre.
    pub fn extent_m(&self) -> f32 {
        0.5 * (self.width_m * self.width_m + self.height_m * self.height_m).sqrt()
    }
}

impl DiskLight {
    pub fn extract(&self, transform: &GlobalTransform) -> Option<ExtractedLight> {
        extract_area(
            ExtractedLightKind::Disk {
                radius_m: self.radius_m,
                tangent: Vec3::X,
            },
            transform,
            self.color,
            self.luminance_nits(),
            self.range_m,
        )
    }
    pub fn extent_m(&self) -> f32 {
        self.radius_m
    }
}

/// Culling sphere of an area light: around its centre, radius range + the emitter's
/// half-diagonal (every lit point is within `range` of some point of the emitter).
pub fn area_bounding_sphere(center: Vec3, extent_m: f32, range_m: f32) -> (Vec3, f32) {
    (center, range_m + extent_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lumens_are_pi_luminance_area() {
        let r = RectLight {
            intensity: AreaIntensity::Lumens(std::f32::consts::PI * 2.0 * 100.0),
            width_m: 2.0,
            height_m: 1.0,
            ..Default::default()
        };
        assert!((r.luminance_nits() - 100.0).abs() < 1e-3);
        let d = DiskLight {
            intensity: AreaIntensity::Nits(5.0),
            ..Default::default()
        };
        assert_eq!(d.luminance_nits(), 5.0);
    }

    #[test]
    fn bad_sizes_and_ranges_are_refused_with_the_field() {
        let r = RectLight {
            width_m: 0.0,
            ..Default::default()
        };
        assert_eq!(r.validate().unwrap_err().field, "width_m");
        let r = RectLight {
            height_m: f32::NAN,
            ..Default::default()
        };
        assert_eq!(r.validate().unwrap_err().field, "height_m");
        let d = DiskLight {
            range_m: -1.0,
            ..Default::default()
        };
        assert_eq!(d.validate().unwrap_err().field, "range_m");
        let d = DiskLight {
            intensity: AreaIntensity::Lumens(-3.0),
            ..Default::default()
        };
        assert_eq!(d.validate().unwrap_err().field, "intensity");
        assert!(
            DiskLight {
                range_m: f32::INFINITY,
                ..Default::default()
            }
            .validate()
            .is_ok()
        );
    }
}
