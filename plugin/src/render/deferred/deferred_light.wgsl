// Deferred light pass: one light volume per light (see light_volume.inc.wgsl) shades the
// G-buffer surface under each covered pixel with the same shade_* functions as Forward and adds
// the exposed result to the HDR target (split, see split_sum.inc.wgsl). One light-kind feature per module:
// LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT; SHADOWS (bind group 3): times the light's
// shadow visibility where the G-buffer's receives bit is set; NO_REMAINDER: the whole sum into
// HDR (no remainder target, see render::workarounds).

#import antumbra::frame::{lights, view}
#import antumbra::brdf::{SurfaceParams, clamp_hdr}
#import antumbra::lighting::{shade_directional, shade_point, shade_spot}
#import antumbra::mesh::{VertexIn, VertexOut, mesh_vertex}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_at_pixel, shadow_factor}
#endif
#import antumbra::receives::{gbuffer_receives, gbuffer_unpack}
#import antumbra::octahedral::{oct_decode}
#import antumbra::split_sum::{split_hi}
#import antumbra::light_volume::{VolumeOut, volume_area, volume_fullscreen, volume_point, volume_spot_cone, volume_spot_sphere, world_at_pixel}
#ifdef AREA_LIGHTS
#import antumbra::area::{shade_area}
#endif

// Group 1, not 2: light shaders have no material texture, and a gap at group 1 is what
// wgpu 30 re-binds wrongly (see deferred_lighting's material pass).
@group(1) @binding(0) var gbuffer_base: texture_2d<f32>;
@group(1) @binding(1) var gbuffer_normal: texture_2d<f32>;
@group(1) @binding(2) var gbuffer_depth: texture_depth_2d;

// Alpha 0: the G-buffer pass wrote alpha 1 and the additive light passes keep it.
struct LightOut {
    @location(0) hi: vec4<f32>,
#ifndef NO_REMAINDER
    @location(1) lo: vec4<f32>,
#endif
}

@fragment
fn fs_main(in: VolumeOut) -> LightOut {
    let px = vec2<i32>(in.clip.xy);
    let p = world_at_pixel(in.clip.xy, textureLoad(gbuffer_depth, px, 0));
    let base = textureLoad(gbuffer_base, px, 0);
    let nr = textureLoad(gbuffer_normal, px, 0);
    let s = SurfaceParams(base.rgb, base.a, nr.z, gbuffer_unpack(nr.w));
    let n = oct_decode(nr.xy);
    let v = normalize(view.camera_position - p);
    let light = lights[in.light];
    var c = vec3<f32>(0.0);
#ifdef LIGHT_DIRECTIONAL
    c = shade_directional(light, s, p, n, v);
#endif
#ifdef LIGHT_POINT
    c = shade_point(light, s, p, n, v);
#endif
#ifdef LIGHT_SPOT
    c = shade_spot(light, s, p, n, v);
#endif
#ifdef AREA_LIGHTS
    c = shade_area(light, s, p, n, v);
#endif
#ifdef SHADOWS
    if gbuffer_receives(nr.w) && any(c > vec3<f32>(0.0)) {
        shadow_at_pixel(vec2<u32>(px));
        c *= shadow_factor(in.light, p, n);
    }
#endif
    let e = clamp_hdr(c * view.exposure);
#ifdef NO_REMAINDER
    return LightOut(vec4<f32>(e, 0.0));
#else
    let hi = split_hi(e);
    return LightOut(vec4<f32>(hi, 0.0), vec4<f32>(e - hi, 0.0));
#endif
}

// The vertex entry points: light_volume_entries.wgsl, appended to this file (see there).
