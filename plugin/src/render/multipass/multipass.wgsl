// Forward multi-pass: a base pass (emitted + ambient, writes depth) and then one additive draw
// per (mesh, light touching it), each shading a single light on the base pass's depth (Equal).
// Permutations: LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT / AMBIENT, BASE_COLOR_TEXTURE,
// SHADOWS (bind group 3: each light draw is multiplied by that light's shadow visibility).
// Both passes use the same vertex function with an @invariant position, so Equal holds.
// Radiance accumulates in 4 f16 accumulators (light i → i mod 4), summed by resolve.wgsl.

#import antumbra::frame::{draws, view}
#import antumbra::mesh::{SurfacePoint, VertexIn, VertexOut, exposed, surface_point, world_tangent}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_receives}
#endif
#import antumbra::light_loop::{shade_light_index, unlit_radiance}

// Per light-pass instance: (draw index, light index).
@group(2) @binding(0) var<storage, read> pairs: array<vec2<u32>>;

struct MultiPassOut {
    @invariant @builtin(position) clip: vec4<f32>,
    @location(0) world_position: vec3<f32>,
    @location(1) world_normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) @interpolate(flat) draw: u32,
    @location(4) @interpolate(flat) light: u32,
#ifdef BASE_COLOR_TEXTURE
    @location(5) tangent: vec4<f32>,
#endif
}

fn mesh_vertex(in: VertexIn, draw: u32, light: u32) -> MultiPassOut {
    let d = draws[draw];
    let world = d.world_from_local * vec4<f32>(in.position, 1.0);
    var out: MultiPassOut;
    out.clip = view.clip_from_world * world;
    out.world_position = world.xyz;
    out.world_normal = d.normal_from_local * in.normal;
    out.uv = in.uv;
    out.draw = draw;
    out.light = light;
#ifdef BASE_COLOR_TEXTURE
    out.tangent = world_tangent(d, in.vertex);
#endif
    return out;
}

// Base pass: instance index = draw index.
@vertex
fn vs_base(in: VertexIn) -> MultiPassOut {
    return mesh_vertex(in, in.draw, 0u);
}

// Light pass: instance index = pair index.
@vertex
fn vs_light(in: VertexIn) -> MultiPassOut {
    let pair = pairs[in.draw];
    return mesh_vertex(in, pair.x, pair.y);
}

fn surface(in: MultiPassOut) -> SurfacePoint {
#ifdef BASE_COLOR_TEXTURE
    return surface_point(VertexOut(in.clip, in.world_position, in.world_normal, in.uv, in.draw,
        in.tangent));
#else
    return surface_point(VertexOut(in.clip, in.world_position, in.world_normal, in.uv, in.draw));
#endif
}

@fragment
fn fs_base(in: MultiPassOut) -> @location(0) vec4<f32> {
    return exposed(unlit_radiance(surface(in)));
}

// The light pass writes one accumulator per draw (the pipeline's write mask picks which).
struct Accumulate {
    @location(0) a0: vec4<f32>,
    @location(1) a1: vec4<f32>,
    @location(2) a2: vec4<f32>,
    @location(3) a3: vec4<f32>,
}

@fragment
fn fs_light(in: MultiPassOut) -> Accumulate {
    let sp = surface(in);
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
    shadow_at_pixel(vec2<u32>(in.clip.xy));
#else
    let receives = false;
#endif
    let l = shade_light_index(in.light, sp, receives);
    let c = exposed(l);
    return Accumulate(c, c, c, c);
}
