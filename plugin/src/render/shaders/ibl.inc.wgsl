#define_import_path antumbra::ibl
#import antumbra::brdf::{MIN_PERCEPTUAL_ROUGHNESS, PI, SurfaceParams, surface_f0, v_smith_ggx_correlated}

// Image-based specular light, mirrored from plugin/src/shading/ibl.rs (same names, same steps;
// tests/ibl_mirror.rs compares both on random inputs). The split sum: prefiltered radiance
// toward the reflection times F0·A + F90·B. Included by lighting.inc.wgsl in ENVIRONMENT
// permutations only (others carry none of it).

// ibl::hammersley: point i of an n-point Hammersley set.
fn hammersley(i: u32, n: u32) -> vec2<f32> {
    return vec2<f32>(f32(i) / f32(max(n, 1u)), f32(reverseBits(i)) * 2.3283064e-10);
}

fn ibl_alpha(perceptual_roughness: f32) -> f32 {
    let r = clamp(perceptual_roughness, MIN_PERCEPTUAL_ROUGHNESS, 1.0);
    return r * r;
}

// ibl::importance_sample_ggx: a GGX half vector in the tangent frame (z = normal).
fn importance_sample_ggx(xi: vec2<f32>, alpha: f32) -> vec3<f32> {
    let a2 = alpha * alpha;
    let phi = 2.0 * PI * xi.x;
    let cos2 = clamp((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y), 0.0, 1.0);
    let cos_theta = sqrt(cos2);
    let sin_theta = sqrt(max(1.0 - cos2, 0.0));
    return vec3<f32>(sin_theta * cos(phi), sin_theta * sin(phi), cos_theta);
}

// ibl::to_world: `local` (z up) in the frame of unit normal n (Duff et al. 2017).
fn to_world(local: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let bt = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return t * local.x + bt * local.y + n * local.z;
}

// ibl::dfg: (A, B) at N·V for a perceptual roughness, by `samples` GGX samples.
fn dfg(n_dot_v: f32, perceptual_roughness: f32, samples: u32) -> vec2<f32> {
    let alpha = ibl_alpha(perceptual_roughness);
    let nv = clamp(n_dot_v, 1e-4, 1.0);
    let v = vec3<f32>(sqrt(max(1.0 - nv * nv, 0.0)), 0.0, nv);
    var sum = vec2<f32>(0.0);
    for (var i = 0u; i < samples; i++) {
        let h = importance_sample_ggx(hammersley(i, samples), alpha);
        let v_dot_h = dot(v, h);
        let l = h * (2.0 * v_dot_h) - v;
        let n_dot_l = l.z;
        if n_dot_l > 0.0 && v_dot_h > 0.0 {
            let n_dot_h = max(h.z, 1e-8);
            let g = v_smith_ggx_correlated(nv, n_dot_l, alpha) * 4.0 * n_dot_l * v_dot_h / n_dot_h;
            let x = clamp(1.0 - v_dot_h, 0.0, 1.0);
            let fc = x * x * x * x * x;
            sum += vec2<f32>(g * (1.0 - fc), g * fc);
        }
    }
    return sum / f32(max(samples, 1u));
}

// ibl::specular_lod: the mip of a `levels`-level prefiltered chain holding the roughness.
fn specular_lod(perceptual_roughness: f32, levels: u32) -> f32 {
    return clamp(perceptual_roughness, 0.0, 1.0) * f32(max(levels, 1u) - 1u);
}

// ibl::env_specular: prefiltered radiance × (F0·A + F90·B).
fn env_specular(s: SurfaceParams, dfg_ab: vec2<f32>, prefiltered: vec3<f32>) -> vec3<f32> {
    let f0 = surface_f0(s);
    let f90 = clamp(max(f0.x, max(f0.y, f0.z)) * 50.0 * 0.33, 0.0, 1.0);
    return prefiltered * (f0 * dfg_ab.x + vec3<f32>(f90 * dfg_ab.y));
}

// ibl::reflect_view: v (toward the viewer) reflected about n.
fn reflect_view(v: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return n * (2.0 * dot(n, v)) - v;
}

// ibl::specular_dominant_direction: the lookup direction, r leaning toward n with roughness
// (Lagarde & de Rousiers 2014); n when the lerp cancels out.
fn specular_dominant_direction(n: vec3<f32>, r: vec3<f32>, perceptual_roughness: f32) -> vec3<f32> {
    let alpha = ibl_alpha(perceptual_roughness);
    let smooth_ = 1.0 - alpha;
    let s = smooth_ * (sqrt(smooth_) + alpha);
    let d = mix(n, r, s);
    let len2 = dot(d, d);
    return select(n, d * inverseSqrt(len2), len2 > 1e-20);
}
