#define_import_path antumbra::fullscreen

// The full-screen triangle of the shadow-mask writers' passes (render/shadow/planar.wgsl,
// render/shadow/volume/stencil.wgsl): vertices 0, 1, 2 of a draw(0..3) cover the whole target
// with one triangle (clip x, y in {-1, 3}). Depth 0 (reverse-Z: the far plane): the writers
// draw it with the depth test `Always` and no depth write, so the depth never matters.
fn fullscreen_clip(i: u32) -> vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}
