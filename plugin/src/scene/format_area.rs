//! The serde types of the scene format's area lights: `Rect(...)` and `Disk(...)` in `lights`.
//!
//! Consumes RON text (through serde); produces plain descriptions that `validate` checks and
//! `spawn` turns into `RectLight` / `DiskLight` components. Every field has a default, listed
//! on it; unknown fields are refused like everywhere in the format.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::format::Orientation;
use crate::light::{AreaIntensity, DiskLight, RectLight};

/// A rectangular area light (becomes `RectLight`): `width_m` along its local X, `height_m`
/// along local Y, emitting along its orientation's forward from one side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RectDesc {
    /// Default "".
    pub name: String,
    /// Centre, metres. Default (0, 0, 0).
    pub position: Vec3,
    /// The direction of emission. Default: along −Z.
    pub orientation: Orientation,
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// `Lumens(f)` (L = Φ / (π·A), a one-sided Lambertian emitter) or `Nits(f)`. Default
    /// `Lumens(2000)`.
    pub intensity: AreaIntensity,
    /// Metres (> 0). Default 1.
    pub width_m: f32,
    /// Metres (> 0). Default 0.5.
    pub height_m: f32,
    /// Distance from the rectangle where the light fades to 0, metres (> 0, or `inf`).
    /// Default 10.
    pub range_m: f32,
    /// `raytraced` or a shadow-map technique (docs/area-lights.md "Shadows"; the other
    /// screen-mask techniques are ignored with a warning). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<crate::shadow::ShadowSettings>,
}

impl Default for RectDesc {
    fn default() -> Self {
        let d = RectLight::default();
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            color: d.color,
            intensity: d.intensity,
            width_m: d.width_m,
            height_m: d.height_m,
            range_m: d.range_m,
            shadows: None,
        }
    }
}

impl RectDesc {
    pub fn to_component(&self) -> RectLight {
        RectLight {
            color: self.color,
            intensity: self.intensity,
            width_m: self.width_m,
            height_m: self.height_m,
            range_m: self.range_m,
        }
    }
}

/// A disk area light (becomes `DiskLight`), in its local XY plane, emitting along its
/// orientation's forward from one side.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DiskDesc {
    /// Default "".
    pub name: String,
    /// Centre, metres. Default (0, 0, 0).
    pub position: Vec3,
    /// The direction of emission. Default: along −Z.
    pub orientation: Orientation,
    /// Linear RGB. Default (1, 1, 1).
    pub color: Vec3,
    /// `Lumens(f)` (L = Φ / (π·A)) or `Nits(f)`. Default `Lumens(2000)`.
    pub intensity: AreaIntensity,
    /// Metres (> 0). Default 0.3.
    pub radius_m: f32,
    /// Metres (> 0, or `inf`). Default 10.
    pub range_m: f32,
    /// `raytraced` or a shadow-map technique (docs/area-lights.md "Shadows"; the other
    /// screen-mask techniques are ignored with a warning). Default: none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shadows: Option<crate::shadow::ShadowSettings>,
}

impl Default for DiskDesc {
    fn default() -> Self {
        let d = DiskLight::default();
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            color: d.color,
            intensity: d.intensity,
            radius_m: d.radius_m,
            range_m: d.range_m,
            shadows: None,
        }
    }
}

impl DiskDesc {
    pub fn to_component(&self) -> DiskLight {
        DiskLight {
            color: self.color,
            intensity: self.intensity,
            radius_m: self.radius_m,
            range_m: self.range_m,
        }
    }
}
