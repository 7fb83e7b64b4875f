//! Environment lighting on the CPU: radiance maps, their nine-coefficient spherical-harmonic
//! (SH9) projection, and the irradiance they give a Lambertian surface.
//!
//! Consumes linear-RGB radiance in nits (cd/m²) — an equirectangular OpenEXR file, six cube
//! faces, or a closure of direction — and produces [`Sh9`] radiance coefficients, irradiance in
//! lux for any normal (SH9 after Ramamoorthi & Hanrahan 2001, or the exact clamped-cosine
//! convolution by brute force), windowed SH against ringing, the constant-ambient
//! approximation, and error statistics comparing them. The GPU side will consume [`Sh9`]
//! (or [`Sh9::irradiance_matrices`]) and must use the same axis conventions, stated here once:
//!
//! # Axes
//!
//! World space is right-handed, **+Y up, −Z forward** (the way cameras look and lights shine).
//!
//! **Equirectangular map** (`width × height`, row 0 at the top, nominally 2:1): with polar angle
//! θ ∈ [0, π] from +Y and azimuth φ ∈ [−π, π),
//! ```text
//! φ = atan2(x, −z)           u = 0.5 + φ / 2π      (u = 0.5 is −Z, 0.75 is +X, 0.25 is −X, 0/1 is +Z)
//! θ = acos(y)                v = θ / π             (v = 0 is +Y, the top row; v = 1 is −Y)
//! dir(u, v) = (sin θ sin φ, cos θ, −sin θ cos φ)
//! ```
//! so the middle of the image is what a camera at the origin sees looking forward, with +X to
//! its right, as in most HDRI viewers. Texel (x, y) has its centre at ((x+½)/W, (y+½)/H) and
//! covers the solid angle Δφ·(cos θ₀ − cos θ₁), Δφ = 2π/W, θ₀ = πy/H, θ₁ = π(y+1)/H (exact; the
//! rows sum to 4π).
//!
//! **SH frame**: the R&H formulas are written with z up; we evaluate them at
//! `(x_sh, y_sh, z_sh) = (x, −z, y)` of the world direction ([`to_sh_frame`]), i.e. SH +x is world
//! +X (right), SH +y is world −Z (forward), SH +z is world +Y (up). This is a rotation (not a
//! mirror), so zonal coefficients (m = 0) describe variation with elevation:
//! Y₁,₋₁ ∝ −z_world, Y₁,₀ ∝ y_world (up), Y₁,₁ ∝ x_world.
//!
//! **Cube maps** use the wgpu/Vulkan (= D3D/OpenGL) cube convention; see [`cube`].

#[cfg(test)]
mod accuracy_tests;
pub mod cube;
pub mod io;
pub mod irradiance;
pub mod maps;
pub mod sh;
pub mod specular;
#[cfg(test)]
mod tests;

pub use cube::{CubeFace, CubeMap};
pub use io::{EnvironmentError, MAX_MAP_HEIGHT, MAX_MAP_WIDTH};
pub use irradiance::{
    IrradianceError, ambient_irradiance, ambient_radiance, exact_irradiance, exact_irradiance_map,
    fibonacci_sphere, irradiance_error, negative_lobe,
};
pub use sh::{A_HAT, R_H_C, SH_COUNT, SH_LM, Sh9, Window, sh9_basis, to_sh_frame};

use glam::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// World direction (need not be normalised; zero gives the −Z texel) → equirect (u, v) in
/// [0, 1]². See the module docs for the convention.
pub fn dir_to_uv(dir: Vec3) -> Vec2 {
    let d = dir.normalize_or(Vec3::NEG_Z);
    // `+ 0.0` turns −0 into +0, so the poles (x = z = 0) get φ = 0 (u = 0.5) rather than ±π.
    let phi = (d.x + 0.0).atan2(-d.z + 0.0);
    let theta = d.y.clamp(-1.0, 1.0).acos();
    Vec2::new(0.5 + phi / TAU, theta / PI)
}

/// Equirect (u, v) → unit world direction; inverse of [`dir_to_uv`].
pub fn uv_to_dir(uv: Vec2) -> Vec3 {
    let phi = (uv.x - 0.5) * TAU;
    let theta = uv.y * PI;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    Vec3::new(st * sp, ct, -st * cp)
}

/// An equirectangular linear-RGB radiance image (nits), f32 per channel, row-major from the top
/// row. Also used for irradiance maps (values in lux) by [`exact_irradiance_map`].
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentMap {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl EnvironmentMap {
    /// Wraps `texels` (row-major, `width × height`, top row first). Refuses empty or mismatched
    /// sizes and non-finite or negative values (radiance cannot be negative; letting it through
    /// would break every energy check downstream).
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<Self, String> {
        if width == 0 || height == 0 {
            return Err(format!("empty map ({width}×{height})"));
        }
        if texels.len() as u64 != width as u64 * height as u64 {
            return Err(format!(
                "{} texels given for a {width}×{height} map",
                texels.len()
            ));
        }
        if let Some(i) = texels
            .iter()
            .position(|t| !t.is_finite() || t.min_element() < 0.0)
        {
            let (x, y) = (i as u32 % width, i as u32 / width);
            return Err(format!(
                "texel ({x}, {y}) is {} (radiance must be finite and ≥ 0)",
                texels[i]
            ));
        }
        Ok(Self {
            width,
            height,
            texels,
        })
    }

    /// A map whose texels are `radiance(dir)` at each texel centre (point-sampled, so features
    /// smaller than a texel are missed — use [`Self::add_disc`] for suns).
    pub fn from_fn(width: u32, height: u32, radiance: impl Fn(Vec3) -> Vec3) -> Self {
        assert!(width > 0 && height > 0, "empty environment map");
        let mut texels = Vec::with_capacity(width as usize * height as usize);
        for y in 0..height {
            for x in 0..width {
                texels.push(radiance(texel_dir(width, height, x, y)));
            }
        }
        Self {
            width,
            height,
            texels,
        }
    }

    pub fn width(&self) -> u32 {
        self.width
    }
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Row-major texels, top row first.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }
    pub fn texel(&self, x: u32, y: u32) -> Vec3 {
        self.texels[(y * self.width + x) as usize]
    }
    /// Unit world direction through the centre of texel (x, y).
    pub fn texel_dir(&self, x: u32, y: u32) -> Vec3 {
        texel_dir(self.width, self.height, x, y)
    }
    /// Exact solid angle (sr) of any texel in row `y`.
    pub fn texel_solid_angle(&self, y: u32) -> f32 {
        row_solid_angle(self.width, self.height, y)
    }

    /// Bilinear radiance in direction `dir`: wraps around in u (the seam at +Z is continuous) and
    /// clamps in v (the poles are a single point, so clamping to the nearest row is exact enough).
    pub fn sample(&self, dir: Vec3) -> Vec3 {
        let uv = dir_to_uv(dir);
        let (w, h) = (self.width as i64, self.height as i64);
        let fx = uv.x * self.width as f32 - 0.5;
        let fy = (uv.y * self.height as f32 - 0.5).clamp(0.0, (h - 1) as f32);
        let (x0, y0) = (fx.floor(), fy.floor());
        let (tx, ty) = (fx - x0, fy - y0);
        let xa = (x0 as i64).rem_euclid(w) as usize;
        let xb = (x0 as i64 + 1).rem_euclid(w) as usize;
        let ya = y0 as usize;
        let yb = (ya + 1).min(h as usize - 1);
        let at = |x: usize, y: usize| self.texels[y * w as usize + x];
        let top = at(xa, ya).lerp(at(xb, ya), tx);
        let bottom = at(xa, yb).lerp(at(xb, yb), tx);
        top.lerp(bottom, ty)
    }

    /// Adds a uniformly bright disc (a sun) of angular radius `angular_radius` (radians) around
    /// `dir`, scaled so that a surface facing it receives `illuminance` lux from it.
    ///
    /// Texel coverage is estimated with 16×16 sub-samples, then the radiance is normalised
    /// against the map's own quadrature (Σ coverage·ΔΩ·cos), so the discretised sun delivers
    /// exactly `illuminance` however few texels it touches. A disc smaller than one sub-sample
    /// lands wholly in the texel containing `dir`.
    pub fn add_disc(&mut self, dir: Vec3, angular_radius: f32, illuminance: Vec3) {
        const SUB: u32 = 16;
        let dir = dir.normalize();
        let cos_r = angular_radius.cos();
        // A texel centre farther than this from `dir` cannot overlap the disc: the texel's
        // half-diagonal in (θ, φ) bounds its angular extent.
        let (dphi, dtheta) = (TAU / self.width as f32, PI / self.height as f32);
        let reach = angular_radius + 0.5 * (dphi * dphi + dtheta * dtheta).sqrt();
        let cos_reach = reach.min(PI).cos();
        let mut covered = Vec::new(); // (texel index, coverage fraction)
        let mut weight = 0.0f64; // Σ coverage · ΔΩ · cos(angle to the sun's centre)
        for y in 0..self.height {
            for x in 0..self.width {
                if self.texel_dir(x, y).dot(dir) < cos_reach {
                    continue;
                }
                let mut hits = 0u32;
                for sy in 0..SUB {
                    for sx in 0..SUB {
                        let uv = Vec2::new(
                            (x as f32 + (sx as f32 + 0.5) / SUB as f32) / self.width as f32,
                            (y as f32 + (sy as f32 + 0.5) / SUB as f32) / self.height as f32,
                        );
                        hits += (uv_to_dir(uv).dot(dir) >= cos_r) as u32;
                    }
                }
                if hits > 0 {
                    let f = hits as f32 / (SUB * SUB) as f32;
                    let cos = self.texel_dir(x, y).dot(dir).max(0.0);
                    weight += (f * self.texel_solid_angle(y) * cos) as f64;
                    covered.push(((y * self.width + x) as usize, f));
                }
            }
        }
        if covered.is_empty() {
            let uv = dir_to_uv(dir);
            let x = ((uv.x * self.width as f32) as u32).min(self.width - 1);
            let y = ((uv.y * self.height as f32) as u32).min(self.height - 1);
            let cos = self.texel_dir(x, y).dot(dir).max(1e-6);
            weight = (self.texel_solid_angle(y) * cos) as f64;
            covered.push(((y * self.width + x) as usize, 1.0));
        }
        let radiance = illuminance / weight as f32;
        for (i, f) in covered {
            self.texels[i] += radiance * f;
        }
    }

    /// An approximately energy-preserving box reduction by an integer factor `f = ⌈width /
    /// max_width⌉`: each source texel's flux L·ΔΩ goes to the target texel containing it, and is
    /// divided by the summed source solid angle. Unlike point sampling, it cannot lose a sun.
    /// Returns a clone when the map is already narrow enough.
    pub fn downsampled(&self, max_width: u32) -> Self {
        let f = self.width.div_ceil(max_width.max(1));
        if f <= 1 {
            return self.clone();
        }
        let (w, h) = (self.width.div_ceil(f), self.height.div_ceil(f));
        let mut flux = vec![glam::DVec3::ZERO; (w * h) as usize];
        let mut area = vec![0.0f64; (w * h) as usize];
        for y in 0..self.height {
            let omega = self.texel_solid_angle(y) as f64;
            for x in 0..self.width {
                let i = ((y / f) * w + x / f) as usize;
                flux[i] += self.texel(x, y).as_dvec3() * omega;
                area[i] += omega;
            }
        }
        let texels = flux
            .iter()
            .zip(&area)
            .map(|(l, a)| (*l / a.max(1e-30)).as_vec3())
            .collect();
        Self {
            width: w,
            height: h,
            texels,
        }
    }
}

/// Unit direction through the centre of texel (x, y) of a `width × height` equirect map.
pub(crate) fn texel_dir(width: u32, height: u32, x: u32, y: u32) -> Vec3 {
    uv_to_dir(Vec2::new(
        (x as f32 + 0.5) / width as f32,
        (y as f32 + 0.5) / height as f32,
    ))
}

/// Δφ·(cos θ₀ − cos θ₁) for row `y`: the exact solid angle of one texel of that row. (The
/// common sin θ_centre·Δθ·Δφ is off by the factor Δθ / (2 sin(Δθ/2)) ≈ 1 + Δθ²/24, so its rows
/// do not sum to 4π; tiny at 64 rows, but the exact form costs nothing.)
pub(crate) fn row_solid_angle(width: u32, height: u32, y: u32) -> f32 {
    let t0 = PI * y as f32 / height as f32;
    let t1 = PI * (y + 1) as f32 / height as f32;
    // cos t0 − cos t1 = 2 sin((t0+t1)/2) sin((t1−t0)/2): no cancellation near the poles.
    let d = 2.0 * (0.5 * (t0 + t1)).sin() * (0.5 * (t1 - t0)).sin();
    TAU / width as f32 * d
}
