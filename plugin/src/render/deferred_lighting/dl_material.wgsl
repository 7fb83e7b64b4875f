// Deferred lighting, pass 3 (`material`): the meshes again (depth Equal), each pixel reads its
// light buffer texel and applies its material:
//   L = diffuse_colour / π · Σ E(n·l)  +  tint · Σ E·D·V·F_y·(n·l)  +  unlit
// tint = F(n·v) / Y(F(n·v)) colours the specular of metals (1 for dielectrics): per-light
// Fresnel is computed for the grey Y(F0) (see the module docs).
// Permutations: the unlit kinds (AMBIENT, ENVIRONMENT/ENV_*, IRRADIANCE_VOLUME: unlit_radiance
// at the mesh's own position and normal), BASE_COLOR_TEXTURE (adds bind group 1).

#import antumbra::frame::{view}
#import antumbra::brdf::{PI, f_schlick, surface_diffuse_color, surface_f0}
#import antumbra::mesh::{VertexIn, VertexOut, exposed, mesh_vertex, surface_point}
#import antumbra::light_loop::{unlit_radiance}
#import antumbra::dl_common::{luminance}

@group(2) @binding(0) var light_buffer: texture_2d<f32>;
@group(2) @binding(1) var light_buffer_rb: texture_2d<f32>;

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let sp = surface_point(in);
    let px = vec2<i32>(in.clip.xy);
    let lb = min(textureLoad(light_buffer, px, 0), vec4<f32>(65504.0)) / view.exposure;
    let rb = min(textureLoad(light_buffer_rb, px, 0).rg, vec2<f32>(65504.0)) / view.exposure;
    // Green from the luminance (it has the largest weight, so rounding errs least there).
    let spec = vec3<f32>(rb.x, max((lb.a - 0.2126 * rb.x - 0.0722 * rb.y) / 0.7152, 0.0), rb.y);
    // The accumulated specular has Fresnel for a grey F0 per light; coloured F0 (metals) adds
    // its tint, taken at n·v with luminance 1 (exactly 1 for dielectrics).
    let f_nv = f_schlick(surface_f0(sp.s), max(abs(dot(sp.n, sp.v)), 1e-4));
    let f_y = luminance(f_nv);
    let tint = select(vec3<f32>(0.0), f_nv / f_y, f_y > 0.0);
    let specular = tint * spec;
    let diffuse = surface_diffuse_color(sp.s) * (1.0 / PI) * lb.rgb;
    return exposed(diffuse + specular + unlit_radiance(sp));
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    return mesh_vertex(in);
}
