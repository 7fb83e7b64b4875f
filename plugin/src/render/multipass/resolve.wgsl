// Multi-pass resolve: the sum of the 4 f16 accumulators (base + lights), in f32, into HDR.
// MSAA: the accumulators are four multisampled textures; the pass runs per sample (it reads
// `sample_index`) into the multisampled HDR target, which is then resolved as in Forward.

#ifdef MSAA
@group(0) @binding(0) var accumulator0: texture_multisampled_2d<f32>;
@group(0) @binding(1) var accumulator1: texture_multisampled_2d<f32>;
@group(0) @binding(2) var accumulator2: texture_multisampled_2d<f32>;
@group(0) @binding(3) var accumulator3: texture_multisampled_2d<f32>;
#else
@group(0) @binding(0) var accumulators: texture_2d_array<f32>;
#endif

@vertex
fn vs_fullscreen(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

#ifdef MSAA
@fragment
fn fs_main(
    @builtin(position) frag: vec4<f32>,
    @builtin(sample_index) sample: u32,
) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    let s = i32(sample);
    let sum = textureLoad(accumulator0, p, s).rgb + textureLoad(accumulator1, p, s).rgb
        + textureLoad(accumulator2, p, s).rgb + textureLoad(accumulator3, p, s).rgb;
    return vec4<f32>(min(sum, vec3<f32>(65504.0)), 1.0);
}
#else
@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let p = vec2<i32>(frag.xy);
    var sum = vec3<f32>(0.0);
    for (var i = 0; i < 4; i++) {
        sum += textureLoad(accumulators, p, i, 0).rgb;
    }
    return vec4<f32>(min(sum, vec3<f32>(65504.0)), 1.0);
}
#endif
