// Single-pass forward shading: each fragment loops over the frame's visible lights.
// Permutations: LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT / AMBIENT (light kinds present),
// BASE_COLOR_TEXTURE (material has a texture; adds bind group 1).

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"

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
    @builtin(position) clip: vec4<f32>,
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

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let d = draws[in.draw];
    var base = d.base_color;
#if BASE_COLOR_TEXTURE
    base = base * textureSample(base_color_texture, base_color_sampler, in.uv);
#endif
    let s = SurfaceParams(base.rgb, d.metallic, d.perceptual_roughness, d.reflectance);
    // Zero or denormal interpolated normals (degenerate geometry) fall back to facing the viewer.
    let v = normalize(view.camera_position - in.world_position);
    let nl = length(in.world_normal);
    let n = select(v, in.world_normal / nl, nl > 1e-20);
    let p = in.world_position;
    var color = d.emissive;
#if AMBIENT
    color += surface_diffuse_color(s) * view.ambient;
#endif
    for (var i = 0u; i < view.light_count; i++) {
        let light = lights[i];
#if LIGHT_DIRECTIONAL
        if light.kind == LIGHT_DIRECTIONAL {
            color += shade_directional(light, s, n, v);
        }
#endif
#if LIGHT_POINT
        if light.kind == LIGHT_POINT {
            color += shade_point(light, s, p, n, v);
        }
#endif
#if LIGHT_SPOT
        if light.kind == LIGHT_SPOT {
            color += shade_spot(light, s, p, n, v);
        }
#endif
    }
    // Exposed value, clamped to the f16 range so the HDR target never holds Inf.
    return vec4<f32>(min(color * view.exposure, vec3<f32>(65504.0)), 1.0);
}
