// Shadow-volume stencil passes. Self-contained: no #include, no #if.
// `vs_volume` draws the extruded clip-space triangles of `silhouette.wgsl` (depth test
// against the scene's depth, stencil counted, colour masked off: `fs_none`); `vs_fullscreen`
// + `fs_shadow` write V = 0 into the light's mask layer where the stencil count is not 0.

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
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.5, 1.0);
}

@fragment
fn fs_shadow() -> @location(0) vec4<f32> {
    return vec4<f32>(0.0);
}
