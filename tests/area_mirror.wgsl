// Evaluates the area-light functions of area.inc.wgsl on a batch of inputs, for comparison
// with plugin/src/shading/area.rs (see area_mirror.rs).

#import antumbra::brdf::{SurfaceParams}
#import antumbra::area::{AreaGeometry, area_distance_sq, area_form_factors, area_light_radiance, edge_integral, ltc_lookup}

struct Sample {
    center: vec4<f32>,   // xyz, disk (> 0.5)
    normal: vec4<f32>,   // xyz, range
    tangent: vec4<f32>,  // xyz, unbounded (> 0.5)
    size: vec4<f32>,     // half width, half height, roughness, metallic
    base: vec4<f32>,     // base colour, reflectance
    p: vec4<f32>,
    n: vec4<f32>,
    v: vec4<f32>,
}

struct Result {
    radiance: vec4<f32>, // area_light_radiance, distance_sq
    ff: vec4<f32>,       // area_form_factors
    ltc_m: vec4<f32>,    // ltc_lookup(roughness, n·v).m
    extra: vec4<f32>,    // magnitude, edge_integral(p, n), cosine weight
}

@group(0) @binding(0) var<storage, read> samples: array<Sample>;
@group(0) @binding(1) var<storage, read_write> results: array<Result>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&samples) {
        return;
    }
    let s = samples[id.x];
    let surface = SurfaceParams(s.base.xyz, s.size.w, s.size.z, s.base.w);
    let g = AreaGeometry(s.center.xyz, s.normal.xyz, s.tangent.xyz, s.size.xy, s.center.w > 0.5);
    let luminance = vec3<f32>(1.0, 0.5, 0.25);
    var r: Result;
    r.radiance = vec4<f32>(
        area_light_radiance(surface, g, luminance, s.normal.w, s.tangent.w > 0.5, s.p.xyz, s.n.xyz, s.v.xyz),
        area_distance_sq(g, s.p.xyz),
    );
    r.ff = area_form_factors(surface, g, s.p.xyz, s.n.xyz, s.v.xyz);
    let ltc = ltc_lookup(s.size.z, dot(s.n.xyz, s.v.xyz));
    r.ltc_m = ltc.m;
    r.extra = vec4<f32>(ltc.magnitude, edge_integral(s.p.xyz, s.n.xyz), ltc.cosine_weight);
    results[id.x] = r;
}
