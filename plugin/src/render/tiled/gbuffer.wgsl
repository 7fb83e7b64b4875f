// Tiled deferred G-buffer pass (MRT): 0 = exposed unlit radiance (emitted, ambient, environment /
// irradiance volume) into the HDR
// target, 1 = base colour + metallic (Rgba16Float), 2 = octahedral normal + perceptual
// roughness + reflectance (Rgba16Float; the reflectance's sign is the receives-shadows bit,
// receives.inc.wgsl); depth into the shared reverse-Z depth buffer.
// Permutations: the unlit kinds (AMBIENT, ENVIRONMENT/ENV_*, IRRADIANCE_VOLUME: the other
// light kinds add nothing here), BASE_COLOR_TEXTURE, SHADOWS
// (bind group 3: reads the draw's receives bit).

#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#ifdef SHADOWS
#import antumbra::shadow::{shadow_receives}
#endif
#import antumbra::light_loop::{unlit_radiance}
#import antumbra::receives::{gbuffer_pack_receives}
#import antumbra::tiled::{oct_encode}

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
#ifdef SHADOWS
    let receives = shadow_receives(in.draw);
#else
    let receives = true;
#endif
    out.normal_roughness_reflectance = vec4<f32>(oct_encode(sp.n), sp.s.perceptual_roughness,
        gbuffer_pack_receives(sp.s.reflectance, receives));
    return out;
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
