//! `sh-info FILE`: an environment map's SH9 coefficients and how well SH9 irradiance matches the
//! exact convolution.
//!
//! Consumes an equirectangular OpenEXR or Radiance `.hdr` radiance map (nits; +Y up, axes as
//! documented in `antumbra::environment`; the format is recognised by its signature). Produces ten lines on stdout:
//! ```text
//! sh l=0 m=0 r=… g=… b=…            nine lines, l = 0..2, m = −l..l: radiance coefficients L_lm
//! irradiance_error mean=… max=…     SH9 vs exact irradiance, as fractions of the peak irradiance
//! ```
//! A file that cannot be used is an `Err` naming it and the problem (never a panic; the size in
//! its header is checked before anything is allocated).

use antumbra::environment::{
    EnvironmentMap, SH_LM, Sh9, exact_irradiance, fibonacci_sphere, irradiance_error,
};
use std::path::Path;

/// The brute-force reference costs texels × normals, so it runs on a box-reduced copy at most
/// this wide (energy-preserving; a sun moves by at most 0.35°, which shifts irradiance by
/// ≲ 0.5 % of the peak).
const REFERENCE_WIDTH: u32 = 256;
/// Normals the error is measured at (a Fibonacci sphere: equal areas, so the mean is a sphere
/// average).
const NORMALS: usize = 1024;

pub fn run(path: &Path) -> Result<(), String> {
    let env = EnvironmentMap::load(path).map_err(|e| e.to_string())?;
    // Coefficients of the map as loaded, at full resolution (projection is linear-time).
    let sh = Sh9::project_equirect(&env);
    for (c, (l, m)) in sh.coeffs.iter().zip(SH_LM) {
        println!("sh l={l} m={m} r={} g={} b={}", c.x, c.y, c.z);
    }
    // Both sides of the comparison use the reduced map, so the figure is SH9's own error and
    // not the reduction's.
    let reduced = env.downsampled(REFERENCE_WIDTH);
    let sh_reduced = Sh9::project_equirect(&reduced);
    let normals = fibonacci_sphere(NORMALS);
    let exact = exact_irradiance(&reduced, &normals);
    // (An all-black map reports 0 and 0: nothing to get wrong.)
    let err = irradiance_error(&normals, &exact, |n| sh_reduced.irradiance(n));
    println!("irradiance_error mean={:.6} max={:.6}", err.mean, err.max);
    Ok(())
}
