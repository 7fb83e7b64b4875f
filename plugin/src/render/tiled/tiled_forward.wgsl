// Tiled forward shading: after the depth pre-pass and tile culling, each fragment loops over
// the directional lights and over its 8×8 list tile's light list only.
// Permutations as forward.wgsl (light kinds present, BASE_COLOR_TEXTURE, SHADOWS, TRANSPARENT:
// the transparent pass, reading lists culled from the camera's near plane).
// Bindings: group 0 frame, group 1 material texture, group 2 tile params + lists, group 3
// shadows (SHADOWS only).

#include "types.inc.wgsl"
#include "lighting.inc.wgsl"
#include "mesh.inc.wgsl"
#include "light_loop.inc.wgsl"
#include "tiled.inc.wgsl"
#include "opacity.inc.wgsl"
#include "heat.inc.wgsl"

@group(2) @binding(0) var<uniform> tile_params: TileParams;
@group(2) @binding(1) var<storage, read> tile_counts: array<u32>;
@group(2) @binding(2) var<storage, read> tile_lists: array<u32>;
#if COUNT_EVALS
// Benchmarks: (fragment, punctual light) evaluations (stages::EvalCounter).
@group(2) @binding(3) var<storage, read_write> eval_count: atomic<u32>;
#endif

#if FORCE_EARLY_DEPTH
@early_depth_test(force)
#endif
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
#if TRANSPARENT
    let alpha = opacity(in);
#endif
    let sp = surface_point(in);
    var color = unlit_radiance(sp);
#if SHADOWS
    let receives = shadow_receives(in.draw);
#if !TRANSPARENT
    // Screen-mask lights read this pixel (the transparent pass leaves them lit).
    shadow_at_pixel(vec2<u32>(in.clip.xy));
#endif
#else
    let receives = false;
#endif
    for (var i = 0u; i < tile_params.first_punctual; i++) {
        color += shade_light_index(i, sp, receives);
    }
    let tile = vec2<u32>(in.clip.xy) / LIST_TILE_SIZE;
    let t = tile.y * tile_params.list_tiles.x + tile.x;
    let n = tile_counts[t];
#if COUNT_EVALS
    atomicAdd(&eval_count, n);
#endif
#if DEBUG_HEATMAP
    // DebugView::TileLightCount: the tile's list length instead of the shading.
    return vec4<f32>(heat(n), 1.0);
#else
    for (var j = 0u; j < n; j++) {
        color += shade_light_index(tile_lists[t * tile_params.list_capacity + j], sp, receives);
    }
#if TRANSPARENT
    return vec4<f32>(exposed(color).rgb, alpha);
#else
    return exposed(color);
#endif
#endif
}
