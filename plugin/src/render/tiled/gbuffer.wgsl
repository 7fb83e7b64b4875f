// Tiled deferred G-buffer pass (MRT): 0 = exposed emitted + ambient radiance into the HDR
// target, 1 = base colour + metallic (Rgba16Float), 2 = octahedral normal + perceptual
// roughness + reflectance (Rgba16Float); depth into the shared reverse-Z depth buffer.
// Permutations: AMBIENT (the other light kinds add nothing here), BASE_COLOR_TEXTURE.

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
#include "light_loop.inc.wgsl"
#include "tiled.inc.wgsl"

struct GBufferOut {
    @location(0) unlit: vec4<f32>,
    @location(1) base_metallic: vec4<f32>,
    @location(2) normal_roughness_reflectance: vec4<f32>,
}

@fragment
fn fs_main(in: VertexOut) -> GBufferOut {
    let sp = surface_point(in);
    var out: GBufferOut;
    out.unlit = exposed(unlit_radiance(sp));
    out.base_metallic = vec4<f32>(sp.s.base_color, sp.s.metallic);
    out.normal_roughness_reflectance = vec4<f32>(oct_encode(sp.n), sp.s.perceptual_roughness,
        sp.s.reflectance);
    return out;
}
