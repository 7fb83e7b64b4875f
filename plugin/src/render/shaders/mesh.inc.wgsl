#define_import_path antumbra::mesh
#import antumbra::types::{GpuDraw}
#import antumbra::frame::{draws, view}
#import antumbra::brdf::{SurfaceParams, clamp_hdr}

// The mesh vertex stage and surface decoding shared by every geometry pass.
// Bindings: group 0 = frame (view, lights, draws); group 1 = the material's textures and the
// mesh's tangents (BASE_COLOR_TEXTURE permutations, i.e. the material has any texture; see
// render/material.rs). Modes put their own bindings at group 2+. `surface_point` mirrors
// `surface::apply_maps` (Rust), which the CPU reference calls.

#ifdef BASE_COLOR_TEXTURE
@group(1) @binding(0) var base_color_texture: texture_2d<f32>;
@group(1) @binding(1) var base_color_sampler: sampler;
@group(1) @binding(2) var metallic_roughness_texture: texture_2d<f32>;
@group(1) @binding(3) var normal_texture: texture_2d<f32>;
@group(1) @binding(4) var emissive_texture: texture_2d<f32>;
@group(1) @binding(5) var<storage, read> tangents: array<vec4<f32>>;
#endif

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(instance_index) draw: u32,
#ifdef BASE_COLOR_TEXTURE
    @builtin(vertex_index) vertex: u32,
#endif
}

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) draw: u32,
#ifdef BASE_COLOR_TEXTURE
    // xyz: world tangent (along +u); w: bitangent sign, flipped by mirroring transforms.
    @location(4) world_tangent: vec4<f32>,
#endif
}

#ifdef BASE_COLOR_TEXTURE
fn world_tangent(d: GpuDraw, vertex: u32) -> vec4<f32> {
    let t = tangents[vertex];
    let linear = mat3x3<f32>(d.world_from_local[0].xyz, d.world_from_local[1].xyz,
        d.world_from_local[2].xyz);
    let flip = select(1.0, -1.0, determinant(linear) < 0.0);
    return vec4<f32>(linear * t.xyz, t.w * flip);
}

// The normal-mapped unit normal (surface::perturb_normal): tangent-space (texel·2 − 1) ×
// (scale, scale, 1) in the frame (T, w·(N × T), N), T orthogonalised against N.
fn perturb_normal(n: vec3<f32>, t: vec4<f32>, texel: vec3<f32>, scale: f32) -> vec3<f32> {
    let tl = (texel * 2.0 - 1.0) * vec3<f32>(scale, scale, 1.0);
    let tll = length(tl);
    let ts = select(vec3<f32>(0.0, 0.0, 1.0), tl / tll, tll > 0.0);
    let t3 = t.xyz - n * dot(n, t.xyz);
    let t3l = length(t3);
    // A vector orthogonal to n when the tangent is degenerate (Duff et al. 2017, as Rust).
    let sgn = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sgn + n.z);
    let fallback = vec3<f32>(n.x * n.y * a, sgn + n.y * n.y * a, -n.y);
    let tangent = select(fallback, t3 / t3l, t3l > 0.0);
    let bitangent = cross(n, tangent) * select(1.0, -1.0, t.w < 0.0);
    let p = tangent * ts.x + bitangent * ts.y + n * ts.z;
    let pl = length(p);
    return select(n, p / pl, pl > 0.0);
}
#endif

fn mesh_vertex(in: VertexIn) -> VertexOut {
    let d = draws[in.draw];
    let world = d.world_from_local * vec4<f32>(in.position, 1.0);
    var out: VertexOut;
    out.clip = view.clip_from_world * world;
    out.world_position = world.xyz;
    out.world_normal = d.normal_from_local * in.normal;
    out.uv = in.uv;
    out.draw = in.draw;
#ifdef BASE_COLOR_TEXTURE
    out.world_tangent = world_tangent(d, in.vertex);
#endif
    return out;
}

// A shaded point: material, unit normal, unit view vector, position, emitted radiance.
struct SurfacePoint {
    s: SurfaceParams,
    n: vec3<f32>,
    v: vec3<f32>,
    p: vec3<f32>,
    emissive: vec3<f32>,
}

fn surface_point(in: VertexOut) -> SurfacePoint {
    let d = draws[in.draw];
    var base = d.base_color;
    var metallic = d.metallic;
    var roughness = d.perceptual_roughness;
    var emissive = d.emissive;
    let v = normalize(view.camera_position - in.world_position);
    // Zero or denormal interpolated normals (degenerate geometry) fall back to facing the viewer.
    let nl = length(in.world_normal);
    var n = select(v, in.world_normal / nl, nl > 1e-20);
#ifdef BASE_COLOR_TEXTURE
    // glTF: factors × texels (absent maps are white placeholders; normal_scale 0 = no map).
    base = base * textureSample(base_color_texture, base_color_sampler, in.uv);
    let mr = textureSample(metallic_roughness_texture, base_color_sampler, in.uv);
    metallic = clamp(metallic * mr.b, 0.0, 1.0);
    roughness = clamp(roughness * mr.g, 0.0, 1.0);
    emissive = emissive * textureSample(emissive_texture, base_color_sampler, in.uv).rgb;
    let texel = textureSample(normal_texture, base_color_sampler, in.uv).rgb;
    n = perturb_normal(n, in.world_tangent, texel, d.normal_scale);
#endif
    return SurfacePoint(SurfaceParams(base.rgb, metallic, roughness, d.reflectance), n, v,
        in.world_position, emissive);
}

// Exposed value, clamped to the f16 range so the HDR target never holds Inf.
fn exposed(radiance: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(clamp_hdr(radiance * view.exposure), 1.0);
}
