//! The environment's specular data, computed once at load on the CPU: a prefiltered radiance
//! cube map chain and the split-sum DFG table (see `shading::ibl` for the math).
//!
//! Consumes an equirect [`EnvironmentMap`] (nits); produces [`PrefilteredCube`] — mip 0 the
//! map resampled to a cube (the sky the renderer draws as background and mirror reflections
//! read), mip k the GGX-prefiltered radiance for perceptual roughness k / (levels − 1) — and
//! [`DfgTable`], (A, B) over N·V × roughness. The GPU uploads both as textures and samples them
//! with hardware trilinear/bilinear filtering; the CPU reference does not use them (it
//! integrates the map directly), so the reference measures the split sum's error.
//!
//! Invariants: every level has `size >> k` (≥ 1) texels per face edge and `size` ≥
//! 2^(levels − 1), so the chain is a valid texture mip chain; texels are finite and ≥ 0.

use std::sync::OnceLock;

use glam::{Vec2, Vec3};

use super::{CubeFace, CubeMap, EnvironmentMap};
use crate::shading::ibl;

/// Mip levels of the prefiltered chain (roughness 0, 0.2, …, 1).
pub const SPECULAR_LEVELS: u32 = 6;
/// Largest face edge of mip 0, texels (a 4096-wide map gets 256² faces).
pub const MAX_CUBE_SIZE: u32 = 256;
/// GGX samples per prefiltered texel (with source-mip selection, enough for smooth mips).
pub const PREFILTER_SAMPLES: u32 = 64;
/// DFG table size (N·V × roughness texels) and its samples per texel.
pub const DFG_SIZE: u32 = 32;
pub const DFG_SAMPLES: u32 = 256;

/// The prefiltered radiance chain, mip 0 first.
#[derive(Clone, Debug, PartialEq)]
pub struct PrefilteredCube {
    pub levels: Vec<CubeMap>,
}

/// Smallest face edge of mip 0, texels: the chain then ends at 4² faces (roughness 1), and
/// roughness 0.2 reads 64² (see docs/accuracy.md: a chain from 32² measured FLIP 0.043 on the
/// metallic sphere at roughness 0.2, from 128² 0.035).
pub const MIN_CUBE_SIZE: u32 = 128;
const _: () = assert!(
    MIN_CUBE_SIZE >> (SPECULAR_LEVELS - 1) >= 4,
    "roughness 1 keeps 4² faces"
);

/// Face edge of mip 0 for a map `width` texels wide: a cube texel no larger than an equirect
/// texel (≈ width / 4), a power of two in [`MIN_CUBE_SIZE`]..=[`MAX_CUBE_SIZE`] (so the chain
/// of [`SPECULAR_LEVELS`] mips is a valid texture mip chain with wide lobes still resolved).
pub fn cube_size_for(width: u32) -> u32 {
    (width / 4)
        .next_power_of_two()
        .clamp(MIN_CUBE_SIZE, MAX_CUBE_SIZE)
}

impl PrefilteredCube {
    pub fn from_equirect(map: &EnvironmentMap) -> Self {
        let size = cube_size_for(map.width());
        // Source pyramid for the prefilter's footprint-matched lookups (halving widths).
        let mut pyramid = vec![map.clone()];
        while pyramid.last().is_some_and(|m| m.width() > 8) {
            let w = pyramid.last().map_or(8, |m| m.width() / 2);
            pyramid.push(map.downsampled(w));
        }
        let texel_sr = |m: &EnvironmentMap| {
            4.0 * std::f32::consts::PI / (m.width() as f32 * m.height() as f32)
        };
        let omega0 = texel_sr(&pyramid[0]);
        let source = |dir: Vec3, omega: f32| {
            // One level up from the footprint's (Křivánek & Colbert's +1 bias), clamped.
            let k = (0.5 * (omega / omega0).max(1.0).log2() + 1.0).floor() as usize;
            pyramid[k.min(pyramid.len() - 1)].sample(dir)
        };
        let mut levels = vec![CubeMap::from_equirect(map, size)];
        for k in 1..SPECULAR_LEVELS {
            let roughness = k as f32 / (SPECULAR_LEVELS - 1) as f32;
            let s = (size >> k).max(1);
            levels.push(CubeMap::from_fn(s, |r| {
                ibl::prefilter(&source, r, roughness, PREFILTER_SAMPLES)
            }));
        }
        PrefilteredCube { levels }
    }

    /// Face edge of mip 0.
    pub fn size(&self) -> u32 {
        self.levels[0].size()
    }

    /// Trilinear lookup (the GPU's `textureSampleLevel`, up to seams and f16 storage).
    pub fn sample(&self, dir: Vec3, lod: f32) -> Vec3 {
        let top = self.levels.len() - 1;
        let lod = lod.clamp(0.0, top as f32);
        let k = (lod.floor() as usize).min(top);
        let t = lod - k as f32;
        let a = self.levels[k].sample(dir);
        if t == 0.0 || k == top {
            return a;
        }
        a.lerp(self.levels[k + 1].sample(dir), t)
    }

    /// Texels of `level`, face after face in [`CubeFace::ALL`] order.
    pub fn level_texels(&self, level: usize) -> impl Iterator<Item = Vec3> + '_ {
        CubeFace::ALL
            .iter()
            .flat_map(move |f| self.levels[level].face(*f).iter().copied())
    }
}

/// The DFG table: texel (x, y) holds `ibl::dfg` at N·V = x / (n − 1), roughness = y / (n − 1)
/// (texel centres on the ends, so bilinear lookups at uv = (0.5 + t·(n − 1)) / n are exact
/// there).
#[derive(Clone, Debug, PartialEq)]
pub struct DfgTable {
    pub size: u32,
    pub texels: Vec<Vec2>,
}

impl DfgTable {
    pub fn compute(size: u32, samples: u32) -> Self {
        let step = 1.0 / (size - 1).max(1) as f32;
        let texels = (0..size * size)
            .map(|i| {
                let (x, y) = (i % size, i / size);
                ibl::dfg(x as f32 * step, y as f32 * step, samples)
            })
            .collect();
        DfgTable { size, texels }
    }

    /// The table the renderer uploads ([`DFG_SIZE`], [`DFG_SAMPLES`]), computed once.
    pub fn shared() -> &'static DfgTable {
        static TABLE: OnceLock<DfgTable> = OnceLock::new();
        TABLE.get_or_init(|| DfgTable::compute(DFG_SIZE, DFG_SAMPLES))
    }

    /// Bilinear lookup at (N·V, roughness) ∈ [0, 1]² (the GPU's sampler, clamped).
    pub fn sample(&self, n_dot_v: f32, roughness: f32) -> Vec2 {
        let n = self.size;
        let m = (n - 1) as f32;
        let fx = (n_dot_v.clamp(0.0, 1.0) * m).min(m);
        let fy = (roughness.clamp(0.0, 1.0) * m).min(m);
        let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(n - 1), (y0 + 1).min(n - 1));
        let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
        let at = |x: u32, y: u32| self.texels[(y * n + x) as usize];
        let top = at(x0, y0).lerp(at(x1, y0), tx);
        let bottom = at(x0, y1).lerp(at(x1, y1), tx);
        top.lerp(bottom, ty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_map_prefilters_to_itself_on_a_halving_chain() {
        let c = Vec3::new(40.0, 50.0, 80.0);
        let cube = PrefilteredCube::from_equirect(&EnvironmentMap::from_fn(64, 32, |_| c));
        assert_eq!(cube.levels.len() as u32, SPECULAR_LEVELS);
        for (k, level) in cube.levels.iter().enumerate() {
            assert_eq!(level.size(), cube.size() >> k, "a valid mip chain");
        }
        // Small maps still get a full chain.
        assert_eq!(cube_size_for(16), MIN_CUBE_SIZE);
        for lod in [0.0, 1.5, 5.0] {
            let s = cube.sample(Vec3::new(0.2, 0.9, -0.3), lod);
            assert!(
                (s - c).abs().max_element() < 1e-3 * c.max_element(),
                "{lod}: {s}"
            );
        }
    }

    #[test]
    fn prefiltering_spreads_a_bright_spot_with_roughness() {
        let map = super::super::maps::dusk_sky(128, 64);
        let cube = PrefilteredCube::from_equirect(&map);
        let sun = super::super::maps::dusk_sun_dir();
        let away = -sun;
        // The glow's peak falls and its far side rises as the lobe widens.
        let peak: Vec<f32> = (0..SPECULAR_LEVELS)
            .map(|k| cube.sample(sun, k as f32).max_element())
            .collect();
        assert!(peak.windows(2).all(|w| w[1] <= w[0] * 1.01), "{peak:?}");
        assert!(cube.sample(away, 5.0).y > cube.sample(away, 0.0).y);
    }

    #[test]
    fn the_dfg_table_matches_its_integral_at_texel_centres() {
        let t = DfgTable::compute(8, 64);
        let step = 1.0 / 7.0;
        for (x, y) in [(0, 0), (3, 5), (7, 7)] {
            let exact = ibl::dfg(x as f32 * step, y as f32 * step, 64);
            let got = t.sample(x as f32 * step, y as f32 * step);
            assert!(
                (got - exact).abs().max_element() < 1e-5,
                "{x},{y}: {got} vs {exact}"
            );
        }
    }
}
