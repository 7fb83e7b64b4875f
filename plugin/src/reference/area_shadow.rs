//! The reference's shadowed area lights: visibility and radiance integrated together over the
//! emitter.
//!
//! Consumes the scene's BVH, an area light's emitter (`shading::area::AreaGeometry`), the
//! surface and the shading point; produces, from the same stratified points of the emitter
//! (the ones `trace::light_visibility` draws), the fraction `V` of the points above the
//! receiver's horizon (its geometric normal, as the GPU tracer's) that the shadow origin sees
//! (1 where none is above: the light adds nothing there) and the radiance-weighted visibility
//! `V_w = Σ c_k·V_k / Σ c_k`, with `c_k = f·(n·l)·(−l·n_e)/r²` each point's share of the
//! light's reflected radiance (per channel).
//!
//! Why: the GPU shades an area light as `V · L` — its LTC / form-factor radiance `L` times the
//! mask's unweighted `V` (the split-sum approximation of `∫ V·L dA`). The reference's shadowed
//! radiance is `L_ref · V_w`, the ratio estimator of the true integral `∫ V·L dA` (its noise is
//! the `samples_per_light` points' only where the emitter is partly hidden), so comparing
//! the two images measures the split's error too; comparing `V` with the mask measures the
//! tracer alone (`metrics::visibility`).
//!
//! Invariant: deterministic for a given `rng` state (the pixel's seed).

use glam::Vec3;

use super::area_light::area_point;
use super::bvh::SceneBvh;
use super::sampling::{Pcg32, stratified_2d};
use crate::shading::area::AreaGeometry;
use crate::shading::{self, SurfaceParams};

/// What [`area_visibility`] returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AreaVisibility {
    /// Fraction of the points above the horizon seen (the mask's quantity).
    pub v: f32,
    /// Radiance-weighted visibility, per channel (`V` where no point lights the surface).
    pub weighted: Vec3,
    pub rays: u64,
}

/// `samples` (≥ 1) stratified points of the emitter `g` seen from `origin` (the shadow origin,
/// pushed off the surface along `ng`, the geometric normal on the camera's side), weighted
/// for the surface at `p` with shading normal `n`, view `v`.
pub fn area_visibility(
    bvh: &SceneBvh,
    g: &AreaGeometry,
    surface: &SurfaceParams,
    (p, n, v): (Vec3, Vec3, Vec3),
    (origin, ng): (Vec3, Vec3),
    samples: u32,
    rng: &mut Pcg32,
) -> AreaVisibility {
    let count = samples.max(1);
    let rot = rng.next_f32();
    let (mut seen, mut above, mut total, mut lit) = (0u32, 0u32, Vec3::ZERO, Vec3::ZERO);
    for i in 0..count {
        let (a, b) = stratified_2d(i, count, rng.next_f32(), rot);
        let q = area_point(g, a, b);
        let to = q - origin;
        if to.dot(ng) <= 0.0 {
            continue; // below the horizon: lights nothing, blocked by the surface itself
        }
        above += 1;
        let d = to.length();
        let visible = !bvh.occluded(origin, to / d, d * (1.0 - 1e-4));
        seen += u32::from(visible);
        let from_p = q - p;
        let r2 = from_p.length_squared();
        if r2 <= 0.0 {
            continue;
        }
        let l = from_p / r2.sqrt();
        let cos_e = -l.dot(g.normal);
        if cos_e <= 0.0 {
            continue;
        }
        let c = shading::brdf_times_n_dot_l(surface, n, v, l) * (cos_e / r2);
        total += c;
        if visible {
            lit += c;
        }
    }
    let frac = if above == 0 {
        1.0
    } else {
        seen as f32 / above as f32
    };
    let weighted = Vec3::select(total.cmpgt(Vec3::ZERO), lit / total, Vec3::splat(frac));
    AreaVisibility {
        v: frac,
        weighted,
        rays: u64::from(count),
    }
}
