// Planar projected shadows into the screen-space shadow mask (render/shadow/planar.rs).
// No defs (one variant); GpuView and GpuDraw come from the types module (checked against
// render/gpu_types.rs there); GpuPlanarProjection mirrors render/shadow/planar.rs (a test
// checks it with naga).
//
// vs_scene: the frame's mesh transform only (the planar depth pre-pass and the receiver
// marking use this one function, so the marking's depth `Equal` test meets the pre-pass bit
// for bit). vs_caster/fs_caster: a caster projected onto the receiver's plane by
// S = (P·L)·I − L·Pᵀ, discarded where S·x has w ≤ 0 (at or beyond the light's height) or
// where x is not on the light's side of the plane; writes V = 0. vs_fullscreen/fs_darken:
// the cheap variant's alpha-blended darkening.

#import antumbra::types::{GpuDraw, GpuView}
#import antumbra::fullscreen::fullscreen_clip

struct GpuPlanarProjection {
    // S, rebased to the render origin, scaled so its largest entry is 1.
    shadow_from_world: mat4x4<f32>,
    // The receiver's plane (unit normal, light on the positive side), rebased.
    plane: vec4<f32>,
    // x: the smallest caster height kept (metres); y: the cheap variant's opacity.
    params: vec4<f32>,
}

@group(0) @binding(0) var<uniform> view: GpuView;
@group(0) @binding(2) var<storage, read> draws: array<GpuDraw>;
@group(1) @binding(0) var<uniform> projection: GpuPlanarProjection;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @builtin(instance_index) draw: u32,
}

struct SceneOut {
    @invariant @builtin(position) clip: vec4<f32>,
}

@vertex
fn vs_scene(in: VertexIn) -> SceneOut {
    let world = draws[in.draw].world_from_local * vec4<f32>(in.position, 1.0);
    return SceneOut(view.clip_from_world * world);
}

// The receiver marking's fragment stage: the stencil does the work; no colour is written
// (the pipeline's write mask is empty).
@fragment
fn fs_mark() -> @location(0) vec4<f32> {
    return vec4<f32>(1.0);
}

struct CasterOut {
    @builtin(position) clip: vec4<f32>,
    // x: P·x of the caster point (its height over the plane); y: w of S·x. Both are affine
    // in the caster's triangle, and the clip position is linear in it, so perspective-correct
    // interpolation gives their exact values at each fragment.
    @location(0) height_w: vec2<f32>,
}

@vertex
fn vs_caster(in: VertexIn) -> CasterOut {
    let world = draws[in.draw].world_from_local * vec4<f32>(in.position, 1.0);
    let projected = projection.shadow_from_world * world;
    var out: CasterOut;
    out.clip = view.clip_from_world * projected;
    out.height_w = vec2<f32>(dot(projection.plane, world), projected.w);
    return out;
}

@fragment
fn fs_caster(in: CasterOut) -> @location(0) vec4<f32> {
    if in.height_w.x < projection.params.x || in.height_w.y <= 0.0 {
        discard;
    }
    return vec4<f32>(0.0);
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_clip(i);
}

@fragment
fn fs_darken() -> @location(0) vec4<f32> {
    // Blended SrcAlpha / OneMinusSrcAlpha over V: V·(1 − opacity).
    return vec4<f32>(0.0, 0.0, 0.0, projection.params.y);
}
