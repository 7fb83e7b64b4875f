//! The serde types of the scene format's light-shaping and environment fields: `cookie` and
//! `profile` on lights, the scene's `environment` and `irradiance_volumes`.
//!
//! Consumes RON text (through serde); produces plain descriptions that `scene::shaping`
//! validates, loads (files relative to the assets root) and spawns as `Cookie`,
//! `LightProfile`, `EnvironmentLight` and `IrradianceVolume` components. Every field but the
//! file paths has a default, listed on it; absent fields are not written back (a scene that
//! uses none of these saves exactly as before).

use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::format::Orientation;
use crate::environment::Window;
use crate::light::{CookieTiling, EnvironmentDiffuse, ProfileIntensity};

/// A cookie on a light, `cookie: (path: "textures/window.png")`. Its kind follows the light:
/// projected through a spot's cone, a cube on a point light (a 6:1 strip of faces
/// +X −X +Y −Y +Z −Z), tiled in light space on a directional light (cloud shadows). PNG
/// (sRGB-decoded) or OpenEXR (linear), relative to the assets root.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CookieDesc {
    pub path: String,
    /// Directional lights only: edge of one tile in light space, metres (> 0). Default 20.
    #[serde(default = "default_tile_m", skip_serializing_if = "is_default_tile")]
    pub scale_m: f32,
    /// Directional lights only: drift of the pattern along the light's local x, y, metres
    /// per second. Default (0, 0).
    #[serde(default, skip_serializing_if = "is_zero2")]
    pub scroll_m_per_s: (f32, f32),
}

fn default_tile_m() -> f32 {
    CookieTiling::default().scale_m
}
fn is_default_tile(v: &f32) -> bool {
    *v == default_tile_m()
}
fn is_zero2(v: &(f32, f32)) -> bool {
    *v == (0.0, 0.0)
}
fn one() -> f32 {
    1.0
}
fn is_one(v: &f32) -> bool {
    *v == 1.0
}

impl CookieDesc {
    pub fn tiling(&self) -> CookieTiling {
        CookieTiling {
            scale_m: self.scale_m,
            scroll_m_per_s: Vec2::new(self.scroll_m_per_s.0, self.scroll_m_per_s.1),
        }
    }
}

/// How an IES profile sets its light's intensity (`light::ProfileIntensity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ProfileIntensityDesc {
    /// The file's absolute candela; the light's own `intensity` is ignored (its colour tints).
    #[default]
    FromFile,
    /// The profile's shape with its peak at the light's own intensity.
    PeakIsLightIntensity,
}

impl ProfileIntensityDesc {
    pub fn to_component(self) -> ProfileIntensity {
        match self {
            ProfileIntensityDesc::FromFile => ProfileIntensity::FromFile,
            ProfileIntensityDesc::PeakIsLightIntensity => ProfileIntensity::PeakIsLightIntensity,
        }
    }
}

/// An IES LM-63 profile on a point or spot light, `profile: (path: "profiles/x.ies")`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileDesc {
    /// Relative to the assets root.
    pub path: String,
    /// Default `FromFile`.
    #[serde(default, skip_serializing_if = "is_from_file")]
    pub intensity: ProfileIntensityDesc,
}

fn is_from_file(v: &ProfileIntensityDesc) -> bool {
    *v == ProfileIntensityDesc::FromFile
}

/// Ringing suppression of the SH9 projection (`environment::Window`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
pub enum WindowDesc {
    #[default]
    None,
    /// `Hanning(strength)`, strength > 0 (1 = the classic window over bands 0..2).
    Hanning(f32),
    /// `Lanczos(strength)`, strength > 0.
    Lanczos(f32),
}

impl WindowDesc {
    pub fn to_window(self) -> Window {
        match self {
            WindowDesc::None => Window::None,
            WindowDesc::Hanning(strength) => Window::Hanning { strength },
            WindowDesc::Lanczos(strength) => Window::Lanczos { strength },
        }
    }
}

/// The scene's environment light (`EnvironmentLight`): an equirect Radiance .hdr or OpenEXR
/// map of radiance in nits, relative to the assets root.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDesc {
    pub path: String,
    /// Multiplies the map's radiance (nits), ≥ 0. Default 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub intensity_scale: f32,
    /// `Sh9`, `IrradianceMap` or `Ambient`. Default `Sh9`.
    #[serde(default)]
    pub diffuse: EnvironmentDiffuse,
    /// Default `None`.
    #[serde(default, skip_serializing_if = "is_no_window")]
    pub window: WindowDesc,
}

fn is_no_window(w: &WindowDesc) -> bool {
    *w == WindowDesc::None
}

/// An irradiance volume (`IrradianceVolume`): an oriented box of probes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IrradianceVolumeDesc {
    /// Default "".
    pub name: String,
    /// Centre of the box, metres. Default (0, 0, 0).
    pub position: Vec3,
    /// Default: identity.
    pub orientation: Orientation,
    /// Full extents of the box, metres, each > 0. Default (4, 4, 4).
    pub size_m: Vec3,
    /// Probes per axis, each in 2..=32. Default (4, 4, 4).
    pub resolution: (u32, u32, u32),
    /// Higher wins where volumes overlap. Default 0.
    pub priority: i32,
    /// Lookup offset along the normal (leak reduction), metres, ≥ 0. Default 0.1.
    pub normal_offset_m: f32,
    /// The baked probes (`.irrvol`, `irradiance::file`), relative to the assets root; its
    /// resolution must equal `resolution`. Default none: unbaked (the volume is ignored until
    /// baked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
}

impl Default for IrradianceVolumeDesc {
    fn default() -> Self {
        Self {
            name: String::new(),
            position: Vec3::ZERO,
            orientation: Orientation::default(),
            size_m: Vec3::splat(4.0),
            resolution: (4, 4, 4),
            priority: 0,
            normal_offset_m: 0.1,
            file: None,
        }
    }
}

impl IrradianceVolumeDesc {
    pub fn to_transform(&self) -> crate::transform::Transform {
        crate::transform::Transform {
            translation: self.position,
            rotation: self.orientation.rotation(self.position),
            scale: self.size_m,
        }
    }
}
