#define_import_path antumbra::tonemap
#import antumbra::brdf::{clamp_hdr, is_nan_f32}

// Mirrors tonemap_pbr_neutral and srgb_encode in plugin/src/shading/mod.rs.
// Needs lighting.inc.wgsl (clamp_hdr, is_nan_f32) included first.

fn tonemap_pbr_neutral(color_in: vec3<f32>) -> vec3<f32> {
    let start_compression = 0.8 - 0.04;
    let desaturation = 0.15;
    // NaN → 0 and Inf → HDR_MAX first (clamp_hdr, lighting.inc.wgsl): Inf would give Inf·0.
    var c = clamp_hdr(color_in);
    let x = min(c.x, min(c.y, c.z));
    let offset = select(0.04, x - 6.25 * x * x, x < 0.08);
    c = c - vec3<f32>(offset);
    let peak = max(c.x, max(c.y, c.z));
    if peak < start_compression {
        return c;
    }
    let d = 1.0 - start_compression;
    let new_peak = 1.0 - d * d / (peak + d - start_compression);
    c = c * (new_peak / peak);
    let g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return c * (1.0 - g) + vec3<f32>(new_peak * g);
}

fn srgb_encode(x_in: f32) -> f32 {
    let x = clamp(select(x_in, 0.0, is_nan_f32(x_in)), 0.0, 1.0);
    if x <= 0.0031308 {
        return 12.92 * x;
    }
    return 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}
