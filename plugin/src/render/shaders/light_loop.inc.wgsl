// One light's reflected radiance, dispatched on its kind. Only the kinds present in the frame
// are compiled in (LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT), so absent kinds cost no branch.

fn shade_light(light: GpuLight, sp: SurfacePoint) -> vec3<f32> {
    var c = vec3<f32>(0.0);
#if LIGHT_DIRECTIONAL
    if light.kind == LIGHT_DIRECTIONAL {
        c = shade_directional(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
#if LIGHT_POINT
    if light.kind == LIGHT_POINT {
        c = shade_point(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
#if LIGHT_SPOT
    if light.kind == LIGHT_SPOT {
        c = shade_spot(light, sp.s, sp.p, sp.n, sp.v);
    }
#endif
    return c;
}

// Emitted plus ambient radiance (the parts that do not depend on any light).
fn unlit_radiance(sp: SurfacePoint) -> vec3<f32> {
    var c = sp.emissive;
#if AMBIENT
    c += surface_diffuse_color(sp.s) * view.ambient;
#endif
#if DIFFUSE_GI
    c += surface_diffuse_color(sp.s) * (diffuse_irradiance(sp.p, sp.n) * (1.0 / PI));
#endif
    return c;
}

#if SHADOWS
#include "shadow.inc.wgsl"
#endif

// Light i of `lights` at sp, times its shadow visibility where `receives` (SHADOWS only:
// `shadow_receives(draw)` or the G-buffer's bit). The shadow lookup is skipped where the
// light contributes nothing (back-facing, outside the cone or range).
fn shade_light_index(i: u32, sp: SurfacePoint, receives: bool) -> vec3<f32> {
    var c = shade_light(lights[i], sp);
#if SHADOWS
    if receives && any(c > vec3<f32>(0.0)) {
        c *= shadow_factor(i, sp.p, sp.n);
    }
#endif
    return c;
}
