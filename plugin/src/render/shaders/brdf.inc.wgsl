#define_import_path antumbra::brdf
#import antumbra::types::{GpuLight, LIGHT_FLAG_UNBOUNDED}

// The light and BRDF math, mirrored from plugin/src/shading/mod.rs (same names, same guards).
// Change both sides together; a GPU test compares them on random inputs.

const PI: f32 = 3.14159265358979;
const MIN_PERCEPTUAL_ROUGHNESS: f32 = 0.045;
const MIN_LIGHT_DISTANCE_M: f32 = 0.01;
const HDR_MAX: f32 = 65504.0;
const MIN_NORMAL_LENGTH_SQ: f32 = 1e-30;
const F32_MIN_POSITIVE: f32 = 1.17549435e-38;

// NaN test on the bits: `x != x` may be folded away by fast-math shader compilers.
fn is_nan_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7fffffffu) > 0x7f800000u;
}

fn is_finite_f32(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// v / |v|, or fallback for zero, denormal or non-finite v (degenerate geometry).
fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let l2 = dot(v, v);
    if l2 > MIN_NORMAL_LENGTH_SQ && is_finite_f32(l2) {
        return v * (1.0 / sqrt(l2));
    }
    return fallback;
}

// Exposed radiance as written to the f16 HDR target: NaN → 0, clamped to [0, HDR_MAX]. Every
// mode writes its radiance through this, so the target never holds Inf/NaN.
fn clamp_hdr(exposed: vec3<f32>) -> vec3<f32> {
    let x = select(exposed.x, 0.0, is_nan_f32(exposed.x));
    let y = select(exposed.y, 0.0, is_nan_f32(exposed.y));
    let z = select(exposed.z, 0.0, is_nan_f32(exposed.z));
    return clamp(vec3<f32>(x, y, z), vec3<f32>(0.0), vec3<f32>(HDR_MAX));
}

// `unbounded` stands for Rust's `range = +inf` (WGSL may assume no infinities, so GPU data
// never holds one): the window is exactly 1 and the light follows pure inverse-square.
fn range_window(distance_sq: f32, range: f32, unbounded: bool) -> f32 {
    if unbounded {
        return 1.0;
    }
    if !(range > 0.0) {
        return 0.0;
    }
    let ratio2 = distance_sq / max(range * range, F32_MIN_POSITIVE);
    let f = clamp(1.0 - ratio2 * ratio2, 0.0, 1.0);
    return f * f;
}

fn inverse_square(distance_sq: f32, source_radius: f32) -> f32 {
    let r_min = max(source_radius, MIN_LIGHT_DISTANCE_M);
    return 1.0 / max(distance_sq, r_min * r_min);
}

fn punctual_attenuation(distance_sq: f32, range: f32, source_radius: f32, unbounded: bool) -> f32 {
    return inverse_square(distance_sq, source_radius) * range_window(distance_sq, range, unbounded);
}

fn light_unbounded(light: GpuLight) -> bool {
    return (light.flags & LIGHT_FLAG_UNBOUNDED) != 0u;
}

fn spot_factor(cd: f32, cos_outer: f32, cos_inner: f32, hard: bool) -> f32 {
    if !(cd >= cos_outer) || is_nan_f32(cd) {
        return 0.0;
    }
    if hard {
        return 1.0;
    }
    let width = max(cos_inner - cos_outer, 1e-4);
    let t = clamp((cd - cos_outer) / width, 0.0, 1.0);
    return t * t;
}

fn d_ggx(n_dot_h: f32, alpha_in: f32) -> f32 {
    let alpha = max(alpha_in, MIN_PERCEPTUAL_ROUGHNESS * MIN_PERCEPTUAL_ROUGHNESS);
    let a2 = alpha * alpha;
    let f = (n_dot_h * a2 - n_dot_h) * n_dot_h + 1.0;
    return a2 / max(PI * f * f, 1e-20);
}

fn v_smith_ggx_correlated(n_dot_v: f32, n_dot_l: f32, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let ggx_l = n_dot_v * sqrt(n_dot_l * n_dot_l * (1.0 - a2) + a2);
    let ggx_v = n_dot_l * sqrt(n_dot_v * n_dot_v * (1.0 - a2) + a2);
    return 0.5 / max(ggx_v + ggx_l, 1e-8);
}

fn f_schlick(f0: vec3<f32>, v_dot_h: f32) -> vec3<f32> {
    let f90 = clamp(max(f0.x, max(f0.y, f0.z)) * 50.0 * 0.33, 0.0, 1.0);
    let x = clamp(1.0 - v_dot_h, 0.0, 1.0);
    let fc = x * x * x * x * x;
    return f0 + (vec3<f32>(f90) - f0) * fc;
}

struct SurfaceParams {
    base_color: vec3<f32>,
    metallic: f32,
    perceptual_roughness: f32,
    reflectance: f32,
}

fn surface_diffuse_color(s: SurfaceParams) -> vec3<f32> {
    return s.base_color * (1.0 - s.metallic);
}

fn surface_f0(s: SurfaceParams) -> vec3<f32> {
    let dielectric = 0.16 * s.reflectance * s.reflectance * (1.0 - s.metallic);
    return vec3<f32>(dielectric) + s.base_color * s.metallic;
}

fn surface_alpha(s: SurfaceParams) -> f32 {
    let r = min(max(s.perceptual_roughness, MIN_PERCEPTUAL_ROUGHNESS), 1.0);
    return r * r;
}

// Lambert + GGX/Smith/Schlick times N·L; n, v, l unit, v and l away from the surface.
fn brdf_times_n_dot_l(s: SurfaceParams, n: vec3<f32>, v: vec3<f32>, l: vec3<f32>) -> vec3<f32> {
    let n_dot_l = dot(n, l);
    if n_dot_l <= 0.0 {
        return vec3<f32>(0.0);
    }
    let n_dot_v = max(abs(dot(n, v)), 1e-4);
    let hv = v + l;
    let hl = length(hv);
    let h = select(n, hv / hl, hl > 0.0);
    let n_dot_h = clamp(dot(n, h), 0.0, 1.0);
    let v_dot_h = clamp(dot(v, h), 0.0, 1.0);
    let alpha = surface_alpha(s);
    let d = d_ggx(n_dot_h, alpha);
    let vis = v_smith_ggx_correlated(n_dot_v, n_dot_l, alpha);
    let f = f_schlick(surface_f0(s), v_dot_h);
    let specular = f * (d * vis);
    let diffuse = surface_diffuse_color(s) * (1.0 / PI);
    return (diffuse + specular) * n_dot_l;
}
