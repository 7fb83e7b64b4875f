// Deferred lighting, pass 1 (`normals`): depth and the thin G-buffer. Rgba16Float: octahedral
// normal xy, perceptual roughness, Y(F0) (the light pass's per-light Fresnel). Values are
// rounded to the nearest f16 first, as the adapter's stores truncate.
// Permutations: BASE_COLOR_TEXTURE (metals take F0 from the base colour), SHADOWS (bind group
// 3: the draw's receives-shadows bit goes into the sign of Y(F0), receives.inc.wgsl).

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
#include "octahedral.inc.wgsl"
#include "split_sum.inc.wgsl"
#include "dl_common.inc.wgsl"
#include "receives.inc.wgsl"
#if SHADOWS
#include "shadow.inc.wgsl"
#endif

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let sp = surface_point(in);
#if SHADOWS
    let receives = shadow_receives(in.draw);
#else
    let receives = true;
#endif
    return f16_nearest(vec4<f32>(oct_encode(sp.n), sp.s.perceptual_roughness,
        gbuffer_pack_receives(luminance(surface_f0(sp.s)), receives)));
}
