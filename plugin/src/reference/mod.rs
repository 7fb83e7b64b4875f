//! CPU ray-traced reference renderer: the ground truth every GPU technique is measured against.
//!
//! Consumes the ECS `World` after the plugin's schedule ran (`ExtractedView`, `FrameDraws` +
//! `MeshStore` + `TextureStore`, and every valid light component), snapshots it into a
//! plain-data [`ReferenceScene`], and traces that into a [`ReferenceImage`]: linear radiance in
//! nits (before exposure), the same without shadows, per-light visibility V_L(x), and per-pixel
//! hit ids/positions for masks and tests.
//!
//! What it computes, per pixel (the seed's direct lighting with ray-traced shadows):
//! ```text
//! L(x) = emissive + diffuse_colour · Σ ambient  +  Σ_L  V_L(x) · f(x, v, l_L) · N·l_L · E_L(x)
//! ```
//! with `f · N·l` = [`shading::brdf_times_n_dot_l`](crate::shading::brdf_times_n_dot_l),
//! `E_L` = colour × lux (directional) or colour × cd × `punctual_attenuation` × `spot_factor`
//! (point/spot), `l_L` towards the light's centre, and V_L the fraction of the light's source
//! (its sphere, or the sun's disc) visible from x. Only direct light: no bounces, no
//! reflections, misses are black. The primary ray goes through the pixel centre the rasterizer
//! samples, and the surface is the interpolated vertex normal as the fragment shader uses it,
//! so a GPU image with exact shadows should match to rounding.
//!
//! Why obvhs for the BVH: it builds a compressed 8-wide BVH (PLOC + reinsertion) in
//! milliseconds, traverses it on the CPU with SIMD node tests, is pure Rust (no C/C++ build
//! like Embree), and speaks glam, which the whole plugin already uses, so triangles and rays
//! need no conversion. Shadow rays dominate the cost, and any-hit traversal
//! (`ray_traverse_miss`) stops at the first occluder.
//!
//! The irradiance-volume bake traces with it: [`bake`] (one volume's probes) and [`rebake`]
//! (only the volumes a change touches). Feature `reference`; the runtime never depends on it.
//!
//! ```no_run
//! # use bevy_ecs::prelude::*;
//! # let mut world = World::new();
//! let image = antumbra::reference::render_world(&mut world, &antumbra::reference::ReferenceOptions::default())?;
//! println!("{:.1} Mrays/s", image.stats.rays_per_second() / 1e6);
//! # Ok::<(), antumbra::reference::ReferenceError>(())
//! ```

mod area_light;
pub mod area_shadow;
pub mod bake;
mod bvh;
pub mod rebake;
mod sampling;
mod scene;
mod trace;

#[cfg(test)]
mod tests;

pub use area_light::{AREA_SAMPLES, area_light_reference, area_point};
pub use bvh::{Hit, SceneBvh};
pub use sampling::Pcg32;
pub use scene::{
    ReferenceCamera, ReferenceDraw, ReferenceError, ReferenceLight, ReferenceLightKind,
    ReferenceScene, ReferenceTriangle, sample_bilinear,
};
pub use trace::{
    diffuse_irradiance, direct_light, light_visibility, primary_ray, shape_factor, trace,
    trace_radiance,
};

use bevy_ecs::prelude::*;

/// `hit_id` / `hit_draw` of a pixel whose primary ray hit nothing.
pub const MISS: u32 = u32::MAX;

/// How to trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Image size in pixels. The projection's aspect ratio comes from the scene's viewport, so
    /// use the viewport's size (see [`ReferenceOptions::matching`]) for pixel-exact comparisons.
    pub width: u32,
    pub height: u32,
    /// Shadow rays per light per pixel for lights with a source size (stratified over the
    /// source); zero-size lights always use one ray. 0 is treated as 1.
    pub samples_per_light: u32,
    /// False: "lit but unshadowed": no shadow rays, V = 1 everywhere, radiance = unshadowed.
    pub shadows: bool,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        Self {
            width: 256,
            height: 256,
            samples_per_light: 16,
            shadows: true,
        }
    }
}

impl ReferenceOptions {
    /// The scene's viewport size, 16 samples per light, shadows on.
    pub fn matching(scene: &ReferenceScene) -> Self {
        Self {
            width: scene.camera.viewport.x.max(1),
            height: scene.camera.viewport.y.max(1),
            ..Self::default()
        }
    }
}

/// Counters and timings of one trace, for benches.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceStats {
    pub primary_rays: u64,
    pub shadow_rays: u64,
    pub triangles: u64,
    pub bvh_build_seconds: f64,
    /// Wall time of the parallel tracing loop alone.
    pub trace_seconds: f64,
    /// BVH build + tracing + assembling the image.
    pub total_seconds: f64,
}

impl ReferenceStats {
    pub fn rays(&self) -> u64 {
        self.primary_rays + self.shadow_rays
    }
    /// Rays (primary + shadow) per second of the tracing loop (all threads together).
    pub fn rays_per_second(&self) -> f64 {
        if self.trace_seconds > 0.0 {
            self.rays() as f64 / self.trace_seconds
        } else {
            0.0
        }
    }
}

/// The traced image. All per-pixel vectors are row-major, top row first, `width × height`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    /// Linear RGB radiance, nits, before exposure. 0 where the primary ray missed.
    pub radiance: Vec<[f32; 3]>,
    /// `visibility[l][pixel]`, l in [`ReferenceScene::lights`] order (see `light_entities`):
    /// the fraction of light l's source visible from the hit point, in [0, 1]. Defined as 1
    /// where no ray was needed: the light contributes exactly 0 there unshadowed (N·L ≤ 0,
    /// outside the cone or range), the draw does not receive shadows, shadows are off, or the
    /// primary ray missed. So `radiance = ambient + emissive + Σ_l V_l · unshadowed_l`.
    pub visibility: Vec<Vec<f32>>,
    /// Radiance with every V_L = 1 ("lit but unshadowed").
    pub unshadowed: Vec<[f32; 3]>,
    /// Smooth-surface id of the hit ([`ReferenceTriangle::surface`]), [`MISS`] for misses:
    /// neighbours with different ids are across a silhouette or a normal crease.
    pub hit_id: Vec<u32>,
    /// Draw index of the hit ([`ReferenceScene::draws`]), [`MISS`] for misses.
    pub hit_draw: Vec<u32>,
    /// World-space hit point, metres ([0, 0, 0] for misses).
    pub position: Vec<[f32; 3]>,
    /// Entity of each light of `visibility` (None for hand-built scenes).
    pub light_entities: Vec<Option<Entity>>,
    /// The camera's exposure scale (radiance × exposure → tonemapper input).
    pub exposure: f32,
    pub stats: ReferenceStats,
}

impl ReferenceImage {
    pub fn index(&self, x: u32, y: u32) -> usize {
        (y * self.width + x) as usize
    }
}

/// Snapshots `world` ([`ReferenceScene::from_world`]) and traces it.
pub fn render_world(
    world: &mut World,
    options: &ReferenceOptions,
) -> Result<ReferenceImage, ReferenceError> {
    let scene = ReferenceScene::from_world(world)?;
    Ok(trace(&scene, options))
}
