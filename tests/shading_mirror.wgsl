// Evaluates every shared light/BRDF/tonemap function of lighting.inc.wgsl and tonemap.inc.wgsl
// on a batch of inputs, for comparison with plugin/src/shading (see shading_mirror.rs).

#import antumbra::brdf::{SurfaceParams, brdf_times_n_dot_l, clamp_hdr, d_ggx, f_schlick, inverse_square, normalize_or, punctual_attenuation, range_window, spot_factor, surface_f0, v_smith_ggx_correlated}
#import antumbra::tonemap::{srgb_encode, tonemap_pbr_neutral}

struct Sample {
    i0: vec4<f32>, // distance_sq, range, radius, cd
    i1: vec4<f32>, // cos_outer, cos_inner, n_dot_h, alpha
    i2: vec4<f32>, // n_dot_v, n_dot_l, v_dot_h, perceptual roughness
    i3: vec4<f32>, // base colour, metallic
    i4: vec4<f32>, // n, reflectance
    i5: vec4<f32>, // v, srgb input
    i6: vec4<f32>, // l, -
    i7: vec4<f32>, // tonemap input colour, -
    i8: vec4<f32>, // normalize_or input, -
    i9: vec4<f32>, // clamp_hdr input, -
}

struct Result {
    o0: vec4<f32>, // range_window, inverse_square, punctual_attenuation, spot hard
    o1: vec4<f32>, // spot smooth, d_ggx, v_smith, srgb_encode
    o2: vec4<f32>, // f_schlick(f0, v_dot_h)
    o3: vec4<f32>, // brdf_times_n_dot_l
    o4: vec4<f32>, // tonemap_pbr_neutral
    o5: vec4<f32>, // normalize_or(i8, +Z)
    o6: vec4<f32>, // clamp_hdr(i9)
    o7: vec4<f32>, // unbounded (Rust: range = +inf): range_window, punctual_attenuation, -, -
}

@group(0) @binding(0) var<storage, read> samples: array<Sample>;
@group(0) @binding(1) var<storage, read_write> results: array<Result>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&samples) {
        return;
    }
    let s = samples[id.x];
    let surface = SurfaceParams(s.i3.xyz, s.i3.w, s.i2.w, s.i4.w);
    var r: Result;
    r.o0 = vec4<f32>(
        range_window(s.i0.x, s.i0.y, false),
        inverse_square(s.i0.x, s.i0.z),
        punctual_attenuation(s.i0.x, s.i0.y, s.i0.z, false),
        spot_factor(s.i0.w, s.i1.x, s.i1.y, true),
    );
    r.o1 = vec4<f32>(
        spot_factor(s.i0.w, s.i1.x, s.i1.y, false),
        d_ggx(s.i1.z, s.i1.w),
        v_smith_ggx_correlated(s.i2.x, s.i2.y, s.i1.w),
        srgb_encode(s.i5.w),
    );
    r.o2 = vec4<f32>(f_schlick(surface_f0(surface), s.i2.z), 0.0);
    r.o3 = vec4<f32>(brdf_times_n_dot_l(surface, s.i4.xyz, s.i5.xyz, s.i6.xyz), 0.0);
    r.o4 = vec4<f32>(tonemap_pbr_neutral(s.i7.xyz), 0.0);
    r.o5 = vec4<f32>(normalize_or(s.i8.xyz, vec3<f32>(0.0, 0.0, 1.0)), 0.0);
    r.o6 = vec4<f32>(clamp_hdr(s.i9.xyz), 0.0);
    r.o7 = vec4<f32>(
        range_window(s.i0.x, s.i0.y, true),
        punctual_attenuation(s.i0.x, s.i0.y, s.i0.z, true),
        0.0,
        0.0,
    );
    results[id.x] = r;
}
