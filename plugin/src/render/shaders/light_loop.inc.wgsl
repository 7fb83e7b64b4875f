#define_import_path antumbra::light_loop
#import antumbra::types::{GpuLight, LIGHT_DIRECTIONAL, LIGHT_DISK, LIGHT_POINT, LIGHT_RECT, LIGHT_SPOT}
#import antumbra::frame::{lights, view}
#import antumbra::brdf::{PI, surface_diffuse_color}
#ifdef SHAPING_ANY
#import antumbra::shaping::{diffuse_irradiance, environment_specular}
#endif
#import antumbra::lighting::{shade_directional, shade_point, shade_spot}
#ifdef AREA_LIGHTS
#import antumbra::area::{shade_area}
#endif
#import antumbra::mesh::{SurfacePoint}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_factor, shadow_is_shadowed, shadow_light, shadow_light_source}
#endif

// One light's reflected radiance, dispatched on its kind. Only the kinds present in the frame
// are compiled in (LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT / AREA_LIGHTS), so absent kinds
// cost no branch.

fn shade_light(light: GpuLight, sp: SurfacePoint) -> vec3<f32> {
    var c = vec3<f32>(0.0);
#ifdef LIGHT_DIRECTIONAL
    if light.kind == LIGHT_DIRECTIONAL {
        c = shade_directional(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
#ifdef LIGHT_POINT
    if light.kind == LIGHT_POINT {
        c = shade_point(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
#ifdef LIGHT_SPOT
    if light.kind == LIGHT_SPOT {
        c = shade_spot(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
#ifdef AREA_LIGHTS
    // Rectangles and disks (LTC; shadowed like the others, by shade_light_index: L · V).
    if light.kind == LIGHT_RECT || light.kind == LIGHT_DISK {
        c = shade_area(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
    return c;
}

// Emitted plus ambient radiance (the parts that do not depend on any light), and the
// environment's diffuse and specular terms. Every mode computes it where the whole surface
// is known (forward passes, G-buffer passes, the deferred-lighting material pass), so the
// environment's specular is the same in all of them.
fn unlit_radiance(sp: SurfacePoint) -> vec3<f32> {
    var c = sp.emissive;
#ifdef AMBIENT
    c += surface_diffuse_color(sp.s) * view.ambient;
#endif
#ifdef DIFFUSE_GI
    c += surface_diffuse_color(sp.s) * (diffuse_irradiance(sp.p, sp.n) * (1.0 / PI));
#endif
#ifdef ENVIRONMENT
    c += environment_specular(sp.s, sp.n, sp.v);
#endif
    return c;
}

#ifdef SHADOWS
#endif

// Light i of `lights` at sp, times its shadow visibility where `receives` (SHADOWS only:
// `shadow_receives(draw)` or the G-buffer's bit). The shadow lookup is skipped where the
// light contributes nothing (back-facing, outside the cone or range).
fn shade_light_index(i: u32, sp: SurfacePoint, receives: bool) -> vec3<f32> {
    var c = shade_light(lights[i], sp);
#ifdef SHADOWS
    if receives && any(c > vec3<f32>(0.0)) {
        c *= shadow_factor(i, sp.p, sp.n);
    }
#endif
    return c;
}

#ifdef SHADOW_DEFER
// Forward's and Clustered's light loops with several shadowed lights (`SHADOW_DEFER`, chosen by
// the renderer when the frame has 2 or more shadowed lights, all FrameLights entries below 32; see
// render/shadow/mod.rs "Cost"). llvmpipe runs both sides of every `if` and at least one
// iteration of every loop, so the `if` in `shade_light_index` skips nothing: every shadowed
// light pays its whole lookup at every pixel, even outside its cone or range. A loop's trip
// count, though, is real (the largest over the SIMD lanes): the first loop adds the lights
// that need no lookup and marks in `deferred` (bit i = FrameLights entry i) the shadowed ones
// that light this pixel; the second loop evaluates only those, each with its lookup.
fn shade_light_or_defer(i: u32, sp: SurfacePoint, receives: bool, deferred: ptr<function, u32>) -> vec3<f32> {
    let c = shade_light(lights[i], sp);
    let shadowed = receives && shadow_is_shadowed(shadow_light(i));
    *deferred |= select(0u, 1u << i, shadowed && any(c > vec3<f32>(0.0)));
    return select(c, vec3<f32>(0.0), shadowed);
}

// The lights marked by `shade_light_or_defer`, times their visibility: one iteration per
// marked light (the most any lane has), each re-evaluating that light's BRDF (cheaper than
// keeping every light's radiance in a per-pixel array, which llvmpipe scatters lane by lane).
fn shade_deferred_lights(sp: SurfacePoint, deferred: u32) -> vec3<f32> {
    var bits = deferred;
    var color = vec3<f32>(0.0);
    while bits != 0u {
        let i = firstTrailingBit(bits);
        bits &= bits - 1u;
        color += shade_light(shadow_light_source(i), sp) * shadow_factor(i, sp.p, sp.n);
    }
    return color;
}
#endif
