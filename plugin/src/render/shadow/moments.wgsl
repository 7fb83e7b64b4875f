// The moment pass: turns re-rendered depth tiles into blurred moment tiles (VSM/ESM/EVSM/MSM).
// Per tile, two full-tile triangles (vs_tile; viewport = the tile):
//   fs_horizontal: depth atlas → linear depth → moments, Gaussian-blurred along x → scratch
//                  (the tile at the scratch's origin);
//   fs_vertical:   scratch, Gaussian-blurred along y → the tile's rect in the moment atlas.
// Taps are clamped to the tile, so a tile never reads its neighbours. Both blurs are
// separable halves of one 2D Gaussian of σ = sigma_texels over ±rect.w texels.
// Bindings: group 0 = the tile's GpuMomentTile (dynamic offset, one 256-byte slot per tile) and
// the source texture (binding 1: depth atlas; binding 2: scratch).

#import antumbra::shadow_types::{GpuMomentTile, shadow_linear_depth, shadow_moments}

@group(0) @binding(0) var<uniform> tile: GpuMomentTile;
@group(0) @binding(1) var depth_atlas: texture_depth_2d;
@group(0) @binding(2) var scratch: texture_2d<f32>;

@vertex
fn vs_tile(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

fn weight(i: i32) -> f32 {
    let s = max(tile.sigma_texels, 1e-3);
    return exp(-0.5 * f32(i * i) / (s * s));
}

@fragment
fn fs_horizontal(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    // Scratch texel (tile-local): the viewport sits at the scratch's origin.
    let local = vec2<i32>(pos.xy);
    let size = i32(tile.rect.z);
    let origin = vec2<i32>(tile.rect.xy);
    let r = i32(tile.rect.w);
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    for (var i = -r; i <= r; i++) {
        let x = clamp(local.x + i, 0, size - 1);
        let d = textureLoad(depth_atlas, origin + vec2<i32>(x, local.y), 0);
        let z = shadow_linear_depth(d, tile.depth_near_m, tile.depth_far_m, tile.orthographic != 0u);
        let w = weight(i);
        sum += w * shadow_moments(tile.technique, z, tile.exponents);
        total += w;
    }
    return sum / total;
}

@fragment
fn fs_vertical(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let local = vec2<i32>(pos.xy) - vec2<i32>(tile.rect.xy);
    let size = i32(tile.rect.z);
    let r = i32(tile.rect.w);
    var sum = vec4<f32>(0.0);
    var total = 0.0;
    for (var i = -r; i <= r; i++) {
        let y = clamp(local.y + i, 0, size - 1);
        let w = weight(i);
        sum += w * textureLoad(scratch, vec2<i32>(local.x, y), 0);
        total += w;
    }
    return sum / total;
}
