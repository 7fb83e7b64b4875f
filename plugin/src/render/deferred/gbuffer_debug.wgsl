// G-buffer debug views (DebugView::Depth / Normal / BaseColor / MetallicRoughness): a
// full-screen pass that writes one channel of the G-buffer into the HDR target instead of the
// lit image. One view feature per module: DEBUG_DEPTH, DEBUG_NORMAL, DEBUG_BASE_COLOR,
// DEBUG_METALLIC_ROUGHNESS; THIN: DeferredLighting's thin G-buffer (normal, roughness, Y(F0);
// no base colour or metallic). Sky pixels (depth 0) are black.

#import antumbra::receives::{gbuffer_unpack}
#import antumbra::octahedral::{oct_decode}

#ifdef THIN
@group(0) @binding(0) var thin_gbuffer: texture_2d<f32>;
@group(0) @binding(1) var gbuffer_depth: texture_depth_2d;
#else
@group(0) @binding(0) var gbuffer_base: texture_2d<f32>;
@group(0) @binding(1) var gbuffer_normal: texture_2d<f32>;
@group(0) @binding(2) var gbuffer_depth: texture_depth_2d;
#endif

@vertex
fn vs_fullscreen(@builtin(vertex_index) vertex: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((vertex << 1u) & 2u), f32(vertex & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let px = vec2<i32>(frag.xy);
    let depth = textureLoad(gbuffer_depth, px, 0);
    if depth <= 0.0 {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
#ifdef THIN
    let nr = textureLoad(thin_gbuffer, px, 0);
#else
    let base = textureLoad(gbuffer_base, px, 0);
    let nr = textureLoad(gbuffer_normal, px, 0);
#endif
    var c = vec3<f32>(0.0);
#ifdef DEBUG_DEPTH
    c = vec3<f32>(sqrt(sqrt(depth)));
#endif
#ifdef DEBUG_NORMAL
    c = oct_decode(nr.xy) * 0.5 + 0.5;
#endif
#ifdef DEBUG_BASE_COLOR
    c = base.rgb;
#endif
#ifdef DEBUG_METALLIC_ROUGHNESS
#ifdef THIN
    c = vec3<f32>(0.0, nr.z, gbuffer_unpack(nr.w));
#else
    c = vec3<f32>(base.a, nr.z, 0.0);
#endif
#endif
    return vec4<f32>(c, 1.0);
}
