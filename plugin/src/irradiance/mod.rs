//! Irradiance volumes: oriented boxes holding a 3D grid of SH9 radiance probes that light
//! diffuse surfaces inside them with baked indirect light.
//!
//! Consumes `IrradianceVolume` components (the box is the entity's transform applied to the
//! unit cube [−½, ½]³; probes sit on a `resolution` grid from corner to corner) and their
//! baked [`VolumeProbes`] (loaded from the file format in [`file`](mod@file), or baked by
//! `reference::bake` with the `reference` feature); produces the
//! frame's volume list ([`FrameVolumes`]; the renderer packs it, `render::shaping::gpu`) and
//! [`volume_irradiance`], the one function the GPU (`render/shaping/shaping.inc.wgsl`) and
//! the CPU reference evaluate.
//!
//! Per shaded point p with normal n:
//! 1. **Which volume**: the volumes are sorted by descending `priority` (ties: smaller box
//!    first, then entity order); the first whose box holds p (after the normal offset) is
//!    used alone — no blending between volumes. Outside every volume the environment light's
//!    diffuse term applies (or nothing, without an environment).
//! 2. **Leak reduction**: p is pushed `normal_offset_m` along n before the lookup (so a
//!    surface right on a thin wall samples the probes on its own side), and each of the 8
//!    trilinear weights is multiplied by a back-face weight `((d·n + 1)/2)² + 0.05` with d
//!    the direction from the offset point to the probe (probes behind the surface fade; the
//!    0.05 keeps a cell whose probes are all behind it from going black). This is normal
//!    offset plus a geometric visibility proxy, not per-probe depth visibility.
//! 3. **Irradiance**: each probe stores radiance SH9 coefficients L_lm; E(n) is
//!    Ramamoorthi & Hanrahan's c1..c5 quadratic form (`Sh9::irradiance`), blended with the
//!    normalised weights. A Lambertian surface reflects `diffuse_colour · E / π`.

pub mod file;

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Mat4, UVec3, Vec3};

use crate::environment::Sh9;
use crate::shared::Shared;
use crate::transform::GlobalTransform;

/// Most volumes one frame uses (the uniform's array size). Must match shaping.inc.wgsl.
pub const MAX_VOLUMES: usize = 8;
/// Probes per row of the probe texture (9 texels each). Must match shaping.inc.wgsl.
pub const PROBES_PER_ROW: u32 = 64;

/// Baked probes of one volume: `resolution.x·y·z` SH9 radiance sets, x fastest then y, z.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeProbes {
    pub resolution: UVec3,
    pub probes: Vec<Sh9>,
}

impl VolumeProbes {
    pub fn index(&self, x: u32, y: u32, z: u32) -> usize {
        ((z * self.resolution.y + y) * self.resolution.x + x) as usize
    }
}

/// An oriented box of probes (the entity's transform scales/rotates/moves the unit cube).
#[derive(Component, Clone, Debug, PartialEq)]
#[require(crate::transform::Transform)]
pub struct IrradianceVolume {
    /// Probes per axis (each ≥ 2).
    pub resolution: UVec3,
    /// Higher wins where volumes overlap.
    pub priority: i32,
    /// Lookup offset along the normal, metres (leak reduction).
    pub normal_offset_m: f32,
    /// None until baked or loaded; an unbaked volume is ignored.
    pub probes: Option<Shared<VolumeProbes>>,
}

impl Default for IrradianceVolume {
    fn default() -> Self {
        Self {
            resolution: UVec3::splat(4),
            priority: 0,
            normal_offset_m: 0.1,
            probes: None,
        }
    }
}

impl IrradianceVolume {
    pub fn with_probes(mut self, probes: VolumeProbes) -> Self {
        self.resolution = probes.resolution;
        self.probes = Some(Shared(Arc::new(probes)));
        self
    }
}

/// World position of probe (x, y, z) of a volume placed by `world_from_local`.
pub fn probe_position(world_from_local: Mat4, resolution: UVec3, x: u32, y: u32, z: u32) -> Vec3 {
    let r = (resolution.max(UVec3::splat(2)) - 1).as_vec3();
    let local = Vec3::new(x as f32, y as f32, z as f32) / r - 0.5;
    world_from_local.transform_point3(local)
}

/// One volume of the frame, CPU side.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameVolume {
    pub local_from_world: Mat4,
    pub normal_offset_m: f32,
    pub probes: Shared<VolumeProbes>,
    /// First probe in the frame's probe list.
    pub first_probe: u32,
}

/// The frame's volumes in lookup order (see the module docs) and all their probes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameVolumes {
    pub volumes: Vec<FrameVolume>,
}

impl FrameVolumes {
    /// From (entity, volume, transform), sorted by priority, then box volume, then entity.
    pub fn collect(mut list: Vec<(Entity, IrradianceVolume, GlobalTransform)>) -> FrameVolumes {
        list.retain(|(_, v, _)| v.probes.is_some());
        let size = |t: &GlobalTransform| t.0.matrix3.determinant().abs();
        list.sort_by(|a, b| {
            b.1.priority
                .cmp(&a.1.priority)
                .then(size(&a.2).total_cmp(&size(&b.2)))
                .then(a.0.cmp(&b.0))
        });
        if list.len() > MAX_VOLUMES {
            log::warn!(
                "{} irradiance volumes: only the first {MAX_VOLUMES} by priority are used",
                list.len()
            );
            list.truncate(MAX_VOLUMES);
        }
        let mut first = 0;
        let volumes = list
            .into_iter()
            .filter_map(|(_, v, t)| {
                let probes = v.probes?;
                let n = probes.probes.len() as u32;
                let local_from_world = Mat4::from(t.0).inverse();
                if !local_from_world.is_finite() {
                    return None;
                }
                let out = FrameVolume {
                    local_from_world,
                    normal_offset_m: v.normal_offset_m.max(0.0),
                    probes,
                    first_probe: first,
                };
                first += n;
                Some(out)
            })
            .collect();
        FrameVolumes { volumes }
    }

    pub fn probe_count(&self) -> u32 {
        self.volumes
            .iter()
            .map(|v| v.probes.probes.len() as u32)
            .sum()
    }

    /// Probe texels: `PROBES_PER_ROW × 9` wide, rgb + unused w, coefficient c of probe i at
    /// (i mod PROBES_PER_ROW)·9 + c, row i / PROBES_PER_ROW.
    pub fn texels(&self) -> (u32, u32, Vec<[f32; 4]>) {
        let n = self.probe_count().max(1);
        let (w, h) = (PROBES_PER_ROW * 9, n.div_ceil(PROBES_PER_ROW));
        let mut t = vec![[0.0; 4]; (w * h) as usize];
        let mut i = 0u32;
        for v in &self.volumes {
            for p in &v.probes.probes {
                for (c, coeff) in p.coeffs.iter().enumerate() {
                    let x = (i % PROBES_PER_ROW) * 9 + c as u32;
                    t[((i / PROBES_PER_ROW) * w + x) as usize] = coeff.extend(0.0).to_array();
                }
                i += 1;
            }
        }
        (w, h, t)
    }

    /// Irradiance (lux) at p with unit normal n from the first volume holding it (see the
    /// module docs); None outside every volume.
    pub fn irradiance(&self, p: Vec3, n: Vec3) -> Option<Vec3> {
        self.volumes.iter().find_map(|v| volume_irradiance(v, p, n))
    }
}

/// One volume's trilinear, back-face-weighted irradiance (module docs, steps 2–3).
pub fn volume_irradiance(v: &FrameVolume, p: Vec3, n: Vec3) -> Option<Vec3> {
    let q = v
        .local_from_world
        .transform_point3(p + n * v.normal_offset_m);
    if q.abs().max_element() > 0.5 {
        return None;
    }
    let res = v.probes.resolution;
    let r = (res - 1).as_vec3();
    let g = (q + 0.5) * r;
    let base = g.floor().min(r - 1.0).max(Vec3::ZERO);
    let f = g - base;
    let b = base.as_uvec3();
    let n_local = v
        .local_from_world
        .transform_vector3(n)
        .normalize_or(Vec3::Y);
    let mut sum = Vec3::ZERO;
    let mut weight = 0.0;
    for corner in 0..8u32 {
        let o = UVec3::new(corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
        let ov = o.as_vec3();
        let tri = (Vec3::ONE - ov + (ov * 2.0 - 1.0) * f).element_product();
        let probe_local = (b + o).as_vec3() / r - 0.5;
        let d = (probe_local - q).normalize_or(n_local);
        let facing = (d.dot(n_local) + 1.0) * 0.5;
        let w = tri * (facing * facing + 0.05);
        let i = v.probes.index(b.x + o.x, b.y + o.y, b.z + o.z);
        sum += v.probes.probes[i].irradiance(n) * w;
        weight += w;
    }
    Some((sum / weight.max(1e-12)).max(Vec3::ZERO))
}

#[cfg(test)]
mod tests;
