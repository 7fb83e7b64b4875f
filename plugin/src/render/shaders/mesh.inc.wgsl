// The mesh vertex stage and surface decoding shared by every geometry pass.
// Bindings: group 0 = frame (view, lights, draws); group 1 = base-colour texture
// (BASE_COLOR_TEXTURE permutations only). Modes put their own bindings at group 2+.

@group(0) @binding(0) var<uniform> view: GpuView;
@group(0) @binding(1) var<storage, read> lights: array<GpuLight>;
@group(0) @binding(2) var<storage, read> draws: array<GpuDraw>;
#if BASE_COLOR_TEXTURE
@group(1) @binding(0) var base_color_texture: texture_2d<f32>;
@group(1) @binding(1) var base_color_sampler: sampler;
#endif

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(instance_index) draw: u32,
}

struct VertexOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) draw: u32,
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    let d = draws[in.draw];
    let world = d.world_from_local * vec4<f32>(in.position, 1.0);
    var out: VertexOut;
    out.clip = view.clip_from_world * world;
    out.world_position = world.xyz;
    out.world_normal = d.normal_from_local * in.normal;
    out.uv = in.uv;
    out.draw = in.draw;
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
#if BASE_COLOR_TEXTURE
    base = base * textureSample(base_color_texture, base_color_sampler, in.uv);
#endif
    let v = normalize(view.camera_position - in.world_position);
    // Zero or denormal interpolated normals (degenerate geometry) fall back to facing the viewer.
    let nl = length(in.world_normal);
    let n = select(v, in.world_normal / nl, nl > 1e-20);
    return SurfacePoint(SurfaceParams(base.rgb, d.metallic, d.perceptual_roughness, d.reflectance), n, v,
        in.world_position, d.emissive);
}

// Exposed value, clamped to the f16 range so the HDR target never holds Inf.
fn exposed(radiance: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(clamp_hdr(radiance * view.exposure), 1.0);
}
