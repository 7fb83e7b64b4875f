// The shadow pass: casters' depth into one atlas tile (viewport + scissor = the tile), and the
// tile clear (a full-tile triangle writing depth 0 = far (reverse-Z), compare Always).
// Bindings: group 0 = the frame group (only `draws` is read); group 1 = this view's
// GpuShadowPassView (dynamic offset, one 256-byte slot per view). Depth only: no fragment stage.

#import antumbra::types::{GpuDraw}
#import antumbra::shadow_types::{GpuShadowPassView}

@group(0) @binding(2) var<storage, read> draws: array<GpuDraw>;
@group(1) @binding(0) var<uniform> shadow_view: GpuShadowPassView;

@vertex
fn vs_main(@location(0) position: vec3<f32>, @builtin(instance_index) draw: u32) -> @builtin(position) vec4<f32> {
    let world = draws[draw].world_from_local * vec4<f32>(position, 1.0);
    return shadow_view.clip_from_world * world;
}

@vertex
fn vs_clear(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}
