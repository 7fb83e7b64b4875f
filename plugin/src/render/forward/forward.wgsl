// Single-pass forward shading: each fragment loops over the frame's visible lights.
// Permutations: LIGHT_DIRECTIONAL / LIGHT_POINT / LIGHT_SPOT / AMBIENT (light kinds present),
// BASE_COLOR_TEXTURE (material has a texture; adds bind group 1).

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
#include "light_loop.inc.wgsl"

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let sp = surface_point(in);
    var color = unlit_radiance(sp);
    for (var i = 0u; i < view.light_count; i++) {
        color += shade_light(lights[i], sp);
    }
    return exposed(color);
}
