#define_import_path antumbra::opacity
#import antumbra::frame::{draws}
#import antumbra::mesh::{VertexOut, base_color_sampler, base_color_texture}

// The opacity of a draw's fragment for the transparent pass (TRANSPARENT permutations): the
// material's alpha times the base-colour texture's. Call it first in fs_main (uniform
// control flow, for the texture sample). Needs mesh.inc.wgsl.

#ifdef TRANSPARENT
fn opacity(in: VertexOut) -> f32 {
    var a = draws[in.draw].base_color.a;
#ifdef BASE_COLOR_TEXTURE
    a *= textureSample(base_color_texture, base_color_sampler, in.uv).a;
#endif
    return clamp(a, 0.0, 1.0);
}
#endif
