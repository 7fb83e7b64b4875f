// Shadow-volume stencil passes. No #if; the full-screen triangle is the shared one.
// `vs_volume` draws the extruded clip-space triangles of `silhouette.wgsl` (depth test
// against the scene's depth, stencil counted, colour masked off: `fs_none`); `vs_fullscreen`
// + `fs_shadow` write V = 0 into the light's mask layer where the stencil count is not 0.

#import antumbra::fullscreen::fullscreen_clip

@vertex
fn vs_volume(@location(0) clip: vec4<f32>) -> @builtin(position) vec4<f32> {
    return clip;
}

@fragment
fn fs_none() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    return fullscreen_clip(i);
}

@fragment
fn fs_shadow() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
