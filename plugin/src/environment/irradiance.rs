//! Reference irradiance: the exact clamped-cosine convolution of a radiance map, the
//! constant-ambient approximation, and the error measures that compare SH9 against them.
//!
//! Consumes an [`EnvironmentMap`] (radiance, nits) and unit normals; produces irradiance in lux
//! per normal (or as a small equirect map), the map's mean radiance, and relative error
//! statistics.

use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::f32::consts::PI;

use super::{EnvironmentMap, Sh9};

/// The exact irradiance E(n) = ∫ L(ω) max(0, n·ω) dω, by brute force over every texel (each
/// taken as a point at its centre carrying L·ΔΩ), for each normal in `normals`.
///
/// Cost is texels × normals, so keep the map small. [`EnvironmentMap::downsampled`] keeps the
/// energy but moves a sun to the centre of its coarse texel (≤ half a texel: 0.35° at 256 wide);
/// measured on the sky + sun map, 512 → 256 wide changes this irradiance by 0.1 % of the peak on
/// average and 0.5 % at worst (256 → 64: 1 % and 4 %). Normals run in parallel; texels with zero
/// radiance are skipped first, which makes a sun-only map cheap.
pub fn exact_irradiance(env: &EnvironmentMap, normals: &[Vec3]) -> Vec<Vec3> {
    let mut lights: Vec<(Vec3, Vec3)> = Vec::with_capacity(env.texels().len());
    for y in 0..env.height() {
        let omega = env.texel_solid_angle(y);
        for x in 0..env.width() {
            let l = env.texel(x, y);
            if l != Vec3::ZERO {
                lights.push((env.texel_dir(x, y), l * omega));
            }
        }
    }
    normals
        .par_iter()
        .map(|n| {
            let n = n.normalize();
            // f64 accumulation: a bright sun next to 10⁴ dim sky texels would otherwise lose
            // the sky's low bits.
            let mut e = DVec3::ZERO;
            for (dir, flux) in &lights {
                let c = n.dot(*dir);
                if c > 0.0 {
                    e += (*flux * c).as_dvec3();
                }
            }
            e.as_vec3()
        })
        .collect()
}

/// [`exact_irradiance`] at the texel centres of a `width × height` equirect grid, returned as an
/// [`EnvironmentMap`] whose values are irradiance (lux) for a surface facing each direction.
/// 32×16 is plenty: irradiance is very smooth.
pub fn exact_irradiance_map(env: &EnvironmentMap, width: u32, height: u32) -> EnvironmentMap {
    let normals: Vec<Vec3> = (0..height)
        .flat_map(|y| (0..width).map(move |x| (x, y)))
        .map(|(x, y)| super::texel_dir(width, height, x, y))
        .collect();
    let values = exact_irradiance(env, &normals);
    EnvironmentMap::new(width, height, values).expect("irradiance of a valid map is valid")
}

/// The map's mean radiance L̄ = (1/4π) ∫ L dω, in nits: the value to give an
/// `AmbientLight` (`color × intensity_nits`) so that the seed's constant ambient K_a·I_a
/// matches this environment on average. Equal to L₀₀·Y₀₀.
pub fn ambient_radiance(env: &EnvironmentMap) -> Vec3 {
    let mut sum = DVec3::ZERO;
    for y in 0..env.height() {
        let omega = env.texel_solid_angle(y) as f64;
        let row: DVec3 = (0..env.width()).map(|x| env.texel(x, y).as_dvec3()).sum();
        sum += row * omega;
    }
    (sum / (4.0 * std::f64::consts::PI)).as_vec3()
}

/// The constant-ambient approximation of irradiance, π·L̄ lux for every normal: what a
/// uniform environment of radiance L̄ gives. It is the l = 0 term of SH9 (c4·L₀₀) alone, so a
/// Lambertian surface of albedo ρ reflects ρ·L̄ — exactly the plugin's ambient shading.
pub fn ambient_irradiance(env: &EnvironmentMap) -> Vec3 {
    ambient_radiance(env) * PI
}

/// `n` nearly uniformly spread unit directions (the spherical Fibonacci lattice: equal-area
/// latitude bands, golden-angle azimuths). Each stands for 4π/n sr, so plain means over them are
/// sphere averages.
pub fn fibonacci_sphere(n: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
            let r = (1.0 - y * y).max(0.0).sqrt();
            let (s, c) = (golden * i as f32).sin_cos();
            Vec3::new(r * c, y, r * s)
        })
        .collect()
}

/// Approximate-vs-exact irradiance, relative to the largest exact irradiance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IrradianceError {
    /// Mean over the normals of the worst channel's |E_approx − E_exact|, divided by the peak.
    pub mean: f32,
    /// Largest such error over the normals, divided by the peak.
    pub max: f32,
    /// The peak: the largest exact irradiance over all normals and channels, lux.
    pub peak: f32,
}

/// Compares `approx(n)` with precomputed `exact[i]` at `normals[i]` (equal weights, so pass
/// [`fibonacci_sphere`] normals for sphere averages). Errors are per normal the largest over
/// R, G, B, normalised by the peak of the exact irradiance — the normalisation under which a
/// directional light's worst error is R&H's ≈ 9.4 % (3/32 at the terminator); per-point
/// relative errors would blow up where E → 0.
pub fn irradiance_error(
    normals: &[Vec3],
    exact: &[Vec3],
    approx: impl Fn(Vec3) -> Vec3,
) -> IrradianceError {
    assert_eq!(normals.len(), exact.len(), "one exact value per normal");
    let peak = exact
        .iter()
        .map(|e| e.max_element())
        .fold(0.0f32, f32::max)
        .max(1e-30);
    let (mut sum, mut max) = (0.0f64, 0.0f32);
    for (n, e) in normals.iter().zip(exact) {
        let err = (approx(*n) - *e).abs().max_element();
        sum += err as f64;
        max = max.max(err);
    }
    IrradianceError {
        mean: (sum / normals.len().max(1) as f64) as f32 / peak,
        max: max / peak,
        peak,
    }
}

/// The SH irradiance's ringing: min over `normals` and channels of E_sh(n), divided by its max.
/// Negative means a negative lobe (a shading artifact: surfaces facing away from a small
/// bright light go darker than black); ≥ 0 means none was found at these normals.
pub fn negative_lobe(sh: &Sh9, normals: &[Vec3]) -> f32 {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for n in normals {
        let e = sh.irradiance(*n);
        lo = lo.min(e.min_element());
        hi = hi.max(e.max_element());
    }
    lo / hi.max(1e-30)
}
