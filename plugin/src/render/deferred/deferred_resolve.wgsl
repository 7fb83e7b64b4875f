// Deferred resolve: adds the small remainders of the split sums (see split_sum.inc.wgsl) to
// the HDR target, once per pixel.

@group(0) @binding(0) var lo_target: texture_2d<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(textureLoad(lo_target, vec2<i32>(frag.xy), 0).rgb, 0.0);
}
