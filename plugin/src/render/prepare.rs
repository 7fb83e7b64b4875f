//! The renderer's prepare step: CPU-typed frame data → the GPU structs of this frame,
//! camera-relative, before any pass is recorded.
//!
//! Consumes `FrameInput` (the ECS's `ExtractedView`, `FrameLights` of `ExtractedLight`s,
//! `FrameDraws`, `FrameShadows`, all in world space); produces [`Prepared`]: the rebased view,
//! the packed [`GpuLight`]s, [`GpuDraw`]s, light-shaping records and irradiance volumes, each
//! measured from the render origin (`upload::render_origin`), plus the origin itself for the
//! parts packed later (shadow views, `render::shadow`). Invariants: the packed lists are
//! persistent (their allocations are reused; nothing of `FrameLights`/`FrameDraws`/
//! `FrameShadows` is cloned) and repacked only when their source changed or the origin moved;
//! positions are subtracted in f64 (`ExtractedLight::position` is f64) and rounded to f32
//! once. Why: one place turns plain data into GPU layout, so every mode's `record` only records
//! and no CPU code decodes a GPU struct.

use glam::{DVec3, Mat4, Vec3};

use crate::camera::ExtractedView;
use crate::draws::{DrawItem, FrameDraws, normal_from_local};
use crate::irradiance::FrameVolumes;
use crate::light::{ExtractedLight, ExtractedLightKind, FrameShaping};
use crate::render::FrameInput;
use crate::render::gpu_types::{
    GpuDraw, GpuLight, LIGHT_DIRECTIONAL, LIGHT_DISK, LIGHT_FLAG_SPOT_HARD, LIGHT_FLAG_UNBOUNDED,
    LIGHT_POINT, LIGHT_RECT, LIGHT_SPOT,
};
use crate::render::shaping::gpu::{
    GpuIrradianceVolumes, GpuLightShaping, LIGHT_FLAG_SHAPED, pack_shape, pack_volume_records,
};
use crate::render::upload::{rebase_from_world, render_origin};

/// `m` (mapping world to something) for origin-relative positions; `m` itself at the world
/// origin (bit for bit).
pub fn rebase_matrix(m: &Mat4, origin: DVec3) -> Mat4 {
    if origin == DVec3::ZERO {
        *m
    } else {
        rebase_from_world(m, origin)
    }
}

/// `p − origin` in f64, rounded to f32.
pub fn rebase_point(p: DVec3, origin: DVec3) -> Vec3 {
    (p - origin).as_vec3()
}

/// One light as the shaders see it, with its position relative to `origin`.
pub fn pack_light(l: &ExtractedLight, origin: DVec3) -> GpuLight {
    let shaped = if l.shaping.is_some() {
        LIGHT_FLAG_SHAPED
    } else {
        0
    };
    let unbounded = if l.unbounded { LIGHT_FLAG_UNBOUNDED } else { 0 };
    let position = rebase_point(l.position, origin).to_array();
    let base = GpuLight {
        intensity: l.intensity.to_array(),
        direction: l.direction.to_array(),
        shaping: l.shaping.unwrap_or(0),
        ..Default::default()
    };
    match l.kind {
        ExtractedLightKind::Directional => GpuLight {
            kind: LIGHT_DIRECTIONAL,
            flags: shaped,
            ..base
        },
        ExtractedLightKind::Point => GpuLight {
            position,
            range: l.range_m,
            kind: LIGHT_POINT,
            radius: l.radius_m,
            flags: shaped | unbounded,
            ..base
        },
        ExtractedLightKind::Spot {
            inner_angle_rad,
            outer_angle_rad,
            hard,
        } => {
            let cos_outer = outer_angle_rad.cos();
            GpuLight {
                position,
                range: l.range_m,
                kind: LIGHT_SPOT,
                spot_cos_outer: cos_outer,
                spot_cos_inner: inner_angle_rad.cos().max(cos_outer).min(1.0),
                radius: l.radius_m,
                flags: if hard { LIGHT_FLAG_SPOT_HARD } else { 0 } | shaped | unbounded,
                ..base
            }
        }
        ExtractedLightKind::Rect { .. } | ExtractedLightKind::Disk { .. } => {
            // See `LIGHT_RECT`: local X × half width in the spot/radius slots, the half
            // height's bits in `shaping`.
            let g = l.area_geometry().expect("an area kind");
            let half_x = g.tangent * g.half_size.x;
            GpuLight {
                position,
                range: l.range_m,
                kind: if g.disk { LIGHT_DISK } else { LIGHT_RECT },
                spot_cos_outer: half_x.x,
                spot_cos_inner: half_x.y,
                radius: half_x.z,
                flags: unbounded,
                shaping: g.half_size.y.to_bits(),
                ..base
            }
        }
    }
}

/// A frame's lights packed relative to `origin` into `out` (cleared first, its allocation
/// kept). Public for tests and tools that inspect what the GPU receives.
pub fn pack_lights_into(lights: &[ExtractedLight], origin: DVec3, out: &mut Vec<GpuLight>) {
    out.clear();
    out.extend(lights.iter().map(|l| pack_light(l, origin)));
}

/// [`pack_lights_into`] a new list.
pub fn pack_lights(lights: &[ExtractedLight], origin: DVec3) -> Vec<GpuLight> {
    let mut out = Vec::with_capacity(lights.len());
    pack_lights_into(lights, origin, &mut out);
    out
}

/// A draw's shader constants (material factors, matrices) with its translation relative to
/// `origin`; the normal matrix is `draws::normal_from_local` of the world matrix.
pub fn pack_draw(item: &DrawItem, origin: DVec3) -> GpuDraw {
    let m = item.world_from_local;
    let n = normal_from_local(m);
    let f = &item.factors;
    let mut d = GpuDraw {
        world_from_local: m.to_cols_array_2d(),
        normal_from_local: [
            n.x_axis.extend(0.0).to_array(),
            n.y_axis.extend(0.0).to_array(),
            n.z_axis.extend(0.0).to_array(),
        ],
        base_color: f.base_color.to_array(),
        emissive: f.emissive_nits.to_array(),
        metallic: f.metallic,
        perceptual_roughness: f.perceptual_roughness,
        reflectance: f.reflectance,
        normal_scale: f.normal_scale,
        _pad: 0.0,
    };
    if origin != DVec3::ZERO {
        let t = &mut d.world_from_local[3];
        let p = rebase_point(Vec3::new(t[0], t[1], t[2]).as_dvec3(), origin);
        t[..3].copy_from_slice(&p.to_array());
    }
    d
}

/// The shaping records (cookies, IES) with their world matrices rebased.
pub fn pack_shaping_into(s: &FrameShaping, origin: DVec3, out: &mut Vec<GpuLightShaping>) {
    out.clear();
    out.extend(s.shapes.iter().map(|shape| {
        let mut g = pack_shape(shape);
        if origin != DVec3::ZERO {
            g.light_from_world = rebase_matrix(&shape.light_from_world, origin).to_cols_array_2d();
            g.clip_from_world = rebase_matrix(&shape.clip_from_world, origin).to_cols_array_2d();
        }
        g
    }));
}

/// The irradiance volumes' record with their `local_from_world` rebased.
pub fn pack_volumes(v: &FrameVolumes, origin: DVec3) -> GpuIrradianceVolumes {
    let mut g = pack_volume_records(v);
    if origin != DVec3::ZERO {
        for (out, volume) in g.volumes.iter_mut().zip(&v.volumes) {
            out.local_from_world =
                rebase_matrix(&volume.local_from_world, origin).to_cols_array_2d();
        }
    }
    g
}

/// This frame's prepared data (kept by the renderer between frames).
#[derive(Default)]
pub struct Prepared {
    /// The render origin, world metres.
    pub origin: DVec3,
    /// The origin moved since the previous frame (everything was repacked).
    pub moved: bool,
    last_origin: Option<DVec3>,
    /// The view measured from the origin.
    pub view: ExtractedView,
    /// `FrameLights::lights`, packed (indexed like it).
    pub lights: Vec<GpuLight>,
    /// `FrameDraws::items`' constants, packed (indexed like it).
    pub draws: Vec<GpuDraw>,
    /// `FrameShaping::shapes`, packed.
    pub shaping: Vec<GpuLightShaping>,
    pub volumes: GpuIrradianceVolumes,
    /// The lights (and their shaping) were repacked this frame.
    pub lights_changed: bool,
    /// The draws were repacked this frame.
    pub draws_changed: bool,
}

impl Prepared {
    /// Packs what changed in `input` (see the module docs).
    pub fn prepare(&mut self, input: &FrameInput) {
        let origin = render_origin(input.view.position);
        self.moved = self.last_origin != Some(origin);
        self.last_origin = Some(origin);
        self.origin = origin;
        self.view = if origin == DVec3::ZERO {
            input.view.clone()
        } else {
            input.view.rebased(origin)
        };
        self.lights_changed = input.lights_changed || self.moved;
        self.draws_changed = input.draws_changed || self.moved;
        if self.lights_changed {
            pack_lights_into(&input.lights.lights, origin, &mut self.lights);
            pack_shaping_into(&input.lights.shaping, origin, &mut self.shaping);
            self.volumes = pack_volumes(&input.lights.shaping.volumes, origin);
        }
        if self.draws_changed {
            self.draws.clear();
            self.draws
                .extend(input.draws.items.iter().map(|d| pack_draw(d, origin)));
        }
    }

    /// Forgets the origin: the next frame repacks everything.
    pub fn invalidate(&mut self) {
        self.last_origin = None;
    }
}

/// The packed draws of `draws` (tests).
pub fn pack_draws(draws: &FrameDraws, origin: DVec3) -> Vec<GpuDraw> {
    draws.items.iter().map(|d| pack_draw(d, origin)).collect()
}

#[cfg(test)]
#[path = "prepare_tests.rs"]
mod tests;
