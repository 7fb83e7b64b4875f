//! The light and BRDF math, once, in Rust.
//!
//! Consumes plain numbers (distances, cosines, roughness) and produces attenuation factors,
//! BRDF values, exposure scales and tonemapped colours. The GPU path mirrors every function here
//! in `render/shaders/lighting.inc.wgsl` and `render/tonemap/tonemap.inc.wgsl` (same names, same
//! guards); the CPU reference renderer calls these directly. Change both sides together.
//!
//! Units: distances in metres, point/spot intensity in candela (cd), directional illuminance in
//! lux (lx), radiance/luminance in nits (cd/m²).
//!
//! Singularity guards live here, once (and in the WGSL mirror): r → 0 ([`inverse_square`]),
//! range → 0 or NaN ([`range_window`]; range = +∞, an unbounded light, has no window and a
//! finite culling radius, [`unbounded_cull_radius_m`]), roughness → 0 ([`d_ggx`], [`SurfaceParams::alpha`]),
//! grazing N·L / N·V ([`brdf_times_n_dot_l`]), zero and denormal normals ([`normalize_or`]),
//! spot cones narrower than f32 resolves ([`spot_cone_cosines`]), NaN/Inf exposed radiance
//! ([`clamp_hdr`], [`tonemap_pbr_neutral`], [`srgb_encode`]); and for the CPU light lists
//! `light::sanitize_frame_lights` (non-finite lights dropped, intensities capped; limits in
//! [`sanitize`]).

use glam::Vec3;

/// Smallest perceptual roughness the BRDF accepts (Filament's `MIN_PERCEPTUAL_ROUGHNESS`);
/// below it GGX's highlight becomes sub-pixel and its f16/f32 evaluation loses precision.
pub const MIN_PERCEPTUAL_ROUGHNESS: f32 = 0.045;
/// Point/spot distances are clamped to at least this (1 cm) so that r → 0 stays finite.
pub const MIN_LIGHT_DISTANCE_M: f32 = 0.01;
/// Largest exposed value written to the HDR target: the largest finite f16. Everything above
/// ~30 already tonemaps to white (within 1/255), so the clamp is invisible.
pub const HDR_MAX: f32 = 65504.0;
/// Narrowest spot cone rendered, radians (0.1°): below ~0.08° `cos θ` rounds to 1.0 in f32
/// and the cone would vanish; narrower cones are widened to this.
pub const MIN_SPOT_ANGLE_RAD: f32 = 0.1 * std::f32::consts::PI / 180.0;
/// Squared lengths below this (denormal territory, where GPUs flush to zero) count as zero
/// vectors in [`normalize_or`].
pub const MIN_NORMAL_LENGTH_SQ: f32 = 1e-30;

/// `v / |v|`, or `fallback` when `v` is zero, denormal or not finite (degenerate geometry:
/// zero-area triangles, zero-length normals, zero scale).
pub fn normalize_or(v: Vec3, fallback: Vec3) -> Vec3 {
    let l2 = v.dot(v);
    if l2 > MIN_NORMAL_LENGTH_SQ && l2.is_finite() {
        v * (1.0 / l2.sqrt())
    } else {
        fallback
    }
}

/// Exposed radiance as written to the f16 HDR target: NaN → 0, then clamped to [0, `HDR_MAX`]
/// (+Inf → `HDR_MAX`), so the target never holds Inf/NaN.
pub fn clamp_hdr(exposed: Vec3) -> Vec3 {
    let f = |x: f32| {
        if x.is_nan() {
            0.0
        } else {
            x.clamp(0.0, HDR_MAX)
        }
    };
    Vec3::new(f(exposed.x), f(exposed.y), f(exposed.z))
}

/// `(cos_outer, cos_inner)` of a spot cone with its angles clamped to
/// [`MIN_SPOT_ANGLE_RAD`, 90°) and `inner ≤ outer`, so the cone never rounds away.
pub fn spot_cone_cosines(outer_angle_rad: f32, inner_angle_rad: f32) -> (f32, f32) {
    let outer = outer_angle_rad.clamp(MIN_SPOT_ANGLE_RAD, 89.99f32.to_radians());
    let inner = inner_angle_rad.clamp(0.0, outer);
    (outer.cos(), inner.cos())
}

/// Finite-range window of a punctual light: `saturate(1 − (r/range)⁴)²`.
///
/// It is 1 near the light, falls smoothly and reaches exactly 0 at `r = range` (and stays 0
/// beyond), so a light's influence is bounded by its range sphere. `range <= 0` gives 0.
///
/// `range = +∞` is an unbounded light (KHR_lights_punctual: an undefined range "is assumed to
/// be infinite"): the window is exactly 1 at every distance, so the light follows pure
/// inverse-square. WGSL lets implementations assume no infinities, so GPU data never holds
/// this one: the mirror takes `unbounded: bool` instead, set from `LIGHT_FLAG_UNBOUNDED`
/// (see [`unbounded_cull_radius_m`] for the finite `range` such a light carries there).
#[allow(clippy::neg_cmp_op_on_partial_ord)] // the negation is what refuses NaN
pub fn range_window(distance_sq: f32, range: f32) -> f32 {
    if range == f32::INFINITY {
        return 1.0;
    }
    // `!(range > 0)` also refuses NaN.
    if !(range > 0.0) {
        return 0.0;
    }
    // range² underflows to 0 for range < 1e-19: keep the divisor normal (0/0 would be NaN).
    let ratio2 = distance_sq / (range * range).max(f32::MIN_POSITIVE);
    let f = (1.0 - ratio2 * ratio2).clamp(0.0, 1.0);
    f * f
}

/// Illuminance (lux, at normal incidence) below which an unbounded light is culled.
///
/// Dropping at most this much per light changes a white Lambertian surface's exposed
/// radiance by at most `UNBOUNDED_CUTOFF_LUX / π · exposure`: under one 8-bit output step
/// (1/255 after the sRGB curve, whose steepest slope is 12.92) for every EV100 ≥ 0: at EV100 0
/// it is 2.65·10⁻⁴, 0.87 of a step. The tonemapper's toe has slope ≤ 1 per channel, so a
/// saturated colour keeps that bound and white light lands far below it. See
/// [`unbounded_cutoff_exposed_error`].
pub const UNBOUNDED_CUTOFF_LUX: f32 = 1e-3;

/// Culling radius of an unbounded light (`range = +∞`) whose brightest direction and channel
/// emit `peak_cd` candela: `sqrt(peak_cd / UNBOUNDED_CUTOFF_LUX)`, where its inverse-square
/// illuminance falls to [`UNBOUNDED_CUTOFF_LUX`]; at least [`MIN_LIGHT_DISTANCE_M`].
///
/// Inside it the light is shaded exactly (no window); outside it the light is left out, and
/// the illuminance that leaves out is below [`UNBOUNDED_CUTOFF_LUX`]. Finite for every finite
/// `peak_cd`; a non-finite one gives the largest finite radius.
pub fn unbounded_cull_radius_m(peak_cd: f32) -> f32 {
    let peak = if peak_cd.is_nan() {
        0.0
    } else {
        peak_cd.max(0.0)
    };
    (peak / UNBOUNDED_CUTOFF_LUX)
        .sqrt()
        .clamp(MIN_LIGHT_DISTANCE_M, f32::MAX)
}

/// Upper bound of the exposed radiance that culling an unbounded light at
/// [`unbounded_cull_radius_m`] removes from a Lambertian surface of albedo `albedo` (≤ 1):
/// `UNBOUNDED_CUTOFF_LUX · albedo / π · exposure`.
pub fn unbounded_cutoff_exposed_error(albedo: f32, exposure: f32) -> f32 {
    UNBOUNDED_CUTOFF_LUX * albedo * std::f32::consts::FRAC_1_PI * exposure
}

/// Inverse-square falloff `1/r²` with r clamped to `max(source_radius, 1 cm)`.
pub fn inverse_square(distance_sq: f32, source_radius: f32) -> f32 {
    let r_min = source_radius.max(MIN_LIGHT_DISTANCE_M);
    1.0 / distance_sq.max(r_min * r_min)
}

/// Irradiance factor of a punctual light at squared distance `distance_sq`: `window(r)/r²`.
/// Multiply by the intensity in candela to get illuminance in lux (before N·L).
pub fn punctual_attenuation(distance_sq: f32, range: f32, source_radius: f32) -> f32 {
    inverse_square(distance_sq, source_radius) * range_window(distance_sq, range)
}

/// Spot-light cone factor.
///
/// `cd = −l·d` is the cosine between the spot's axis `d` and the direction from the light to the
/// surface (`l` points from the surface to the light). Hard mode is the seed's s(x): 1 inside
/// the outer cone (`cd ≥ cos θ_outer`), else 0. Smooth mode ramps from 0 at the outer angle to 1
/// at the inner angle and squares the ramp (as Filament does) so the edge has no visible kink.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // the negation is what refuses NaN
pub fn spot_factor(cd: f32, cos_outer: f32, cos_inner: f32, hard: bool) -> f32 {
    // Outside the cone, or NaN (a zero light-to-surface vector): unlit, in both modes.
    if !(cd >= cos_outer) {
        return 0.0;
    }
    if hard {
        return 1.0;
    }
    // Guard inner == outer (a zero-width ramp): behave like the hard cut-off.
    let width = (cos_inner - cos_outer).max(1e-4);
    let t = ((cd - cos_outer) / width).clamp(0.0, 1.0);
    t * t
}

/// GGX / Trowbridge-Reitz normal distribution `D(h)` with `alpha = roughness²`.
pub fn d_ggx(n_dot_h: f32, alpha: f32) -> f32 {
    // roughness → 0: D becomes a delta; keep α at the BRDF's floor so it stays finite.
    let alpha = alpha.max(MIN_PERCEPTUAL_ROUGHNESS * MIN_PERCEPTUAL_ROUGHNESS);
    let a2 = alpha * alpha;
    let f = (n_dot_h * a2 - n_dot_h) * n_dot_h + 1.0;
    a2 / (std::f32::consts::PI * f * f).max(1e-20)
}

/// Height-correlated Smith visibility `V = G / (4 N·L N·V)` (Heitz 2014, Filament's form).
pub fn v_smith_ggx_correlated(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let ggx_l = n_dot_v * (n_dot_l * n_dot_l * (1.0 - a2) + a2).sqrt();
    let ggx_v = n_dot_l * (n_dot_v * n_dot_v * (1.0 - a2) + a2).sqrt();
    0.5 / (ggx_v + ggx_l).max(1e-8)
}

/// Schlick's Fresnel with `f90 = saturate(50·0.33·max(F0))`, so that F0 = 0 (reflectance 0)
/// switches specular off entirely and leaves a pure Lambertian surface.
pub fn f_schlick(f0: Vec3, v_dot_h: f32) -> Vec3 {
    let f90 = (f0.x.max(f0.y).max(f0.z) * 50.0 * 0.33).clamp(0.0, 1.0);
    let fc = (1.0 - v_dot_h).clamp(0.0, 1.0).powi(5);
    f0 + (Vec3::splat(f90) - f0) * fc
}

/// Surface inputs of the BRDF, already decoded from the material.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceParams {
    /// Linear base colour (albedo for dielectrics, F0 for metals).
    pub base_color: Vec3,
    pub metallic: f32,
    /// Perceptual roughness in [0, 1]; clamped to [`MIN_PERCEPTUAL_ROUGHNESS`, 1].
    pub perceptual_roughness: f32,
    /// Filament's reflectance: dielectric F0 = 0.16·reflectance².
    pub reflectance: f32,
}

impl SurfaceParams {
    pub fn diffuse_color(&self) -> Vec3 {
        self.base_color * (1.0 - self.metallic)
    }
    pub fn f0(&self) -> Vec3 {
        let dielectric = 0.16 * self.reflectance * self.reflectance * (1.0 - self.metallic);
        Vec3::splat(dielectric) + self.base_color * self.metallic
    }
    #[allow(clippy::manual_clamp)] // clamp would propagate NaN
    pub fn alpha(&self) -> f32 {
        // max/min (not clamp): NaN roughness becomes the floor instead of NaN.
        let r = self
            .perceptual_roughness
            .max(MIN_PERCEPTUAL_ROUGHNESS)
            .min(1.0);
        r * r
    }
}

/// Lambert + GGX/Smith/Schlick BRDF times N·L: multiply by the light's illuminance (lux, at
/// normal incidence) to get outgoing radiance (nits). `n`, `v`, `l` are unit vectors; `v` and
/// `l` point away from the surface. Returns 0 for lights below the horizon.
pub fn brdf_times_n_dot_l(surface: &SurfaceParams, n: Vec3, v: Vec3, l: Vec3) -> Vec3 {
    let n_dot_l = n.dot(l);
    if n_dot_l <= 0.0 {
        return Vec3::ZERO;
    }
    // Grazing views: keep N·V away from 0 so V_smith stays finite (Filament's 1e-4 clamp).
    let n_dot_v = n.dot(v).abs().max(1e-4);
    // Written as hv / |hv| (not hv · (1/|hv|)) to round exactly like the WGSL mirror: GGX at
    // low roughness amplifies a one-ulp difference in h by ~1/α².
    let hv = v + l;
    let hl = hv.length();
    let h = if hl > 0.0 { hv / hl } else { n };
    let n_dot_h = n.dot(h).clamp(0.0, 1.0);
    let v_dot_h = v.dot(h).clamp(0.0, 1.0);
    let alpha = surface.alpha();
    let d = d_ggx(n_dot_h, alpha);
    let vis = v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha);
    let f = f_schlick(surface.f0(), v_dot_h);
    let specular = f * (d * vis);
    let diffuse = surface.diffuse_color() * std::f32::consts::FRAC_1_PI;
    (diffuse + specular) * n_dot_l
}

/// Exposure scale for an EV100 setting: `1 / (1.2 · 2^EV100)`.
///
/// From the saturation-based sensitivity model with ISO S = 100, lens/vignetting factor
/// q = 0.65 and the standard calibration constant K = 12.5: `L_max = 78 / (S·q) · 2^EV100`
/// = 1.2 · 2^EV100 nits maps to 1.0.
pub fn exposure_from_ev100(ev100: f32) -> f32 {
    1.0 / (1.2 * 2f32.powf(ev100))
}

/// Khronos PBR Neutral tonemapper (linear exposed colour → linear display colour in [0, 1]).
///
/// Chosen because it keeps base colours under moderate light unchanged (hue-preserving below
/// the compression start) and only desaturates highlights.
pub fn tonemap_pbr_neutral(color: Vec3) -> Vec3 {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    // NaN → 0 and Inf → HDR_MAX first: Inf would give Inf·0 = NaN below.
    let c = clamp_hdr(color);
    let x = c.x.min(c.y).min(c.z);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c - Vec3::splat(offset);
    let peak = c.x.max(c.y).max(c.z);
    if peak < START_COMPRESSION {
        return c;
    }
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c * (1.0 - g) + Vec3::splat(new_peak * g)
}

/// sRGB opto-electronic transfer function (linear \[0, 1\] → encoded \[0, 1\]).
pub fn srgb_encode(x: f32) -> f32 {
    // NaN → 0 (clamp would pass NaN through).
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// sRGB EOTF (encoded \[0, 1\] → linear), the exact inverse of [`srgb_encode`]. The GPU decodes
/// in the texture unit (`Rgba8UnormSrgb`); the CPU needs it for cookie images and the
/// reference's base-colour textures.
pub fn srgb_decode(x: f32) -> f32 {
    if x <= 0.040_45 {
        x / 12.92
    } else {
        ((x + 0.055) / 1.055).powf(2.4)
    }
}

pub mod area;
pub mod ibl;
pub mod ltc_fit;
pub mod sanitize;

#[cfg(test)]
mod tests;
