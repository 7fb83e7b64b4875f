// Single-pass forward shading: each fragment loops over the frame's visible lights.
// Permutations: LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT / AMBIENT (light kinds present),
// BASE_COLOR_TEXTURE (material has a texture; adds bind group 1), SHADOWS (the frame has
// shadowed lights; adds bind group 3, see shadow.inc.wgsl; with SHADOW_DEFER the shadowed
// lights' lookups run only where they light the pixel), TRANSPARENT (the transparent pass:
// alpha = the material's opacity, blended over the opaque frame).
// The forward-family shaders (clustered, tiled forward, multipass) share `opacity` below.

#import antumbra::frame::{view}
#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_receives}
#endif
#import antumbra::light_loop::{shade_deferred_lights, shade_light_index, shade_light_or_defer, unlit_radiance}
#import antumbra::opacity::{opacity}


@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
#ifdef TRANSPARENT
    let alpha = opacity(in);
#endif
    let sp = surface_point(in);
    var color = unlit_radiance(sp);
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
#ifndef TRANSPARENT
    // Screen-mask lights read this pixel (the transparent pass leaves them lit).
    shadow_at_pixel(vec2<u32>(in.clip.xy));
#endif
#else
    let receives = false;
#endif
#ifdef SHADOW_DEFER
    // Shadowed lights are looked up only where they light the pixel (light_loop.inc.wgsl).
    var deferred = 0u;
    for (var i = 0u; i < view.light_count; i++) {
        color += shade_light_or_defer(i, sp, receives, &deferred);
    }
    color += shade_deferred_lights(sp, deferred);
#else
    for (var i = 0u; i < view.light_count; i++) {
        color += shade_light_index(i, sp, receives);
    }
#endif
#ifdef TRANSPARENT
    return vec4<f32>(exposed(color).rgb, alpha);
#else
    return exposed(color);
#endif
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
