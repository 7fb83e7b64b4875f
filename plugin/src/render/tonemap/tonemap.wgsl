// Full-screen pass: exposed HDR radiance → PBR Neutral → display target.
// Permutation SRGB_ENCODE: the target is not an *Srgb format, so encode in the shader.

#import antumbra::tonemap::{srgb_encode, tonemap_pbr_neutral}

@group(0) @binding(0) var hdr: texture_2d<f32>;
// xy: the viewport's top-left corner in the target (the HDR target is the viewport's size).
@group(0) @binding(1) var<uniform> viewport_origin: vec4<u32>;

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the screen.
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let texel = vec2<i32>(frag.xy) - vec2<i32>(viewport_origin.xy);
    let exposed = textureLoad(hdr, texel, 0).rgb;
    let mapped = tonemap_pbr_neutral(exposed);
#ifdef SRGB_ENCODE
    return vec4<f32>(srgb_encode(mapped.r), srgb_encode(mapped.g), srgb_encode(mapped.b), 1.0);
#else
    return vec4<f32>(mapped, 1.0);
#endif
}
