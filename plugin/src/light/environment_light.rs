//! `EnvironmentLight`: diffuse light from a distant environment map, in three switchable
//! forms (the error of each approximation can be shown against the exact one).
//!
//! Consumes an `EnvironmentMap` (radiance in nits, equirect; see `environment`); produces the
//! data computed once at construction — SH9 radiance coefficients (optionally windowed), the
//! exact cosine-convolved irradiance map and the constant ambient irradiance — and
//! [`EnvironmentData::irradiance`], the one function the GPU (shaping.inc.wgsl) and the CPU
//! reference both evaluate. A Lambertian surface reflects `diffuse_colour · E(n) / π`; the
//! environment is unshadowed (like ambient light) and adds no specular term.

use std::path::Path;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::shaping::{ShapingError, Shared};
use crate::environment::{self, EnvironmentMap, Sh9, Window};

/// Width × height of the exact irradiance map (equirect). Irradiance is smooth: 32×16 already
/// tracks the exact convolution within 1% (measured in `environment::accuracy_tests`).
pub const IRRADIANCE_MAP_SIZE: (u32, u32) = (64, 32);
/// The source map is box-downsampled to at most this width before the exact convolution
/// (O(map texels × source texels), computed once).
pub const CONVOLUTION_SOURCE_WIDTH: u32 = 128;

/// Which approximation lights diffuse surfaces.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, Default, serde::Serialize, serde::Deserialize,
)]
pub enum EnvironmentDiffuse {
    /// Ramamoorthi & Hanrahan's SH9 irradiance (c1..c5 quadratic form).
    #[default]
    Sh9,
    /// The exact clamped-cosine convolution, tabulated once (the reference approximation).
    IrradianceMap,
    /// One constant: π × the map's mean radiance (the seed's K_a·I_a).
    Ambient,
}

/// What an environment map becomes once (shared by every frame that uses it).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentData {
    pub sh: Sh9,
    /// Exact irradiance (lux) toward each direction, equirect [`IRRADIANCE_MAP_SIZE`].
    pub irradiance_map: EnvironmentMap,
    pub ambient_irradiance: Vec3,
    /// The map box-downsampled to `CONVOLUTION_SOURCE_WIDTH` (radiance of rays that miss, for
    /// bakes).
    pub radiance_map: EnvironmentMap,
}

impl EnvironmentData {
    pub fn from_map(map: &EnvironmentMap, window: Window) -> EnvironmentData {
        let source = map.downsampled(CONVOLUTION_SOURCE_WIDTH);
        let (w, h) = IRRADIANCE_MAP_SIZE;
        EnvironmentData {
            sh: Sh9::project_equirect(map).windowed(window),
            irradiance_map: environment::exact_irradiance_map(&source, w, h),
            ambient_irradiance: environment::ambient_irradiance(map),
            radiance_map: source,
        }
    }

    /// Irradiance (lux, before `intensity_scale`) at unit normal n by `mode`.
    pub fn irradiance(&self, mode: EnvironmentDiffuse, n: Vec3) -> Vec3 {
        match mode {
            EnvironmentDiffuse::Sh9 => self.sh.irradiance(n),
            EnvironmentDiffuse::IrradianceMap => self.irradiance_map.sample(n),
            EnvironmentDiffuse::Ambient => self.ambient_irradiance,
        }
        .max(Vec3::ZERO)
    }
}

/// Light from the environment at infinity. One per world is used (the lowest entity; others
/// are ignored with a warning).
#[derive(Component, Clone, Debug, PartialEq)]
pub struct EnvironmentLight {
    pub data: Shared<EnvironmentData>,
    /// Multiplies the map's radiance (nits) — e.g. to calibrate an LDR map. ≥ 0.
    pub intensity_scale: f32,
    pub diffuse: EnvironmentDiffuse,
}

impl EnvironmentLight {
    pub fn new(map: &EnvironmentMap, window: Window, diffuse: EnvironmentDiffuse) -> Self {
        EnvironmentLight {
            data: Shared(Arc::new(EnvironmentData::from_map(map, window))),
            intensity_scale: 1.0,
            diffuse,
        }
    }

    /// Loads a Radiance .hdr / OpenEXR equirect map.
    pub fn load(path: &Path, diffuse: EnvironmentDiffuse) -> Result<Self, ShapingError> {
        let map = EnvironmentMap::load(path).map_err(|e| ShapingError {
            path: path.display().to_string(),
            reason: e.to_string(),
        })?;
        Ok(Self::new(&map, Window::None, diffuse))
    }

    /// Radiance (nits) arriving from direction `dir` (from the downsampled map), scaled.
    pub fn radiance(&self, dir: Vec3) -> Vec3 {
        self.data.radiance_map.sample(dir) * self.intensity_scale.max(0.0)
    }

    /// Irradiance (lux) at unit normal n, scaled.
    pub fn irradiance(&self, n: Vec3) -> Vec3 {
        self.data.irradiance(self.diffuse, n) * self.intensity_scale.max(0.0)
    }
}
