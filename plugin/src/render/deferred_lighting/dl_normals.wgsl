// Deferred lighting, pass 1 (`normals`): depth and the thin G-buffer. Rgba16Float: octahedral
// normal xy, perceptual roughness, Y(F0) (the light pass's per-light Fresnel). Values are
// rounded to the nearest f16 first, as the adapter's stores truncate.
// Permutations: BASE_COLOR_TEXTURE (metals take F0 from the base colour), SHADOWS (bind group
// 3: the draw's receives-shadows bit goes into the sign of Y(F0), receives.inc.wgsl).

#import antumbra::brdf::{surface_f0}
#import antumbra::mesh::{VertexIn, VertexOut, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_receives}
#endif
#import antumbra::receives::{gbuffer_pack_receives}
#import antumbra::octahedral::{oct_encode}
#import antumbra::split_sum::{f16_nearest}
#import antumbra::dl_common::{luminance}
#ifdef SHADOWS
#endif

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let sp = surface_point(in);
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
#else
    let receives = true;
#endif
    return f16_nearest(vec4<f32>(oct_encode(sp.n), sp.s.perceptual_roughness,
        gbuffer_pack_receives(luminance(surface_f0(sp.s)), receives)));
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
