// Deferred G-buffer pass: every opaque mesh writes its material and normal, plus the radiance
// that needs no light (emitted + ambient + environment / irradiance volume) straight into the
// HDR target, so the light passes only add. Permutations: the unlit kinds (AMBIENT,
// ENVIRONMENT/ENV_*, IRRADIANCE_VOLUME), BASE_COLOR_TEXTURE (adds bind group 1), SHADOWS (bind
// group 3: the draw's receives-shadows bit goes into the sign of RT1.a, receives.inc.wgsl),
// NO_REMAINDER (no remainder target: the whole unlit radiance into HDR, see render::workarounds).

#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_receives}
#endif
#import antumbra::light_loop::{unlit_radiance}
#import antumbra::receives::{gbuffer_pack_receives}
#import antumbra::octahedral::{oct_encode}
#import antumbra::split_sum::{f16_nearest, split_hi}

struct GBufferOut {
    // Rgba16Float: base colour, metallic (rounded to the nearest f16 before the store).
    @location(0) base_metallic: vec4<f32>,
    // Rgba16Float: octahedral normal, perceptual roughness, reflectance (sign: receives).
    @location(1) normal_roughness: vec4<f32>,
    // The HDR target: exposed unlit radiance, split (see split_sum.inc.wgsl).
    @location(2) unlit_hi: vec4<f32>,
#ifndef NO_REMAINDER
    // Rgba16Float remainder target, resolved into HDR after the lights.
    @location(3) unlit_lo: vec4<f32>,
#endif
}

@fragment
fn fs_main(in: VertexOut) -> GBufferOut {
    let sp = surface_point(in);
    var out: GBufferOut;
    out.base_metallic = f16_nearest(vec4<f32>(sp.s.base_color, sp.s.metallic));
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
#else
    let receives = true;
#endif
    out.normal_roughness = f16_nearest(vec4<f32>(oct_encode(sp.n), sp.s.perceptual_roughness,
        gbuffer_pack_receives(sp.s.reflectance, receives)));
    let unlit = exposed(unlit_radiance(sp));
#ifdef NO_REMAINDER
    out.unlit_hi = vec4<f32>(unlit.rgb, 1.0);
#else
    let hi = split_hi(unlit.rgb);
    out.unlit_hi = vec4<f32>(hi, 1.0);
    out.unlit_lo = vec4<f32>(unlit.rgb - hi, 0.0);
#endif
    return out;
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
