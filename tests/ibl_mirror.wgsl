// Evaluates the image-based specular functions of ibl.inc.wgsl on a batch of inputs, for
// comparison with plugin/src/shading/ibl.rs (see ibl_mirror.rs).

#import antumbra::brdf::{SurfaceParams}
#import antumbra::ibl::{dfg, env_specular, hammersley, ibl_alpha, importance_sample_ggx, reflect_view, specular_dominant_direction, specular_lod, to_world}

struct Sample {
    i0: vec4<f32>, // n_dot_v, perceptual roughness, xi
    i1: vec4<f32>, // n, alpha
    i2: vec4<f32>, // local direction, mip levels
    i3: vec4<f32>, // base colour, metallic
    i4: vec4<f32>, // reflectance, dfg (A, B), Hammersley index
    i5: vec4<f32>, // prefiltered radiance, Hammersley count
    i6: vec4<f32>, // v, -
}

struct Result {
    o0: vec4<f32>, // dfg(n_dot_v, roughness, 64), specular_lod, ibl_alpha
    o1: vec4<f32>, // importance_sample_ggx(xi, alpha), -
    o2: vec4<f32>, // to_world(local, n), -
    o3: vec4<f32>, // env_specular(surface, dfg, prefiltered), -
    o4: vec4<f32>, // reflect_view(v, n), -
    o5: vec4<f32>, // hammersley(i, count), -
    o6: vec4<f32>, // specular_dominant_direction(n, v as r, roughness), -
}

@group(0) @binding(0) var<storage, read> samples: array<Sample>;
@group(0) @binding(1) var<storage, read_write> results: array<Result>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&samples) {
        return;
    }
    let s = samples[id.x];
    let surface = SurfaceParams(s.i3.xyz, s.i3.w, s.i0.y, s.i4.x);
    var r: Result;
    r.o0 = vec4<f32>(dfg(s.i0.x, s.i0.y, 64u), specular_lod(s.i0.y, u32(s.i2.w)), ibl_alpha(s.i0.y));
    r.o1 = vec4<f32>(importance_sample_ggx(s.i0.zw, s.i1.w), 0.0);
    r.o2 = vec4<f32>(to_world(s.i2.xyz, s.i1.xyz), 0.0);
    r.o3 = vec4<f32>(env_specular(surface, s.i4.yz, s.i5.xyz), 0.0);
    r.o4 = vec4<f32>(reflect_view(s.i6.xyz, s.i1.xyz), 0.0);
    r.o5 = vec4<f32>(hammersley(u32(s.i4.w), u32(s.i5.w)), 0.0, 0.0);
    r.o6 = vec4<f32>(specular_dominant_direction(s.i1.xyz, s.i6.xyz, s.i0.y), 0.0);
    results[id.x] = r;
}
