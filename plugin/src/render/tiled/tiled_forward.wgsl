// Tiled forward shading: after the depth pre-pass and tile culling, each fragment loops over
// the directional lights and over its 16×16 tile's light list only.
// Permutations as forward.wgsl (light kinds present, BASE_COLOR_TEXTURE).
// Bindings: group 0 frame, group 1 material texture, group 2 tile params + lists.

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
#include "light_loop.inc.wgsl"
#include "tiled.inc.wgsl"

@group(2) @binding(0) var<uniform> tile_params: TileParams;
@group(2) @binding(1) var<storage, read> tile_counts: array<u32>;
@group(2) @binding(2) var<storage, read> tile_lists: array<u32>;

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let sp = surface_point(in);
    var color = unlit_radiance(sp);
    for (var i = 0u; i < tile_params.first_punctual; i++) {
        color += shade_light(lights[i], sp);
    }
    let tile = vec2<u32>(in.clip.xy) / TILE_SIZE;
    let t = tile.y * tile_params.tiles.x + tile.x;
    let n = tile_counts[t];
    for (var j = 0u; j < n; j++) {
        color += shade_light(lights[tile_lists[t * TILE_CAPACITY + j]], sp);
    }
    return exposed(color);
}
