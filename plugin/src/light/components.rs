//! Light components a game (or a RON scene) puts on entities, and their validation.
//!
//! Every light takes its position and direction from the entity's `GlobalTransform`: lights
//! shine along their local −Z. Colours are linear RGB (not sRGB-encoded) with components in
//! [0, ∞); the physical quantity is carried by the intensity field, whose unit is in its name.

use bevy_ecs::prelude::*;
use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::transform::Transform;

/// Phong-style ambient term `K_a · I_a` (the seed's hack for unlit regions): every surface
/// reflects `diffuse_colour × color × intensity_nits` regardless of position or normal.
/// Several ambient lights add up. Not physically based; use it sparingly.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AmbientLight {
    pub color: Vec3,
    /// Luminance of the uniform ambient environment, cd/m² (nits).
    pub intensity_nits: f32,
}

impl Default for AmbientLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity_nits: 0.0,
        }
    }
}

/// A light infinitely far away (the sun): one direction and one illuminance everywhere.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(Transform)]
#[serde(default, deny_unknown_fields)]
pub struct DirectionalLight {
    pub color: Vec3,
    /// Illuminance on a surface facing the light, lux (lm/m²). Clear-sky sun ≈ 100 000 lx.
    pub illuminance_lux: f32,
    /// Angular diameter of the source, radians (the sun ≈ 0.0093). Used for soft shadows.
    pub angular_diameter_rad: f32,
}

impl Default for DirectionalLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            illuminance_lux: 10_000.0,
            angular_diameter_rad: 0.0093,
        }
    }
}

/// How bright a point or spot light is.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum LuminousIntensity {
    /// Total luminous power, lumens. For both point and spot lights it is spread over the whole
    /// sphere (cd = lm / 4π), so narrowing a spot's cone masks light without brightening it.
    Lumens(f32),
    /// Luminous intensity, candela (lm/sr).
    Candela(f32),
}

impl LuminousIntensity {
    /// Intensity in candela under the convention documented on [`LuminousIntensity::Lumens`].
    pub fn candela(&self) -> f32 {
        match *self {
            LuminousIntensity::Lumens(lm) => lm / (4.0 * std::f32::consts::PI),
            LuminousIntensity::Candela(cd) => cd,
        }
    }
    pub fn value(&self) -> f32 {
        match *self {
            LuminousIntensity::Lumens(v) | LuminousIntensity::Candela(v) => v,
        }
    }
}

/// An omnidirectional light at the entity's position: `E = I/r² · window(r)`; the window
/// `saturate(1 − (r/range)⁴)²` reaches exactly 0 at `range_m`. `range_m = f32::INFINITY` is
/// an unbounded light (glTF's undefined `range`): no window, pure inverse-square.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(Transform, LightBounds)]
#[serde(default, deny_unknown_fields)]
pub struct PointLight {
    pub color: Vec3,
    pub intensity: LuminousIntensity,
    /// Distance at which the light's contribution reaches 0, metres (> 0), or `f32::INFINITY`
    /// for none (culled only where its illuminance is below
    /// `shading::UNBOUNDED_CUTOFF_LUX`).
    pub range_m: f32,
    /// Radius of the emitting sphere, metres (≥ 0): the r → 0 clamp, and soft shadows.
    pub radius_m: f32,
}

impl Default for PointLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity: LuminousIntensity::Lumens(800.0),
            range_m: 10.0,
            radius_m: 0.0,
        }
    }
}

/// How a spot light's cone edge is shaped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum SpotMode {
    /// The seed's s(x): lit when −l·d ≥ cos θ_outer, otherwise dark. `inner_angle` is unused.
    Hard,
    /// Smooth falloff from the inner to the outer angle.
    #[default]
    Smooth,
}

/// A point light restricted to a cone around its local −Z.
///
/// With `l` the unit vector from the surface to the light and `d` the spot's direction, a point
/// is inside the cone when `−l·d ≥ cos θ_outer`.
#[derive(Component, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[require(Transform, LightBounds)]
#[serde(default, deny_unknown_fields)]
pub struct SpotLight {
    pub color: Vec3,
    pub intensity: LuminousIntensity,
    /// As [`PointLight::range_m`] (`f32::INFINITY`: unbounded).
    pub range_m: f32,
    pub radius_m: f32,
    /// Half-angle where the smooth falloff starts, radians, in [0, outer].
    pub inner_angle_rad: f32,
    /// Half-angle of the cone, radians, in (0, π/2).
    pub outer_angle_rad: f32,
    pub mode: SpotMode,
}

impl Default for SpotLight {
    fn default() -> Self {
        Self {
            color: Vec3::ONE,
            intensity: LuminousIntensity::Lumens(800.0),
            range_m: 10.0,
            radius_m: 0.0,
            inner_angle_rad: 20f32.to_radians(),
            outer_angle_rad: 30f32.to_radians(),
            mode: SpotMode::Smooth,
        }
    }
}

/// Why a light was refused. Produced on load, on insert and on every change.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field}: {reason}")]
pub struct LightError {
    pub field: &'static str,
    pub reason: String,
}

fn err(field: &'static str, reason: impl Into<String>) -> LightError {
    LightError {
        field,
        reason: reason.into(),
    }
}

pub(crate) fn check_color(c: Vec3) -> Result<(), LightError> {
    if !c.is_finite() || c.min_element() < 0.0 {
        return Err(err(
            "color",
            format!("must be finite and ≥ 0 in every channel, got {c}"),
        ));
    }
    Ok(())
}

fn check_non_negative(field: &'static str, unit: &str, v: f32) -> Result<(), LightError> {
    if !v.is_finite() || v < 0.0 {
        return Err(err(
            field,
            format!("must be finite and ≥ 0 {unit}, got {v}"),
        ));
    }
    Ok(())
}

/// A range is finite and > 0, or +∞ (unbounded).
fn check_range(v: f32) -> Result<(), LightError> {
    if v == f32::INFINITY {
        return Ok(());
    }
    if !v.is_finite() || v <= 0.0 {
        return Err(err(
            "range_m",
            format!("must be > 0 m (or inf for an unbounded light), got {v}"),
        ));
    }
    Ok(())
}

fn check_intensity(i: &LuminousIntensity) -> Result<(), LightError> {
    match i {
        LuminousIntensity::Lumens(v) => check_non_negative("intensity", "lm", *v),
        LuminousIntensity::Candela(v) => check_non_negative("intensity", "cd", *v),
    }
}

impl AmbientLight {
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_non_negative("intensity_nits", "nits", self.intensity_nits)
    }
}

impl DirectionalLight {
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_non_negative("illuminance_lux", "lux", self.illuminance_lux)?;
        check_non_negative("angular_diameter_rad", "rad", self.angular_diameter_rad)
    }
}

impl PointLight {
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_intensity(&self.intensity)?;
        check_range(self.range_m)?;
        check_non_negative("radius_m", "m", self.radius_m)
    }
}

impl SpotLight {
    pub fn validate(&self) -> Result<(), LightError> {
        check_color(self.color)?;
        check_intensity(&self.intensity)?;
        check_range(self.range_m)?;
        check_non_negative("radius_m", "m", self.radius_m)?;
        let o = self.outer_angle_rad;
        if !o.is_finite() || o <= 0.0 || o >= std::f32::consts::FRAC_PI_2 {
            return Err(err(
                "outer_angle",
                format!("must be in (0°, 90°), got {:.4}°", o.to_degrees()),
            ));
        }
        let i = self.inner_angle_rad;
        if !i.is_finite() || i < 0.0 {
            return Err(err(
                "inner_angle",
                format!("must be finite and ≥ 0°, got {:.4}°", i.to_degrees()),
            ));
        }
        if i > o {
            return Err(err(
                "inner_angle",
                format!(
                    "inner angle {:.4}° is greater than outer angle {:.4}°",
                    i.to_degrees(),
                    o.to_degrees()
                ),
            ));
        }
        Ok(())
    }
}

/// Marks a light whose current values were refused; it is left out of the frame until fixed.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct InvalidLight(pub LightError);

/// World-space bounding sphere of a point or spot light's influence, kept up to date by
/// `compute_light_bounds`. An unbounded light (infinite range) has `radius = f32::INFINITY`
/// around its position: its finite culling radius depends on its shaped intensity and is
/// derived when the frame's light list is packed (`shading::unbounded_cull_radius_m`).
#[derive(Component, Clone, Copy, Debug, PartialEq, Default)]
pub struct LightBounds {
    pub center: Vec3,
    pub radius: f32,
}
