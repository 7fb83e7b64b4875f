//! The in-engine bake: each probe's incoming radiance, traced with the CPU reference and
//! projected onto SH9.
//!
//! Consumes a `ReferenceScene` (the world as the reference sees it, volumes removed so a bake
//! never feeds on an older bake) and a volume's placement; produces [`VolumeProbes`] and a
//! [`BakeReport`]. Per probe, `directions` rays on the spherical Fibonacci lattice (each
//! 4π/N sr) gather `reference::trace_radiance`: the first hit's directly lit radiance
//! (shadowed lights, emissive, ambient and the environment's diffuse term) — the one bounce
//! — or the environment's radiance on a miss. Direct light from the lights themselves is not
//! stored: the renderer adds it per pixel. L_lm = Σ L(ωᵢ) Y_lm(ωᵢ) · 4π/N. Probes are traced
//! in parallel (rayon); `progress(done, total)` is called as probes finish.

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

use glam::{Mat4, UVec3, Vec3};
use rayon::prelude::*;

use super::{ReferenceOptions, ReferenceScene, SceneBvh, trace_radiance};
use crate::environment::{Sh9, fibonacci_sphere, sh9_basis};
use crate::irradiance::{VolumeProbes, probe_position};

#[derive(Clone, Copy, Debug)]
pub struct BakeOptions {
    /// Rays per probe.
    pub directions: u32,
    /// Shadow rays per light at each hit (for lights with a size).
    pub samples_per_light: u32,
}

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            directions: 256,
            samples_per_light: 4,
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub struct BakeReport {
    pub probes: u32,
    pub rays: u64,
    pub seconds: f64,
}

impl BakeReport {
    pub fn ms_per_probe(&self) -> f64 {
        self.seconds * 1e3 / self.probes.max(1) as f64
    }
}

/// SH9 of the radiance arriving at `p` (the bake of one probe).
pub fn bake_probe(
    scene: &ReferenceScene,
    bvh: &SceneBvh,
    p: Vec3,
    dirs: &[Vec3],
    options: &ReferenceOptions,
    seed: u32,
) -> Sh9 {
    let w = 4.0 * std::f32::consts::PI / dirs.len().max(1) as f32;
    let mut sh = Sh9::default();
    for (i, d) in dirs.iter().enumerate() {
        let l = trace_radiance(scene, bvh, options, p, *d, (seed, i as u32));
        let basis = sh9_basis(*d);
        for (c, b) in sh.coeffs.iter_mut().zip(basis) {
            *c += l * (b * w);
        }
    }
    sh
}

/// Bakes a volume placed by `world_from_local` with `resolution` probes per axis.
pub fn bake_volume(
    scene: &ReferenceScene,
    world_from_local: Mat4,
    resolution: UVec3,
    options: BakeOptions,
    progress: &(dyn Fn(u32, u32) + Sync),
) -> (VolumeProbes, BakeReport) {
    let start = Instant::now();
    let mut scene = scene.clone();
    scene.shaping.volumes = Default::default();
    let bvh = SceneBvh::build(&scene.triangles);
    let dirs = fibonacci_sphere(options.directions.max(1) as usize);
    let ref_options = ReferenceOptions {
        samples_per_light: options.samples_per_light,
        shadows: true,
        ..Default::default()
    };
    let res = resolution.max(UVec3::splat(2));
    let total = res.x * res.y * res.z;
    let done = AtomicU32::new(0);
    let probes: Vec<Sh9> = (0..total)
        .into_par_iter()
        .map(|i| {
            let (x, y, z) = (i % res.x, (i / res.x) % res.y, i / (res.x * res.y));
            let p = probe_position(world_from_local, res, x, y, z);
            let sh = bake_probe(&scene, &bvh, p, &dirs, &ref_options, i);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            sh
        })
        .collect();
    let report = BakeReport {
        probes: total,
        rays: total as u64 * dirs.len() as u64,
        seconds: start.elapsed().as_secs_f64(),
    };
    (
        VolumeProbes {
            resolution: res,
            probes,
        },
        report,
    )
}
