//! `EnvironmentLight`: diffuse light from a distant environment map, in three switchable
//! forms (the error of each approximation can be shown against the exact one).
//!
//! Consumes an `EnvironmentMap` (radiance in nits, equirect; see `environment`); produces the
//! data computed once at construction — SH9 radiance coefficients (optionally windowed), the
//! exact cosine-convolved irradiance map and the constant ambient irradiance — and
//! [`EnvironmentData::irradiance`], the one function the GPU (shaping.inc.wgsl) and the CPU
//! reference both evaluate. A Lambertian surface reflects `diffuse_colour · E(n) / π`. The
//! specular term reads [`EnvironmentData::specular`] (prefiltered radiance mips, split sum;
//! `environment::specular`) on the GPU, and integrates the map directly in the reference
//! ([`EnvironmentLight::specular_reference`]). Both are unshadowed, like ambient light.

use std::path::Path;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::Vec3;

use super::shaping::{ShapingError, Shared};
use crate::environment::specular::PrefilteredCube;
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
    /// Mip 0: the map as a cube (the drawn sky); mips 1..: GGX-prefiltered radiance.
    pub specular: PrefilteredCube,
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
            specular: PrefilteredCube::from_equirect(map),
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

    /// Radiance (nits) of the drawn sky toward `dir`: the prefiltered chain's mip 0, scaled
    /// (the GPU's background).
    pub fn sky_radiance(&self, dir: Vec3) -> Vec3 {
        self.data.specular.sample(dir, 0.0) * self.intensity_scale.max(0.0)
    }

    /// Specular radiance (nits) reflected toward unit v at unit normal n, by `samples` GGX
    /// importance samples of the map itself (no prefiltering, no split sum): the reference the
    /// GPU's split sum is measured against. `rotation` ∈ [0, 1)² offsets the sample set (per
    /// pixel, so the residual noise is not a pattern).
    pub fn specular_reference(
        &self,
        surface: &crate::shading::SurfaceParams,
        n: Vec3,
        v: Vec3,
        samples: u32,
        rotation: glam::Vec2,
    ) -> Vec3 {
        use crate::shading::{f_schlick, ibl, v_smith_ggx_correlated};
        let n_dot_v = n.dot(v).abs().max(1e-4);
        let alpha = ibl::ibl_alpha(surface.perceptual_roughness);
        let f0 = surface.f0();
        let mut sum = Vec3::ZERO;
        for i in 0..samples {
            let xi = (ibl::hammersley(i, samples) + rotation).fract();
            let h = ibl::to_world(ibl::importance_sample_ggx(xi, alpha), n);
            let v_dot_h = v.dot(h);
            let l = h * (2.0 * v_dot_h) - v;
            let n_dot_l = n.dot(l);
            if n_dot_l > 0.0 && v_dot_h > 0.0 {
                // f·cos / pdf with pdf(l) = D·(N·H) / (4 V·H).
                let g = v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha) * 4.0 * n_dot_l * v_dot_h
                    / n.dot(h).max(1e-8);
                sum += self.data.radiance_map.sample(l) * f_schlick(f0, v_dot_h) * g;
            }
        }
        sum / samples.max(1) as f32 * self.intensity_scale.max(0.0)
    }
}
