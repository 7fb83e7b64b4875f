// Multi-pass resolve: the sum of the 4 f16 accumulators (base + lights), in f32, into HDR.

@group(0) @binding(0) var accumulators: texture_2d_array<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    var sum = vec3<f32>(0.0);
    for (var i = 0; i < 4; i++) {
        sum += textureLoad(accumulators, p, i, 0).rgb;
    }
    return vec4<f32>(min(sum, vec3<f32>(65504.0)), 1.0);
}
