// The sky: the environment's radiance (EnvironmentLight::sky_radiance) where no surface was
// drawn. A full-screen triangle at the far plane (depth 0, reverse Z), depth-tested
// GreaterEqual against the frame's depth, so it covers exactly the pixels (or, with MSAA,
// samples) still at the cleared far depth. Exposed and clamped like every surface
// (`exposed` in mesh.inc.wgsl); the tonemapper then treats it like the rest of the frame.
// Permutation: SHAPING_ANY + ENVIRONMENT (only frames with an environment draw a sky).

#import antumbra::types::{GpuView}
#import antumbra::brdf::{clamp_hdr}
#ifdef SHAPING_ANY
#import antumbra::shaping::{environment_sky}
#endif

@group(0) @binding(0) var<uniform> view: GpuView;

@vertex
fn vs_fullscreen(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let ndc = vec2<f32>(frag.x * view.viewport.z * 2.0 - 1.0, 1.0 - frag.y * view.viewport.w * 2.0);
    // A point on the near plane (depth 1) under the pixel; the view ray runs through it.
    let p = view.world_from_clip * vec4<f32>(ndc, 1.0, 1.0);
    let dir = p.xyz / p.w - view.camera_position;
    return vec4<f32>(clamp_hdr(environment_sky(dir) * view.exposure), 1.0);
}
